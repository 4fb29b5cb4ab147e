//! `emns sweep heatmap DIR --x KEY --y KEY`: a study's results over two of its axes
//! ([`crate::study::heatmap`]) as a PNG heatmap ([`crate::figure::study`]).

use super::CliError;
use crate::study::sweep::load_rows;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct HeatmapArgs {
    /// A folder of `emns sweep run` (or merge).
    dir: PathBuf,
    /// The axis key along x.
    #[arg(long)]
    x: String,
    /// The axis key along y.
    #[arg(long)]
    y: String,
    /// `upright` or `passed` (share of runs), or a numeric column (mean).
    #[arg(long, default_value = "upright")]
    value: String,
    /// The PNG.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: HeatmapArgs) -> Result<(), CliError> {
    let rows = load_rows(&a.dir).map_err(CliError::input)?;
    let what = a.dir.display().to_string();
    let c = crate::study::heatmap::cells(&rows, &a.x, &a.y, &a.value, &what)
        .map_err(CliError::input)?;
    let n_runs = rows.len();
    crate::figure::study::study_heatmap_png(
        &a.out,
        &crate::figure::study::StudyHeatmap {
            x_key: &a.x,
            y_key: &a.y,
            value: &a.value,
            xs: &c.xs,
            ys: &c.ys,
            cells: &c.cells,
            share: c.share,
            n_runs,
        },
    )?;
    println!(
        "{}: {} × {} cells from {n_runs} runs",
        a.out.display(),
        c.xs.len(),
        c.ys.len()
    );
    Ok(())
}
