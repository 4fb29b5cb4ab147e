// setup: octomag-2x3d
// 2×3D with 2:1 asynchronous circles (one twice as fast as the other).
import "emns/release" as release;
import "emns/trajectories" as traj;

let rig = rig();
let l = rig.agent("left");
let r = rig.agent("right");
release::sequential([l, r], #{ integrator_s: 10.0 });
l.integrator.enable();
r.integrator.enable();
l.track(traj::circle(#{ amplitude: deg(1.0), freq_hz: 0.2 }));
r.track(traj::circle(#{ amplitude: deg(1.0), freq_hz: 0.4 }));
wait(15.0);
let sl = l.stats(10.0);
let sr = r.stats(10.0);
print(`α max: left ${to_deg(sl.alpha_max)}°, right ${to_deg(sr.alpha_max)}°; largest current ${sl.current_max_a} A`);
expect_lt(sl.phi_max, deg(2.0), "left upright");
expect_lt(sr.phi_max, deg(2.0), "right upright");
// actual currents where measured (1.18 A here), else the commands' own bound (1.72 A here):
// see octomag_2x3d_circles.rhai
if sl.currents_measured {
    expect_lt(sl.current_max_a, 1.5, "actual |i| ≤ 1.5 A (the drivers' output; paper about ±1 A)");
} else {
    expect_lt(sl.command_max_a, 2.0, "commanded |i| ≤ 2.0 A (no measured currents on this backend)");
}
