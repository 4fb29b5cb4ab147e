//! Length prefixes inside an MCAP record, checked before the `mcap` crate parses it. The
//! crate (through binrw) reserves the length a string or byte field claims before reading
//! it, so a damaged record whose name claims 1.6 GB was a 1.6 GB allocation (found by
//! `fuzz/mcap_reader`; tests/fuzz_regressions.rs). [`prefixes_fit`] walks the records emns
//! reads — schema, channel, metadata, attachment — and accepts one only when every prefix
//! fits in the bytes that follow it. Layouts: the MCAP specification, "Records".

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
    }
}
