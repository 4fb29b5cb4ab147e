//! A run's plan (ARCHITECTURE §4): the setup, the controller's and the rig's field models
//! (the rig's with the model error a study asks for), the loop configuration, the simulated
//! rig's options and the safety settings — built and checked once, then turned into a
//! runtime, on the simulated rig or over a hardware backend.
//!
//! Every run is assembled here: `emns simulate`, sweeps and the report
//! (`study::simrun::SimRun` is a plan with its duration and judging window), a script's
//! session (`script::runner`, on either backend) and the rig emulator (its true model).
//!
//! Invariants: both models drive exactly the setup's coils (`config::models`); the
//! perturbation applies to the rig's truth only, never to what the controller inverts; a
//! plan's runtime on the simulated rig is deterministic in `sim.seed`.

use super::backend::Backend;
use super::controller::{Controller, LoopConfig, LoopError, RunParadigm};
use super::engine::Runtime;
use super::safety::SafetyConfig;
use crate::config::setup::Setup;
use crate::magnetics::perturb::Perturbation;
use crate::magnetics::FieldModel;
use crate::sim::rig::SimOptions;
use std::path::Path;

/// What a run is made of.
#[derive(Clone, Debug)]
pub struct RunPlan {
    /// The rig.
    pub setup: Setup,
    /// What the controller allocates with.
    pub controller_model: FieldModel,
    /// What the rig produces (simulated rig and emulator).
    pub true_model: FieldModel,
    /// The controller configuration at the start.
    pub cfg: LoopConfig,
    /// The simulated rig's options.
    pub sim: SimOptions,
    /// The safety monitor's settings.
    pub safety: SafetyConfig,
}

impl RunPlan {
    /// The plan of a run on `setup` with one model for both sides, torque control with
    /// the paradigm's defaults, the simulated rig's default options.
    pub fn new(setup: Setup) -> RunPlan {
        let model = setup.system.field.clone();
        RunPlan::with_models(setup, model.clone(), model)
    }

    /// The plan of a run on `setup` with the two given models (defaults otherwise).
    pub fn with_models(
        setup: Setup,
        controller_model: FieldModel,
        true_model: FieldModel,
    ) -> RunPlan {
        let cfg = LoopConfig::new(RunParadigm::Torque, setup.agents.len());
        RunPlan {
            setup,
            controller_model,
            true_model,
            cfg,
            sim: SimOptions::default(),
            safety: SafetyConfig::default(),
        }
    }

    /// The plan of a run on `setup` with its models loaded and checked: `calibration`
    /// (else the setup system's field) for the controller, `true_calibration` (else the
    /// controller's) for the rig, perturbed by `perturbation` when given.
    pub fn load(
        setup: Setup,
        calibration: Option<&Path>,
        true_calibration: Option<&Path>,
        perturbation: Option<&Perturbation>,
    ) -> Result<RunPlan, String> {
        let models = crate::config::models::run_models(&setup, calibration, true_calibration)?;
        let truth = match perturbation {
            Some(p) => p.apply(&models.truth),
            None => models.truth,
        };
        Ok(RunPlan::with_models(setup, models.controller, truth))
    }

    /// The runtime on the simulated rig (lockstep clock), controllers designed.
    pub fn simulated_runtime(&self) -> Result<Runtime, LoopError> {
        Runtime::new_sim(
            &self.setup,
            self.controller_model.clone(),
            self.true_model.clone(),
            &self.cfg,
            self.sim.clone(),
            self.safety.clone(),
        )
    }

    /// The runtime over `backend` (hardware, a replay), controllers designed.
    pub fn runtime_on(&self, backend: Box<dyn Backend>) -> Result<Runtime, LoopError> {
        let controller = Controller::new(&self.setup, self.controller_model.clone(), &self.cfg)?;
        Ok(Runtime::new(
            &self.setup,
            backend,
            controller,
            self.safety.clone(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::setup::find_setup;

    #[test]
    fn a_perturbation_reaches_the_truth_and_never_the_controller() {
        let setup = find_setup("octomag-1x3d").expect("bundled");
        let p = Perturbation {
            gain_sigma: 0.1,
            shift_sigma_m: 0.0,
            seed: 3,
        };
        let plan = RunPlan::load(setup.clone(), None, None, Some(&p)).expect("plan");
        let x = [0.0, 0.0, 0.02];
        let ctrl = plan.controller_model.actuation_matrix(&x);
        let truth = plan.true_model.actuation_matrix(&x);
        let same = setup.system.field.actuation_matrix(&x);
        assert_eq!(ctrl, same, "the controller keeps the setup's calibration");
        assert!(
            (truth - same).norm() > 1e-3 * same.norm(),
            "the truth is perturbed"
        );
        let rt = plan.simulated_runtime().expect("designs");
        assert!((rt.period_s() - 1.0 / setup.system.control_rate_hz).abs() < 1e-12);
    }
}
