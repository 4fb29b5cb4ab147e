//! `emns reproduce [--out DIR] [--quick]`: the paper's headline results as `DIR/REPORT.md`
//! and figures (`study::report`); prints each row as it is measured; exit 1 if a row fails.

use super::CliError;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Output folder (REPORT.md and the figures).
    #[arg(long, default_value = "reproduction")]
    out: PathBuf,
    /// Shorter runs and coarser grids (CI; under 2 minutes in release).
    #[arg(long)]
    quick: bool,
}

pub fn run(a: ReproduceArgs) -> Result<(), CliError> {
    let mut progress = |r: &crate::study::report::Row| {
        println!(
            "{} {}: {}",
            if r.ok { "ok  " } else { "FAIL" },
            r.result,
            r.emns
        );
    };
    let w = crate::study::report::reproduce(&a.out, a.quick, &mut progress)
        .map_err(|e| CliError::input(e.0))?;
    let failed = w.failed();
    println!(
        "{}: {} rows, {failed} failed ({:.1} s)",
        w.path.display(),
        w.rows.len(),
        w.wall_s
    );
    if failed > 0 {
        return Err(CliError {
            message: format!("{failed} result(s) outside tolerance — see the report"),
            code: 1,
        });
    }
    Ok(())
}
