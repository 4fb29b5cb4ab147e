//! `emns recover BROKEN FIXED`: copy every readable record of a damaged or cut-short
//! recording (a killed run) into a new, properly closed MCAP file, with an
//! `emns.recovered` metadata record naming the source and the damage found. The copy keeps
//! channels, schemas, sequence numbers and times; what lies past the damage is lost.

use super::reader::{Log, ReadError};
use std::collections::BTreeMap;
use std::path::Path;

/// Copy every readable record of `broken` into a new, properly closed file `fixed`.
/// Returns (messages copied, the damage found).
pub fn recover(broken: &Path, fixed: &Path) -> Result<(usize, Option<String>), ReadError> {
    let log = Log::read_linear(broken, None)?;
    let io = |e: &dyn std::fmt::Display| ReadError::Io {
        path: fixed.to_path_buf(),
        msg: e.to_string(),
    };
    let mut rec = BTreeMap::new();
    rec.insert("source".to_string(), crate::config::paths::portable(broken));
    rec.insert(
        "damage".to_string(),
        log.damage.clone().unwrap_or_else(|| "none".into()),
    );
    let mut metadata = log.metadata.clone();
    metadata.push(("emns.recovered".into(), rec));
    let mut w = super::writer::create_with_provenance(
        fixed,
        &format!("emns {} (recovered)", env!("CARGO_PKG_VERSION")),
        &metadata,
        &log.attachments,
    )
    .map_err(|e| io(&e))?;
    let mut ids = BTreeMap::new();
    for (id, c) in &log.channels {
        let sid = w
            .add_schema(&c.schema_name, &c.schema_encoding, &c.schema)
            .map_err(|e| io(&e))?;
        let new = w
            .add_channel(sid, &c.topic, &c.message_encoding, &BTreeMap::new())
            .map_err(|e| io(&e))?;
        ids.insert(*id, new);
    }
    let mut n = 0;
    for m in log.messages()? {
        let Some(&cid) = ids.get(&m.channel) else {
            continue;
        };
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: cid,
                sequence: m.sequence,
                log_time: m.log_time_ns,
                publish_time: m.publish_time_ns,
            },
            &m.data,
        )
        .map_err(|e| io(&e))?;
        n += 1;
    }
    w.finish().map_err(|e| io(&e))?;
    Ok((n, log.damage))
}
