//! The log commands give the same output as before they streamed (issue 14), and keep
//! giving it. The golden files in `tests/fixtures/golden_log/` were first written by emns at
//! 7e82e90 — the last revision whose readers loaded the whole recording — and the streamed,
//! indexed readers reproduced them byte for byte on that recording. On 2026-12-20 (issue 22)
//! the recording was written anew so its metadata names no machine path (`emns simulate
//! --setup octomag-2x3d --paradigm torque --duration 1.5 --record …` at 60ffbec; its
//! simulated angles differ from the old file's in the last bits, from the faster simulator
//! of issue 13), and `inspect` text, `export` CSV, `replay --allocation two_step` text and
//! CSV and `plot --preset currents` PNG were regenerated from it by the readers that had
//! just reproduced the old goldens (the PNG came out identical). The readers must reproduce
//! them byte for byte, and so must the windowed readers on the rows inside a window. On
//! 2026-12-24 (issue 26) `inspect` split its coil line into the commanded and the actual
//! (drivers' output) current; the new line's numbers (1.382 A, p98 1.077 A) equal the largest
//! |coil<k>.i| per row of the golden export CSV, computed with Python's csv module; the
//! `currents` figure's axis now says "commanded coil current (A)" (its PNG was redrawn; the
//! curves are the same samples).

mod common;
use common::emns;
use std::path::PathBuf;

const DIR: &str = "tests/fixtures/golden_log";

fn golden(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(DIR)
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("emns-golden-log-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    d.join(name)
}

const RUN: &str = "tests/fixtures/golden_log/run.mcap";

#[test]
fn inspect_prints_what_it_printed_before_streaming() {
    let (code, o, e) = emns(&["inspect", RUN]);
    assert_eq!(code, 0, "{e}");
    assert_eq!(o, golden("inspect.txt"));
}

#[test]
fn export_writes_the_same_csv_rows() {
    let csv = out("export.csv");
    let (code, o, e) = emns(&["export", RUN, "--csv", csv.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{o}{e}");
    let got = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(got, golden("export.csv"));
    // a window: exactly the golden rows whose time is inside it
    let (code, o, e) = emns(&[
        "export",
        RUN,
        "--csv",
        csv.to_str().expect("utf8"),
        "--from",
        "0.5",
        "--to",
        "1.0",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let windowed = std::fs::read_to_string(&csv).expect("csv");
    let g = golden("export.csv");
    let mut lines = g.lines();
    let header = lines.next().expect("header");
    let inside: Vec<&str> = lines
        .filter(|l| {
            let t: f64 = l.split(',').next().and_then(|v| v.parse().ok()).expect("t");
            (0.5 - 1e-9..=1.0 + 1e-9).contains(&t)
        })
        .collect();
    let mut w = windowed.lines();
    assert_eq!(w.next(), Some(header));
    let rows: Vec<&str> = w.collect();
    assert_eq!(rows.len(), 101);
    assert_eq!(rows, inside);
}

#[test]
fn replay_reports_the_same_numbers_and_rows() {
    let csv = out("replay.csv");
    let (code, o, e) = emns(&[
        "replay",
        RUN,
        "--allocation",
        "two_step",
        "--csv",
        csv.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let strip = |s: &str| -> String {
        // the CSV path in the last line is this run's temporary file
        s.lines()
            .filter(|l| !l.contains("replay.csv"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(&o), strip(&golden("replay.txt")));
    assert_eq!(
        std::fs::read_to_string(&csv).expect("csv"),
        golden("replay.csv")
    );
}

#[test]
fn plot_draws_the_same_figure() {
    // below 2 048 samples per series the decimation keeps every sample: the same pixels
    let png = out("currents.png");
    let (code, o, e) = emns(&[
        "plot",
        RUN,
        "--preset",
        "currents",
        "--out",
        png.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let want = std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(DIR)
            .join("currents.png"),
    )
    .expect("golden png");
    assert!(
        std::fs::read(&png).expect("png") == want,
        "the figure differs from the golden one"
    );
}
