//! Damaged recordings (issue 15's list of crashes of the log commands on mutated copies of a
//! 2-second recording). The short-currents export is a regression test: it panicked with an
//! index out of bounds before the fix. The three length/size damages guard the reader's
//! bound (`RECORD_LENGTH_LIMIT`, chunk CRCs checked before unpacking). With the mcap 0.26 of
//! Cargo.lock these three hand-made damages did not abort even without the bound; the exact
//! inputs of the reported aborts are for the fuzzer of issue 15 to reproduce. Every log
//! command must end with an exit code and a message — never an abort, a panic or an
//! allocation sized by the damaged file.

mod common;

use emns::record::reader::Log;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    common::scratch_file("damaged", name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

fn emns(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(args)
        .output()
        .expect("emns")
}

/// A 2-second recording of the 1×3D balance.
fn recording(name: &str) -> PathBuf {
    let f = tmp(name);
    let (code, _, err) = common::record_1x3d(&f, "2");
    assert_eq!(code, 0, "{err}");
    f
}

/// Byte offset of the first record with `opcode` (records after the 8-byte magic:
/// opcode u8, length u64, body).
fn first_record(bytes: &[u8], opcode: u8) -> usize {
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().expect("8 bytes")) as usize;
        if bytes[at] == opcode {
            return at;
        }
        at += 9 + len;
    }
    panic!("no record with opcode {opcode:#x}");
}

/// Every log command on `file`: an exit code (no signal: no abort), no allocation failure,
/// and an explanation when it fails.
fn every_command_ends_cleanly(file: &Path) {
    let fixed = tmp("fixed.mcap");
    let csv = tmp("out.csv");
    let png = tmp("out.png");
    let cmds: Vec<Vec<&str>> = vec![
        vec!["inspect", s(file)],
        vec!["export", s(file), "--csv", s(&csv)],
        vec!["replay", s(file), "--allocation", "two_step"],
        vec!["plot", s(file), "--preset", "currents", "--out", s(&png)],
        vec!["recover", s(file), s(&fixed)],
    ];
    for c in cmds {
        let o = emns(&c);
        let err = String::from_utf8_lossy(&o.stderr);
        let code = o.status.code();
        assert!(code.is_some(), "{c:?} died of a signal: {err}");
        assert!(!err.contains("memory allocation"), "{c:?}: {err}");
        assert!(!err.contains("panicked"), "{c:?}: {err}");
        if code != Some(0) {
            assert!(
                err.contains(s(file)) || err.contains("damage") || err.contains("error"),
                "{c:?}: {err}"
            );
        }
    }
}

#[test]
fn a_chunk_header_claiming_an_enormous_uncompressed_size_is_refused_not_allocated() {
    let f = recording("huge_chunk.mcap");
    let mut b = std::fs::read(&f).expect("read");
    let at = first_record(&b, 0x06);
    // chunk body: message_start_time u64, message_end_time u64, uncompressed_size u64, …
    let size = at + 9 + 16;
    b[size..size + 8].copy_from_slice(&3_196_822_856_916_887_093u64.to_le_bytes());
    let bad = tmp("huge_chunk_bad.mcap");
    std::fs::write(&bad, &b).expect("write");
    let log = Log::read_any(&bad).expect("the readable part is read");
    assert!(log.damage.is_some(), "the damage is reported");
    every_command_ends_cleanly(&bad);
}

#[test]
fn a_record_length_beyond_the_file_is_refused_not_allocated() {
    let f = recording("huge_record.mcap");
    let mut b = std::fs::read(&f).expect("read");
    let at = first_record(&b, 0x06);
    b[at + 1..at + 9].copy_from_slice(&(u64::MAX / 3).to_le_bytes());
    let bad = tmp("huge_record_bad.mcap");
    std::fs::write(&bad, &b).expect("write");
    every_command_ends_cleanly(&bad);
}

#[test]
fn a_command_message_with_fewer_currents_than_coils_exports_nan_instead_of_panicking() {
    // the index-out-of-bounds `emns export` hit: a /coils/command message with 7 of 8 currents
    let f = recording("short_currents.mcap");
    let log = Log::read(&f).expect("read");
    let out = tmp("short_currents_bad.mcap");
    {
        let w = std::fs::File::create(&out).expect("create");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(w)).expect("writer");
        let mut ids = std::collections::BTreeMap::new();
        for (id, c) in &log.channels {
            let sid = w
                .add_schema(&c.schema_name, &c.schema_encoding, &c.schema)
                .expect("schema");
            let cid = w
                .add_channel(sid, &c.topic, &c.message_encoding, &Default::default())
                .expect("channel");
            ids.insert(*id, (cid, c.topic.clone()));
        }
        let mut shortened = false;
        for m in log.messages().expect("messages") {
            let (cid, topic) = &ids[&m.channel];
            let mut data = m.data.clone();
            if topic == "/coils/command" && !shortened && m.sequence > 100 {
                let mut v: serde_json::Value = serde_json::from_slice(&data).expect("json");
                let a = v["currents_a"].as_array_mut().expect("currents");
                a.pop();
                data = serde_json::to_vec(&v).expect("json");
                shortened = true;
            }
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: *cid,
                    sequence: m.sequence,
                    log_time: m.log_time_ns,
                    publish_time: m.publish_time_ns,
                },
                &data,
            )
            .expect("message");
        }
        for (name, meta) in &log.metadata {
            w.write_metadata(&mcap::records::Metadata {
                name: name.clone(),
                metadata: meta.clone(),
            })
            .expect("metadata");
        }
        w.finish().expect("finish");
        assert!(shortened);
    }
    let csv = tmp("short.csv");
    let o = emns(&["export", s(&out), "--csv", s(&csv)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert!(
        text.lines().any(|l| l.contains("NaN")),
        "the missing current is NaN"
    );
    every_command_ends_cleanly(&out);
}

#[test]
fn a_record_inside_a_chunk_claiming_an_enormous_length_is_refused_not_allocated() {
    // a record length inside a chunk (here an uncompressed chunk, so the damage survives
    // decompression): the reader must not reserve what it says
    let f = recording("inner.mcap");
    let log = Log::read(&f).expect("read");
    let out = tmp("inner_plain.mcap");
    {
        let w = std::fs::File::create(&out).expect("create");
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(std::io::BufWriter::new(w))
            .expect("writer");
        let mut ids = std::collections::BTreeMap::new();
        for (id, c) in &log.channels {
            let sid = w
                .add_schema(&c.schema_name, &c.schema_encoding, &c.schema)
                .expect("schema");
            let cid = w
                .add_channel(sid, &c.topic, &c.message_encoding, &Default::default())
                .expect("channel");
            ids.insert(*id, cid);
        }
        for m in log.messages().expect("messages") {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ids[&m.channel],
                    sequence: m.sequence,
                    log_time: m.log_time_ns,
                    publish_time: m.publish_time_ns,
                },
                &m.data,
            )
            .expect("message");
        }
        w.finish().expect("finish");
    }
    let mut b = std::fs::read(&out).expect("read");
    let chunk = first_record(&b, 0x06);
    // chunk body: start u64, end u64, uncompressed_size u64, crc u32, compression "" (u32 0),
    // records length u64, then the records
    let records = chunk + 9 + 8 + 8 + 8 + 4 + 4 + 8;
    assert_eq!(
        &b[chunk + 9 + 28..chunk + 9 + 32],
        &[0, 0, 0, 0],
        "uncompressed chunk"
    );
    let inner = records; // the first record in the chunk (a schema or channel)
    b[inner + 1..inner + 9].copy_from_slice(&3_196_822_856_916_887_093u64.to_le_bytes());
    let bad = tmp("inner_bad.mcap");
    std::fs::write(&bad, &b).expect("write");
    every_command_ends_cleanly(&bad);
}
