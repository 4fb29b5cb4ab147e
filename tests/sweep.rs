//! `emns sweep` end to end with the real binary: a plan on two cores, resumed after runs
//! are lost, split into shards (by flag and by Slurm's array variables) and merged back to
//! the same table row for row, a script study with `param` axes and `report()`, refusals of
//! mixed folders, and Ctrl-C keeping what is done.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(tag: &str) -> PathBuf {
    common::fresh_dir("sweep", tag)
}

fn emns(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(args)
        .envs(env.iter().copied())
        .env_remove("SLURM_ARRAY_TASK_ID")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// 2 delays (0, and 100 ms: past even the delay compensation) × 2 gain errors × 2 seeds of
/// the 1×3D torque controller, 4 s each.
const PLAN: &str = "[study]\nname = \"t\"\nseed = 1\n\
    [run]\nkind = \"simulate\"\nsetup = \"octomag-1x3d\"\nduration_s = 4.0\njudge_from_s = 2.0\n\
    [[axis]]\nkey = \"rig.delay_ms\"\nvalues = [0, 100]\n\
    [[axis]]\nkey = \"calibration.gain_error\"\nvalues = [0.0, 0.1]\n\
    [[axis]]\nkey = \"seed\"\nvalues = [1, 2]\n";

fn plan(dir: &Path) -> PathBuf {
    let p = dir.join("plan.toml");
    std::fs::write(&p, PLAN).expect("plan");
    p
}

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("results.csv")).expect("results.csv")
}

#[test]
fn a_plan_runs_on_two_cores_resumes_and_its_shards_merge_to_the_same_table() {
    let d = tmp("full");
    let p = plan(&d);
    let full = d.join("full");
    let (c, out, err) = emns(
        &["sweep", "run", s(&p), "--out", s(&full), "--jobs", "2"],
        &[],
    );
    assert_eq!(c, 0, "{out}{err}");
    assert!(
        out.contains("8 runs: 4 passed, 0 failed, 4 stopped, 0 errors"),
        "{out}"
    );
    let table = csv(&full);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 9);
    assert!(lines[0].starts_with("run,rig.delay_ms,calibration.gain_error,seed,status,exit_code"));
    // the last axis varies fastest: run 5 = delay 100, gain 0, seed 2
    assert!(
        lines[6].starts_with("5,100,0.0,2,stopped,1,"),
        "{}",
        lines[6]
    );
    assert!(
        lines[1].starts_with("0,0,0.0,1,passed,0,,true,"),
        "{}",
        lines[1]
    );

    // lost runs are redone, the others skipped; the table is the same
    std::fs::remove_file(full.join("runs/000003.json")).expect("rm");
    std::fs::remove_file(full.join("results.csv")).expect("rm");
    let (c, out, err) = emns(
        &["sweep", "run", s(&p), "--out", s(&full), "--jobs", "2"],
        &[],
    );
    assert_eq!(c, 0, "{out}{err}");
    assert!(err.contains("7 done already, 1 to run"), "{err}");
    assert_eq!(csv(&full), table);

    // shards: one by flag, one as Slurm array task 6 of 5..=6; merged row for row
    let (a, b) = (d.join("a"), d.join("b"));
    let (c, out, err) = emns(
        &["sweep", "run", s(&p), "--out", s(&a), "--shard", "0/2"],
        &[],
    );
    assert_eq!(c, 0, "{out}{err}");
    assert!(out.contains("4 runs (shard 0/2)"), "{out}");
    assert!(!a.join("results.csv").exists(), "a shard writes no table");
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "6"),
        ("SLURM_ARRAY_TASK_MIN", "5"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ];
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["sweep", "run", s(&p), "--out", s(&b)])
        .envs(slurm)
        .output()
        .expect("runs");
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("shard 1/2"));
    let merged = d.join("merged");
    let (c, o, e) = emns(&["sweep", "merge", s(&a), s(&b), "--out", s(&merged)], &[]);
    assert_eq!(c, 0, "{o}{e}");
    assert!(o.contains("merged 8 runs of 8 from 2 folders"), "{o}");
    assert_eq!(csv(&merged), table, "the merged shards are the whole run");
    assert!(merged.join("results.parquet").is_file());

    // a merge with a shard missing names what to do
    let (c, _, e) = emns(&["sweep", "merge", s(&a), "--out", s(&d.join("half"))], &[]);
    assert_eq!(c, 1);
    assert!(
        e.contains("4 runs are missing") && e.contains("rerun"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_folder_of_another_plan_is_refused_and_bad_plans_name_the_fix() {
    let d = tmp("refuse");
    let p = plan(&d);
    let out = d.join("out");
    let one = d.join("one.toml");
    std::fs::write(&one, PLAN.replace("values = [1, 2]", "values = [1]")).expect("plan");
    let (c, o, e) = emns(&["sweep", "run", s(&one), "--out", s(&out)], &[]);
    assert_eq!(c, 0, "{o}{e}");
    let (c, _, e) = emns(&["sweep", "run", s(&p), "--out", s(&out)], &[]);
    assert_eq!(c, 2);
    assert!(
        e.contains("holds the runs of another plan") && e.contains("new --out"),
        "{e}"
    );
    let (c, _, e) = emns(
        &[
            "sweep",
            "merge",
            s(&out),
            s(&d.join("nothing")),
            "--out",
            s(&d),
        ],
        &[],
    );
    assert_eq!(c, 2);
    assert!(e.contains("nothing") && e.contains("emns sweep run"), "{e}");
    let bad = d.join("bad.toml");
    std::fs::write(&bad, PLAN.replace("rig.delay_ms", "rig.dely_ms")).expect("plan");
    let (c, _, e) = emns(&["sweep", "run", s(&bad), "--out", s(&d.join("x"))], &[]);
    assert_eq!(c, 2);
    assert!(
        e.contains("bad.toml") && e.contains("unknown key") && e.contains("rig.delay_ms"),
        "{e}"
    );
    let (c, o, _) = emns(&["sweep", "show", s(&p)], &[]);
    assert_eq!(c, 0);
    assert!(
        o.contains("8 runs") && o.contains("rig.delay_ms") && o.contains("param.NAME"),
        "{o}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_script_study_varies_params_and_tables_expectations_and_reports() {
    let d = tmp("script");
    let script = d.join("amp.rhai");
    std::fs::write(
        &script,
        "// setup: octomag-1x3d\n\
         let amp = param(\"amplitude_deg\", 1.0);\n\
         let a = rig().agent(\"a\");\n\
         a.release();\n\
         wait(1.0);\n\
         a.track(traj_circle(#{ amplitude: deg(amp), freq_hz: 0.5, direction: \"ccw\", phase: 0.0 }));\n\
         wait(2.0);\n\
         let st = a.stats(2.0);\n\
         report(#{ phi_max_deg: st.phi_max * 57.2958, amp_echo: amp, tag: `amp ${amp}` });\n\
         expect_lt(st.alpha_max, deg(amp) + deg(2.5), \"follows the circle\");\n",
    )
    .expect("script");
    let p = d.join("plan.toml");
    std::fs::write(
        &p,
        "[run]\nkind = \"script\"\nscript = \"amp.rhai\"\n\
         [[axis]]\nkey = \"param.amplitude_deg\"\nvalues = [1.0, 3.0]\n\
         [[axis]]\nkey = \"seed\"\nvalues = [4]\n",
    )
    .expect("plan");
    let out = d.join("out");
    let (c, o, e) = emns(
        &["sweep", "run", s(&p), "--out", s(&out), "--jobs", "2"],
        &[],
    );
    assert_eq!(c, 0, "{o}{e}");
    assert!(o.contains("2 runs: 2 passed"), "{o}{e}");
    let (h, rows) = {
        let t = csv(&out);
        let mut l = t.lines().map(str::to_string);
        let h: Vec<String> = l
            .next()
            .expect("header")
            .split(',')
            .map(str::to_string)
            .collect();
        (h, l.collect::<Vec<_>>())
    };
    for col in [
        "param.amplitude_deg",
        "expectations_passed",
        "report.amp_echo",
        "report.phi_max_deg",
        "report.tag",
        "p98_current_a",
        "peak_i2t",
    ] {
        assert!(h.iter().any(|c| c == col), "{col} in {h:?}");
    }
    assert_eq!(rows.len(), 2);
    // levels written as integers stay integers (the seed 4), floats stay floats (3.0)
    assert!(rows[1].starts_with("1,3.0,4,passed,0,"), "{}", rows[1]);
    assert!(
        rows[1].contains("amp.rhai:10") && rows[1].contains("amp 3"),
        "{}",
        rows[1]
    );
    // the study over its two axes as a heatmap: a PNG of 900×640, and an axis that is not
    // one named with the axes there are
    let png = d.join("heat.png");
    for value in ["passed", "report.phi_max_deg"] {
        let (c, o, e) = emns(
            &[
                "sweep",
                "heatmap",
                s(&out),
                "--x",
                "param.amplitude_deg",
                "--y",
                "seed",
                "--value",
                value,
                "--out",
                s(&png),
            ],
            &[],
        );
        assert_eq!(c, 0, "{o}{e}");
        assert!(o.contains("2 × 1 cells from 2 runs"), "{o}");
        let bytes = std::fs::read(&png).expect("png");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&bytes[16..24], &[0, 0, 3, 132, 0, 0, 2, 128], "900 × 640");
    }
    let (c, _, e) = emns(
        &[
            "sweep",
            "heatmap",
            s(&out),
            "--x",
            "gain",
            "--y",
            "seed",
            "--out",
            s(&png),
        ],
        &[],
    );
    assert_eq!(c, 2, "{e}");
    assert!(
        e.contains("--x/--y gain") && e.contains("param.amplitude_deg, seed"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_stops_a_sweep_with_every_finished_run_kept_and_a_rerun_completes_it() {
    let d = tmp("int");
    let p = d.join("plan.toml");
    std::fs::write(
        &p,
        PLAN.replace("duration_s = 4.0", "duration_s = 30.0")
            .replace("values = [1, 2]", "values = [1, 2, 3, 4]"),
    )
    .expect("plan");
    let out = d.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["sweep", "run", s(&p), "--out", s(&out), "--jobs", "1"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // wait for the first finished run, then Ctrl-C
    let t0 = std::time::Instant::now();
    while std::fs::read_dir(out.join("runs")).map_or(0, |r| r.count()) == 0 {
        assert!(t0.elapsed().as_secs() < 60, "no run finished in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let o = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stopped:") && err.contains("run the same command again"),
        "{err}"
    );
    let kept = std::fs::read_dir(out.join("runs")).expect("runs").count();
    assert!((1..16).contains(&kept), "{kept} runs kept");
    let (c, o, e) = emns(
        &["sweep", "run", s(&p), "--out", s(&out), "--jobs", "2"],
        &[],
    );
    assert_eq!(c, 0, "{o}{e}");
    assert!(e.contains(&format!("{kept} done already")), "{e}");
    assert_eq!(csv(&out).lines().count(), 17);
    let _ = std::fs::remove_dir_all(&d);
}
