// setup: octomag-1x3d
// 1×3D on the OctoMag, torque control with one-step (minimum-energy) allocation.
// Paper: currents 0.1–0.2 A while balancing. Run with the real calibration:
//   emns script experiments/octomag_single_torque.rhai --calibration OctoMag_Calibration.yaml
import "emns/release" as release;

let rig = rig();
let a = rig.agent("a");
rig.control(#{ paradigm: "torque", allocation: "one_step" });
release::single(a, #{ settle_s: 4.5 });
mark("balancing");
wait(param("balance_s", 10.0));
let s = a.stats(10.0);
print(`p98 of the largest coil current: ${s.current_p98_a} A; max |φ| ${to_deg(s.phi_max)}°`);
// actual currents where measured (p98 0.19 A here); the commands carry the measurement noise
// the drivers filter (p98 0.38 A here): their own bound where nothing measures the currents
if s.currents_measured {
    expect_lt(s.current_p98_a, 0.3, "p98 of the largest actual coil current (A, the drivers' output; paper 0.1–0.2 A)");
} else {
    expect_lt(s.command_p98_a, 0.6, "p98 of the largest commanded coil current (A; no measured currents on this backend)");
}
expect_lt(s.phi_max, deg(2.0), "pendulum upright (max |φ|)");
expect_lt(s.theta_max, deg(2.0), "pendulum upright (max |θ|)");
