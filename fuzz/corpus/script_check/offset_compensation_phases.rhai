// setup: octomag-2x3d
// The paper's offset-compensation phases (practical considerations, appendix figure):
// I release together (warm-started integrators held), II no compensation, III gravity
// (motion-capture tilt) compensation only, IV integrators on. The tilt is simulated.
import "emns/release" as release;
import "emns/gravity" as gravity;

let rig = rig();
let l = rig.agent("left");
let r = rig.agent("right");
let sim = rig.sim();
// learn warm starts without tilt (the lab does this once and stores them)
release::sequential([l, r], #{ integrator_s: 10.0 });
let warm = #{ left: l.integrator.value(), right: r.integrator.value() };
l.hold(); r.hold();
sim.tilt_mocap(deg(0.6), deg(-0.3));
wait(1.0);
mark("phase I: release together");
release::simultaneous([l, r], warm, #{ settle_s: 2.0 });
mark("phase II: no compensation");
wait(4.0);
let off2 = abs(sim.true_angles(l).alpha) + abs(sim.true_angles(r).alpha);
mark("phase III: gravity compensation");
let est = gravity::calibrate([l, r], #{ settle_s: 0.0, duration_s: 6.0 });
gravity::apply([l, r], est);
wait(4.0);
let off3 = abs(sim.true_angles(l).alpha) + abs(sim.true_angles(r).alpha);
mark("phase IV: integrators on");
l.integrator.enable();
r.integrator.enable();
wait(10.0);
let off4 = abs(sim.true_angles(l).alpha) + abs(sim.true_angles(r).alpha);
print(`actuator offsets (sum of |α|): II ${to_deg(off2)}°, III ${to_deg(off3)}°, IV ${to_deg(off4)}°; tilt estimate left ${to_deg(est.left[0])}°, ${to_deg(est.left[1])}°`);
expect_lt(abs(est.left[0] - deg(0.6)), deg(0.1), "tilt estimated (α plane)");
expect(off3 < off2, "gravity compensation reduces the offset");
expect(off4 < off3 || off4 < deg(0.1), "integrators remove the rest");
expect_lt(l.stats(3.0).phi_max, deg(2.0), "left upright throughout phase IV");
