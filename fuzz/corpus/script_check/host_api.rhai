// setup: octomag-2x3d
// Host API: parameters, units, limits, control switching, errors that name the fix.

fn test_param_defaults_and_units() {
    let amp = param("amplitude_deg", 3.0);
    expect(amp == 3.0, "default value");
    expect(abs(deg(180) - PI()) < 1e-12, "deg() takes integers");
    expect(abs(ms(5) - 0.005) < 1e-15, "ms()");
    wait(1);
    expect(abs(rig().time() - 1.0) < 1e-9, "wait() takes integers");
    mark("a label");
}

fn test_unknown_agent_names_the_choices() {
    expect_error(|| rig().agent("middle"), "setup octomag-2x3d has: `left`, `right`");
}

fn test_limits_only_tighten() {
    expect_error(|| rig().limits(#{ max_current_a: 40.0 }), "looser than the system's 16 A");
    rig().limits(#{ max_current_a: 4 });
    expect_error(|| rig().limits(#{ max_amps: 4 }), "unknown key `max_amps`");
}

fn test_control_switching_and_errors() {
    expect_error(|| rig().control(#{ paradigm: "magic" }), "use \"torque\" or \"field\"");
    expect_error(|| rig().control(#{ allocation: "three_step" }), "unknown allocation `three_step`");
    expect_error(|| rig().control(#{ paradigm: "torque", allocation: "field_alignment" }), "does not serve the torque paradigm");
    rig().control(#{ allocation: "two_step" });
    rig().control(#{ paradigm: "field", field_t: 0.03 });
    rig().control(#{ paradigm: "torque" });
}

fn test_lqr_weights_per_phase() {
    let l = rig().agent("left");
    let r = rig().agent("right");
    l.release(); r.release();
    // the old weights for one phase: the pair still balances for a few seconds
    rig().control(#{ q: [1.0, 1.0, 0.1, 0.1], r: 1e4 });
    wait(2.0);
    expect_lt(l.stats(1.0).phi_max, deg(2.0), "balancing with the phase's weights");
    rig().control(#{ q: [300.0, 1.0, 0.1, 0.1], r: 1e5 });
    wait(1.0);
    expect_lt(r.stats(0.5).phi_max, deg(2.0), "and after switching back");
    expect_error(|| rig().control(#{ q: [1.0, 1.0] }), "give 4");
    expect_error(|| rig().control(#{ r: -1.0 }), "must be a positive weight");
    expect_error(|| rig().control(#{ q: [1.0, -1.0, 0.1, 0.1] }), "must be finite and ≥ 0");
}

fn test_setpoints_are_radians() {
    expect_error(|| rig().agent("left").setpoint(3.0, 0.0), "use deg(");
    expect_error(|| rig().agent("left").setpoint("x", 0.0), "must be a number");
}

fn test_safety_stop_surfaces_as_an_error() {
    let l = rig().agent("left");
    let r = rig().agent("right");
    l.release(); r.release();
    wait(0.5);
    rig().sim().push(l, 0.0, 0.2, 0.3);
    rig().sim().push(r, 0.0, -0.2, 0.3);
    expect_error(|| wait(5.0), "the run stopped");
}
