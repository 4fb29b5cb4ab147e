// setup: octomag-2x3d
// stdlib release on the 2×3D platform: sequential release, warm-started simultaneous release.
import "emns/release" as release;
import "emns/warmstart" as warmstart;

fn test_sequential_release_keeps_both_up() {
    let l = rig().agent("left");
    let r = rig().agent("right");
    let times = release::sequential([l, r], #{ integrator_s: 12.0 });
    expect(times.len() == 2, "one convergence time per agent");
    wait(3.0);
    expect_lt(l.stats(3.0).phi_max, deg(2.0), "left upright");
    expect_lt(r.stats(3.0).phi_max, deg(2.0), "right upright");
    expect_lt(l.stats(3.0).current_max_a, 1.5, "actual currents within 1.5 A");
}

fn test_warm_started_release_has_a_smaller_transient() {
    let l = rig().agent("left");
    let r = rig().agent("right");
    release::sequential([l, r], #{ integrator_s: 12.0 });
    let warm = #{ left: l.integrator.value(), right: r.integrator.value() };
    // take both back, forget the integrators, release cold
    l.hold(); r.hold();
    l.integrator.reset(); r.integrator.reset();
    l.integrator.disable(); r.integrator.disable();
    wait(1.0);
    release::simultaneous([l, r], #{}, #{ settle_s: 3.0 });
    let cold = max(l.stats(3.0).alpha_max, r.stats(3.0).alpha_max);
    // again with the warm start
    l.hold(); r.hold();
    wait(1.0);
    release::simultaneous([l, r], warm, #{ settle_s: 3.0 });
    let hot = max(l.stats(3.0).alpha_max, r.stats(3.0).alpha_max);
    log("info", `max actuator angle: cold ${to_deg(cold)}°, warm ${to_deg(hot)}°`);
    expect(hot < cold, `warm start transient ${to_deg(hot)}° < cold ${to_deg(cold)}°`);
    expect_lt(l.stats(2.0).phi_max, deg(2.0), "left upright after the warm release");
}

fn test_warmstart_save_and_load_round_trip() {
    let l = rig().agent("left");
    let r = rig().agent("right");
    l.integrator.set_value(#{ alpha: 0.001, beta: -0.002 });
    warmstart::save([l, r], "scripted-test");
    let w = warmstart::load("scripted-test", false);
    expect(abs(w.left[0] - 0.001) < 1e-12 && abs(w.left[1] + 0.002) < 1e-12, "values round-trip");
    expect(w.right[0] == 0.0, "right stored too");
}
