//! The one parser of the `key=value,…` part of a rig spec (`udp:driver=…,mocap=…`,
//! `ros1:master=…`): every backend splits, trims and reports its keys the same way, and a
//! bad entry names the rig, the entry and the form to write.

/// The `key=value` entries of `spec` (empty entries skipped), or the error for the first
/// entry without `=`; `rig` names the backend in messages (`udp rig`), `example` is the
/// form to suggest (`driver=HOST:PORT,mocap=PORT`).
pub fn pairs<'a>(
    rig: &str,
    spec: &'a str,
    example: &str,
) -> Result<Vec<(&'a str, &'a str)>, String> {
    spec.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|part| {
            part.split_once('=')
                .map(|(k, v)| (k.trim(), v.trim()))
                .ok_or_else(|| format!("{rig}: `{part}` — write key=value ({example})"))
        })
        .collect()
}

/// A positive, finite number for `key`; `unit` completes the message (`" of ms"` or `""`).
pub fn positive(rig: &str, key: &str, value: &str, unit: &str) -> Result<f64, String> {
    value
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
        .ok_or_else(|| format!("{rig}: {key}={value} is not a positive number{unit}"))
}

/// The error for a key the backend does not know, listing the ones it does.
pub fn unknown(rig: &str, key: &str, known: &[&str]) -> String {
    format!("{rig}: unknown key `{key}` — known: {}", known.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_split_trim_and_bad_ones_name_the_fix() {
        assert_eq!(
            pairs(
                "udp rig",
                " driver = 127.0.0.1:9 ,, mocap=5 ",
                "driver=HOST:PORT"
            )
            .expect("ok"),
            vec![("driver", "127.0.0.1:9"), ("mocap", "5")]
        );
        let e = pairs("ros1 rig", "master", "master=http://HOST:11311").expect_err("no =");
        assert_eq!(
            e,
            "ros1 rig: `master` — write key=value (master=http://HOST:11311)"
        );
        assert_eq!(positive("udp rig", "link_ms", "20", " of ms"), Ok(20.0));
        for bad in ["0", "-1", "nan", "inf", "x"] {
            assert!(positive("udp rig", "link_ms", bad, " of ms")
                .expect_err(bad)
                .contains("is not a positive number of ms"));
        }
        assert_eq!(
            unknown("ros1 rig", "foo", &["master", "stale_ms"]),
            "ros1 rig: unknown key `foo` — known: master, stale_ms"
        );
    }
}
