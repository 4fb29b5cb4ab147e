//! A script on a non-simulated backend: simulation-only calls fail with a clear error, the
//! rest of the API works through the `Backend` trait. The backend here is the library's
//! `SyntheticBackend` with a constant upright measurement (the shape a log replay takes). `release()` asks the
//! operator there.

use emns::runtime::backend::SyntheticBackend;
use emns::runtime::controller::{Controller, LoopConfig, RunParadigm};
use emns::runtime::engine::Runtime;
use emns::runtime::safety::{SafetyConfig, StopReason};
use emns::script::handle::{Handle, Operator};
use emns::script::session::Session;
use emns::sim::setup::find_setup;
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
        weights: None,
        velocity_cutoff_hz: None,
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
        Default::default(),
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
