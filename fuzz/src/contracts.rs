//! The contract every fuzz target checks, one function per target (each panics when the
//! contract is broken, which libFuzzer reports as a crash). The same functions run the
//! corpus and the minimized crash inputs in `cargo test` (tests/fuzz_regressions.rs
//! includes this file), so a fixed crash stays fixed without a fuzzer.
//!
//! The contract (issue 15): no panic, no abort, no hang (each input bounded in time), no
//! allocation sized by untrusted input without a bound; a parse error names the file; a host
//! call either works or fails with a script error at the caller's `file:line`; and whenever
//! a run was started, it ends with the coils at zero.

use std::path::{Path, PathBuf};

/// A per-process scratch folder for inputs that the product reads from files.
fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("emns-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&d);
    d
}

/// Write `data` to the scratch file `name` and return its path.
fn input_file(name: &str, data: &[u8]) -> PathBuf {
    let p = scratch().join(name);
    std::fs::write(&p, data).expect("scratch file");
    p
}

/// A command's error must name the input file (the user has to know which file is wrong).
fn names_file(message: &str, file: &Path, what: &str) {
    let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
    assert!(
        message.contains(name),
        "{what}: the error does not name the file {name}: {message}"
    );
    assert!(!message.trim().is_empty(), "{what}: an empty error");
}

/// MSRL MPEM calibration YAML (`emns field`, every setup's calibration): a model whose
/// evaluation never panics, or an error naming the file.
pub fn mpem_yaml(data: &[u8]) {
    let path = Path::new("fuzz_calibration.yaml");
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match emns::magnetics::yaml::parse_mpem_yaml(text, path) {
        Ok(model) => {
            // evaluating an accepted model never panics (points at and off the centre)
            let n = model.n_coils();
            let _ = model.actuation_matrix(&[0.0, 0.0, 0.0]);
            let _ = model.actuation_matrix(&[0.01, -0.02, 0.03]);
            let _ = model.field_at(&[0.0, 0.0, 0.0], &vec![1.0; n]);
        }
        Err(e) => names_file(&e.to_string(), path, "mpem yaml"),
    }
}

/// System, agent and setup TOML (the first byte picks which): loaded from a file, as
/// `--setup FILE` does, or an error naming the file.
pub fn config_toml(data: &[u8]) {
    use emns::config::setup::Setup;
    use emns::magnetics::system::System;
    use emns::plant::agent::Agent;
    let Some((&kind, rest)) = data.split_first() else {
        return;
    };
    let (name, r): (&str, Result<(), String>) = match kind % 3 {
        0 => {
            let p = input_file("fuzz_system.toml", rest);
            (
                "fuzz_system.toml",
                System::load(&p).map(drop).map_err(|e| e.to_string()),
            )
        }
        1 => {
            let p = input_file("fuzz_agent.toml", rest);
            (
                "fuzz_agent.toml",
                Agent::load(&p).map(drop).map_err(|e| e.to_string()),
            )
        }
        _ => {
            let p = input_file("fuzz_setup.toml", rest);
            (
                "fuzz_setup.toml",
                Setup::load(&p).map(drop).map_err(|e| e.to_string()),
            )
        }
    };
    if let Err(e) = r {
        // the file the user gave, or the calibration it names when the problem is inside
        // that calibration (a path that cannot be read is the naming file's mistake)
        let in_calibration = e.contains(".yaml") && !e.contains("cannot read");
        if !in_calibration {
            names_file(&e, Path::new(name), "config toml");
        }
    }
}

/// `emns allocate --request REQ.json`: a table of currents, or an error naming the file.
pub fn allocate_json(data: &[u8]) {
    let p = input_file("fuzz_request.json", data);
    let path = p.to_string_lossy().to_string();
    for extra in [&[][..], &["--json"][..]] {
        let mut args = vec!["emns", "allocate", "--request", &path];
        args.extend_from_slice(extra);
        if let Err(e) = emns::cli::run_args(args) {
            let named = e.message.contains("fuzz_request.json")
                || e.message.contains(".yaml")
                || e.message.contains(".toml");
            assert!(named, "allocate: the error names no file: {}", e.message);
        }
    }
}

/// The MCAP reader behind every log command: `inspect`, `export`, `replay`, `plot`,
/// `recover` and `view` (its text snapshot) on the same bytes: output, or an error naming
/// the file.
pub fn mcap_reader(data: &[u8]) {
    mcap_reader_one(data);
    // the same bytes with every chunk's CRC zeroed ("not computed"), so that mutations
    // inside chunks reach the record and message decoding behind the CRC check
    let mut unchecked = data.to_vec();
    if zero_chunk_crcs(&mut unchecked) {
        mcap_reader_one(&unchecked);
    }
}

/// Zero the `uncompressed_crc` of every chunk record that lies within the bytes; returns
/// whether any was changed.
fn zero_chunk_crcs(d: &mut [u8]) -> bool {
    const CHUNK: u8 = 0x06;
    let mut changed = false;
    let mut pos = 8usize;
    while pos + 9 <= d.len() {
        let mut len = [0u8; 8];
        len.copy_from_slice(&d[pos + 1..pos + 9]);
        let Ok(len) = usize::try_from(u64::from_le_bytes(len)) else {
            break;
        };
        let body = pos + 9;
        if d[pos] == CHUNK && body + 28 <= d.len() && d[body + 24..body + 28] != [0; 4] {
            d[body + 24..body + 28].fill(0);
            changed = true;
        }
        match body.checked_add(len) {
            Some(next) if next <= d.len() => pos = next,
            _ => break,
        }
    }
    changed
}

fn mcap_reader_one(data: &[u8]) {
    let p = input_file("fuzz_log.mcap", data);
    let d = scratch();
    let log = p.to_string_lossy().to_string();
    let csv = d.join("fuzz_export.csv").to_string_lossy().to_string();
    let rcsv = d.join("fuzz_replay.csv").to_string_lossy().to_string();
    let png = d.join("fuzz_plot.png").to_string_lossy().to_string();
    let fixed = d.join("fuzz_fixed.mcap").to_string_lossy().to_string();
    let commands: [Vec<&str>; 6] = [
        vec!["emns", "inspect", &log],
        vec!["emns", "export", &log, "--csv", &csv],
        vec![
            "emns",
            "replay",
            &log,
            "--allocation",
            "two_step",
            "--csv",
            &rcsv,
        ],
        vec!["emns", "recover", &log, &fixed],
        vec!["emns", "plot", &log, "--preset", "currents", "--out", &png],
        vec!["emns", "view", &log, "--at", "1", "--print", "80x24"],
    ];
    for args in commands {
        // plotting renders a PNG (slow), the view a screen: only for files that read as an
        // emns recording
        if (args[1] == "plot" || args[1] == "view") && emns::record::reader::Log::read(&p).is_err()
        {
            continue;
        }
        if let Err(e) = emns::cli::run_args(args.clone()) {
            let m = &e.message;
            // replay's calibration errors name the recorded calibration instead
            let named = m.contains("fuzz_log.mcap") || m.contains("calibration");
            assert!(named, "{}: the error names no file: {m}", args[1]);
        }
    }
}

/// Script source through `emns check`: valid, or errors that name the script's file.
pub fn script_check(data: &[u8]) {
    let p = input_file("fuzz_script.rhai", data);
    let path = p.to_string_lossy().to_string();
    if let Err(e) = emns::cli::run_args(["emns", "check", &path]) {
        names_file(&e.message, &p, "check");
    }
}

/// Values a host call gets: ordinary, boundary, non-finite, huge, negative, and the wrong
/// types.
const VALUES: &[&str] = &[
    "0.0",
    "1.0",
    "-1.0",
    "0.05",
    "2.5",
    "-0.3",
    "1e9",
    "-1e9",
    "1e308",
    "1e-300",
    "parse_float(\"NaN\")",
    "parse_float(\"inf\")",
    "-parse_float(\"inf\")",
    "0",
    "3",
    "-5",
    "100000",
    "\"\"",
    "\"a\"",
    "\"b\"",
    "\"one_step\"",
    "\"two_step\"",
    "\"torque\"",
    "\"field\"",
    "[]",
    "[0.0, 0.0, 0.01]",
    "#{}",
    "true",
    "()",
];

/// Host calls with `$` for an argument; `a` is agent "a", `rig` the rig.
const CALLS: &[&str] = &[
    "a.release();",
    "wait($);",
    "wait_until($);",
    "a.setpoint($, $);",
    "a.setpoint(deg($), deg($));",
    "let s = a.stats($);",
    "a.hold();",
    "a.enable();",
    "a.disable();",
    "a.integrator.set_value(#{ alpha: $, beta: $ });",
    "a.integrator.set_value($);",
    "a.integrator.hold();",
    "a.integrator.enable();",
    "a.integrator.disable();",
    "a.set_gravity_offset($, $);",
    "rig.control(#{ paradigm: $, allocation: $ });",
    "rig.control(#{ paradigm: \"field\", field_t: $ });",
    "rig.control(#{ paradigm: \"torque\", allocation: \"one_step\", max_current_a: $ });",
    "rig.control($);",
    "rig.shadow_allocation($);",
    "a.track(traj_circle(#{ amplitude: $, period: $ }));",
    "a.track(traj_step(#{ to_alpha: $, to_beta: $, duration_s: $ }));",
    "a.track(traj_ramp(#{ to_alpha: $, to_beta: $, duration_s: $ }));",
    "a.track(traj_lissajous(#{ amp_alpha: $, amp_beta: $, freq_alpha_hz: $, freq_beta_hz: $ }));",
    "a.track($);",
    "a.move_pivot($);",
    "rig.sim().push(a, $, $);",
    "rig.sim().noise($);",
    "rig.sim().tilt_mocap($, $);",
    "mark($);",
    "let p = param(\"x\", $);",
    "expect_lt($, $, \"fuzz\");",
    "expect($, \"fuzz\");",
    "store_save($, $);",
    "let v = store_load($);",
    "print(a.angles());",
    "print(a.true_angles());",
    "print(rig.agent($));",
    "log($);",
    "print(to_deg($));",
];

/// The most host calls one input makes.
const MAX_CALLS: usize = 12;

/// The script a host-API input stands for: pairs of bytes pick a call and its arguments.
pub fn host_api_script(data: &[u8]) -> String {
    let mut s =
        String::from("// setup: octomag-1x3d\nlet rig = rig();\nlet a = rig.agent(\"a\");\n");
    let mut bytes = data.iter().copied();
    for _ in 0..MAX_CALLS {
        let Some(c) = bytes.next() else { break };
        let call = CALLS[c as usize % CALLS.len()];
        let mut line = String::new();
        for part in call.split_inclusive('$') {
            if let Some(head) = part.strip_suffix('$') {
                line.push_str(head);
                let v = bytes.next().unwrap_or(0);
                line.push_str(VALUES[v as usize % VALUES.len()]);
            } else {
                line.push_str(part);
            }
        }
        s.push_str(&line);
        s.push('\n');
    }
    s
}

/// The host API: a random sequence of host calls with random arguments, run on the
/// simulated rig in lockstep (at most 3 s of rig time). A call works or fails with a
/// script error at its `file:line`; the run ends with the coils at zero.
pub fn host_api(data: &[u8]) {
    let src = host_api_script(data);
    let p = input_file("fuzz_host.rhai", src.as_bytes());
    let opts = emns::script::runner::RunOptions {
        seed: 1,
        max_duration_s: Some(3.0),
        ..Default::default()
    };
    let out = match emns::script::runner::run_script(&p, &opts) {
        Ok(o) => o,
        // refused before a run started (no session): must say why, naming the file
        Err(e) => {
            names_file(&e, &p, "host api (not started)");
            return;
        }
    };
    if out.exit_code == 2 {
        let e = out.error.clone().unwrap_or_default();
        assert!(
            e.contains("fuzz_host.rhai:"),
            "host api: a script error without the caller's file:line: {e}\n{src}"
        );
    }
    let zero = out
        .session
        .local(|g| g.rt.last_command().iter().all(|&i| i == 0.0))
        .expect("session");
    assert!(zero, "host api: the run ended with coils energised\n{src}");
}

/// The UDP protocol's decoder: a packet or a decode error, never a panic; a decoded packet
/// re-encodes to a packet that decodes to the same bytes again (no state the wire cannot
/// carry), and a frame's poses give finite angles or none.
pub fn udp_decode(data: &[u8]) {
    udp_decode_one(data);
    // the same bytes with the length and CRC made right, so that mutations reach the body
    // (a random CRC matches once in 4·10⁹)
    let n = data.len();
    if (emns::hw::protocol::HEADER_LEN + 4..=usize::from(u16::MAX)).contains(&n) {
        let mut fixed = data.to_vec();
        fixed[6..8].copy_from_slice(&(n as u16).to_le_bytes());
        let crc = emns::hw::protocol::crc32c(&fixed[..n - 4]);
        fixed[n - 4..].copy_from_slice(&crc.to_le_bytes());
        udp_decode_one(&fixed);
    }
}

fn udp_decode_one(data: &[u8]) {
    use emns::hw::protocol::{self as p, Packet};
    let Ok(packet) = p::decode(data) else {
        return;
    };
    let encode = |pk: &Packet| -> Vec<u8> {
        let mut buf = [0u8; p::MAX_PACKET];
        let n = match pk {
            Packet::Command(c) => p::encode_command(
                &mut buf,
                &c.header,
                c.flags(),
                c.timeout_ms,
                &c.currents_a[..c.n_coils]
                    .iter()
                    .map(|&i| f64::from(i))
                    .collect::<Vec<_>>(),
            ),
            Packet::Status(s) => p::encode_status(&mut buf, s),
            Packet::Frame(f) => p::encode_frame(&mut buf, f),
            Packet::Release(r) => p::encode_release(&mut buf, &r.header, r.agent),
        };
        buf[..n].to_vec()
    };
    let once = encode(&packet);
    let again = p::decode(&once).expect("a re-encoded packet decodes");
    assert_eq!(encode(&again), once, "udp: re-encoding is not stable");
    if let Packet::Frame(f) = packet {
        for b in &f.bodies[..f.n_bodies] {
            if let Some((x, y)) = emns::hw::mocap::angles_of_quat(b.quat_wxyz) {
                assert!(
                    x.is_finite() && y.is_finite(),
                    "udp: non-finite angles {b:?}"
                );
            }
        }
    }
}

/// The ROS message handlers on bytes off the wire (the first byte picks the topic's type):
/// decoded as rosrust decodes them for emns's subscriptions, then handled; nothing panics,
/// no decode reserves memory by an untrusted count, and what reaches the tick is finite.
pub fn ros_handlers(data: &[u8]) {
    use emns::hw::ros::rosrust::RosMsg;
    use emns::hw::ros::{self as r, msg};
    let Some((&kind, rest)) = data.split_first() else {
        return;
    };
    match kind % 4 {
        0 => {
            if let Ok(m) = msg::geometry_msgs::TransformStamped::decode_slice(rest) {
                let prev = [0.0; 12];
                if let Some(a) = r::pose_sample(&m, 1.0e9, 1.0, 0.05, &prev) {
                    let b = r::pose_sample(&m, 1.0e9, 1.0, 0.05, &a).unwrap_or(a);
                    if let Some((angles, ..)) = r::agent_angles(&a, &b) {
                        assert!(angles.iter().all(|v| v.is_finite()), "ros: {angles:?}");
                    }
                }
            }
        }
        1 => {
            if let Ok(m) = r::CurrentsIn::decode_slice(rest) {
                assert!(m.0.currents.len() <= r::MAX_ROS_CURRENTS);
                if let Some(v) = r::measured_sample(&m.0) {
                    assert!(v.iter().all(|x| x.is_finite()), "ros: measured {v:?}");
                }
                let _ = r::command_of_currents(&m.0, 8);
            }
        }
        2 => {
            if let Ok(m) = msg::ecb_msgs::CurrentsBlockStamped::decode_slice(rest) {
                let _ = r::command_of_ecb(&m, &[0, 1, 2, 3, 4, 5, 7, 8, 400]);
            }
        }
        _ => {
            let _ = msg::std_msgs::String::decode_slice(rest);
        }
    }
}
