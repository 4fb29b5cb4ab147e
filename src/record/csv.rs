//! The tick CSV (the contract columns of `emns simulate --csv`, `emns script --csv` and
//! `emns export`): one row per tick from its [`TickSample`], written as the run goes
//! ([`CsvWriter`]) or from a recording's ticks ([`super::ticks`]) — the same bytes either way.
//!
//! Columns: `t`; per agent `NAME.alpha … NAME.theta` (true angles, rad), `NAME.meas_alpha …`
//! (measured, rad) and the controller output — torque paradigm `NAME.tau_x, NAME.tau_y`
//! (N·m, body frame: `(τx, τy) = (u_β, u_α)`), field paradigm `NAME.u_alpha, NAME.u_beta`
//! (rad); per coil `coilK.i_cmd, coilK.i` (A) and `coilK.sat` (0/1). Numbers are Rust's
//! shortest round-trip form.

use crate::runtime::sample::TickSample;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const ANGLES: [&str; 4] = ["alpha", "beta", "phi", "theta"];

/// The column names, in order (what the header line lists).
pub fn columns(agents: &[String], n_coils: usize, field_paradigm: bool) -> Vec<String> {
    let outs = if field_paradigm {
        ["u_alpha", "u_beta"]
    } else {
        ["tau_x", "tau_y"]
    };
    let mut c = vec!["t".to_string()];
    for a in agents {
        c.extend(ANGLES.iter().map(|n| format!("{a}.{n}")));
        c.extend(ANGLES.iter().map(|n| format!("{a}.meas_{n}")));
        c.extend(outs.iter().map(|n| format!("{a}.{n}")));
    }
    for k in 0..n_coils {
        c.extend([
            format!("coil{k}.i_cmd"),
            format!("coil{k}.i"),
            format!("coil{k}.sat"),
        ]);
    }
    c
}

/// The header line (with its newline).
pub fn header(agents: &[String], n_coils: usize, field_paradigm: bool) -> String {
    let mut s = columns(agents, n_coils, field_paradigm).join(",");
    s.push('\n');
    s
}

/// Append one tick's values to `out`, in the order of [`columns`] (the sample's agents and
/// coils; the header's paradigm; a saturation flag is 0.0 or 1.0). The CSV line is these
/// numbers in Rust's shortest round-trip form, so a table built from them equals the CSV.
pub fn values(r: &TickSample, field_paradigm: bool, out: &mut Vec<f64>) {
    out.push(r.t_s);
    for a in &r.agents[..r.n_agents] {
        out.extend_from_slice(&a.true_rad);
        out.extend_from_slice(&a.meas_rad);
        let o = a.output;
        let (x, y) = if field_paradigm {
            (o[0], o[1])
        } else {
            (o[1], o[0])
        };
        out.extend([x, y]);
    }
    for c in 0..r.n_coils {
        out.extend([
            r.cmd_a[c],
            r.meas_a[c],
            if r.saturated[c] { 1.0 } else { 0.0 },
        ]);
    }
}

/// Append one tick's line to `s` (the sample's agents and coils; the header's paradigm).
pub fn row(s: &mut String, r: &TickSample, field_paradigm: bool) {
    let _ = write!(s, "{}", r.t_s);
    for a in &r.agents[..r.n_agents] {
        for v in a.true_rad.iter().chain(&a.meas_rad) {
            let _ = write!(s, ",{v}");
        }
        let o = a.output;
        let (x, y) = if field_paradigm {
            (o[0], o[1])
        } else {
            (o[1], o[0])
        };
        let _ = write!(s, ",{x},{y}");
    }
    for c in 0..r.n_coils {
        let _ = write!(
            s,
            ",{},{},{}",
            r.cmd_a[c],
            r.meas_a[c],
            u8::from(r.saturated[c])
        );
    }
    s.push('\n');
}

/// A tick CSV written as the ticks come (buffered; memory does not grow with the run).
pub struct CsvWriter {
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
    line: String,
    field_paradigm: bool,
    rows: usize,
}

impl CsvWriter {
    /// Create `path` and write the header.
    pub fn create(
        path: &Path,
        agents: &[String],
        n_coils: usize,
        field_paradigm: bool,
    ) -> Result<CsvWriter, String> {
        let err = |e: std::io::Error| format!("{}: cannot write: {e}", path.display());
        let file = std::fs::File::create(path).map_err(err)?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        out.write_all(header(agents, n_coils, field_paradigm).as_bytes())
            .map_err(err)?;
        Ok(CsvWriter {
            path: path.to_path_buf(),
            out,
            line: String::with_capacity(1024),
            field_paradigm,
            rows: 0,
        })
    }

    /// Append one tick.
    pub fn push(&mut self, s: &TickSample) -> Result<(), String> {
        self.line.clear();
        row(&mut self.line, s, self.field_paradigm);
        self.rows += 1;
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", self.path.display()))
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flush and close.
    pub fn finish(mut self) -> Result<usize, String> {
        self.out
            .flush()
            .map_err(|e| format!("{}: cannot write: {e}", self.path.display()))?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> TickSample {
        let mut s = TickSample {
            t_s: 0.125,
            n_agents: 2,
            n_coils: 3,
            ..TickSample::default()
        };
        for k in 0..2 {
            s.agents[k].true_rad = [0.1 * k as f64, -2e-5, 1.0 / 3.0, f64::MIN_POSITIVE];
            s.agents[k].meas_rad = [1e-300, -0.0, 7.0, 0.5 + k as f64];
            s.agents[k].output = [1.5e-3, -2.25e-4];
        }
        s.cmd_a[..3].copy_from_slice(&[1.0, -3.75, 1e17]);
        s.meas_a[..3].copy_from_slice(&[0.999, -3.7, 12.0]);
        s.saturated[1] = true;
        s
    }

    #[test]
    fn a_row_is_its_values_in_shortest_form_and_the_header_names_each() {
        let names = vec!["a".to_string(), "b".to_string()];
        for field in [false, true] {
            let s = sample();
            let mut v = Vec::new();
            values(&s, field, &mut v);
            let cols = columns(&names, 3, field);
            assert_eq!(cols.len(), v.len());
            assert_eq!(header(&names, 3, field), format!("{}\n", cols.join(",")));
            let mut line = String::new();
            row(&mut line, &s, field);
            let from_values: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
            assert_eq!(line, format!("{}\n", from_values.join(",")));
            // the torque paradigm writes (τx, τy) = (u_β, u_α)
            let tau_x = cols.iter().position(|c| c == "a.tau_x" || c == "a.u_alpha");
            let expect = if field { 1.5e-3 } else { -2.25e-4 };
            assert_eq!(v[tau_x.expect("output column")], expect);
            assert_eq!(
                v[cols.iter().position(|c| c == "coil1.sat").expect("sat")],
                1.0
            );
        }
    }
}
