//! `emns sweep slurm` on a real Slurm (Debian's slurm-wlm and munge, installed by .ci/run):
//! a single-node cluster from `tests/slurm/slurm.conf.in` (munged, slurmctld and slurmd in
//! the foreground as children of this test, every path private, loopback addresses) runs
//! the generated 4-task job array and its `afterok` merge job; the merged table equals the
//! local `--jobs 2` run row for row. Bounded in time; every daemon is stopped at the end.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The daemons, stopped (SIGTERM, then SIGKILL) in reverse order when dropped.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        while let Some((_, mut c)) = self.daemons.pop() {
            // SAFETY: a signal to our own child.
            unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
            let t0 = Instant::now();
            while c.try_wait().ok().flatten().is_none() && t0.elapsed() < Duration::from_secs(5) {
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = c.kill();
            let _ = c.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn free_tcp_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

fn available() -> bool {
    let have = Command::new("slurmctld").arg("-V").output().is_ok()
        && Command::new("munged").arg("-V").output().is_ok();
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    if have && root {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!("CI must run the Slurm test: .ci/run installs slurm-wlm and munge and runs as root (slurm: {have}, root: {root})");
    }
    eprintln!("skipping: needs slurm-wlm and munge and root (apt-get install slurm-wlm munge)");
    false
}

fn spawn(name: &'static str, cmd: &mut Command, log: &Path) -> (&'static str, Child) {
    let f = std::fs::File::create(log).expect("log");
    let e = f.try_clone().expect("log");
    let c = cmd
        .stdin(Stdio::null())
        .stdout(f)
        .stderr(e)
        .spawn()
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    (name, c)
}

fn start() -> Cluster {
    use std::os::unix::fs::PermissionsExt;
    let dir = std::env::temp_dir().join(format!("emns-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for d in ["munge", "state", "spool", "log"] {
        std::fs::create_dir_all(dir.join(d)).expect("dirs");
    }
    // munged wants its folders closed to others
    for d in [dir.clone(), dir.join("munge")] {
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700)).expect("chmod");
    }
    let key = dir.join("munge/munge.key");
    let mut bytes = vec![0u8; 1024];
    let mut urandom = std::fs::File::open("/dev/urandom").expect("urandom");
    std::io::Read::read_exact(&mut urandom, &mut bytes).expect("random key");
    std::fs::write(&key, &bytes).expect("key");
    std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o400)).expect("chmod");
    let host = String::from_utf8(
        Command::new("hostname")
            .arg("-s")
            .output()
            .expect("hostname")
            .stdout,
    )
    .expect("utf-8")
    .trim()
    .to_string();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let conf_text = include_str!("slurm/slurm.conf.in")
        .replace("@DIR@", dir.to_str().expect("utf-8"))
        .replace("@HOST@", &host)
        .replace("@CPUS@", &cpus.to_string())
        .replace("@CTLD_PORT@", &free_tcp_port().to_string())
        .replace("@SLURMD_PORT@", &free_tcp_port().to_string());
    let conf = dir.join("slurm.conf");
    std::fs::write(&conf, conf_text).expect("conf");
    let mut c = Cluster {
        dir: dir.clone(),
        conf: conf.clone(),
        daemons: Vec::new(),
    };
    let m = |f: &str| format!("{}", dir.join("munge").join(f).display());
    c.daemons.push(spawn(
        "munged",
        Command::new("munged").args([
            "-F",
            "-f",
            &format!("--socket={}", m("munge.socket")),
            &format!("--key-file={}", m("munge.key")),
            &format!("--log-file={}", m("munged.log")),
            &format!("--pid-file={}", m("munged.pid")),
            &format!("--seed-file={}", m("munged.seed")),
        ]),
        &dir.join("log/munged.out"),
    ));
    let t0 = Instant::now();
    while !dir.join("munge/munge.socket").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "munged did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let conf_s = conf.to_str().expect("utf-8");
    c.daemons.push(spawn(
        "slurmctld",
        Command::new("slurmctld").args(["-D", "-f", conf_s]),
        &dir.join("log/slurmctld.out"),
    ));
    std::thread::sleep(Duration::from_millis(500));
    c.daemons.push(spawn(
        "slurmd",
        Command::new("slurmd").args(["-D", "-f", conf_s]),
        &dir.join("log/slurmd.out"),
    ));
    // the node is up when sinfo says idle
    let t0 = Instant::now();
    loop {
        let o = Command::new("sinfo")
            .args(["-h", "-o", "%t"])
            .env("SLURM_CONF", &conf)
            .output()
            .expect("sinfo");
        if String::from_utf8_lossy(&o.stdout).trim() == "idle" {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the Slurm node did not come up: {}\n{}",
            String::from_utf8_lossy(&o.stderr),
            std::fs::read_to_string(dir.join("log/slurmctld.log")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    c
}

fn emns(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

const PLAN: &str = "[study]\nname = \"slurmtest\"\nseed = 2\n\
    [run]\nkind = \"simulate\"\nsetup = \"octomag-1x3d\"\nduration_s = 3.0\njudge_from_s = 1.5\n\
    [[axis]]\nkey = \"rig.delay_ms\"\nvalues = [0, 10, 40]\n\
    [[axis]]\nkey = \"rig.noise_deg\"\nuniform = [0.0, 0.05]\ndraws = 2\n\
    [[axis]]\nkey = \"seed\"\nvalues = [1, 2]\n";

#[test]
fn a_slurm_job_array_and_its_afterok_merge_give_the_table_of_a_local_run() {
    if !available() {
        return;
    }
    let c = start();
    let plan = c.dir.join("plan.toml");
    std::fs::write(&plan, PLAN).expect("plan");
    let s = |p: &Path| p.to_str().expect("utf-8").to_string();
    let local = c.dir.join("local");
    let (code, o, e) = emns(&[
        "sweep",
        "run",
        &s(&plan),
        "--out",
        &s(&local),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let cluster = c.dir.join("cluster");
    let (code, o, e) = emns(&[
        "sweep",
        "slurm",
        &s(&plan),
        "--out",
        &s(&cluster),
        "--tasks",
        "4",
        "--time",
        "00:05:00",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let sub_out = submit_and_wait(&c, &cluster, &cluster.join("results.csv"));
    assert!(sub_out.contains("(4 tasks)"), "{sub_out}");
    let results = cluster.join("results.csv");
    // four array tasks ran, each its shard, and the merge ran after them
    for k in 0..4 {
        let log =
            std::fs::read_to_string(cluster.join(format!("slurm/task-{k}.out"))).expect("task log");
        assert!(log.contains(&format!("shard {k}/4")), "task {k}: {log}");
    }
    let merge_log = std::fs::read_to_string(cluster.join("slurm/merge.out")).expect("merge log");
    assert!(
        merge_log.contains("merged 12 runs of 12 from 1 folders"),
        "{merge_log}"
    );
    let local_csv = std::fs::read_to_string(local.join("results.csv")).expect("local");
    let cluster_csv = std::fs::read_to_string(&results).expect("cluster");
    assert_eq!(
        cluster_csv, local_csv,
        "Slurm's table equals the local one row for row"
    );
    assert_eq!(
        std::fs::read(cluster.join("results.parquet")).expect("parquet"),
        std::fs::read(local.join("results.parquet")).expect("parquet"),
    );

    // a workspace map (a 3D grid) in 3 array tasks and its merge: the local map, byte for byte
    let map = [
        "--system",
        "navion",
        "--paradigm",
        "torque",
        "--grid",
        "-0.03,0.03,-0.03,0.03,-0.02,0.02",
        "--step",
        "0.005",
    ];
    let local_map = c.dir.join("local_map.csv");
    let mut args = vec!["workspace"];
    args.extend(map);
    let local_s = s(&local_map);
    args.extend(["--out", local_s.as_str(), "--quiet"]);
    let (code, o, e) = emns(&args);
    assert_eq!(code, 0, "{o}{e}");
    let cluster_map = c.dir.join("cluster_map");
    let cluster_map_s = s(&cluster_map);
    let mut args = vec!["workspace", "slurm"];
    args.extend(map);
    args.extend([
        "--out",
        cluster_map_s.as_str(),
        "--tasks",
        "3",
        "--time",
        "00:05:00",
    ]);
    let (code, o, e) = emns(&args);
    assert_eq!(code, 0, "{o}{e}");
    let sub_out = submit_and_wait(&c, &cluster_map, &cluster_map.join("map.csv"));
    assert!(sub_out.contains("(3 tasks)"), "{sub_out}");
    for k in 0..3 {
        let log = std::fs::read_to_string(cluster_map.join(format!("slurm/task-{k}.out")))
            .expect("task log");
        assert!(
            log.contains(&format!("shard {k}/3: points")),
            "task {k}: {log}"
        );
    }
    assert_eq!(
        std::fs::read_to_string(cluster_map.join("map.csv")).expect("cluster map"),
        std::fs::read_to_string(&local_map).expect("local map"),
        "Slurm's map equals the local one"
    );
    drop(c);
}

/// Run `dir/submit.sh` on the cluster and wait (≤ 120 s) until `result` exists and the
/// queue is empty; submit.sh's output.
fn submit_and_wait(c: &Cluster, dir: &Path, result: &Path) -> String {
    let sub = Command::new(dir.join("submit.sh"))
        .env("SLURM_CONF", &c.conf)
        .output()
        .expect("submit.sh");
    let sub_out = String::from_utf8_lossy(&sub.stdout).into_owned();
    assert!(
        sub.status.success(),
        "{sub_out}{}",
        String::from_utf8_lossy(&sub.stderr)
    );
    let t0 = Instant::now();
    loop {
        let q = Command::new("squeue")
            .args(["-h", "-o", "%i %T"])
            .env("SLURM_CONF", &c.conf)
            .output()
            .expect("squeue");
        let queue = String::from_utf8_lossy(&q.stdout).into_owned();
        if result.is_file() && queue.trim().is_empty() {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the array and merge jobs did not finish in 120 s; queue:\n{queue}\nlogs: {:?}",
            std::fs::read_dir(dir.join("slurm"))
                .map(|r| r.flatten().map(|e| e.path()).collect::<Vec<_>>())
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    sub_out
}
