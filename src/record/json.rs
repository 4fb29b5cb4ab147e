//! A tiny JSON object writer for the recorder's hot path: numbers with Rust's shortest
//! round-trip formatting (so a float read back is bit-identical), `null` for NaN/∞ (JSON
//! has neither), strings escaped by serde_json. Writes into a reused buffer.

use std::fmt::Write as _;

/// Builds one JSON object into a buffer.
pub struct Obj<'a> {
    buf: &'a mut String,
    first: bool,
}

impl<'a> Obj<'a> {
    /// Start an object (clears the buffer).
    pub fn new(buf: &'a mut String) -> Obj<'a> {
        buf.clear();
        buf.push('{');
        Obj { buf, first: true }
    }

    fn key(&mut self, k: &str) {
        if !self.first {
            self.buf.push(',');
        }
        self.first = false;
        self.buf.push('"');
        self.buf.push_str(k);
        self.buf.push_str("\":");
    }

    /// `{sec, nsec}` timestamp (Foxglove's time format) from seconds.
    pub fn time(&mut self, k: &str, t_s: f64) -> &mut Self {
        let ns = (t_s.max(0.0) * 1e9).round() as u64;
        self.key(k);
        let _ = write!(
            self.buf,
            "{{\"sec\":{},\"nsec\":{}}}",
            ns / 1_000_000_000,
            ns % 1_000_000_000
        );
        self
    }

    /// A number.
    pub fn num(&mut self, k: &str, v: f64) -> &mut Self {
        self.key(k);
        push_num(self.buf, v);
        self
    }

    /// An integer.
    pub fn int(&mut self, k: &str, v: u64) -> &mut Self {
        self.key(k);
        let _ = write!(self.buf, "{v}");
        self
    }

    /// A boolean.
    pub fn bool(&mut self, k: &str, v: bool) -> &mut Self {
        self.key(k);
        self.buf.push_str(if v { "true" } else { "false" });
        self
    }

    /// A string.
    pub fn str(&mut self, k: &str, v: &str) -> &mut Self {
        self.key(k);
        push_str(self.buf, v);
        self
    }

    /// An array of numbers.
    pub fn nums(&mut self, k: &str, v: &[f64]) -> &mut Self {
        self.key(k);
        self.buf.push('[');
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                self.buf.push(',');
            }
            push_num(self.buf, *x);
        }
        self.buf.push(']');
        self
    }

    /// An array of booleans.
    pub fn bools(&mut self, k: &str, v: &[bool]) -> &mut Self {
        self.key(k);
        self.buf.push('[');
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                self.buf.push(',');
            }
            self.buf.push_str(if *x { "true" } else { "false" });
        }
        self.buf.push(']');
        self
    }

    /// An array of 3-vectors.
    pub fn rows3(&mut self, k: &str, v: &[[f64; 3]]) -> &mut Self {
        self.key(k);
        self.buf.push('[');
        for (i, r) in v.iter().enumerate() {
            if i > 0 {
                self.buf.push(',');
            }
            self.buf.push('[');
            for (j, x) in r.iter().enumerate() {
                if j > 0 {
                    self.buf.push(',');
                }
                push_num(self.buf, *x);
            }
            self.buf.push(']');
        }
        self.buf.push(']');
        self
    }

    /// A nested object of named numbers.
    pub fn named(&mut self, k: &str, names: &[&str], v: &[f64]) -> &mut Self {
        self.key(k);
        self.buf.push('{');
        for (i, (n, x)) in names.iter().zip(v).enumerate() {
            if i > 0 {
                self.buf.push(',');
            }
            self.buf.push('"');
            self.buf.push_str(n);
            self.buf.push_str("\":");
            push_num(self.buf, *x);
        }
        self.buf.push('}');
        self
    }

    /// Close the object.
    pub fn end(&mut self) {
        self.buf.push('}');
    }
}

fn push_num(buf: &mut String, v: f64) {
    if v.is_finite() {
        let _ = write!(buf, "{v}");
    } else {
        buf.push_str("null");
    }
}

fn push_str(buf: &mut String, v: &str) {
    match serde_json::to_string(v) {
        Ok(s) => buf.push_str(&s),
        Err(_) => buf.push_str("\"\""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_bit_exactly_and_nan_is_null() {
        let mut b = String::new();
        let xs = [0.1, -1.0 / 3.0, 1e-300, 6.02214076e23, f64::NAN];
        Obj::new(&mut b)
            .time("timestamp", 12.005)
            .nums("x", &xs)
            .str("s", "a \"q\"\n")
            .end();
        let v: serde_json::Value = serde_json::from_str(&b).expect("valid JSON");
        assert_eq!(v["timestamp"]["sec"], 12);
        assert_eq!(v["timestamp"]["nsec"], 5_000_000);
        for (i, x) in xs.iter().enumerate().take(4) {
            assert_eq!(v["x"][i].as_f64().expect("num").to_bits(), x.to_bits());
        }
        assert!(v["x"][4].is_null());
        assert_eq!(v["s"], "a \"q\"\n");
    }
}
