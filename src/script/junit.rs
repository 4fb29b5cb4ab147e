//! The JUnit XML report of `emns test --junit` (what a lab's CI reads): one testsuite per
//! test file, a testcase per test with its wall time, `<skipped>` and `<failure>` with the
//! first line as the message and the whole detail as the text; a file that could not run is
//! a suite with one `<error>`. Text is XML-escaped.

use super::runner::TestResult;
use std::path::PathBuf;

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// JUnit XML of the results (one testsuite per file).
pub fn junit_xml(results: &[(PathBuf, Result<Vec<TestResult>, String>)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"emns test\">\n",
    );
    for (file, r) in results {
        let suite = xml_escape(&file.display().to_string());
        match r {
            // a file all of whose tests were filtered out is not a suite
            Ok(tests) if tests.is_empty() => {}
            Ok(tests) => {
                let fail = tests.iter().filter(|t| !t.passed).count();
                let skip = tests.iter().filter(|t| t.skipped.is_some()).count();
                let time: f64 = tests.iter().map(|t| t.wall_s).sum();
                s.push_str(&format!("  <testsuite name=\"{suite}\" tests=\"{}\" failures=\"{fail}\" skipped=\"{skip}\" time=\"{time:.3}\">\n", tests.len()));
                for t in tests {
                    let name = xml_escape(t.name.rsplit("::").next().unwrap_or(&t.name));
                    s.push_str(&format!(
                        "    <testcase classname=\"{suite}\" name=\"{name}\" time=\"{:.3}\"",
                        t.wall_s
                    ));
                    if let Some(why) = &t.skipped {
                        s.push_str(&format!(
                            ">\n      <skipped message=\"{}\"/>\n    </testcase>\n",
                            xml_escape(why)
                        ));
                    } else if !t.passed {
                        let d = xml_escape(&t.detail);
                        s.push_str(&format!(
                            ">\n      <failure message=\"{}\">{d}</failure>\n    </testcase>\n",
                            xml_escape(t.detail.lines().next().unwrap_or("failed"))
                        ));
                    } else {
                        s.push_str("/>\n");
                    }
                }
                s.push_str("  </testsuite>\n");
            }
            Err(e) => {
                s.push_str(&format!("  <testsuite name=\"{suite}\" tests=\"1\" failures=\"0\" errors=\"1\">\n    <testcase classname=\"{suite}\" name=\"(file)\">\n      <error message=\"{}\">{}</error>\n    </testcase>\n  </testsuite>\n", xml_escape(e.lines().next().unwrap_or("error")), xml_escape(e)));
            }
        }
    }
    s.push_str("</testsuites>\n");
    s
}
