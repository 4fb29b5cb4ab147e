//! The live view's commands as the session sees them (issue 10): `space` pauses the setpoint
//! schedules — the agents keep balancing at the setpoint they had, and on resume the schedule
//! continues from where it stood, not from where the clock went.

mod common;

use std::sync::Arc;

use emns::config::setup::find_setup;
use emns::magnetics::yaml::load_mpem_yaml;
use emns::runtime::telemetry::Telemetry;
use emns::script::session::Session;
use emns::script::trajectory::Trajectory;

fn session() -> (Session, Arc<Telemetry>) {
    let setup = find_setup("octomag-1x3d").expect("bundled setup");
    let model = load_mpem_yaml(&common::bundled("OctoMag_Calibration.yaml")).expect("loads");
    let mut s = Session::new_sim(&setup, model.clone(), model, 7).expect("sim");
    let board = Arc::new(Telemetry::new());
    s.attach_telemetry(board.clone());
    s.rt.apply(emns::runtime::command::Command::Release { agent: 0 })
        .expect("agent 0 exists");
    s.run_for(1.0).expect("balances");
    (s, board)
}

fn setpoint(s: &Session) -> [f64; 4] {
    s.rt.controller().setpoints[0]
}

#[test]
fn pause_freezes_the_schedule_and_resume_continues_where_it_stood() {
    let (mut s, board) = session();
    let circle = Trajectory::Circle {
        amplitude: 0.05,
        freq_hz: 0.25,
        phase: 0.0,
        direction: 1.0,
        center: [0.0, 0.0],
    };
    s.track(0, circle.clone());
    s.run_for(1.0).expect("tracks");
    let before = setpoint(&s);
    let expect = circle.eval(1.0 - s.rt.period_s());
    assert!(
        (before[0] - expect[0]).abs() < 1e-9 && (before[1] - expect[1]).abs() < 1e-9,
        "the schedule runs: {before:?} vs {expect:?}"
    );

    board.set_paused(true);
    s.run_for(2.0).expect("paused, still balancing");
    let paused = setpoint(&s);
    // the schedule's clock stood still: the setpoint is the one of the first paused tick
    assert!(
        (paused[0] - before[0]).abs() < 1e-3 && (paused[1] - before[1]).abs() < 1e-3,
        "paused for 2 s the setpoint moved: {before:?} → {paused:?}"
    );
    // two seconds at 0.25 Hz would have moved it by half a turn (0.1 rad in β)
    assert!((circle.eval(3.0)[1] - before[1]).abs() > 0.05);
    let r = s.rt.sample();
    let [phi, theta] = [r.agents[0].true_rad[2], r.agents[0].true_rad[3]];
    assert!(
        phi.abs() < 0.02 && theta.abs() < 0.02,
        "the pendulum stays up while paused: φ {phi}, θ {theta}"
    );

    board.set_paused(false);
    s.run_for(1.0).expect("resumed");
    // resumed: 1 s of schedule time after the pause, as if the pause had not happened
    let expect = circle.eval(2.0 - s.rt.period_s());
    let now = setpoint(&s);
    assert!(
        (now[0] - expect[0]).abs() < 2e-3 && (now[1] - expect[1]).abs() < 2e-3,
        "resumed at {now:?}, expected the schedule at 2 s: {expect:?}"
    );
}
