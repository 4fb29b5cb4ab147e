//! Black-box tests of the calculator commands' contracts (flags, CSV columns, JSON keys).

mod common;

use common::emns;

use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    d.join(name)
}

#[test]
fn field_csv_reproduces_the_golden_layout_and_values() {
    let Some(dir) = common::reference_dir() else {
        return;
    };
    for (cal, golden, tol) in [
        ("OctoMag_Calibration.yaml", "octomag_mpem_golden.csv", 1e-10),
        (
            "C_Mag_Calibration_06-25-2015.yaml",
            "cmag_2015_offset_mpem_golden.csv",
            1e-12,
        ),
    ] {
        let g = dir.join("mpem").join(golden);
        let c = dir.join("mpem").join(cal);
        let (code, out, err) = emns(&[
            "field",
            "--calibration",
            c.to_str().expect("utf8"),
            "--positions",
            g.to_str().expect("utf8"),
            "--format",
            "csv",
        ]);
        assert_eq!(code, 0, "{err}");
        let gold = std::fs::read_to_string(&g).expect("golden");
        assert_eq!(out.lines().next(), gold.lines().next(), "header layout");
        assert_eq!(out.lines().count(), gold.lines().count());
        for (a, b) in out.lines().skip(1).zip(gold.lines().skip(1)) {
            let a: Vec<f64> = a.split(',').map(|v| v.parse().expect("num")).collect();
            let b: Vec<f64> = b.split(',').map(|v| v.parse().expect("num")).collect();
            assert_eq!(&a[..3], &b[..3], "positions echoed exactly");
            for grp in (3..a.len()).step_by(8) {
                for (lo, hi) in [(grp, grp + 3), (grp + 3, grp + 8)] {
                    let scale = b[lo..hi].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for k in lo..hi {
                        assert!(
                            (a[k] - b[k]).abs() <= tol * scale,
                            "{golden}: {} vs {}",
                            a[k],
                            b[k]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn field_table_and_currents() {
    let (code, out, err) = emns(&["field", "--system", "octomag-nominal", "--at", "0,0,0"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("coil7") && out.contains("not a calibration"),
        "{out}"
    );
    // the default system is the bundled MSRL calibration
    let (code, out, err) = emns(&["field", "--system", "octomag", "--at", "0,0,0"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("msrl/OctoMag_Calibration.yaml") && !out.contains("not a calibration"),
        "{out}"
    );
    let (code, out, err) = emns(&[
        "field",
        "--system",
        "navion",
        "--at",
        "0,-0.1,0",
        "--currents",
        "10,0,-5",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("b (mT)") && out.contains("g (T/m)"), "{out}");
}

#[test]
fn allocate_json_has_the_contract_keys() {
    let req = tmp("req.json");
    std::fs::write(&req, r#"{ "system": "octomag", "strategy": "one_step", "saturation": "box", "max_current_a": 16,
      "agents": [ { "pivot": [0.0, 0.0, -0.0325], "alpha": 0.02, "beta": -0.01, "lever_m": 0.0325, "moment_am2": 1.8, "torque_body_nm": [0.001, 0.001] } ] }"#).expect("write");
    let (code, out, err) = emns(&[
        "allocate",
        "--request",
        req.to_str().expect("utf8"),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    for k in [
        "currents_a",
        "saturated",
        "norm2_a",
        "norm_inf_a",
        "condition_number",
        "residual",
    ] {
        assert!(v.get(k).is_some(), "key {k} in {out}");
    }
    assert_eq!(v["currents_a"].as_array().expect("list").len(), 8);
    assert_eq!(v["saturated"].as_array().expect("list").len(), 8);
    let a0 = &v["agents"][0];
    for k in ["torque_nm", "force_n", "field_t", "gradient_t_per_m"] {
        assert!(a0.get(k).is_some(), "agent key {k}");
    }
    assert_eq!(a0["gradient_t_per_m"].as_array().expect("list").len(), 5);
    assert!(v["residual"].as_f64().expect("num") < 1e-12);
    // the readable table
    let (code, out, _) = emns(&["allocate", "--request", req.to_str().expect("utf8")]);
    assert_eq!(code, 0);
    assert!(out.contains("‖i‖₂"), "{out}");
}

#[test]
fn allocate_field_alignment_with_a_real_calibration() {
    let req = tmp("req_field.json");
    let cal = common::bundled("OctoMag_Calibration.yaml");
    std::fs::write(&req, format!(r#"{{ "calibration": "{}", "strategy": "field_alignment",
      "agents": [ {{ "magnet": [-0.0325, 0, 0], "field_t": 0.065 }}, {{ "magnet": [0.0325, 0, 0], "field_t": 0.065 }} ] }}"#, cal.display())).expect("write");
    let (code, out, err) = emns(&[
        "allocate",
        "--request",
        req.to_str().expect("utf8"),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let sat: Vec<bool> = v["saturated"]
        .as_array()
        .expect("list")
        .iter()
        .map(|b| b.as_bool().expect("bool"))
        .collect();
    assert!(sat.iter().any(|&s| s), "one coil over 16 A: {out}");
}

#[test]
fn workspace_csv_and_png() {
    let cal = common::bundled("Navion_2-1_Calibration_25-05-2022.yaml");
    let (code, out, err) = emns(&[
        "workspace",
        "--calibration",
        cal.to_str().expect("utf8"),
        "--paradigm",
        "torque",
        "--moment",
        "4.82",
        "--lever",
        "0.0205",
        "--line",
        "-0.011,0.022,0:-0.011,-0.25,0:30",
        "--format",
        "csv",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "px,py,pz,fm_a");
    assert_eq!(lines.len(), 31);
    let fm: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.rsplit(',').next().expect("col").parse().expect("num"))
        .collect();
    assert!(fm[0] > 15.0 && fm[29] < 0.0, "{fm:?}");
    let png = tmp("ws.png");
    let oct = common::bundled("OctoMag_Calibration.yaml");
    let (code, _, err) = emns(&[
        "workspace",
        "--calibration",
        oct.to_str().expect("utf8"),
        "--paradigm",
        "field",
        "--grid",
        "-0.05,0.05,-0.05,0.05,0,0",
        "--step",
        "0.005",
        "--second-agent",
        "0.0325,0,0",
        "--format",
        "png",
        "--out",
        png.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&png).expect("png written");
    assert_eq!(&bytes[1..4], b"PNG");
    let line_png = tmp("ws_line.png");
    let (code, _, err) = emns(&[
        "workspace",
        "--system",
        "navion",
        "--calibration",
        cal.to_str().expect("utf8"),
        "--paradigm",
        "torque",
        "--moment",
        "4.82",
        "--lever",
        "0.0205",
        "--line",
        "-0.011,0.022,0:-0.011,-0.25,0:30",
        "--format",
        "png",
        "--out",
        line_png.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::metadata(&line_png).expect("written").len() > 1000);
}

#[test]
fn shipped_systems_state_the_paper_figures() {
    use emns::config::discovery::find_system;
    use emns::magnetics::system::FieldSource;
    let o = find_system("octomag").expect("octomag");
    assert_eq!(o.coils.len(), 8);
    assert!(o.coils.iter().all(|c| c.max_current_a == 16.0));
    assert_eq!((o.control_rate_hz, o.driver_bandwidth_hz), (200.0, 26.4));
    assert_eq!(
        o.field_source,
        FieldSource::File(
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("calibrations/msrl/OctoMag_Calibration.yaml")
        )
    );
    for nominal in ["octomag-nominal", "navion-nominal"] {
        let s = find_system(nominal).expect("ships");
        assert_eq!(s.field_source, FieldSource::Inline { nominal: true });
        assert!(s.field_description().contains("nominal"));
    }
    let n = find_system("navion").expect("navion");
    assert_eq!(n.coils.len(), 3);
    assert!(n
        .coils
        .iter()
        .all(|c| c.max_current_a == 25.0 && c.hardware_limit() == 45.0));
    assert_eq!((n.control_rate_hz, n.driver_bandwidth_hz), (125.0, 24.5));
}

#[test]
fn bench_json_lists_names_and_timings() {
    let (code, out, err) = emns(&["bench", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let names: Vec<&str> = v
        .as_array()
        .expect("list")
        .iter()
        .map(|e| e["name"].as_str().expect("name"))
        .collect();
    assert!(
        names.contains(&"actuation_matrix_octomag_per_point")
            && names.contains(&"one_step_2_agents_incl_A"),
        "{names:?}"
    );
    assert!(v
        .as_array()
        .expect("list")
        .iter()
        .all(|e| e["ns_per_iter"].as_f64().expect("num") > 0.0));
}

#[test]
fn lqr_json_contract_and_stable_designs_for_both_agents_paradigms_and_rates() {
    for agent in ["octomag_pendulum", "navion_pendulum", "octomag_pendulum_2d"] {
        for paradigm in ["torque", "field"] {
            for rate in ["200", "125"] {
                let (code, out, err) = emns(&[
                    "lqr",
                    "--agent",
                    agent,
                    "--paradigm",
                    paradigm,
                    "--field-t",
                    "0.025",
                    "--rate-hz",
                    rate,
                    "--json",
                ]);
                assert_eq!(code, 0, "{agent} {paradigm} {rate}: {err}");
                let v: serde_json::Value = serde_json::from_str(&out).expect("json");
                assert!(v["parameters"]["moment_am2"].as_f64().expect("moment") > 1.0);
                for plane in ["alpha", "beta"] {
                    let p = &v["planes"][plane];
                    for k in [
                        "A",
                        "B",
                        "Ad",
                        "Bd",
                        "Q",
                        "R",
                        "K",
                        "closed_loop_eigenvalues",
                    ] {
                        assert!(p.get(k).is_some(), "{plane}.{k}");
                    }
                    assert_eq!(p["A"].as_array().expect("A").len(), 4);
                    assert_eq!(p["K"][0].as_array().expect("K").len(), 4);
                    let rho = p["closed_loop_eigenvalues"]
                        .as_array()
                        .expect("eig")
                        .iter()
                        .map(|e| {
                            (e[0].as_f64().expect("re").powi(2)
                                + e[1].as_f64().expect("im").powi(2))
                            .sqrt()
                        })
                        .fold(0.0, f64::max);
                    assert!(
                        rho < 1.0,
                        "{agent} {paradigm} {rate} Hz: spectral radius {rho}"
                    );
                    assert!(
                        p["spectral_radius_with_integrator"]
                            .as_f64()
                            .expect("rho_i")
                            < 1.0
                    );
                }
            }
        }
    }
    let (code, out, _) = emns(&[
        "lqr",
        "--agent",
        "octomag_pendulum",
        "--paradigm",
        "torque",
        "--rate-hz",
        "200",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("K = [") && out.contains("closed-loop eigenvalues"),
        "{out}"
    );
}

#[test]
fn simulate_csv_has_the_contract_columns_and_a_summary() {
    let csv = tmp("sim_2x2d.csv");
    let (code, out, err) = emns(&[
        "simulate",
        "--setup",
        "octomag-2x2d",
        "--paradigm",
        "field",
        "--field-t",
        "0.02",
        "--duration",
        "1",
        "--judge-from",
        "0.5",
        "--csv",
        csv.to_str().expect("utf8"),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    assert!(out.contains("upright") && out.contains("p98"), "{out}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let header = text.lines().next().expect("header");
    let mut want = vec!["t".to_string()];
    for a in ["left", "right"] {
        for c in ["alpha", "beta", "phi", "theta"] {
            want.push(format!("{a}.{c}"));
        }
        for c in ["alpha", "beta", "phi", "theta"] {
            want.push(format!("{a}.meas_{c}"));
        }
        want.push(format!("{a}.u_alpha"));
        want.push(format!("{a}.u_beta"));
    }
    for k in 0..8 {
        want.push(format!("coil{k}.i_cmd"));
        want.push(format!("coil{k}.i"));
        want.push(format!("coil{k}.sat"));
    }
    assert_eq!(header, want.join(","));
    let csv = tmp("sim_1x3d.csv");
    let (code, _, err) = emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        "1",
        "--push",
        "a:0.7:0.001,0:0.05",
        "--tilt-deg",
        "0.5,-0.2",
        "--driver-delay-periods",
        "1",
        "--csv",
        csv.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert!(text
        .lines()
        .next()
        .expect("header")
        .contains("a.tau_x,a.tau_y"));
    assert_eq!(text.lines().count(), 201, "one row per tick at 200 Hz");
}

#[test]
fn reproduce_quick_writes_the_report_and_its_figures() {
    let out = std::env::temp_dir().join(format!("emns-reproduce-{}", std::process::id()));
    let (code, stdout, err) = emns(&["reproduce", "--quick", "--out", out.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{stdout}{err}");
    let report = std::fs::read_to_string(out.join("REPORT.md")).expect("REPORT.md");
    assert!(
        report.contains("| result | paper | emns | within tolerance |"),
        "{report}"
    );
    let rows = report.lines().filter(|l| l.ends_with("| yes |")).count();
    assert!(
        rows >= 15 && !report.contains("**NO**"),
        "{rows} rows\n{report}"
    );
    for needle in ["0.49 m", "16.65 A", "2800 of 2800 ticks", "interaction"] {
        assert!(report.contains(needle), "missing {needle:?}\n{report}");
    }
    let figures: Vec<_> = std::fs::read_dir(&out)
        .expect("dir")
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
        .collect();
    assert!(figures.len() >= 10, "{} figures", figures.len());
    for f in figures {
        let b = std::fs::read(f.path()).expect("png");
        assert_eq!(&b[1..4], b"PNG");
        assert!(
            report.contains(&*f.file_name().to_string_lossy()),
            "figure linked from the report"
        );
    }
}

#[test]
fn setup_control_weights_reach_the_design_and_the_preflight() {
    let dir = std::env::temp_dir().join(format!("emns-setup-control-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let f = dir.join("weighted.toml");
    std::fs::write(
        &f,
        "name = \"weighted\"\nsystem = \"octomag\"\n\n[control]\nq = [10.0, 1.0, 0.1, 0.1]\nr = 3.0e4\ntau_max_nm = 0.005\n\n[[agents]]\nname = \"a\"\nagent = \"octomag_pendulum\"\npivot_m = [0.0, 0.0, -0.033]\n",
    )
    .expect("write");
    let k_of = |args: &[&str]| -> Vec<f64> {
        let (code, out, err) = emns(args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("json");
        v["planes"]["alpha"]["K"][0]
            .as_array()
            .expect("K")
            .iter()
            .map(|x| x.as_f64().expect("num"))
            .collect()
    };
    let from_setup = k_of(&["lqr", "--setup", f.to_str().expect("utf8"), "--json"]);
    let explicit = k_of(&[
        "lqr",
        "--agent",
        "octomag_pendulum",
        "--paradigm",
        "torque",
        "--rate-hz",
        "200",
        "--q",
        "10,1,0.1,0.1",
        "--r",
        "3e4",
        "--json",
    ]);
    let default = k_of(&[
        "lqr",
        "--agent",
        "octomag_pendulum",
        "--paradigm",
        "torque",
        "--rate-hz",
        "200",
        "--json",
    ]);
    assert_eq!(
        from_setup, explicit,
        "the setup's [control] weights are used"
    );
    assert_ne!(
        from_setup, default,
        "and differ from the agent's [lqr] defaults"
    );
    // τ̄ of the preflight comes from the setup
    let (code, out, err) = emns(&[
        "simulate",
        "--setup",
        f.to_str().expect("utf8"),
        "--paradigm",
        "torque",
        "--duration",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("‖τ‖∞ ≤ 5.0 mN·m"), "{out}");
    // invalid weights name the file and the key
    std::fs::write(&f, "name = \"weighted\"\nsystem = \"octomag\"\n\n[control]\nr = -1.0\n\n[[agents]]\nname = \"a\"\nagent = \"octomag_pendulum\"\npivot_m = [0.0, 0.0, -0.033]\n").expect("write");
    let (code, _, err) = emns(&["lqr", "--setup", f.to_str().expect("utf8")]);
    assert_eq!(code, 2);
    assert!(
        err.contains("weighted.toml") && err.contains("control"),
        "{err}"
    );
}
