//! The two field models of a run (ARCHITECTURE §1, §12): the controller's (what the
//! allocation inverts: `--calibration`, else the setup's system) and the rig's true one
//! (what the simulated rig or the emulator produces: `--true-calibration`, else the
//! controller's), loaded and checked in one place for every command that builds a run —
//! `simulate`, `script`, `sweep`, `reproduce`, the rig emulator.
//!
//! Invariant: both models drive exactly the setup's coils; a calibration of another system
//! is an error that names the file, both coil counts and the fix.

use super::setup::Setup;
use crate::magnetics::yaml::load_mpem_yaml;
use crate::magnetics::FieldModel;
use std::path::Path;

/// The controller's and the rig's field models.
#[derive(Clone, Debug)]
pub struct RunModels {
    /// What the controller allocates with.
    pub controller: FieldModel,
    /// What the rig produces.
    pub truth: FieldModel,
}

/// Load the models of a run on `setup`: `calibration` (else the setup system's field) for
/// the controller, `true_calibration` (else the controller's) for the rig.
pub fn run_models(
    setup: &Setup,
    calibration: Option<&Path>,
    true_calibration: Option<&Path>,
) -> Result<RunModels, String> {
    let controller = match calibration {
        Some(c) => load_for(setup, c)?,
        None => setup.system.field.clone(),
    };
    let truth = match true_calibration {
        Some(c) => load_for(setup, c)?,
        None => controller.clone(),
    };
    Ok(RunModels { controller, truth })
}

/// A calibration file for `setup`'s coils.
pub fn load_for(setup: &Setup, file: &Path) -> Result<FieldModel, String> {
    let m = load_mpem_yaml(file).map_err(|e| e.to_string())?;
    check_coils(setup, &m, &file.display().to_string())?;
    Ok(m)
}

/// `model` (named `what` in the error) drives the setup's coils.
pub fn check_coils(setup: &Setup, model: &FieldModel, what: &str) -> Result<(), String> {
    let n = setup.system.coils.len();
    if model.n_coils() == n {
        return Ok(());
    }
    Err(format!(
        "{what}: {} coils, but setup {} uses system {} with {n} coils — pass that system's calibration",
        model.n_coils(),
        setup.name,
        setup.system.name
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibration_of_another_system_names_the_file_both_counts_and_the_fix() {
        let octomag = super::super::setup::find_setup("octomag-1x3d").expect("setup");
        let navion = super::super::discovery::find_system("navion").expect("system");
        let err = check_coils(&octomag, &navion.field, "navion.yaml").expect_err("3 ≠ 8");
        assert!(err.starts_with("navion.yaml: 3 coils"), "{err}");
        assert!(
            err.contains("with 8 coils — pass that system's calibration"),
            "{err}"
        );
        let m = run_models(&octomag, None, None).expect("defaults");
        assert_eq!(m.controller.n_coils(), 8);
        assert_eq!(m.truth.n_coils(), 8);
    }
}
