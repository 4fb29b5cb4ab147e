//! `emns export LOG --channels TOPICS --csv OUT`: chosen channels as one table, a row per
//! log time (emns writes a tick's messages with the tick's time, so a row is a tick) and a
//! column per field, named `topic:field.path` (objects dotted, arrays indexed, as
//! `emns plot --field` names them). Two streamed passes: the first collects the columns
//! (every field any selected message has, in order of first appearance), the second writes
//! the rows; memory holds the columns and one row, never the recording.

use super::CliError;
use crate::record::reader::Log;
use std::collections::{BTreeMap, HashMap};
use std::io::Write as _;
use std::path::Path;

/// Whether `topic` is one of the `--channels` patterns (exact, or a prefix ending in `*`);
/// no patterns select every topic.
pub fn selected(patterns: &[String], topic: &str) -> bool {
    patterns.is_empty()
        || patterns.iter().any(|p| match p.strip_suffix('*') {
            Some(prefix) => topic.starts_with(prefix),
            None => p == topic,
        })
}

/// More columns than this is not a table anyone reads (and a sign of a malformed file).
const MAX_COLUMNS: usize = 20_000;

/// The leaves of a JSON message: `out(dotted path, value)` for each.
fn leaves(
    prefix: &mut String,
    v: &serde_json::Value,
    out: &mut dyn FnMut(&str, &serde_json::Value),
) {
    let len = prefix.len();
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                if !prefix.is_empty() && !prefix.ends_with(':') {
                    prefix.push('.');
                }
                prefix.push_str(k);
                leaves(prefix, x, out);
                prefix.truncate(len);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                prefix.push('.');
                prefix.push_str(&i.to_string());
                leaves(prefix, x, out);
                prefix.truncate(len);
            }
        }
        _ => out(prefix, v),
    }
}

/// One CSV cell: numbers as written, booleans `true`/`false`, strings quoted, null empty.
fn cell(out: &mut String, v: &serde_json::Value) {
    match v {
        serde_json::Value::Null => {}
        serde_json::Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        serde_json::Value::Number(n) => out.push_str(&n.to_string()),
        serde_json::Value::String(s) => {
            out.push('"');
            out.push_str(&s.replace('"', "\"\""));
            out.push('"');
        }
        _ => {}
    }
}

fn quoted(name: &str) -> String {
    if name.contains([',', '"', '\n']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// Write the selected channels of `log` (its window) to `csv`.
pub fn export(log: &Log, patterns: &[String], csv: &Path) -> Result<(), CliError> {
    let rerr = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
    let werr = |e: std::io::Error| CliError::input(format!("{}: cannot write: {e}", csv.display()));
    let topics: Vec<String> = log
        .channels
        .values()
        .filter(|c| selected(patterns, &c.topic))
        .map(|c| c.topic.clone())
        .collect();
    // pass 1: the columns
    let mut columns: Vec<String> = Vec::new();
    let mut column_of: HashMap<String, usize> = HashMap::new();
    let mut prefix = String::new();
    log.scan(&topics, |k, m| {
        prefix.clear();
        prefix.push_str(&topics[k]);
        prefix.push(':');
        let mut too_many = false;
        leaves(&mut prefix, &m, &mut |name, _| {
            if !column_of.contains_key(name) {
                if columns.len() >= MAX_COLUMNS {
                    too_many = true;
                    return;
                }
                column_of.insert(name.to_string(), columns.len());
                columns.push(name.to_string());
            }
        });
        if too_many {
            return Err(log.content_error(format!(
                "the channels {} have more than {MAX_COLUMNS} fields — export fewer with --channels",
                topics.join(", ")
            )));
        }
        Ok(())
    })
    .map_err(rerr)?;
    // pass 2: a row per log time
    let file = std::fs::File::create(csv).map_err(werr)?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    let header: Vec<String> = std::iter::once("t_s".to_string())
        .chain(columns.iter().map(|c| quoted(c)))
        .collect();
    writeln!(w, "{}", header.join(",")).map_err(werr)?;
    let ids: BTreeMap<u16, usize> = topics
        .iter()
        .enumerate()
        .filter_map(|(k, t)| log.topic_id(t).map(|id| (id, k)))
        .collect();
    let mut row: Vec<String> = vec![String::new(); columns.len()];
    let mut row_time: Option<u64> = None;
    let mut rows = 0usize;
    let mut line = String::new();
    let mut flush =
        |row: &mut Vec<String>, t_ns: u64, w: &mut std::io::BufWriter<std::fs::File>| {
            line.clear();
            line.push_str(&format!("{}", t_ns as f64 * 1e-9));
            for c in row.iter_mut() {
                line.push(',');
                line.push_str(c);
                c.clear();
            }
            line.push('\n');
            w.write_all(line.as_bytes())
        };
    let mut it = log.messages_of(Some(&topics)).map_err(rerr)?;
    for m in it.by_ref() {
        let Some(&k) = ids.get(&m.channel) else {
            continue;
        };
        let v = log.decode(&m).map_err(|e| {
            CliError::input(format!(
                "{}: {}: message {}: {e}",
                log.path.display(),
                topics[k],
                m.sequence
            ))
        })?;
        if row_time.is_some_and(|t| t != m.log_time_ns) {
            if let Some(t) = row_time {
                flush(&mut row, t, &mut w).map_err(werr)?;
                rows += 1;
            }
        }
        row_time = Some(m.log_time_ns);
        prefix.clear();
        prefix.push_str(&topics[k]);
        prefix.push(':');
        leaves(&mut prefix, &v, &mut |name, x| {
            if let Some(&c) = column_of.get(name) {
                row[c].clear();
                cell(&mut row[c], x);
            }
        });
    }
    if let Some(d) = it.damage() {
        return Err(CliError::input(format!("{}: {d}", log.path.display())));
    }
    if let Some(t) = row_time {
        flush(&mut row, t, &mut w).map_err(werr)?;
        rows += 1;
    }
    w.flush().map_err(werr)?;
    println!(
        "{}: {rows} rows, {} columns of {}",
        csv.display(),
        columns.len(),
        topics.join(", ")
    );
    Ok(())
}
