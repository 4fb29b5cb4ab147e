//! A script on a non-simulated backend: simulation-only calls fail with a clear error, the
//! rest of the API works through the `Backend` trait. The backend here is the library's
//! `SyntheticBackend` with a constant upright measurement (the shape a log replay takes). `release()` asks the
//! operator there.

use emns::config::setup::find_setup;
use emns::runtime::backend::SyntheticBackend;
use emns::runtime::controller::{Controller, LoopConfig, RunParadigm};
use emns::runtime::engine::Runtime;
use emns::runtime::safety::{SafetyConfig, StopReason};
use emns::script::handle::{Handle, Operator};
use emns::script::session::Session;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

/// An operator that records whom it was asked to release, and can refuse.
struct ScriptedOperator {
    asked: Arc<Mutex<Vec<String>>>,
    refuse: bool,
}

impl Operator for ScriptedOperator {
    fn confirm_release(&mut self, agent: &str, _abort: &AtomicBool) -> Result<(), String> {
        if self.refuse {
            return Err(format!("release of `{agent}`: no operator (test)"));
        }
        self.asked.lock().expect("lock").push(agent.to_string());
        Ok(())
    }
}

#[test]
fn sim_only_calls_fail_clearly_on_other_backends_and_the_coils_end_at_zero() {
    let setup = find_setup("octomag-1x3d").expect("ships");
    let cfg = LoopConfig {
        paradigm: RunParadigm::Torque,
        allocation: "one_step".into(),
        saturation: emns::allocation::SaturationPolicy::Report,
        integrator_until_s: None,
        gravity_offset_rad: vec![[0.0; 2]],
        weights: Default::default(),
        velocity_cutoff_hz: None,
        delay: None,
    };
    let controller = Controller::new(&setup, setup.system.field.clone(), &cfg).expect("controller");
    let backend = SyntheticBackend::new(&setup, 0.0);
    let rt = Runtime::new(
        &setup,
        Box::new(backend),
        controller,
        SafetyConfig::default(),
    );
    let session = Handle::new(Session::with_runtime(
        &setup,
        setup.system.field.clone(),
        cfg,
        rt,
    ));
    // on a non-sim backend release() asks the operator: a scripted operator answers
    let asked = Arc::new(Mutex::new(Vec::<String>::new()));
    session.set_operator(Box::new(ScriptedOperator {
        asked: asked.clone(),
        refuse: false,
    }));
    let engine = emns::script::engine::build(&session, std::path::Path::new("."));
    engine
        .run("let a = rig().agent(\"a\"); a.release(); wait(0.5);")
        .expect("the API works on a replay backend");
    assert_eq!(*asked.lock().expect("lock"), vec!["a".to_string()]);
    session.set_operator(Box::new(ScriptedOperator {
        asked: asked.clone(),
        refuse: true,
    }));
    let err = engine
        .run("rig().agent(\"a\").release();")
        .expect_err("the operator did not release");
    assert!(err.to_string().contains("no operator"), "{err}");
    let err = engine
        .run("rig().sim().push(rig().agent(\"a\"), 0.001, 0.0, 0.1);")
        .expect_err("simulation-only");
    assert!(
        err.to_string()
            .contains("simulation-only controls are not available on this backend"),
        "{err}"
    );
    let err = engine
        .run("rig().agent(\"a\").hold();")
        .expect_err("no simulated hand");
    assert!(err.to_string().contains("ask the operator"), "{err}");
    let zero = session
        .local(|g| {
            g.rt.shutdown(StopReason::ScriptError("sim-only call".into()));
            g.rt.last_command().iter().all(|&i| i == 0.0)
        })
        .expect("local session");
    assert!(zero, "coils at zero");
}

fn synthetic_session(setup_name: &str, force: bool) -> Handle {
    let setup = find_setup(setup_name).expect("ships");
    let cfg = LoopConfig::new(RunParadigm::Torque, setup.agents.len());
    let controller = Controller::new(&setup, setup.system.field.clone(), &cfg).expect("controller");
    let rt = Runtime::new(
        &setup,
        Box::new(SyntheticBackend::new(&setup, 0.0)),
        controller,
        SafetyConfig::default(),
    );
    let mut s = Session::with_runtime(&setup, setup.system.field.clone(), cfg, rt);
    s.force = force;
    Handle::new(s)
}

#[test]
fn off_the_simulated_rig_an_infeasible_preflight_refuses_to_energise_unless_forced() {
    // field alignment at 25 mT on the Navion needs ≈ 34 A on coil 0 (limit 25 A)
    let session = synthetic_session("navion-1x3d", false);
    session.start_preflight().expect("torque is feasible");
    let engine = emns::script::engine::build(&session, std::path::Path::new("."));
    let err = engine
        .run("rig().control(#{ paradigm: \"field\", field_t: 0.025 });")
        .expect_err("refused");
    let msg = err.to_string();
    assert!(
        msg.contains("refusing to energise") && msg.contains("--force") && msg.contains("coil 0"),
        "{msg}"
    );
    assert!(
        msg.contains("--field-t ≤ 18."),
        "the way out names the feasible field: {msg}"
    );
    // nothing was applied: still torque, and the coils are at zero
    let (torque, zero) = session
        .local(|g| {
            (
                g.loop_cfg.paradigm == RunParadigm::Torque,
                g.rt.last_command().iter().all(|&i| i == 0.0),
            )
        })
        .expect("session");
    assert!(torque && zero);
    // a feasible field passes
    engine
        .run("rig().control(#{ paradigm: \"field\", field_t: 0.010 });")
        .expect("10 mT is feasible");
    // --force lets an infeasible configuration through (with a warning in the log)
    let forced = synthetic_session("navion-1x3d", true);
    let engine = emns::script::engine::build(&forced, std::path::Path::new("."));
    engine
        .run("rig().control(#{ paradigm: \"field\", field_t: 0.025 });")
        .expect("forced");
    let warned = forced
        .ledger()
        .log
        .iter()
        .any(|l| l.contains("warn") && l.contains("34."));
    assert!(warned, "the forced run still says what cannot work");
    forced
        .local(|g| g.rt.shutdown(StopReason::Completed))
        .expect("session");
    session
        .local(|g| g.rt.shutdown(StopReason::Completed))
        .expect("session");
}
