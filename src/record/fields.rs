//! Length prefixes inside an MCAP record, checked before the `mcap` crate parses it. The
//! crate (through binrw) reserves the length a string or byte field claims before reading
//! it, so a damaged record whose name claims 1.6 GB was a 1.6 GB allocation (found by
//! `fuzz/mcap_reader`; tests/fuzz_regressions.rs). [`prefixes_fit`] walks the records emns
//! reads — schema, channel, metadata, attachment, and the summary section's chunk,
//! attachment and metadata indexes and statistics — and accepts one only when every prefix
//! fits in the bytes that follow it; [`summary_fits`] applies it to a file's summary section
//! before the crate's summary reader parses it. Layouts: the MCAP specification, "Records".

use mcap::records::op;

/// Take `n` bytes.
fn skip(b: &mut &[u8], n: usize) -> Option<()> {
    *b = b.get(n..)?;
    Some(())
}

/// A little-endian length prefix of `width` bytes (4 or 8).
fn prefix(b: &mut &[u8], width: usize) -> Option<usize> {
    let bytes = b.get(..width)?;
    let mut v = [0u8; 8];
    v[..width].copy_from_slice(bytes);
    *b = &b[width..];
    usize::try_from(u64::from_le_bytes(v)).ok()
}

/// A prefixed field (string, bytes): its length must fit in what follows.
fn field(b: &mut &[u8], width: usize) -> Option<()> {
    let n = prefix(b, width)?;
    skip(b, n)
}

/// A `Map<string, string>`: a byte length, then pairs that must fit inside it.
fn string_map(b: &mut &[u8]) -> Option<()> {
    let n = prefix(b, 4)?;
    let mut inner = b.get(..n)?;
    while !inner.is_empty() {
        field(&mut inner, 4)?;
        field(&mut inner, 4)?;
    }
    skip(b, n)
}

/// Whether every length prefix of the record `data` (opcode `opcode`) fits in the record.
/// Records without prefixed fields are always accepted.
pub fn prefixes_fit(opcode: u8, data: &[u8]) -> bool {
    let mut b = data;
    let b = &mut b;
    let ok = match opcode {
        op::SCHEMA => skip(b, 2)
            .and_then(|_| field(b, 4))
            .and_then(|_| field(b, 4))
            .and_then(|_| field(b, 4)),
        op::CHANNEL => skip(b, 4)
            .and_then(|_| field(b, 4))
            .and_then(|_| field(b, 4))
            .and_then(|_| string_map(b)),
        op::METADATA => field(b, 4).and_then(|_| string_map(b)),
        op::ATTACHMENT => skip(b, 16)
            .and_then(|_| field(b, 4))
            .and_then(|_| field(b, 4))
            .and_then(|_| field(b, 8)),
        // start, end, chunk offset, chunk length; Map<u16, u64> of message index offsets;
        // message index length; compression; compressed and uncompressed size
        op::CHUNK_INDEX => skip(b, 32)
            .and_then(|_| field(b, 4))
            .and_then(|_| skip(b, 8))
            .and_then(|_| field(b, 4))
            .and_then(|_| skip(b, 16)),
        // offset, length, log time, create time, data size; name; media type
        op::ATTACHMENT_INDEX => skip(b, 40)
            .and_then(|_| field(b, 4))
            .and_then(|_| field(b, 4)),
        // offset, length; name
        op::METADATA_INDEX => skip(b, 16).and_then(|_| field(b, 4)),
        // message count (u64), schema count (u16), channel, attachment, metadata and chunk
        // counts (u32), the time span; Map<u16, u64> of per-channel message counts
        op::STATISTICS => skip(b, 8 + 2 + 4 * 4 + 16).and_then(|_| field(b, 4)),
        _ => Some(()),
    };
    ok.is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &str) -> Vec<u8> {
        [
            (v.len() as u32).to_le_bytes().to_vec(),
            v.as_bytes().to_vec(),
        ]
        .concat()
    }

    #[test]
    fn well_formed_records_pass_and_overlong_prefixes_do_not() {
        let pairs = [s("k"), s("v")].concat();
        let map = [(pairs.len() as u32).to_le_bytes().to_vec(), pairs].concat();
        let meta = [s("emns.run"), map.clone()].concat();
        assert!(prefixes_fit(op::METADATA, &meta));
        // the name claims more than the record holds
        let mut bad = meta.clone();
        bad[..4].copy_from_slice(&1_601_464_679u32.to_le_bytes());
        assert!(!prefixes_fit(op::METADATA, &bad));
        // a string inside the map claims more than the map holds
        let mut bad = meta.clone();
        let at = 4 + 8 + 4;
        bad[at..at + 4].copy_from_slice(&100u32.to_le_bytes());
        assert!(!prefixes_fit(op::METADATA, &bad));
        let schema = [vec![1, 0], s("emns.Tick"), s("jsonschema"), s("{}")].concat();
        assert!(prefixes_fit(op::SCHEMA, &schema));
        assert!(!prefixes_fit(op::SCHEMA, &schema[..schema.len() - 1]));
        let channel = [vec![1, 0, 1, 0], s("/coils"), s("json"), map].concat();
        assert!(prefixes_fit(op::CHANNEL, &channel));
        let data = [8u64.to_le_bytes().to_vec(), vec![7; 8]].concat();
        let att = [vec![0; 16], s("cal.yaml"), s("text/yaml"), data, vec![0; 4]].concat();
        assert!(prefixes_fit(op::ATTACHMENT, &att));
        let mut bad = att.clone();
        let at = 16 + 12 + 13;
        bad[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(!prefixes_fit(op::ATTACHMENT, &bad));
        assert!(prefixes_fit(op::MESSAGE, &[0; 3]));
        // a chunk index whose compression string claims 1.6 GB (found by fuzz/mcap_reader:
        // the summary reader reserved it)
        let offsets = [10u32.to_le_bytes().to_vec(), vec![0; 10]].concat();
        let index = [vec![0; 32], offsets, vec![0; 8], s("zstd"), vec![0; 16]].concat();
        assert!(prefixes_fit(op::CHUNK_INDEX, &index));
        let mut bad = index.clone();
        let at = 32 + 14 + 8;
        bad[at..at + 4].copy_from_slice(&1_634_559_336u32.to_le_bytes());
        assert!(!prefixes_fit(op::CHUNK_INDEX, &bad));
        assert!(!prefixes_fit(op::CHUNK_INDEX, &index[..index.len() - 1]));
        let ai = [vec![0; 40], s("cal.yaml"), s("text/yaml")].concat();
        assert!(prefixes_fit(op::ATTACHMENT_INDEX, &ai));
        assert!(!prefixes_fit(op::ATTACHMENT_INDEX, &ai[..ai.len() - 1]));
        let mi = [vec![0; 16], s("emns.run")].concat();
        assert!(prefixes_fit(op::METADATA_INDEX, &mi));
        assert!(!prefixes_fit(op::METADATA_INDEX, &mi[..mi.len() - 1]));
        let counts = [10u32.to_le_bytes().to_vec(), vec![0; 10]].concat();
        let stats = [vec![0; 42], counts].concat();
        assert!(prefixes_fit(op::STATISTICS, &stats));
        assert!(!prefixes_fit(op::STATISTICS, &stats[..stats.len() - 1]));
    }
}

/// Whether every record of the summary section of the file `f` (between the footer's
/// `summary_start` and the footer) lies inside the section, within `limit` bytes, and has
/// its length prefixes fit ([`prefixes_fit`]). `false` for a file without a readable footer
/// or summary: the caller then reads the file linearly.
pub fn summary_fits<R: std::io::Read + std::io::Seek>(f: &mut R, limit: u64) -> bool {
    summary_fits_inner(f, limit).unwrap_or(false)
}

fn summary_fits_inner<R: std::io::Read + std::io::Seek>(f: &mut R, limit: u64) -> Option<bool> {
    use std::io::SeekFrom;
    let end = f.seek(SeekFrom::End(0)).ok()?;
    // footer record (opcode, length 20, summary start, summary offset start, crc), magic
    let footer_at = end.checked_sub(8 + 9 + 20)?;
    let mut footer = [0u8; 29];
    f.seek(SeekFrom::Start(footer_at)).ok()?;
    f.read_exact(&mut footer).ok()?;
    let u64_of = |b: &[u8]| {
        let mut v = [0u8; 8];
        v.copy_from_slice(&b[..8]);
        u64::from_le_bytes(v)
    };
    if footer[0] != op::FOOTER || u64_of(&footer[1..]) != 20 {
        return Some(false);
    }
    let start = u64_of(&footer[9..]);
    if start == 0 || start > footer_at {
        return Some(false);
    }
    let mut pos = start;
    let mut head = [0u8; 9];
    let mut body = Vec::new();
    while pos < footer_at {
        if pos + 9 > footer_at {
            return Some(false);
        }
        f.seek(SeekFrom::Start(pos)).ok()?;
        f.read_exact(&mut head).ok()?;
        let len = u64_of(&head[1..]);
        let next = (pos + 9).checked_add(len)?;
        if len > limit || next > footer_at {
            return Some(false);
        }
        body.resize(usize::try_from(len).ok()?, 0);
        f.read_exact(&mut body).ok()?;
        if !prefixes_fit(head[0], &body) {
            return Some(false);
        }
        pos = next;
    }
    Some(true)
}

/// The first uncompressed chunk (file offset) whose records do not fit inside it, if any.
///
/// mcap 0.26's linear reader subtracts each record's length from what remains of an
/// uncompressed chunk without checking it (`sans_io/linear_reader.rs:745`): a record that
/// claims more than its chunk holds overflows (a panic where overflow checks are on, a
/// wrapped count and garbage records where they are off; found by `fuzz/mcap_reader`).
/// This walks the top-level records by their headers (seeking past compressed chunks, which
/// the reader checks itself) and the records inside uncompressed chunks, so the caller can
/// stop reading before such a chunk.
pub fn first_inconsistent_chunk<R: std::io::Read + std::io::Seek>(f: &mut R) -> Option<u64> {
    use std::io::SeekFrom;
    let end = f.seek(SeekFrom::End(0)).ok()?;
    let mut pos = 8u64;
    let u64_at = |f: &mut R, at: u64| -> Option<u64> {
        let mut b = [0u8; 8];
        f.seek(SeekFrom::Start(at)).ok()?;
        f.read_exact(&mut b).ok()?;
        Some(u64::from_le_bytes(b))
    };
    let u8_at = |f: &mut R, at: u64| -> Option<u8> {
        let mut b = [0u8; 1];
        f.seek(SeekFrom::Start(at)).ok()?;
        f.read_exact(&mut b).ok()?;
        Some(b[0])
    };
    while pos + 9 <= end {
        let op = u8_at(f, pos)?;
        let len = u64_at(f, pos + 1)?;
        let body = pos + 9;
        let next = body.checked_add(len)?;
        if next > end {
            return None; // the reader reports a record cut short
        }
        if op == op::CHUNK && len >= 28 + 4 {
            let mut c = [0u8; 4];
            f.seek(SeekFrom::Start(body + 28)).ok()?;
            f.read_exact(&mut c).ok()?;
            let clen = u64::from(u32::from_le_bytes(c));
            let records_at = body + 32 + clen + 8;
            if clen == 0 && records_at <= next {
                let size = u64_at(f, body + 32)?;
                let stop = records_at.checked_add(size)?.min(next);
                let mut at = records_at;
                while at < stop {
                    if at + 9 > stop {
                        return Some(pos);
                    }
                    let ilen = u64_at(f, at + 1)?;
                    match (at + 9).checked_add(ilen) {
                        Some(n) if n <= stop => at = n,
                        _ => return Some(pos),
                    }
                }
            }
        }
        pos = next;
    }
    None
}

#[cfg(test)]
mod chunk_tests {
    use super::*;

    fn chunk(records: &[u8]) -> Vec<u8> {
        let mut body = Vec::new();
        body.extend_from_slice(&[0u8; 24]); // start, end, uncompressed size
        body.extend_from_slice(&0u32.to_le_bytes()); // crc
        body.extend_from_slice(&0u32.to_le_bytes()); // compression ""
        body.extend_from_slice(&(records.len() as u64).to_le_bytes());
        body.extend_from_slice(records);
        let mut r = vec![op::CHUNK];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(&body);
        r
    }

    #[test]
    fn a_record_longer_than_its_uncompressed_chunk_is_found() {
        let mut good_inner = vec![op::MESSAGE];
        good_inner.extend_from_slice(&3u64.to_le_bytes());
        good_inner.extend_from_slice(&[1, 2, 3]);
        let file = [mcap::MAGIC.to_vec(), chunk(&good_inner)].concat();
        assert_eq!(
            first_inconsistent_chunk(&mut std::io::Cursor::new(&file)),
            None
        );
        let mut bad_inner = good_inner.clone();
        bad_inner[1..9].copy_from_slice(&300u64.to_le_bytes());
        let file = [mcap::MAGIC.to_vec(), chunk(&good_inner), chunk(&bad_inner)].concat();
        let first_len = 8 + chunk(&good_inner).len() as u64;
        assert_eq!(
            first_inconsistent_chunk(&mut std::io::Cursor::new(&file)),
            Some(first_len)
        );
    }
}
