//! A study's results over two of its axes (`emns sweep heatmap`): per pair of levels the
//! share of the runs that stayed upright (`upright`) or passed (`passed`), or the mean of a
//! numeric column (`p98_current_a`, `peak_i2t`, `report.NAME`, …) over them; the other
//! axes, seeds included, are pooled. [`crate::figure::study`] draws it.

use crate::study::sweep::RunRow;

/// The cells of a study over two axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Cells {
    /// Levels along x, sorted.
    pub xs: Vec<f64>,
    /// Levels along y, sorted.
    pub ys: Vec<f64>,
    /// `cells[i][j]`: the value at `(xs[i], ys[j])`, `None` where no run had it.
    pub cells: Vec<Vec<Option<f64>>>,
    /// The value is a share of runs (0–1).
    pub share: bool,
}

/// The cells of `rows` over the axes `x_key` and `y_key` for `value_name`; `what` names the
/// study in errors (its folder).
pub fn cells(
    rows: &[RunRow],
    x_key: &str,
    y_key: &str,
    value_name: &str,
    what: &str,
) -> Result<Cells, String> {
    let keys: Vec<String> = rows
        .first()
        .map(|r| r.params.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    for k in [x_key, y_key] {
        if !keys.iter().any(|have| have == k) {
            return Err(format!(
                "--x/--y {k}: not a numeric axis of {what} (axes: {})",
                keys.join(", ")
            ));
        }
    }
    let xs = distinct(rows.iter().filter_map(|r| level(r, x_key)).collect());
    let ys = distinct(rows.iter().filter_map(|r| level(r, y_key)).collect());
    let mut sum = vec![vec![(0.0f64, 0usize); ys.len()]; xs.len()];
    for r in rows {
        let (Some(x), Some(y)) = (level(r, x_key), level(r, y_key)) else {
            continue;
        };
        let Some(v) = value(r, value_name) else {
            continue;
        };
        let i = xs.partition_point(|p| *p < x);
        let j = ys.partition_point(|p| *p < y);
        sum[i][j].0 += v;
        sum[i][j].1 += 1;
    }
    if sum.iter().flatten().all(|c| c.1 == 0) {
        return Err(format!(
            "--value {value_name}: no run of {what} has it (upright, passed, p98_current_a, peak_current_a (actual), p98_command_a, peak_command_a (commanded), peak_i2t, rms_actuator_deg, rms_pendulum_deg, end_s, safety_events, trips or report.NAME)"
        ));
    }
    let share = matches!(value_name, "upright" | "passed");
    let cells: Vec<Vec<Option<f64>>> = sum
        .iter()
        .map(|col| {
            col.iter()
                .map(|(s, n)| (*n > 0).then(|| s / *n as f64))
                .collect()
        })
        .collect();
    Ok(Cells {
        xs,
        ys,
        cells,
        share,
    })
}

fn level(r: &RunRow, key: &str) -> Option<f64> {
    r.params
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, l)| l.num())
        .filter(|v| v.is_finite())
}

fn value(r: &RunRow, what: &str) -> Option<f64> {
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    let v = match what {
        "upright" => b(r.upright.unwrap_or(r.status == "passed")),
        "passed" => b(r.status == "passed"),
        "p98_current_a" => r.p98_current_a,
        "peak_current_a" => r.peak_current_a,
        "p98_command_a" => r.p98_command_a,
        "peak_command_a" => r.peak_command_a,
        "peak_i2t" => r.peak_i2t,
        "rms_actuator_deg" => r.rms_actuator_deg,
        "rms_pendulum_deg" => r.rms_pendulum_deg,
        "end_s" => r.end_s,
        "safety_events" => r.safety_events as f64,
        "trips" => r.trips as f64,
        other => {
            let name = other.strip_prefix("report.")?;
            let x = r.reports.get(name)?;
            x.as_f64().or_else(|| x.as_bool().map(b))?
        }
    };
    v.is_finite().then_some(v)
}

/// Sorted distinct values.
fn distinct(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::plan::Level;

    fn row(gain: f64, seed: i64, status: &str, p98: f64) -> RunRow {
        RunRow {
            run: 0,
            params: vec![
                ("gain".into(), Level::Num(gain)),
                ("seed".into(), Level::Int(seed)),
            ],
            status: status.into(),
            exit_code: 0,
            message: String::new(),
            upright: None,
            expectations: Vec::new(),
            reports: Default::default(),
            p98_current_a: p98,
            peak_current_a: p98,
            p98_command_a: f64::NAN,
            peak_command_a: f64::NAN,
            peak_i2t: 0.0,
            rms_actuator_deg: f64::NAN,
            rms_pendulum_deg: f64::NAN,
            safety_events: 0,
            trips: 0,
            end_s: 1.0,
            wall_s: 0.0,
        }
    }

    #[test]
    fn cells_are_shares_or_means_over_the_pooled_runs() {
        let rows = [
            row(0.0, 1, "passed", 2.0),
            row(0.0, 1, "failed", 4.0),
            row(0.1, 1, "passed", 6.0),
            row(0.0, 2, "passed", 8.0),
        ];
        let c = cells(&rows, "gain", "seed", "passed", "t").expect("cells");
        assert_eq!(
            (c.xs.clone(), c.ys.clone(), c.share),
            (vec![0.0, 0.1], vec![1.0, 2.0], true)
        );
        assert_eq!(
            c.cells,
            vec![vec![Some(0.5), Some(1.0)], vec![Some(1.0), None]]
        );
        let m = cells(&rows, "gain", "seed", "p98_current_a", "t").expect("means");
        assert!(!m.share);
        assert_eq!(m.cells[0][0], Some(3.0));
        let e = cells(&rows, "gain", "nope", "passed", "DIR").expect_err("no such axis");
        assert!(
            e.contains("nope") && e.contains("DIR") && e.contains("gain, seed"),
            "{e}"
        );
        let e = cells(&rows, "gain", "seed", "report.x", "DIR").expect_err("no such value");
        assert!(e.contains("report.x"), "{e}");
    }
}
