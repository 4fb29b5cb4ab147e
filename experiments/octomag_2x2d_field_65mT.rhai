// setup: octomag-2x2d
// 2×2D on the OctoMag, field alignment at 65 mT at each pendulum (paper: one coil over the
// 16 A limit, both stay up). See calibrations/agents/octomag_pendulum_2d.toml for the lever.
let rig = rig();
let l = rig.agent("left");
let r = rig.agent("right");
rig.control(#{ paradigm: "field", field_t: 0.065, allocation: "field_alignment" });
l.integrator.enable();
r.integrator.enable();
l.release();
r.release();
wait(10.0);
let sl = l.stats(5.0);
let sr = r.stats(5.0);
print(`max |φ|: left ${to_deg(sl.phi_max)}°, right ${to_deg(sr.phi_max)}°; largest coil current ${sl.current_max_a} A`);
expect_lt(sl.phi_max, deg(2.0), "left upright");
expect_lt(sr.phi_max, deg(2.0), "right upright");
expect(sl.current_max_a >= 15.99, "a coil is held at the 16 A limit (actual: the driver reaches it)");
