// setup: octomag-1x3d
// stdlib trajectories: every constructor, tracking, and bad input.
import "emns/trajectories" as traj;
import "emns/release" as release;

fn test_hold_and_step() {
    let a = rig().agent("a");
    release::single(a, #{ settle_s: 1.0 });
    a.integrator.enable();
    a.track(traj::step(#{ to_alpha: deg(1.0), at_s: 0.5 }));
    wait(8.0);
    expect_lt(abs(a.angles().alpha - deg(1.0)), deg(0.2), "step reached with the integrator");
    a.track(traj::hold(0.0, 0.0));
    wait(6.0);
    expect_lt(abs(a.angles().alpha), deg(0.2), "back to hold");
}

fn test_ramp_and_sequence() {
    let a = rig().agent("a");
    release::single(a, #{ settle_s: 1.0 });
    a.integrator.enable();
    a.track(traj::sequence([[traj::ramp(#{ to_beta: deg(1.0), duration_s: 2.0 }), 8.0], [traj::hold(0.0, 0.0), 1.0]]));
    wait(7.0);
    expect_lt(abs(a.angles().beta - deg(1.0)), deg(0.25), "ramp target reached");
    wait(7.0);
    expect_lt(abs(a.angles().beta), deg(0.25), "sequence moved on");
}

fn test_circle_tracking() {
    let a = rig().agent("a");
    release::single(a, #{ settle_s: 1.0 });
    a.integrator.enable();
    a.track(traj::circle(#{ amplitude: deg(1.0), freq_hz: 0.2, direction: "cw" }));
    wait(15.0);
    let s = a.stats(10.0);
    // the decoupled LQR tracks a 0.2 Hz circle with about half the amplitude (weak actuator gain)
    expect(s.alpha_max > deg(0.3) && s.alpha_max < deg(1.5), `circle amplitude in α ${to_deg(s.alpha_max)}°`);
    expect_lt(s.phi_max, deg(2.0), "pendulum up while circling");
}

fn test_lissajous_runs() {
    let a = rig().agent("a");
    release::single(a, #{ settle_s: 1.0 });
    a.track(traj::lissajous(#{ amp_alpha: deg(0.5), amp_beta: deg(0.5), freq_alpha_hz: 0.2, freq_beta_hz: 0.4 }));
    wait(8.0);
    expect_lt(a.stats(5.0).phi_max, deg(2.0), "pendulum up");
}

fn test_bad_trajectories_are_explained() {
    expect_error(|| traj::circle(#{ amplitude: deg(1.0), freq_hz: 0.2, direction: "left" }), "use \"ccw\" or \"cw\"");
    expect_error(|| traj::circle(#{ amplitude: deg(1.0) }), "missing key `freq_hz`");
    expect_error(|| traj::circle(#{ amplitude: deg(1.0), freq_hz: 1.0, radius: 2 }), "unknown key `radius`");
    expect_error(|| traj::sequence([]), "at least one");
    expect_error(|| rig().agent("a").track(42), "expected a trajectory");
}
