// setup: octomag-2x3d
// 2×3D on the OctoMag, torque control: sequential release, then in-phase circles
// (param async = true: 2:1 asynchronous circles). Paper: currents within about ±1 A.
import "emns/release" as release;
import "emns/trajectories" as traj;

let rig = rig();
let l = rig.agent("left");
let r = rig.agent("right");
rig.control(#{ paradigm: "torque" });
release::sequential([l, r], #{ integrator_s: 10.0 });
l.integrator.enable();
r.integrator.enable();
let amp = deg(param("amplitude_deg", 1.0));
let f = param("freq_hz", 0.2);
let fr = if param("async", false) { 2.0 * f } else { f };
l.track(traj::circle(#{ amplitude: amp, freq_hz: f }));
r.track(traj::circle(#{ amplitude: amp, freq_hz: fr }));
mark("tracking");
wait(15.0);
let sl = l.stats(10.0);
let sr = r.stats(10.0);
print(`α max: left ${to_deg(sl.alpha_max)}°, right ${to_deg(sr.alpha_max)}°; largest current ${max(sl.current_max_a, sr.current_max_a)} A actual, ${max(sl.command_max_a, sr.command_max_a)} A commanded`);
expect_lt(sl.phi_max, deg(2.0), "left upright while tracking");
expect_lt(sr.phi_max, deg(2.0), "right upright while tracking");
expect(sl.alpha_max > 0.3 * amp && sr.alpha_max > 0.3 * amp, "both track a circle");
// the bound is on the actual currents (the drivers' output: what makes the field and heats
// the coils; the paper's figures do not say which they show); a backend that cannot read them
// (ROS without a measured topic or GetActCurrents) has only the commands, which lead the
// drivers by their lag and peak higher (1.68 A commanded vs 1.17 A actual here): their own bound
if sl.currents_measured {
    expect_lt(max(sl.current_max_a, sr.current_max_a), 1.5, "actual |i| ≤ 1.5 A (paper about ±1 A)");
} else {
    expect_lt(max(sl.command_max_a, sr.command_max_a), 2.0, "commanded |i| ≤ 2.0 A (no measured currents on this backend)");
}
