//! Recordings read through their summary section and by time window (issue 14): the
//! indexed header equals the linear scan's; a window keeps exactly the messages whose log
//! time is inside it, through the index and through the linear scan alike; data damaged
//! behind an intact summary is an error, not a silent end; `--from/--to` and `--channels`
//! on the log commands, with their errors; split recordings (`--record-split-s/-mb`): each
//! part a valid MCAP, the set read as one run equal to the unsplit run.

mod common;
use common::emns;
use emns::record::reader::Log;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn tmp(name: &str) -> PathBuf {
    common::scratch_file("win", name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

/// A 4-second 2×3D recording, made once.
fn recording() -> &'static Path {
    static REC: OnceLock<PathBuf> = OnceLock::new();
    REC.get_or_init(|| {
        let out = tmp("four.mcap");
        let (code, o, e) = emns(&[
            "simulate",
            "--setup",
            "octomag-2x3d",
            "--paradigm",
            "torque",
            "--duration",
            "4",
            "--record",
            s(&out),
        ]);
        assert_eq!(code, 0, "{o}{e}");
        out
    })
}

#[test]
fn the_indexed_header_equals_the_linear_scan() {
    let indexed = Log::read(recording()).expect("reads");
    assert!(
        indexed.index.is_some(),
        "a closed recording has a usable summary"
    );
    let linear = Log::read_linear(recording(), None).expect("reads");
    assert!(linear.index.is_none());
    assert_eq!(indexed.channels, linear.channels);
    assert_eq!(indexed.metadata, linear.metadata);
    assert_eq!(indexed.attachments, linear.attachments);
    assert_eq!(indexed.message_counts, linear.message_counts);
    assert_eq!(indexed.message_total, linear.message_total);
    assert_eq!(indexed.log_time_ns, linear.log_time_ns);
    assert!(indexed.complete && linear.complete);
    assert!(indexed.damage.is_none() && linear.damage.is_none());
    assert!(
        indexed.meta("emns.end").is_some(),
        "the end metadata is indexed"
    );
    // and the messages are the same, in the same order
    let a: Vec<_> = indexed.messages().expect("messages").collect();
    let b: Vec<_> = linear.messages().expect("messages").collect();
    assert_eq!(a.len(), indexed.message_total);
    assert!(a == b, "indexed and linear passes differ");
}

#[test]
fn a_window_keeps_exactly_the_messages_inside_it() {
    let whole = Log::read(recording()).expect("reads");
    let (from, to) = (1_000_000_000u64, 2_500_000_000u64);
    let expect: Vec<_> = whole
        .messages()
        .expect("messages")
        .filter(|m| (from..=to).contains(&m.log_time_ns))
        .collect();
    for log in [
        Log::read_window(recording(), Some((from, to))).expect("indexed window"),
        Log::read_linear(recording(), Some((from, to))).expect("linear window"),
    ] {
        let got: Vec<_> = log.messages().expect("messages").collect();
        assert!(
            got == expect,
            "window differs (indexed: {})",
            log.index.is_some()
        );
        assert_eq!(log.message_total, expect.len());
        let (lo, hi) = log.log_time_ns.expect("messages in the window");
        assert_eq!((lo, hi), (from, to), "ticks at both ends (5 ms grid)");
        // 1.0 s to 2.5 s inclusive at 200 Hz: 301 ticks
        assert_eq!(log.count_of("/coils/command"), 301);
        assert_eq!(log.count_of("/agent/left/state"), 301);
    }
}

#[test]
fn data_damaged_behind_an_intact_summary_is_an_error_not_a_silent_end() {
    let mut bytes = std::fs::read(recording()).expect("read");
    // flip bytes in the middle of the chunk that holds the middle of the file (its
    // compressed records; the indexed reader never reads the message index records)
    let mid = bytes.len() / 2;
    let mut pos = 8usize;
    let chunk = loop {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes")) as usize;
        if op == 0x06 && pos + 9 + len > mid {
            break (pos, len);
        }
        pos += 9 + len;
    };
    let at = chunk.0 + 9 + chunk.1 / 2;
    for b in &mut bytes[at..at + 64] {
        *b ^= 0x5a;
    }
    let bad = tmp("damaged_mid.mcap");
    std::fs::write(&bad, &bytes).expect("write");
    let log = Log::read(&bad).expect("the header comes from the summary");
    assert!(log.index.is_some());
    let err = log
        .scan(&["/coils/command".to_string()], |_, _| Ok(()))
        .expect_err("a damaged chunk stops the pass with an error");
    let msg = err.to_string();
    assert!(msg.contains("damaged_mid.mcap"), "{msg}");
    assert!(msg.contains("emns recover"), "{msg}");
    // recover takes the linear scan, which stops before the damage and copies the rest
    let fixed = tmp("damaged_mid_fixed.mcap");
    let (code, o, e) = emns(&["recover", s(&bad), s(&fixed)]);
    assert_eq!(code, 0, "{o}{e}");
    let rec = Log::read(&fixed).expect("the recovered file reads");
    assert!(rec.message_total > 0 && rec.message_total < log.message_total);
}

#[test]
fn inspect_export_plot_and_replay_take_a_window() {
    let rec = recording();
    let (code, o, e) = emns(&["inspect", s(rec), "--from", "1", "--to", "2"]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("window 1.000–2.000 s"), "{o}");
    assert!(o.contains("log time 1.000–2.000 s"), "{o}");
    let line = o
        .lines()
        .find(|l| l.contains("/coils/command"))
        .expect("the channel is listed");
    assert!(line.trim_end().ends_with("201 messages"), "{line}");

    let csv = tmp("window.csv");
    let (code, o, e) = emns(&[
        "export",
        s(rec),
        "--csv",
        s(&csv),
        "--from",
        "1",
        "--to",
        "2",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 201, "{o}");
    let t = |r: &str| r.split(',').next().and_then(|v| v.parse::<f64>().ok());
    assert!((t(rows[0]).expect("t") - 1.0).abs() < 1e-9, "{}", rows[0]);
    assert!(
        (t(rows[200]).expect("t") - 2.0).abs() < 1e-9,
        "{}",
        rows[200]
    );
    // the same rows as the whole export
    let all = tmp("all.csv");
    let (code, o, e) = emns(&["export", s(rec), "--csv", s(&all)]);
    assert_eq!(code, 0, "{o}{e}");
    let all_text = std::fs::read_to_string(&all).expect("csv");
    let first = all_text
        .lines()
        .position(|l| l == rows[0])
        .expect("row in the whole export");
    let whole: Vec<&str> = all_text.lines().skip(first).take(201).collect();
    assert_eq!(whole, rows);

    let (code, o, e) = emns(&[
        "replay",
        s(rec),
        "--allocation",
        "two_step",
        "--from",
        "2",
        "--to",
        "3",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("201") || o.contains("ticks"), "{o}");

    let png = tmp("window.png");
    let (code, o, e) = emns(&[
        "plot",
        s(rec),
        "--preset",
        "currents",
        "--out",
        s(&png),
        "--from",
        "0.5",
        "--to",
        "1.5",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(std::fs::metadata(&png).expect("png").len() > 1000);
}

#[test]
fn export_of_chosen_channels_has_a_column_per_field_and_a_row_per_tick() {
    let rec = recording();
    let csv = tmp("channels.csv");
    let (code, o, e) = emns(&[
        "export",
        s(rec),
        "--csv",
        s(&csv),
        "--channels",
        "/coils/command,/agent/left/state",
        "--from",
        "1",
        "--to",
        "1.5",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header[0], "t_s");
    for k in 0..8 {
        let c = format!("/coils/command:currents_a.{k}");
        assert!(header.contains(&c.as_str()), "{c} in {header:?}");
    }
    assert!(
        header.contains(&"/agent/left/state:measured_rad.phi"),
        "{header:?}"
    );
    assert!(header.contains(&"/agent/left/state:released"), "{header:?}");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 101);
    // values equal the recorded messages
    let log = Log::read_window(rec, Some((1_000_000_000, 1_500_000_000))).expect("reads");
    let c0 = header
        .iter()
        .position(|h| *h == "/coils/command:currents_a.0")
        .expect("column");
    let mut k = 0;
    log.scan(&["/coils/command".to_string()], |_, m| {
        let want = m["currents_a"][0].as_f64().expect("number");
        let got: f64 = rows[k][c0].parse().expect("number cell");
        assert_eq!(got, want, "row {k}");
        k += 1;
        Ok(())
    })
    .expect("scan");
    assert_eq!(k, 101);
    // a prefix pattern selects every channel under it
    let (code, o, e) = emns(&[
        "export",
        s(rec),
        "--csv",
        s(&csv),
        "--channels",
        "/agent/right/*",
        "--to",
        "0.1",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let header = text.lines().next().expect("header");
    for t in [
        "/agent/right/state:",
        "/agent/right/setpoint:",
        "/agent/right/control:",
    ] {
        assert!(header.contains(t), "{t} in {header}");
    }
    assert!(!header.contains("/agent/left/"), "{header}");
}

#[test]
fn bad_windows_and_channels_are_errors_that_say_what_to_give() {
    let rec = recording();
    let (code, _, e) = emns(&["inspect", s(rec), "--from", "3", "--to", "2"]);
    assert_eq!(code, 2, "{e}");
    assert!(
        e.contains("--from 3 --to 2") && e.contains("--to ≥ --from"),
        "{e}"
    );
    let (code, _, e) = emns(&["inspect", s(rec), "--from=-1"]);
    assert_eq!(code, 2, "{e}");
    assert!(e.contains("--from -1"), "{e}");
    let (code, _, e) = emns(&["inspect", s(rec), "--from", "100"]);
    assert_eq!(code, 2, "{e}");
    assert!(
        e.contains("no message in the window") && e.contains("spans 0.000–"),
        "{e}"
    );
    let (code, _, e) = emns(&["inspect", s(rec), "--channels", "/coils/comand"]);
    assert_eq!(code, 2, "{e}");
    assert!(
        e.contains("--channels /coils/comand") && e.contains("/coils/command"),
        "{e}"
    );
}

fn simulate(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "simulate",
        "--setup",
        "octomag-2x3d",
        "--paradigm",
        "torque",
        "--duration",
        "6",
        "--record",
        s(out),
    ];
    args.extend_from_slice(extra);
    let (code, o, e) = emns(&args);
    assert_eq!(code, 0, "{o}{e}");
}

#[test]
fn a_split_recording_reads_as_the_unsplit_run() {
    let whole = tmp("whole6.mcap");
    simulate(&whole, &[]);
    let base = tmp("split6.mcap");
    simulate(&base, &["--record-split-s", "2"]);
    assert!(!base.exists(), "the parts carry the name, not the base");
    let parts: Vec<PathBuf> = (0..4)
        .map(|k| tmp(&format!("split6_{k:03}.mcap")))
        .collect();
    for (k, p) in parts.iter().enumerate() {
        // each part is a valid recording on its own
        let log = Log::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(log.complete, "{}", p.display());
        let m = log.meta("emns.split").expect("split metadata");
        assert_eq!(m["part"], k.to_string());
        assert!(
            log.meta("emns.run").is_some(),
            "the start metadata is repeated"
        );
        assert_eq!(
            log.attachments.len(),
            Log::read(&whole).expect("w").attachments.len()
        );
        assert_eq!(
            log.meta("emns.end").is_some(),
            k == 3,
            "emns.end only in the last part"
        );
    }
    assert!(!tmp("split6_004.mcap").exists());
    let run_ids: Vec<String> = parts
        .iter()
        .map(|p| Log::read(p).expect("r").meta("emns.split").expect("m")["run_id"].clone())
        .collect();
    assert!(run_ids.iter().all(|r| *r == run_ids[0]));
    // the set, by its base name and by its parts in any order
    let set = emns::record::split::read_set(std::slice::from_ref(&base), None).expect("the set");
    let one = Log::read(&whole).expect("whole");
    assert_eq!(set.message_counts, one.message_counts);
    assert_eq!(set.message_total, one.message_total);
    assert_eq!(set.log_time_ns, one.log_time_ns);
    assert!(set.meta("emns.end").is_some());
    let a: Vec<_> = set
        .messages()
        .expect("m")
        .map(|m| (m.channel, m.log_time_ns, m.data))
        .collect();
    let b: Vec<_> = one
        .messages()
        .expect("m")
        .map(|m| (m.channel, m.log_time_ns, m.data))
        .collect();
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the parts' messages are the run's");
    let shuffled = [
        parts[2].clone(),
        parts[0].clone(),
        parts[3].clone(),
        parts[1].clone(),
    ];
    let again = emns::record::split::read_set(&shuffled, None).expect("any order");
    assert_eq!(again.message_total, one.message_total);
    // the commands: same CSV as the unsplit run
    let (c1, c2) = (tmp("split6.csv"), tmp("whole6.csv"));
    let (code, o, e) = emns(&["export", s(&base), "--csv", s(&c1)]);
    assert_eq!(code, 0, "{o}{e}");
    let (code, o, e) = emns(&["export", s(&whole), "--csv", s(&c2)]);
    assert_eq!(code, 0, "{o}{e}");
    assert_eq!(
        std::fs::read(&c1).expect("csv"),
        std::fs::read(&c2).expect("csv")
    );
    let (code, o, e) = emns(&["inspect", s(&base)]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("(4 files)") && o.contains("emns.end"), "{o}");
    // a window across a part boundary (2.0 s is the first tick of part 1)
    let (code, o, e) = emns(&["inspect", s(&base), "--from", "1.5", "--to", "2.5"]);
    assert_eq!(code, 0, "{o}{e}");
    let line = o
        .lines()
        .find(|l| l.contains("/coils/command"))
        .expect("listed");
    assert!(line.trim_end().ends_with("201 messages"), "{line}");
    let (code, o, e) = emns(&[
        "replay",
        s(&parts[0]),
        s(&parts[1]),
        s(&parts[2]),
        s(&parts[3]),
        "--allocation",
        "two_step",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("(4 files)"), "{o}");
}

#[test]
fn parts_that_are_not_one_run_are_refused_by_name() {
    let a = tmp("runa.mcap");
    simulate(&a, &["--record-split-s", "3"]);
    let b = tmp("runb.mcap");
    simulate(&b, &["--record-split-s", "3"]);
    let (a0, a1, b1) = (
        tmp("runa_000.mcap"),
        tmp("runa_001.mcap"),
        tmp("runb_001.mcap"),
    );
    let (code, _, e) = emns(&["inspect", s(&a0), s(&b1)]);
    assert_eq!(code, 2, "{e}");
    assert!(
        e.contains("runb_001.mcap") && e.contains("not of run"),
        "{e}"
    );
    let (code, _, e) = emns(&["inspect", s(&a1), s(&tmp("runa_002.mcap"))]);
    assert_eq!(code, 2, "{e}");
    assert!(e.contains("part 1 where part 0 was expected"), "{e}");
    let (code, _, e) = emns(&["inspect", s(&a0), s(recording())]);
    assert_eq!(code, 2, "{e}");
    assert!(
        e.contains("four.mcap") && e.contains("not a part of a split recording"),
        "{e}"
    );
    let (code, _, e) = emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        "1",
        "--record-split-mb",
        "10",
    ]);
    assert_eq!(code, 2, "{e}");
    assert!(e.contains("add --record"), "{e}");
    let (code, _, e) = emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        "1",
        "--record",
        s(&tmp("x.mcap")),
        "--record-split-s",
        "0",
    ]);
    assert_eq!(code, 2, "{e}");
    assert!(e.contains("--record-split-s 0"), "{e}");
}

#[test]
fn a_size_split_keeps_each_part_near_its_limit() {
    let base = tmp("bysize.mcap");
    simulate(&base, &["--record-split-mb", "1"]);
    let parts: Vec<PathBuf> = (0..)
        .map(|k| tmp(&format!("bysize_{k:03}.mcap")))
        .take_while(|p| p.exists())
        .collect();
    assert!(parts.len() >= 2, "{parts:?}");
    for p in &parts[..parts.len() - 1] {
        let n = std::fs::metadata(p).expect("meta").len();
        // at most 50 ticks (checked every 50) and one open chunk past 1 MB
        assert!(
            (1_000_000..1_400_000).contains(&n),
            "{}: {n} bytes",
            p.display()
        );
    }
    let set = emns::record::split::read_set(&[base], None).expect("set");
    assert_eq!(
        set.count_of("/coils/command"),
        1251,
        "6.25 s of ticks at 200 Hz"
    );
}
