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

/// The header line (with its newline).
pub fn header(agents: &[String], n_coils: usize, field_paradigm: bool) -> String {
    let mut s = String::from("t");
    let outs = if field_paradigm {
        ["u_alpha", "u_beta"]
    } else {
        ["tau_x", "tau_y"]
    };
    for a in agents {
        for c in ANGLES {
            let _ = write!(s, ",{a}.{c}");
        }
        for c in ANGLES {
            let _ = write!(s, ",{a}.meas_{c}");
        }
        for c in outs {
            let _ = write!(s, ",{a}.{c}");
        }
    }
    for k in 0..n_coils {
        let _ = write!(s, ",coil{k}.i_cmd,coil{k}.i,coil{k}.sat");
    }
    s.push('\n');
    s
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
