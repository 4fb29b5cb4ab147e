// setup: octomag-1x3d
// 1×3D on the OctoMag: torque control vs field alignment at 25 mT, same run.
// Paper: 0.1–0.2 A (torque) vs 8–14 A (field alignment); DESIGN §9: ≳ 30× more current.
import "emns/release" as release;

let rig = rig();
let a = rig.agent("a");
rig.control(#{ paradigm: "torque" });
release::single(a, #{ settle_s: 4.0 });
wait(8.0);
let torque = a.stats(8.0);
mark("field alignment");
rig.control(#{ paradigm: "field", field_t: param("field_t", 0.025) });
wait(4.0);
wait(8.0);
let field = a.stats(8.0);
let ratio = field.current_p98_a / torque.current_p98_a;
print(`p98 current: torque ${torque.current_p98_a} A, field alignment ${field.current_p98_a} A (${ratio}×)`);
expect_lt(field.phi_max, deg(2.0), "upright under field alignment");
// in actual currents (the drivers' output) 34× here; in commanded ones 16×, the torque
// controller's commands carrying measurement noise the drivers filter — where nothing
// measures the currents the commands are all there is, with their own bound
if field.currents_measured {
    expect(ratio >= 30.0, `field alignment needs ≥ 30× the actual current (${ratio}×)`);
} else {
    let cmd_ratio = field.command_p98_a / torque.command_p98_a;
    expect(cmd_ratio >= 10.0, `field alignment needs ≥ 10× the commanded current (${cmd_ratio}×; no measured currents on this backend)`);
}
