//! The MSRL calibrations shipped in `calibrations/msrl/` are the reference files, byte for
//! byte (the copies in `reference/mpem/`), with their licence texts and the README
//! that states their origin and the attribution the BSD licence asks for.

mod common;

const FILES: [&str; 5] = [
    "OctoMag_Calibration.yaml",
    "C_Mag_Calibration_06-25-2015.yaml",
    "Navion_2-1_Calibration_25-05-2022.yaml",
    "LICENSE-Apache-2.0.txt",
    "LICENSE-Tesla_core_public.txt",
];

#[test]
fn bundled_calibrations_are_byte_identical_to_the_reference() {
    let Some(dir) = common::reference_dir() else {
        return;
    };
    for f in FILES {
        let mine = std::fs::read(common::bundled(f)).expect("bundled file");
        let theirs = std::fs::read(dir.join("mpem").join(f)).expect("reference file");
        assert!(
            mine == theirs,
            "calibrations/msrl/{f} differs from the reference copy"
        );
    }
}

#[test]
fn bundled_calibrations_state_origin_licence_and_attribution() {
    for f in FILES {
        assert!(
            common::bundled(f).is_file(),
            "calibrations/msrl/{f} missing"
        );
    }
    let readme = std::fs::read_to_string(common::bundled("README.md")).expect("README");
    for want in [
        "ethz-msrl/Tesla_core_public",
        "mag_control/mpem/cal/",
        "Apache License 2.0",
        "This product includes software developed by the Multi-Scale Robotics Lab, ETH Zurich,",
    ] {
        assert!(
            readme.contains(want),
            "calibrations/msrl/README.md lacks {want:?}"
        );
    }
    // the systems use them by default
    for (sys, file) in [
        ("octomag", "OctoMag_Calibration.yaml"),
        ("navion", "Navion_2-1_Calibration_25-05-2022.yaml"),
    ] {
        let s = emns::config::discovery::find_system(sys).expect("ships");
        assert!(
            s.field_description().contains(file),
            "{sys}: {}",
            s.field_description()
        );
    }
}
