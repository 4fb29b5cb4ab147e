//! `emns workspace` maps in shards: `--shard i/N` (and a Slurm array task's
//! `SLURM_ARRAY_TASK_*`) write contiguous blocks of a 3D grid into a folder, `merge` gives
//! the CSV of the unsharded run byte for byte (and its PNG); a re-run skips what is done; a
//! folder of another map, a missing part and a damaged part are refused with the fix.

mod common;
use common::emns;
use std::path::Path;
use std::process::Command;

const MAP: [&str; 8] = [
    "--system",
    "navion",
    "--paradigm",
    "torque",
    "--grid",
    "-0.03,0.03,-0.03,0.03,-0.02,0.02",
    "--step",
    "0.005",
];

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// `emns workspace MAP… EXTRA…`.
fn with(extra: &[&str]) -> Vec<String> {
    command(&["workspace"], extra)
}

fn command(head: &[&str], extra: &[&str]) -> Vec<String> {
    head.iter()
        .chain(MAP.iter())
        .chain(extra.iter())
        .map(|x| x.to_string())
        .collect()
}

fn run(args: &[String]) -> (i32, String, String) {
    let v: Vec<&str> = args.iter().map(String::as_str).collect();
    emns(&v)
}

#[test]
fn shards_merge_into_the_unsharded_map_byte_for_byte() {
    let dir = std::env::temp_dir().join(format!("emns-ws-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let whole = dir.join("whole.csv");
    let (code, o, e) = run(&with(&["--out", s(&whole), "--quiet"]));
    assert_eq!(code, 0, "{o}{e}");
    let whole_text = std::fs::read_to_string(&whole).expect("whole");
    // 13 × 13 × 9 points
    assert_eq!(whole_text.lines().count(), 1 + 13 * 13 * 9);

    let parts = dir.join("map");
    for i in [0, 2] {
        let (code, o, e) = run(&with(&["--shard", &format!("{i}/4"), "--out", s(&parts)]));
        assert_eq!(code, 0, "{o}{e}");
        assert!(o.contains(&format!("shard {i}/4: points")), "{o}");
    }
    // not all there yet: merge names what is missing and how to make it
    let (code, _, e) = emns(&["workspace", "merge", s(&parts)]);
    assert_eq!(code, 2, "{e}");
    assert!(
        e.contains("2 of 4 shards missing (1, 3)") && e.contains("--shard 1/4"),
        "{e}"
    );
    // shards 1 and 3 as a Slurm array task sees them (array 7-10: ids 8 and 10)
    for id in ["8", "10"] {
        let o = Command::new(env!("CARGO_BIN_EXE_emns"))
            .args(with(&["--out", s(&parts), "--quiet"]))
            .env("SLURM_ARRAY_TASK_ID", id)
            .env("SLURM_ARRAY_TASK_MIN", "7")
            .env("SLURM_ARRAY_TASK_COUNT", "4")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("runs");
        assert!(o.status.success(), "{o:?}");
    }
    // a re-run skips a part that is there
    let (code, o, e) = run(&with(&["--shard", "2/4", "--out", s(&parts)]));
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("already in"), "{o}");
    let (code, o, e) = emns(&["workspace", "merge", s(&parts)]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("merged 1521 points from 4 parts"), "{o}");
    assert_eq!(
        std::fs::read_to_string(parts.join("map.csv")).expect("merged"),
        whole_text,
        "the merged map is the unsharded one"
    );
    let png = dir.join("map.png");
    let (code, o, e) = emns(&[
        "workspace",
        "merge",
        s(&parts),
        "--format",
        "png",
        "--out",
        s(&png),
    ]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(std::fs::metadata(&png).expect("png").len() > 10_000);

    // another map into the same folder is refused
    let mut other = with(&["--shard", "0/4", "--out", s(&parts)]);
    assert_eq!(other[4], "torque");
    other[4] = "field".into();
    let (code, _, e) = run(&other);
    assert_eq!(code, 2);
    assert!(
        e.contains("holds the parts of another map") && e.contains("new --out"),
        "{e}"
    );
    // a damaged (cut) part is named, with the fix
    let part = parts.join("parts/part_00001_of_00004.csv");
    let text = std::fs::read_to_string(&part).expect("part");
    std::fs::write(&part, &text[..text.len() / 2]).expect("cut");
    let (code, _, e) = emns(&["workspace", "merge", s(&parts)]);
    assert_eq!(code, 2);
    assert!(
        e.contains("part_00001_of_00004.csv") && e.contains("run the shard again"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn slurm_scripts_for_a_map_run_its_shards_and_merge_after_them() {
    let dir = std::env::temp_dir().join(format!("emns-ws-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, o, e) = run(&command(
        &["workspace", "slurm"],
        &[
            "--out",
            s(&dir),
            "--format",
            "png",
            "--tasks",
            "3",
            "--cpus-per-task",
            "2",
        ],
    ));
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("1521 points in 3 array tasks"), "{o}");
    let array = std::fs::read_to_string(dir.join("workspace.sbatch")).expect("array");
    assert!(array.contains("#SBATCH --array=0-2"), "{array}");
    assert!(array.contains("#SBATCH --cpus-per-task=2"), "{array}");
    assert!(array.contains("RAYON_NUM_THREADS"), "{array}");
    assert!(
        array.contains("workspace --paradigm torque --system navion --grid"),
        "{array}"
    );
    let merge = std::fs::read_to_string(dir.join("merge.sbatch")).expect("merge");
    assert!(merge.contains("workspace merge") && merge.contains("--format png"));
    let submit = std::fs::read_to_string(dir.join("submit.sh")).expect("submit");
    assert!(submit.contains("--dependency=afterok:") && submit.contains("workspace.sbatch"));
    assert!(dir.join("workspace.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}
