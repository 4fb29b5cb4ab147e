// setup: navion-1x3d
// perturb-true: gain=0.1,shift_mm=2,seed=1
// emns/ilc on the Navion far-field agent: the pivot 35 cm from the coils (the paper balances
// it to 50 cm), the true calibration perturbed (gain σ 10 %, shift σ 2 mm); 1° circles at
// 1 Hz (the feedback alone leaves 1.6° RMS: past its bandwidth) learned over at most 8 trials.
// The floor is the loop's own noise-driven motion, 0.07° RMS with no schedule at all: not
// repeated, not learnable. (At 0.25 Hz the feedback leaves 0.085°, barely above that floor.)
import "emns/ilc" as ilc;
import "emns/trajectories" as traj;

fn far_field_agent() {
    let a = rig().agent("a");
    let sim = rig().sim();
    rig().control(#{ paradigm: "torque", saturation: "clip" });
    a.release();
    wait(2.0);
    let p = sim.pivot(a);
    // the coils lie towards +y: 35 cm from them
    sim.move_pivot(a, [p[0], 0.25 - 0.35, p[2]], 0.05);
    wait(8.0);
    a.integrator.enable();
    wait(3.0);
    a
}

fn test_learning_cuts_the_far_field_tracking_error_five_times() {
    let a = far_field_agent();
    let circle = traj::circle(#{ amplitude: deg(1.0), freq_hz: 1.0 });
    let res = ilc::learn([a], circle, #{ period_s: 1.0, trials: 8 });
    let ra = res.rms_alpha.a;
    let rb = res.rms_beta.a;
    let b = res.best.a;
    print(`Navion at 35 cm: RMS α ${to_deg(ra[0])}° → ${to_deg(ra[b])}°, β ${to_deg(rb[0])}° → ${to_deg(rb[b])}° (trial ${b}, stop ${res.stop.a})`);
    expect(b <= 8, "within 8 trials");
    expect(ra[b] * 5.0 <= ra[0], "α's RMS error ≥ 5× smaller");
    expect(rb[b] * 5.0 <= rb[0], "β's RMS error ≥ 5× smaller");
    for i in 0..ra.len() {
        expect(ra[i] <= ra[0] && rb[i] <= rb[0], `trial ${i} no worse than the first`);
    }
    expect_lt(a.stats(4.0).phi_max, deg(2.0), "upright while learning");
    expect_lt(a.stats(4.0).command_max_a, 25.0, "commanded within the Navion's 25 A (what its amplifiers are asked for)");
}
