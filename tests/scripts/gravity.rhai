// setup: octomag-1x3d
// Gravity-offset calibration recovers a simulated motion-capture tilt (notes §10).
import "emns/gravity" as gravity;
import "emns/release" as release;

fn test_calibration_recovers_the_tilt() {
    let a = rig().agent("a");
    rig().sim().tilt_mocap(deg(0.8), deg(-0.25));
    release::single(a, #{ settle_s: 3.0 });
    let est = gravity::calibrate([a], #{ duration_s: 15.0 });
    let e = est["a"];
    log("info", `estimated tilt ${to_deg(e[0])}°, ${to_deg(e[1])}°`);
    expect_lt(abs(e[0] - deg(0.8)), deg(0.05), "α-plane tilt within 0.05°");
    expect_lt(abs(e[1] - deg(-0.25)), deg(0.05), "β-plane tilt within 0.05°");
}

fn test_apply_corrects_the_measured_angles() {
    let a = rig().agent("a");
    rig().sim().tilt_mocap(deg(0.8), 0.0);
    release::single(a, #{ settle_s: 3.0 });
    gravity::apply([a], #{ a: [deg(0.8), 0.0] });
    let off = a.gravity_offset();
    expect_lt(abs(off.alpha - deg(0.8)), 1e-12, "offset applied");
    a.integrator.enable();
    wait(15.0);
    let t = rig().sim().true_angles(a);
    expect_lt(abs(t.alpha), deg(0.1), "with correction and integrator the actuator is truly upright");
}

fn test_gravity_store_round_trip() {
    gravity::save(#{ a: [0.01, -0.004] }, "scripted-test");
    let g = gravity::load("scripted-test", false);
    expect(abs(g.a[0] - 0.01) < 1e-15 && abs(g.a[1] + 0.004) < 1e-15, "stored and loaded");
}
