// setup: octomag-2x3d
// perturb-true: gain=0.1,shift_mm=2,seed=1
// 2×3D on the OctoMag, torque control, on a rig whose true calibration differs from the
// controller's (per-coil gain σ 10 %, shift σ 2 mm): the 1° circles at 0.2 Hz learned by
// iterative learning control (emns/ilc) over 8 trials of one period each. Goal (issue 26):
// the RMS tracking error of α and β at least 5× below the first trial's, never above it.
// The learning curve: emns plot RUN.mcap --preset ilc.
import "emns/release" as release;
import "emns/trajectories" as traj;
import "emns/ilc" as ilc;

let rig = rig();
let l = rig.agent("left");
let r = rig.agent("right");
rig.control(#{ paradigm: "torque" });
release::sequential([l, r], #{ integrator_s: 10.0 });
l.integrator.enable();
r.integrator.enable();
let amp = deg(param("amplitude_deg", 1.0));
let f = param("freq_hz", 0.2);
let circle = traj::circle(#{ amplitude: amp, freq_hz: f });
let res = ilc::learn([l, r], circle, #{
    period_s: 1.0 / f,
    trials: param("trials", 8),
    gain: param("gain", 1.0),
    robustness: param("robustness", 1e-3),
    q_cutoff_hz: param("q_cutoff_hz", 5.0),
});
for a in [l, r] {
    let ra = res.rms_alpha[a.name];
    let rb = res.rms_beta[a.name];
    let n = ra.len() - 1;
    let b = res.best[a.name];
    print(`${a.name}: RMS α ${to_deg(ra[0])}° → ${to_deg(ra[b])}°, β ${to_deg(rb[0])}° → ${to_deg(rb[b])}° (best: trial ${b} of ${n}; stop: ${res.stop[a.name]})`);
    let worst_a = 0.0;
    let worst_b = 0.0;
    for x in ra { worst_a = max(worst_a, x); }
    for x in rb { worst_b = max(worst_b, x); }
    let b = res.best[a.name];
    expect(ra[b] * 5.0 <= ra[0] && rb[b] * 5.0 <= rb[0], `${a.name}: α and β tracking errors ≥ 5× smaller (trial ${b})`);
    expect(worst_a <= ra[0] && worst_b <= rb[0], `${a.name}: no trial worse than the first`);
    expect_lt(a.stats(1.0 / f).phi_max, deg(2.0), `${a.name} upright while learning`);
}
