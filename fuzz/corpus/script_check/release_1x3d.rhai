// setup: octomag-1x3d
// stdlib release on one pendulum.
import "emns/release" as release;

fn test_single_release_balances() {
    let a = rig().agent("a");
    release::single(a, #{ settle_s: 3.0 });
    let s = a.stats(2.0);
    expect_lt(s.phi_max, deg(1.0), "balances after release");
    expect(rig().time() > 2.9, "settle time elapsed");
}

fn test_converge_reports_a_time_and_leaves_the_integrator_on() {
    let a = rig().agent("a");
    a.release();
    let t = release::converge(a, #{ integrator_s: 6.0, min_s: 2.0 });
    expect(t >= 2.0 && t <= 6.01, `converged in ${t} s`);
    expect(a.integrator.is_enabled(), "integrator still enabled");
}

fn test_hold_takes_the_pendulum_back() {
    let a = rig().agent("a");
    release::single(a, #{ settle_s: 1.0 });
    a.hold();
    wait(1.0);
    let t = rig().sim().true_angles(a);
    expect_lt(abs(t.phi), deg(1.0), "held near upright");
}
