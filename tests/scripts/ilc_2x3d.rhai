// setup: octomag-2x3d
// perturb-true: gain=0.1,shift_mm=2,seed=1
// emns/ilc on the 2×3D: a learned feed-forward saved to the stores and replayed on a fresh
// schedule, the stop rules' record, and the natives' refusals.
import "emns/release" as release;
import "emns/trajectories" as traj;
import "emns/ilc" as ilc;

fn balancing() {
    let l = rig().agent("left");
    let r = rig().agent("right");
    rig().control(#{ paradigm: "torque" });
    release::sequential([l, r], #{ integrator_s: 10.0 });
    l.integrator.enable();
    r.integrator.enable();
    [l, r]
}

fn test_a_learned_feedforward_is_stored_and_replayed() {
    let agents = balancing();
    let circle = traj::circle(#{ amplitude: deg(1.0), freq_hz: 0.5 });
    let res = ilc::learn(agents, circle, #{ period_s: 2.0, trials: 3 });
    expect(res.trials <= 3, "at most 3 learning trials");
    let file = ilc::save(res, "test-circles");
    expect(file.ends_with("ilc-test-circles.toml"), `the ilc store: ${file}`);
    let back = ilc::load("test-circles", false);
    expect(back.period_s == 2.0 && back.agents.left.alpha.len() == 400, "the table read back: one value per tick");
    expect(back.notes.contains("trials"), "how it was learned");
    // back on plain tracking (the feed-forward ends), then the stored one replayed
    for a in agents { a.track(circle); }
    wait(4.0);
    let replayed = ilc::replay(agents, circle, back);
    for a in agents {
        let r0 = res.rms_alpha[a.name][0];
        let rb = res.rms_alpha[a.name][res.best[a.name]];
        let t = replayed[a.name];
        print(`${a.name}: first ${to_deg(r0)}°, best ${to_deg(rb)}°, replayed ${to_deg(t.rms_alpha)}°`);
        expect(t.rms_alpha < 1.5 * rb && t.rms_beta < 3.0 * res.rms_beta[a.name][res.best[a.name]], `${a.name}: the replay tracks as well as the learning's best`);
        expect(t.rms_alpha * 3.0 < r0, `${a.name}: the replay beats no feed-forward 3×`);
    }
}

fn test_the_natives_refuse_what_cannot_work() {
    let agents = balancing();
    let l = agents[0];
    expect_error(|| l.trial(), "does not track a periodic schedule");
    expect_error(|| l.track_periodic(traj_hold(0.0, 0.0), 1.0013), "whole number of control periods");
    l.track_periodic(traj_hold(0.0, 0.0), 0.5);
    expect_error(|| l.set_feedforward(#{ alpha: [0.0, 0.0], beta: [] }), "2 values for a period of 100 ticks");
    let big = [];
    for i in 0..100 { big.push(1.0); }
    expect_error(|| l.set_feedforward(#{ alpha: big, beta: [] }), "beyond the anti-windup bound");
    expect_error(|| l.set_feedforward(#{ alpha: [] }), "needs `beta`");
    expect_error(|| ilc_learner(l, #{ gain: 2.5 }), "gain = 2.5");
    expect_error(|| ilc::learn(agents, traj_hold(0.0, 0.0), #{}), "give period_s");
    expect_error(|| ilc_load("never-saved", false), "no stored ilc `never-saved`");
    // a plain schedule ends the periodic one (and its feed-forward)
    l.track(traj_hold(0.0, 0.0));
    expect_error(|| l.trial(), "does not track a periodic schedule");
}
