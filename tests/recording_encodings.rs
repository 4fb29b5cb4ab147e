//! The protobuf encoding of recordings (`--record-encoding protobuf`, issue 14): the same
//! deterministic run recorded as JSON and as protobuf reads back identically through every
//! log command (inspect, export, export --channels, replay, plot: same text, same CSV
//! bytes, same PNG bytes), for split recordings too; the protobuf file declares protobuf
//! channels whose schemas are a FileDescriptorSet naming each channel's message; it is
//! smaller; damaged protobuf messages are errors that name the channel and the message.

mod common;
use common::emns;
use emns::record::reader::Log;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn tmp(name: &str) -> PathBuf {
    common::scratch_file("enc", name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

const EXPERIMENT: &str = "experiments/octomag_2x3d_circles.rhai";

/// The circles experiment recorded in `encoding` (made once per encoding).
fn recorded(encoding: &str) -> PathBuf {
    static JSON: OnceLock<PathBuf> = OnceLock::new();
    static PROTO: OnceLock<PathBuf> = OnceLock::new();
    let cell = if encoding == "json" { &JSON } else { &PROTO };
    cell.get_or_init(|| {
        let out = tmp(&format!("circles-{encoding}.mcap"));
        let (code, o, e) = emns(&[
            "script",
            EXPERIMENT,
            "--quiet",
            "--record",
            s(&out),
            "--record-encoding",
            encoding,
        ]);
        assert_eq!(code, 0, "{o}{e}");
        out
    })
    .clone()
}

/// A command's stdout on the file, with the file's name taken out.
fn run_on(args: &[&str], file: &Path) -> String {
    let mut a = args.to_vec();
    a.insert(1, s(file));
    let (code, o, e) = emns(&a);
    assert_eq!(code, 0, "{args:?}: {o}{e}");
    o.replace(s(file), "FILE")
}

#[test]
fn inspect_reads_both_encodings_alike() {
    let (j, p) = (recorded("json"), recorded("protobuf"));
    let strip = |t: String| -> String {
        // the encoding (also in the command line) and the start time differ, by design
        t.lines()
            .filter(|l| !l.contains("encoding") && !l.contains("start_time_unix_ns"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let (tj, tp) = (run_on(&["inspect"], &j), run_on(&["inspect"], &p));
    assert_eq!(strip(tj.clone()), strip(tp.clone()));
    assert!(
        tp.contains("\n  encoding: protobuf\n"),
        "inspect names the encoding:\n{tp}"
    );
    assert!(!tj.contains("\n  encoding: "), "JSON goes unsaid:\n{tj}");
}

#[test]
fn export_and_export_channels_write_the_same_bytes() {
    for (name, extra) in [
        ("all", vec![]),
        (
            "channels",
            vec!["--channels", "/agent/left/state,/allocation,/loop"],
        ),
        ("window", vec!["--from", "10", "--to", "12"]),
    ] {
        let mut outs = Vec::new();
        for enc in ["json", "protobuf"] {
            let csv = tmp(&format!("export-{name}-{enc}.csv"));
            let mut args = vec!["export", "--csv", s(&csv)];
            args.extend(extra.iter().copied());
            run_on(&args, &recorded(enc));
            outs.push(std::fs::read(&csv).expect("csv"));
        }
        assert!(outs[0].len() > 1000, "{name}: {} bytes", outs[0].len());
        assert!(outs[0] == outs[1], "{name}: the CSVs differ");
    }
}

#[test]
fn replay_and_plot_give_the_same_numbers_and_pixels() {
    let mut texts = Vec::new();
    let mut csvs = Vec::new();
    let mut pngs = Vec::new();
    for enc in ["json", "protobuf"] {
        let csv = tmp(&format!("replay-{enc}.csv"));
        let t = run_on(
            &["replay", "--allocation", "two_step", "--csv", s(&csv)],
            &recorded(enc),
        );
        texts.push(t.replace(s(&csv), "CSV"));
        csvs.push(std::fs::read(&csv).expect("csv"));
        let png = tmp(&format!("currents-{enc}.png"));
        run_on(
            &["plot", "--preset", "currents", "--out", s(&png)],
            &recorded(enc),
        );
        pngs.push(std::fs::read(&png).expect("png"));
    }
    assert_eq!(texts[0], texts[1]);
    assert!(csvs[0] == csvs[1], "replay CSVs differ");
    assert!(pngs[0] == pngs[1], "plots differ");
}

#[test]
fn the_protobuf_file_declares_protobuf_channels_with_descriptor_schemas_and_is_smaller() {
    let p = recorded("protobuf");
    let log = Log::read(&p).expect("reads");
    assert!(log.channels.len() >= 13, "{}", log.topic_list());
    for c in log.channels.values() {
        assert_eq!(c.message_encoding, "protobuf", "{}", c.topic);
        assert_eq!(c.schema_encoding, "protobuf", "{}", c.topic);
        let set: prost_types::FileDescriptorSet =
            prost::Message::decode(c.schema.as_slice()).expect("a FileDescriptorSet");
        let names: Vec<String> = set
            .file
            .iter()
            .flat_map(|f| {
                f.message_type
                    .iter()
                    .map(move |m| format!("{}.{}", f.package(), m.name()))
            })
            .collect();
        assert!(
            names.contains(&c.schema_name),
            "{}: {names:?}",
            c.schema_name
        );
    }
    let log_channel = log
        .channels
        .values()
        .find(|c| c.topic == "/script/log")
        .expect("log channel");
    assert_eq!(log_channel.schema_name, "foxglove.Log");
    let (jb, pb) = (
        std::fs::metadata(recorded("json")).expect("json").len(),
        std::fs::metadata(&p).expect("proto").len(),
    );
    assert!(pb < jb, "protobuf {pb} B, JSON {jb} B");
    eprintln!(
        "MEASURED circles 2x3D on disk: json {jb} B, protobuf {pb} B ({:.2}x)",
        jb as f64 / pb as f64
    );
}

#[test]
fn split_protobuf_recordings_read_as_one_run() {
    let base = tmp("split-proto.mcap");
    let (code, o, e) = emns(&[
        "script",
        EXPERIMENT,
        "--quiet",
        "--record",
        s(&base),
        "--record-encoding",
        "protobuf",
        "--record-split-s",
        "10",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let csv_split = tmp("split-proto.csv");
    let (code, o, e) = emns(&["export", s(&base), "--csv", s(&csv_split)]);
    assert_eq!(code, 0, "{o}{e}");
    let csv_whole = tmp("whole-json.csv");
    run_on(&["export", "--csv", s(&csv_whole)], &recorded("json"));
    assert!(
        std::fs::read(&csv_split).expect("split") == std::fs::read(&csv_whole).expect("whole"),
        "a split protobuf run exports as the JSON run"
    );
}

#[test]
fn a_damaged_protobuf_message_names_the_channel_and_the_message() {
    // rewrite the recording with one /allocation message cut short
    let src = Log::read(&recorded("protobuf")).expect("reads");
    let bad = tmp("damaged-proto.mcap");
    let mut w = mcap::WriteOptions::new()
        .create(std::io::BufWriter::new(
            std::fs::File::create(&bad).expect("create"),
        ))
        .expect("writer");
    let mut ids = std::collections::BTreeMap::new();
    for (id, c) in &src.channels {
        let sid = w
            .add_schema(&c.schema_name, &c.schema_encoding, &c.schema)
            .expect("schema");
        let cid = w
            .add_channel(sid, &c.topic, &c.message_encoding, &Default::default())
            .expect("channel");
        ids.insert(*id, cid);
    }
    let alloc = src.topic_id("/allocation").expect("allocation");
    let mut cut = false;
    for m in src.messages_of(None).expect("messages") {
        let mut data = m.data.to_vec();
        if m.channel == alloc && !cut && m.sequence == 5 {
            data.truncate(data.len() / 2);
            cut = true;
        }
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ids[&m.channel],
                sequence: m.sequence,
                log_time: m.log_time_ns,
                publish_time: m.log_time_ns,
            },
            &data,
        )
        .expect("write");
    }
    w.finish().expect("finish");
    assert!(cut);
    let (code, o, e) = emns(&["export", s(&bad), "--csv", s(&tmp("damaged.csv"))]);
    assert_ne!(code, 0, "{o}");
    assert!(e.contains("/allocation") && e.contains("message 5"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}
