//! The study table: one row per run ([`super::sweep::RunRow`]), written as Parquet (what
//! `pandas.read_parquet` and polars read directly) and CSV beside it. Columns, in order:
//! `run`; one per axis key (as written in the plan; numbers as doubles, text as strings);
//! `status`, `exit_code`, `message`, `upright`, `expectations_passed`,
//! `expectations_failed`, `expectations` (JSON list), `p98_current_a`, `peak_current_a`
//! (the largest *actual* coil current, the drivers' output), `p98_command_a`,
//! `peak_command_a` (the largest *commanded* one, what the amplifiers are told), `peak_i2t`, `rms_actuator_deg`, `rms_pendulum_deg` (simulate runs), `safety_events`,
//! `trips`, `end_s`; then `report.NAME` for every name any run
//! reported (null where a run did not). Nulls: Parquet nulls, empty CSV cells. The wall
//! time is not in the table (it belongs to the machine; the run files keep it), so a table
//! depends only on the plan.

use super::plan::Level;
use super::sweep::RunRow;
use parquet::basic::{Compression, ConvertedType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use serde_json::Value;
use std::path::Path;
use std::sync::Arc;

/// One column's cells.
#[derive(Clone, Debug, PartialEq)]
pub enum Cells {
    Int(Vec<Option<i64>>),
    Num(Vec<Option<f64>>),
    Bool(Vec<Option<bool>>),
    Text(Vec<Option<String>>),
}

/// The table: named columns of equal length.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub columns: Vec<(String, Cells)>,
    pub rows: usize,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The table of `rows` (in run order).
pub fn table(rows: &[RunRow]) -> Table {
    let mut keys: Vec<String> = Vec::new();
    for r in rows {
        for (k, _) in &r.params {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let mut columns = vec![(
        "run".to_string(),
        Cells::Int(rows.iter().map(|r| Some(r.run as i64)).collect()),
    )];
    for k in &keys {
        let cell = |r: &RunRow| {
            r.params
                .iter()
                .find(|(n, _)| n == k)
                .map(|(_, l)| l.clone())
        };
        let numeric = rows
            .iter()
            .all(|r| !matches!(cell(r), Some(Level::Text(_))));
        // levels written as integers (seeds, integer delays) are an integer column
        let integral = rows.iter().all(|r| matches!(cell(r), Some(Level::Int(_))));
        columns.push((
            k.clone(),
            if integral {
                Cells::Int(
                    rows.iter()
                        .map(|r| match cell(r) {
                            Some(Level::Int(i)) => Some(i),
                            _ => None,
                        })
                        .collect(),
                )
            } else if numeric {
                Cells::Num(
                    rows.iter()
                        .map(|r| cell(r).and_then(|l| finite(l.num())))
                        .collect(),
                )
            } else {
                Cells::Text(rows.iter().map(|r| cell(r).map(|l| l.text())).collect())
            },
        ));
    }
    let text =
        |f: &dyn Fn(&RunRow) -> String| Cells::Text(rows.iter().map(|r| Some(f(r))).collect());
    let int = |f: &dyn Fn(&RunRow) -> i64| Cells::Int(rows.iter().map(|r| Some(f(r))).collect());
    let num = |f: &dyn Fn(&RunRow) -> f64| Cells::Num(rows.iter().map(|r| finite(f(r))).collect());
    columns.push(("status".into(), text(&|r| r.status.clone())));
    columns.push(("exit_code".into(), int(&|r| r.exit_code as i64)));
    columns.push(("message".into(), text(&|r| r.message.clone())));
    columns.push((
        "upright".into(),
        Cells::Bool(rows.iter().map(|r| r.upright).collect()),
    ));
    columns.push((
        "expectations_passed".into(),
        int(&|r| r.expectations.iter().filter(|e| e.1).count() as i64),
    ));
    columns.push((
        "expectations_failed".into(),
        int(&|r| r.expectations.iter().filter(|e| !e.1).count() as i64),
    ));
    columns.push((
        "expectations".into(),
        text(&|r| {
            let v: Vec<Value> = r
                .expectations
                .iter()
                .map(|(at, ok, m)| serde_json::json!({"at": at, "passed": ok, "message": m}))
                .collect();
            Value::Array(v).to_string()
        }),
    ));
    columns.push(("p98_current_a".into(), num(&|r| r.p98_current_a)));
    columns.push(("peak_current_a".into(), num(&|r| r.peak_current_a)));
    columns.push(("p98_command_a".into(), num(&|r| r.p98_command_a)));
    columns.push(("peak_command_a".into(), num(&|r| r.peak_command_a)));
    columns.push(("peak_i2t".into(), num(&|r| r.peak_i2t)));
    columns.push(("rms_actuator_deg".into(), num(&|r| r.rms_actuator_deg)));
    columns.push(("rms_pendulum_deg".into(), num(&|r| r.rms_pendulum_deg)));
    columns.push(("safety_events".into(), int(&|r| r.safety_events as i64)));
    columns.push(("trips".into(), int(&|r| r.trips as i64)));
    columns.push(("end_s".into(), num(&|r| r.end_s)));
    let mut names: Vec<&String> = rows.iter().flat_map(|r| r.reports.keys()).collect();
    names.sort();
    names.dedup();
    for n in names {
        let vals: Vec<Option<&Value>> = rows.iter().map(|r| r.reports.get(n)).collect();
        let present = || vals.iter().flatten();
        let cells = if present().all(|v| v.is_number()) {
            Cells::Num(vals.iter().map(|v| v.and_then(Value::as_f64)).collect())
        } else if present().all(|v| v.is_boolean()) {
            Cells::Bool(vals.iter().map(|v| v.and_then(Value::as_bool)).collect())
        } else {
            Cells::Text(
                vals.iter()
                    .map(|v| {
                        v.map(|x| match x {
                            Value::String(s) => s.clone(),
                            other => other.to_string(),
                        })
                    })
                    .collect(),
            )
        };
        columns.push((format!("report.{n}"), cells));
    }
    Table {
        columns,
        rows: rows.len(),
    }
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table as CSV (header, then one line per run; numbers in Rust's shortest round-trip
/// form, empty cells for nulls).
pub fn csv(t: &Table) -> String {
    let mut out = t
        .columns
        .iter()
        .map(|(n, _)| csv_cell(n))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for i in 0..t.rows {
        let cells: Vec<String> = t
            .columns
            .iter()
            .map(|(_, c)| match c {
                Cells::Int(v) => v[i].map_or(String::new(), |x| x.to_string()),
                Cells::Num(v) => v[i].map_or(String::new(), |x| format!("{x:?}")),
                Cells::Bool(v) => v[i].map_or(String::new(), |x| x.to_string()),
                Cells::Text(v) => v[i].as_deref().map_or(String::new(), csv_cell),
            })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// Write the table as Parquet (one row group, Snappy).
pub fn write_parquet(t: &Table, path: &Path) -> Result<(), String> {
    let err = |e: parquet::errors::ParquetError| format!("{}: {e}", path.display());
    let mut fields = Vec::with_capacity(t.columns.len());
    for (name, cells) in &t.columns {
        let (phys, conv) = match cells {
            Cells::Int(_) => (Physical::INT64, ConvertedType::NONE),
            Cells::Num(_) => (Physical::DOUBLE, ConvertedType::NONE),
            Cells::Bool(_) => (Physical::BOOLEAN, ConvertedType::NONE),
            Cells::Text(_) => (Physical::BYTE_ARRAY, ConvertedType::UTF8),
        };
        let f = Type::primitive_type_builder(name, phys)
            .with_repetition(Repetition::OPTIONAL)
            .with_converted_type(conv)
            .build()
            .map_err(err)?;
        fields.push(Arc::new(f));
    }
    let schema = Type::group_type_builder("emns_sweep")
        .with_fields(fields)
        .build()
        .map_err(err)?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("emns {}", env!("CARGO_PKG_VERSION")))
        .build();
    let tmp = path.with_extension(format!("parquet.tmp{}", std::process::id()));
    let file =
        std::fs::File::create(&tmp).map_err(|e| format!("{}: cannot write: {e}", tmp.display()))?;
    let mut w = SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props)).map_err(err)?;
    let mut rg = w.next_row_group().map_err(err)?;
    let mut k = 0;
    while let Some(mut col) = rg.next_column().map_err(err)? {
        let cells = &t.columns[k].1;
        k += 1;
        fn split<T: Clone>(v: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
            let def = v.iter().map(|x| i16::from(x.is_some())).collect();
            (v.iter().flatten().cloned().collect(), def)
        }
        match cells {
            Cells::Int(v) => {
                let (vals, def) = split(v);
                col.typed::<Int64Type>()
                    .write_batch(&vals, Some(&def), None)
                    .map_err(err)?;
            }
            Cells::Num(v) => {
                let (vals, def) = split(v);
                col.typed::<DoubleType>()
                    .write_batch(&vals, Some(&def), None)
                    .map_err(err)?;
            }
            Cells::Bool(v) => {
                let (vals, def) = split(v);
                col.typed::<BoolType>()
                    .write_batch(&vals, Some(&def), None)
                    .map_err(err)?;
            }
            Cells::Text(v) => {
                let (vals, def) = split(v);
                let bytes: Vec<ByteArray> =
                    vals.iter().map(|t| ByteArray::from(t.as_str())).collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&bytes, Some(&def), None)
                    .map_err(err)?;
            }
        }
        col.close().map_err(err)?;
    }
    rg.close().map_err(err)?;
    w.close().map_err(err)?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Write `results.parquet` and `results.csv` of `rows` into `dir`.
pub fn write_results(dir: &Path, rows: &[RunRow]) -> Result<(), String> {
    let t = table(rows);
    write_parquet(&t, &dir.join("results.parquet"))?;
    let csv_path = dir.join("results.csv");
    std::fs::write(&csv_path, csv(&t))
        .map_err(|e| format!("{}: cannot write: {e}", csv_path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn row(i: usize, latency: f64, report: Option<f64>) -> RunRow {
        let mut reports = BTreeMap::new();
        if let Some(v) = report {
            reports.insert("phi_rms_deg".to_string(), serde_json::json!(v));
        }
        RunRow {
            run: i,
            params: vec![("rig.latency_ms".into(), Level::Num(latency))],
            status: "passed".into(),
            exit_code: 0,
            message: "a, \"quoted\" message".into(),
            upright: Some(true),
            expectations: vec![("x.rhai:3".into(), true, "ok".into())],
            reports,
            p98_current_a: 1.5,
            peak_current_a: f64::NAN,
            p98_command_a: 1.9,
            peak_command_a: f64::NAN,
            peak_i2t: 0.01,
            rms_actuator_deg: f64::NAN,
            rms_pendulum_deg: f64::NAN,
            safety_events: 0,
            trips: 0,
            end_s: 10.0,
            wall_s: 0.3,
        }
    }

    #[test]
    fn the_table_has_the_axes_the_outcome_and_every_reported_name_with_nulls() {
        let t = table(&[row(0, 0.0, Some(0.2)), row(1, 10.0, None)]);
        let names: Vec<&str> = t.columns.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names[..3], ["run", "rig.latency_ms", "status"]);
        assert_eq!(names.last(), Some(&"report.phi_rms_deg"));
        assert!(!names.contains(&"wall_s"));
        assert_eq!(
            t.columns.last().map(|c| &c.1),
            Some(&Cells::Num(vec![Some(0.2), None]))
        );
        let text = csv(&t);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[1].starts_with("0,0.0,passed,0,\"a, \"\"quoted\"\" message\",true,1,0,"));
        // a NaN is a null: an empty cell
        assert!(lines[1].contains(",1.5,,1.9,,0.01,"), "{}", lines[1]);
        assert!(lines[2].ends_with(",10.0,"), "{}", lines[2]);
    }

    #[test]
    fn levels_written_as_integers_are_an_integer_column() {
        let mut a = row(0, 0.0, None);
        let mut b = row(1, 10.0, None);
        a.params.push(("seed".into(), Level::Int(1)));
        b.params.push(("seed".into(), Level::Int(2)));
        let t = table(&[a, b]);
        let col = |name: &str| &t.columns.iter().find(|c| c.0 == name).expect(name).1;
        assert_eq!(col("seed"), &Cells::Int(vec![Some(1), Some(2)]));
        assert_eq!(
            col("rig.latency_ms"),
            &Cells::Num(vec![Some(0.0), Some(10.0)])
        );
        // a run file keeps the integer: it reads back as one
        let mut r2 = row(3, 0.0, None);
        r2.params.push(("seed".into(), Level::Int(7)));
        let back = RunRow::from_json(&r2.to_json(), "test").expect("reads back");
        assert_eq!(
            back.params.last(),
            Some(&("seed".to_string(), Level::Int(7)))
        );
    }

    #[test]
    fn the_parquet_file_reads_back_with_the_parquet_reader() {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let dir = std::env::temp_dir().join(format!("emns-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let rows = [row(0, 0.0, Some(0.2)), row(1, 10.0, None)];
        write_results(&dir, &rows).expect("writes");
        let f = std::fs::File::open(dir.join("results.parquet")).expect("file");
        let r = SerializedFileReader::new(f).expect("a parquet file");
        let md = r.metadata();
        assert_eq!(md.file_metadata().num_rows(), 2);
        assert_eq!(
            md.file_metadata().schema_descr().num_columns(),
            table(&rows).columns.len()
        );
        let got: Vec<String> = r
            .get_row_iter(None)
            .expect("rows")
            .map(|row| row.expect("row").to_string())
            .collect();
        assert!(
            got[0].contains("run: 0, rig.latency_ms: 0E0")
                && got[0].contains("report.phi_rms_deg: 0.2"),
            "{}",
            got[0]
        );
        assert!(got[1].contains("report.phi_rms_deg: null"), "{}", got[1]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
