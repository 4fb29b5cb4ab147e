//! Gravity-offset calibration (reference/pendulum-notes.md §10): while the pendulums balance,
//! the true pendulum angle averages zero, so the mean measured pendulum angle per plane is
//! the tilt of the motion-capture frame. Store it and subtract it from both angles of the
//! plane (`agent.set_gravity_offset`).
//!
//! ```rhai
//! // setup: octomag-1x3d
//! import "emns/gravity" as gravity;
//! let a = rig().agent("a");
//! a.release();
//! let est = gravity::calibrate([a], #{ duration_s: 5.0 });  // #{ a: [φ, θ] }
//! gravity::save(est, "octomag-1x3d");
//! gravity::apply([a], est);
//! ```

import "emns/util" as util;

/// Average the measured pendulum angles of balancing agents over `duration_s` (default
/// 20 s, after `settle_s` = 2 s); returns #{ name: [φ_mean, θ_mean] } (rad).
fn calibrate(agents, opts) {
    wait(util::get(opts, "settle_s", 2.0));
    let n = 0;
    let sums = #{};
    for a in agents { sums[a.name] = [0.0, 0.0]; }
    let steps = to_int(util::get(opts, "duration_s", 20.0) / rig().period());
    for k in 0..steps {
        wait(rig().period());
        for a in agents {
            let m = a.angles();
            let s = sums[a.name];
            s[0] += m.phi;
            s[1] += m.theta;
            sums[a.name] = s;
        }
        n += 1;
    }
    let est = #{};
    for a in agents {
        let s = sums[a.name];
        est[a.name] = [s[0] / n, s[1] / n];
    }
    est
}

/// Subtract the estimated offsets from the agents' measured angles from now on.
fn apply(agents, est) {
    for a in agents {
        if a.name in est {
            let e = est[a.name];
            a.set_gravity_offset(e[0], e[1]);
        }
    }
}

/// Store the estimate under `name`.
fn save(est, name) { store_save("gravity", name, est) }

/// Load a stored estimate (refused for another setup/calibration unless `force`).
fn load(name, force) { store_load("gravity", name, force) }
