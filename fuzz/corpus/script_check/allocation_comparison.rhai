// setup: octomag-1x3d
// Allocation comparison on the same run (paper appendix D and its figure): the pendulum is
// balanced with the torque-only one-step allocation (M_b A_b)^†; every tick the two-step
// allocation A_b^† M_b^† is computed for the same torque task without being applied.
// Theory: ‖i_one-step‖₂ ≤ ‖i_two-step‖₂ at every sample.
import "emns/release" as release;

let rig = rig();
let a = rig.agent("a");
rig.control(#{ allocation: "torque_one_step" });
rig.shadow_allocation("two_step");
release::single(a, #{ settle_s: 4.0 });
wait(10.0);
let s = a.stats(10.0);
print(`RMS ‖i‖₂: one-step ${s.norm2_rms_a} A, two-step ${s.shadow_norm2_rms_a} A; two-step ≥ one-step on ${100.0 * s.shadow_ge_fraction} % of the ticks`);
expect(s.shadow_ge_fraction == 1.0, "two-step norm ≥ one-step norm at every tick");
expect(s.shadow_norm2_rms_a > s.norm2_rms_a, "the one-step allocation needs less current on average");
expect_lt(s.phi_max, deg(2.0), "upright");
