// setup: octomag-1x3d
// A warm start recorded on the 2×3D setup (the fixture tests/scripts/state/warmstart-other-setup.toml,
// copied into the scratch state folder by `emns test`) is refused here unless forced.
import "emns/warmstart" as warmstart;

fn test_warm_start_from_another_setup_is_refused() {
    expect_error(|| warmstart::load("other-setup", false), "recorded on setup `octomag-2x3d`");
}

fn test_forcing_loads_it() {
    let w = warmstart::load("other-setup", true);
    expect("left" in w, "forced load returns the values");
}

fn test_bad_store_names_are_refused() {
    expect_error(|| store_save("warmstart", "../evil", #{}), "use letters, digits");
    expect_error(|| store_save("secrets", "x", #{}), "use \"warmstart\" or \"gravity\"");
}
