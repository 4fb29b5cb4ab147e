// setup: octomag-1x3d
// The shipped default calibration is the reference one (skipped without reference/, e.g. outside a checkout).

fn test_bundled_octomag_calibration_is_the_reference() {
    let h = reference_calibration_hash("OctoMag_Calibration.yaml");
    expect(rig().calibration_hash() == h, "bundled OctoMag model = reference model");
}
