//! `emns field`: A(p) at points as CSV in the golden-file layout, a readable table at one
//! point, or b and g for given currents.

use super::parse::{emit, field_model, float_list, floats, read_positions};
use super::CliError;
use crate::magnetics::mpem::pack;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct FieldArgs {
    /// MSRL MPEM calibration YAML.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Shipped system name (octomag, navion) or system TOML path.
    #[arg(long)]
    system: Option<String>,
    /// CSV with columns px,py,pz (m); other columns are ignored.
    #[arg(long)]
    positions: Option<PathBuf>,
    /// Output format for --positions.
    #[arg(long, default_value = "csv", value_parser = ["csv"])]
    format: String,
    /// One point x,y,z (m): print a readable table.
    #[arg(long, allow_hyphen_values = true)]
    at: Option<String>,
    /// Currents i0,i1,… (A): print b (mT) and g (T/m) at --at.
    #[arg(long, allow_hyphen_values = true)]
    currents: Option<String>,
    /// Write to this file instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(a: FieldArgs) -> Result<(), CliError> {
    let (model, desc) = field_model(&a.calibration, &a.system)?;
    let n = model.n_coils();
    let offset = !model.offset.is_empty();
    if let Some(pos) = &a.positions {
        let pts = read_positions(pos)?;
        let mut s = String::from("px,py,pz");
        for j in 0..n {
            let _ = write!(
                s,
                ",b{j}x,b{j}y,b{j}z,g{j}_xx,g{j}_xy,g{j}_xz,g{j}_yy,g{j}_yz"
            );
        }
        if offset {
            s.push_str(",off_bx,off_by,off_bz,off_g_xx,off_g_xy,off_g_xz,off_g_yy,off_g_yz");
        }
        s.push('\n');
        for p in &pts {
            let am = model.actuation_matrix(p);
            let _ = write!(s, "{},{},{}", p[0], p[1], p[2]);
            for j in 0..n {
                for k in 0..8 {
                    let _ = write!(s, ",{}", am[(k, j)]);
                }
            }
            if offset {
                for v in model.offset_field_gradient(p) {
                    let _ = write!(s, ",{v}");
                }
            }
            s.push('\n');
        }
        return emit(&a.out, &s);
    }
    let Some(at) = &a.at else {
        return Err(CliError::input(
            "emns field needs --positions POS.csv or --at x,y,z",
        ));
    };
    let p = floats(at, 3, "--at")?;
    let p = [p[0], p[1], p[2]];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{desc}\nposition (m): {:.6}, {:.6}, {:.6}",
        p[0], p[1], p[2]
    );
    if let Some(cur) = &a.currents {
        let i = float_list(cur, "--currents")?;
        if i.len() != n {
            return Err(CliError::input(format!(
                "--currents: {} values for {n} coils — give one current (A) per coil",
                i.len()
            )));
        }
        let (b, g) = model.field_at(&p, &i);
        let bg = pack(&b, &g);
        let _ = writeln!(
            s,
            "b (mT):    {:>10.4} {:>10.4} {:>10.4}   |b| = {:.4} mT",
            1e3 * bg[0],
            1e3 * bg[1],
            1e3 * bg[2],
            1e3 * b.norm()
        );
        let _ = writeln!(
            s,
            "g (T/m):   xx {:.5}  xy {:.5}  xz {:.5}  yy {:.5}  yz {:.5}",
            bg[3], bg[4], bg[5], bg[6], bg[7]
        );
        return emit(&a.out, &s);
    }
    let am = model.actuation_matrix(&p);
    let _ = writeln!(
        s,
        "{:<10} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "coil", "bx mT/A", "by mT/A", "bz mT/A", "gxx T/m/A", "gxy", "gxz", "gyy", "gyz"
    );
    for j in 0..n {
        let _ = write!(s, "{:<10}", model.coils[j].name);
        for k in 0..8 {
            let v = if k < 3 { 1e3 * am[(k, j)] } else { am[(k, j)] };
            let _ = write!(s, " {v:>11.5}");
        }
        s.push('\n');
    }
    if offset {
        let o = model.offset_field_gradient(&p);
        let _ = writeln!(s, "{:<10} {:>11.5} {:>11.5} {:>11.5} {:>11.5} {:>11.5} {:>11.5} {:>11.5} {:>11.5}  (constant, mT and T/m)", "offset", 1e3 * o[0], 1e3 * o[1], 1e3 * o[2], o[3], o[4], o[5], o[6], o[7]);
    }
    emit(&a.out, &s)
}
