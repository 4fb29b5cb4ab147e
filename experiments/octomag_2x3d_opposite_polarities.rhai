// setup: octomag-2x3d-opposite
// 2×3D with opposite polarities (right pendulum south pole up): still stable (paper video).
import "emns/release" as release;

let rig = rig();
let l = rig.agent("left");
let r = rig.agent("right");
release::sequential([l, r], #{ integrator_s: 10.0 });
wait(5.0);
let sl = l.stats(5.0);
let sr = r.stats(5.0);
print(`max |φ| left ${to_deg(sl.phi_max)}°, right ${to_deg(sr.phi_max)}°; largest current ${sl.current_max_a} A`);
expect_lt(sl.phi_max, deg(2.0), "left upright");
expect_lt(sr.phi_max, deg(2.0), "right (south pole up) upright");
// actual currents where measured (0.63 A here), else the commands' own bound (1.27 A here)
if sl.currents_measured {
    expect_lt(sl.current_max_a, 1.5, "actual |i| ≤ 1.5 A (the drivers' output)");
} else {
    expect_lt(sl.command_max_a, 2.0, "commanded |i| ≤ 2.0 A (no measured currents on this backend)");
}
