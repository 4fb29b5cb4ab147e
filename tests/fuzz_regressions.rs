//! The fuzz targets' contracts without a fuzzer (issue 15): every seed (`fuzz/seeds/TARGET/`,
//! plus a grown working corpus `fuzz/corpus/TARGET/` where one exists) and every minimized
//! crash (`fuzz/regressions/TARGET/`) goes
//! through the same contract function the fuzzer runs (fuzz/src/contracts.rs, included
//! here), and each crash the fuzzers found has its own test named after what it broke.

#[allow(dead_code)]
#[path = "../fuzz/src/contracts.rs"]
mod contracts;

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};

/// libFuzzer's `-malloc_limit_mb=1024` in `cargo test`: a request above 1 GiB fails (the
/// process aborts with "memory allocation of … bytes failed"), so an allocation sized by a
/// damaged input fails the test here as it fails the fuzzer, and not only under a sanitizer.
struct MallocLimit;

const MALLOC_LIMIT_BYTES: usize = 1 << 30;

// SAFETY: forwards to the system allocator; refusing (null) is allowed by GlobalAlloc.
unsafe impl GlobalAlloc for MallocLimit {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > MALLOC_LIMIT_BYTES {
            return std::ptr::null_mut();
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > MALLOC_LIMIT_BYTES {
            return std::ptr::null_mut();
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOCATOR: MallocLimit = MallocLimit;

use common::root;

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.is_file());
    v.sort();
    v
}

/// Run `f` on every seed and regression input of `target` (and on the machine's working
/// corpus, `fuzz/corpus/TARGET`, when one was grown); returns how many.
fn replay(target: &str, f: fn(&[u8])) -> usize {
    let mut n = 0;
    for sub in ["seeds", "regressions", "corpus"] {
        for p in inputs(&root().join("fuzz").join(sub).join(target)) {
            let data = std::fs::read(&p).expect("input");
            let r = std::panic::catch_unwind(|| f(&data));
            assert!(r.is_ok(), "{target}: the contract fails on {}", p.display());
            n += 1;
        }
    }
    n
}

/// One minimized crash input.
fn regression(target: &str, name: &str) -> Vec<u8> {
    let p = root().join("fuzz/regressions").join(target).join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn corpus_mpem_yaml() {
    assert!(replay("mpem_yaml", contracts::mpem_yaml) >= 3);
}

#[test]
fn corpus_config_toml() {
    assert!(replay("config_toml", contracts::config_toml) >= 3);
}

#[test]
fn corpus_allocate_json() {
    assert!(replay("allocate_json", contracts::allocate_json) >= 1);
}

#[test]
fn corpus_mcap_reader() {
    assert!(replay("mcap_reader", contracts::mcap_reader) >= 3);
}

#[test]
fn corpus_script_check() {
    assert!(replay("script_check", contracts::script_check) >= 3);
}

#[test]
fn corpus_host_api() {
    assert!(replay("host_api", contracts::host_api) >= 1);
}

#[test]
fn corpus_udp_decode() {
    assert!(replay("udp_decode", contracts::udp_decode) >= 4);
}

#[test]
fn corpus_ros_handlers() {
    assert!(replay("ros_handlers", contracts::ros_handlers) >= 4);
}

/// The host-API generator makes scripts that run: the seed "release, wait, setpoint, wait"
/// balances and ends with the coils at zero (the contract is not vacuous).
#[test]
fn host_api_seed_is_a_real_run() {
    let src = contracts::host_api_script(&[0, 1, 1, 3, 0, 3, 1, 1]);
    assert!(src.contains("a.release();"), "{src}");
    assert!(src.contains("wait(1.0);"), "{src}");
    assert!(src.contains("a.setpoint(0.0, 0.05);"), "{src}");
    contracts::host_api(&[0, 1, 1, 3, 0, 3, 1, 1]);
}

// ---- the crashes found, on their minimized inputs ----

/// rosrust's generated decoder reserves the count a `float64[]` claims: a
/// `mag_msgs/CurrentsStamped` whose array says 4·10⁹ entries was a 32 GB allocation and an
/// abort of emns (the measured-currents subscription) and of the rig emulator. Found by
/// reading the decoder while writing the ros_handlers target; the input is the smallest
/// message that shows it (the header, then the count).
#[test]
fn ros_currents_array_count_does_not_size_an_allocation() {
    contracts::ros_handlers(&regression("ros_handlers", "currents_count_4e9"));
}

/// A setup naming a system that does not exist ("controloctomag", a fuzzer's splice) was
/// refused as "--system: no system named …": the message named neither the setup file nor
/// its `system` key. Now: the setup file, the key, the system's own message and the fix.
#[test]
fn setup_with_an_unknown_system_names_the_setup_file() {
    let data = regression("config_toml", "setup_unknown_system");
    contracts::config_toml(&data);
    let d = std::env::temp_dir().join(format!("emns-fr-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let p = d.join("lab_setup.toml");
    std::fs::write(&p, &data[1..]).expect("setup");
    let e = emns::config::setup::Setup::load(&p)
        .expect_err("unknown system")
        .to_string();
    assert!(e.contains("lab_setup.toml") && e.contains("system"), "{e}");
    assert!(
        e.contains("controloctomag") && e.contains("calibrations/systems"),
        "{e}"
    );
}

/// A metadata record whose string field claims 1.6 GB inside a 70 KB recording: the mcap
/// crate (binrw) reserved the claimed length before reading it — an allocation sized by
/// the file, past the reader's record bound (which limits records, not the fields inside
/// them). Found by fuzz/mcap_reader under AddressSanitizer's malloc limit; now the record is
/// refused as damage and every log command ends with a message.
#[test]
fn mcap_field_longer_than_its_record_is_refused_not_allocated() {
    let data = regression("mcap_reader", "metadata_string_claims_1_6_gb");
    contracts::mcap_reader(&data);
    let d = std::env::temp_dir().join(format!("emns-fr-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let p = d.join("damaged.mcap");
    std::fs::write(&p, &data).expect("file");
    let log = emns::record::reader::Log::read_any(&p).expect("readable as far as it goes");
    let damage = log.damage.unwrap_or_default();
    assert!(damage.contains("longer than the record"), "{damage}");
    // minimized (35 bytes): a header record whose library string claims 2.4 GB
    contracts::mcap_reader(&regression("mcap_reader", "header_string_claims_2_4_gb"));
}

/// A recording whose summary section has a chunk index with its compression string's length
/// mutated to 1.6 GB: the `mcap` crate's summary reader (binrw) reserved the claimed length
/// before reading it — `malloc(1634559336)` under the fuzzer's limit, found by the bounded CI
/// step (`fuzz/run ci`). Now the summary section's fields are checked before the crate parses
/// it; the damaged summary is refused and the file read linearly (its data is intact).
#[test]
fn mcap_summary_string_longer_than_its_record_is_not_allocated() {
    let data = regression("mcap_reader", "summary_chunk_index_string_claims_1_6_gb");
    contracts::mcap_reader(&data);
    let d = std::env::temp_dir().join(format!("emns-fr-summary-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let p = d.join("damaged.mcap");
    std::fs::write(&p, &data).expect("file");
    assert!(emns::record::index::read_summary(&p).is_none());
    let log = emns::record::reader::Log::read_any(&p).expect("read linearly");
    assert!(
        log.counts().values().sum::<usize>() > 0,
        "the data is still read"
    );
    // an intact recording's summary is accepted (the indexed path stays in use)
    let intact = d.join("intact.mcap");
    let (code, _, err) = common::record_1x3d(&intact, "1");
    assert_eq!(code, 0, "{err}");
    let mut f = std::fs::File::open(&intact).expect("recording");
    assert!(emns::record::fields::summary_fits(&mut f, 64 << 20));
    assert!(emns::record::index::read_summary(&intact).is_some());
    std::fs::remove_dir_all(&d).ok();
}

/// A recording whose plotted channel kept samples at a single time (a fuzzer's mutation of
/// the timestamps): `emns plot` failed with "nothing to plot", naming the PNG it was to write
/// but not the recording. Now the recording is named, with what to check.
#[test]
fn plot_of_samples_at_one_time_names_the_recording() {
    contracts::mcap_reader(&regression("mcap_reader", "plot_single_time_sample"));
}

/// An uncompressed chunk (CRC zeroed: "not computed") holding a record that claims more
/// than the chunk: mcap 0.26's linear reader subtracted the record's length from the chunk's
/// remainder unchecked — "attempt to subtract with overflow" (linear_reader.rs:745) in every
/// build with overflow checks (`cargo test`, debug), a wrapped count and garbage records in
/// release. Now the reader stops before that chunk and says why.
#[test]
fn mcap_record_longer_than_its_chunk_stops_the_reader_before_the_chunk() {
    let data = regression("mcap_reader", "chunk_record_longer_than_chunk");
    contracts::mcap_reader(&data);
}

/// The aborts issue 15 reported (`memory allocation of … bytes failed` in the mcap crate's
/// linear reader): reproduced by fuzz/repro (emns's reader before the bound, mcap's
/// ChunkFlattener without limits), which asked for 8·10¹⁸ bytes after 29 executions from
/// the seed corpus; minimized to 17 bytes it is a record whose length says 2⁶⁴ − 2. Today's
/// reader refuses both.
#[test]
fn mcap_sizes_from_a_damaged_file_are_not_allocated() {
    contracts::mcap_reader(&regression("mcap_reader", "prebound_allocation_8e18"));
    contracts::mcap_reader(&regression("mcap_reader", "prebound_record_length_2e19"));
}

/// A script whose `// setup:` line names no shipped setup (a fuzzer's splice:
/// `// setup: octo// setup: octomag-1x3d`) was refused as "key `--setup`: no setup named …"
/// — naming a flag the user never gave, and neither the script nor its line. Now the error
/// is at the script's `file:line` with the directive and the setups there are.
#[test]
fn unknown_setup_directive_is_an_error_at_the_scripts_line() {
    let data = regression("script_check", "setup_directive_unknown_name");
    contracts::script_check(&data);
    let d = std::env::temp_dir().join(format!("emns-fr-setup-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let p = d.join("experiment.rhai");
    std::fs::write(&p, "// a comment\n// setup: octomag-9x3d\nwait(1.0);\n").expect("script");
    let e = emns::cli::run_args(["emns", "check", p.to_str().expect("utf-8")])
        .expect_err("unknown setup")
        .message;
    assert!(
        e.contains("experiment.rhai:2: `// setup: octomag-9x3d`"),
        "{e}"
    );
    assert!(e.contains("octomag-2x3d"), "the setups there are: {e}");
}

/// Writes the protocol seeds (run once: `cargo test --test fuzz_regressions -- --ignored`):
/// one packet of each UDP kind, and one ROS message of each handled type.
#[test]
#[ignore]
fn write_protocol_seeds() {
    use emns::hw::protocol as p;
    use emns::hw::ros::msg;
    use emns::hw::ros::rosrust::RosMsg;
    let dir = root().join("fuzz/seeds/udp_decode");
    std::fs::create_dir_all(&dir).expect("dir");
    let h = |kind: u8| p::Header {
        kind,
        seq: 42,
        stamp_ns: 1_700_000_000_000_000_000,
        sent_ns: 1_700_000_000_000_100_000,
    };
    let mut buf = [0u8; p::MAX_PACKET];
    let n = p::encode_command(
        &mut buf,
        &h(1),
        p::flag::ENABLE,
        50,
        &[0.1, -0.2, 0.3, 0.0, 1.5, -1.5, 2.0, 0.05],
    );
    std::fs::write(dir.join("command_8"), &buf[..n]).expect("seed");
    let st = p::Status {
        header: h(2),
        applied_seq: 41,
        heartbeat: 9,
        faults: p::fault::CLAMPED,
        enabled: true,
        n_coils: 8,
        currents_a: [0.25; p::MAX_COILS],
        temperatures_c: Some([31.0; p::MAX_COILS]),
    };
    let n = p::encode_status(&mut buf, &st);
    std::fs::write(dir.join("status_8_temps"), &buf[..n]).expect("seed");
    let mut f = p::Frame::empty();
    f.header = h(3);
    f.n_bodies = 2;
    f.bodies[0] = p::Body {
        id: 1,
        valid: true,
        position_m: [0.0, 0.0, -0.03],
        quat_wxyz: [0.0, 1.0, 0.0, 0.0],
    };
    f.bodies[1] = p::Body {
        id: 2,
        valid: true,
        position_m: [0.0, 0.0, 0.01],
        quat_wxyz: [0.0, 0.999, 0.0436, 0.0],
    };
    let n = p::encode_frame(&mut buf, &f);
    std::fs::write(dir.join("frame_2_bodies"), &buf[..n]).expect("seed");
    let n = p::encode_release(&mut buf, &h(4), 1);
    std::fs::write(dir.join("release"), &buf[..n]).expect("seed");

    let dir = root().join("fuzz/seeds/ros_handlers");
    std::fs::create_dir_all(&dir).expect("dir");
    let tagged = |kind: u8, bytes: Vec<u8>| [vec![kind], bytes].concat();
    let mut t = msg::geometry_msgs::TransformStamped::default();
    t.header.frame_id = "vicon/world".into();
    t.child_frame_id = "vicon/pendulum/pendulum".into();
    t.header.stamp =
        emns::hw::ros::rosrust::Time::from_nanos(1_000_000_000 * 1_000_000_000 - 2_000_000);
    t.transform.rotation.x = 1.0;
    std::fs::write(dir.join("pose"), tagged(0, t.encode_vec().expect("enc"))).expect("seed");
    let mut c = msg::mag_msgs::CurrentsStamped::default();
    c.header.frame_id = "emns".into();
    c.currents = vec![0.1, 0.2, -0.3, 0.0, 0.5, 0.6, 0.7, 0.8];
    std::fs::write(
        dir.join("currents_8"),
        tagged(1, c.encode_vec().expect("enc")),
    )
    .expect("seed");
    let mut e = msg::ecb_msgs::CurrentsBlockStamped::default();
    e.block.currents_mA[0] = 1500;
    e.block.currents_mA[8] = -250;
    std::fs::write(
        dir.join("ecb_block"),
        tagged(2, e.encode_vec().expect("enc")),
    )
    .expect("seed");
    let s = msg::std_msgs::String {
        data: "left".into(),
    };
    std::fs::write(
        dir.join("release_left"),
        tagged(3, s.encode_vec().expect("enc")),
    )
    .expect("seed");

    // the crash: a CurrentsStamped whose float64[] count says u32::MAX
    let reg = root().join("fuzz/regressions/ros_handlers");
    std::fs::create_dir_all(&reg).expect("dir");
    let mut bad = msg::mag_msgs::CurrentsStamped::default()
        .encode_vec()
        .expect("enc");
    let n = bad.len();
    bad[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
    std::fs::write(reg.join("currents_count_4e9"), tagged(1, bad)).expect("seed");

    let dir = root().join("fuzz/seeds/host_api");
    std::fs::create_dir_all(&dir).expect("dir");
    // release, wait 1 s, setpoint, wait; then a sequence with odd values
    std::fs::write(
        dir.join("release_wait_setpoint"),
        [0u8, 1, 1, 3, 0, 3, 1, 1],
    )
    .expect("seed");
    std::fs::write(dir.join("odd_values"), [0u8, 9, 10, 11, 5, 12, 16, 8, 1, 1]).expect("seed");
    std::fs::write(dir.join("trajectories"), [0u8, 20, 3, 4, 21, 5, 5, 2, 1, 2]).expect("seed");
}
