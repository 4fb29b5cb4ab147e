// setup: navion-1x3d
// Navion far field: move the pivot away from the coils (−y) at 3 cm/s with the currents
// clipped at the 25 A limit; report where balance is lost and the current there.
// Paper: stable up to 50 cm with ‖i‖∞ < 25 A. Use --calibration Navion_2-1_… for real numbers.
let rig = rig();
let a = rig.agent("a");
let sim = rig.sim();
rig.control(#{ paradigm: "torque", saturation: "clip" });
a.release();
wait(3.0);
let start = sim.pivot(a);
sim.move_pivot(a, [start[0], -1.5, start[2]], param("speed_m_s", 0.03));
let at_limit = ();
let lost = ();
try {
    loop {
        wait(0.25);
        let s = a.stats(0.25);
        let y = sim.pivot(a)[1];
        if at_limit == () && s.current_max_a >= 24.99 { at_limit = 0.25 - y; }
        if abs(sim.true_angles(a).phi) > deg(10.0) { lost = 0.25 - y; break; }
        if y <= -1.49 { break; }
    }
} catch (e) {
    // the safety monitor tripped the agent: balance is lost here
    lost = 0.25 - sim.pivot(a)[1];
}
print(`25 A first reached ${at_limit} m from the coils; balance lost ${lost} m from the coils`);
expect(at_limit != (), "the currents reach the 25 A limit on the way");
expect(lost != () && lost >= at_limit, "balance is kept at least until the 25 A limit");
