//! Campaigns as Slurm job arrays (spec/budget-evidence.md, "Campaigns on a cluster"): the
//! mapping of Slurm's array variables to a shard, budget shards run under that environment
//! and merged equal to a single run, detector-study shards merged equal to a single run.
//! (A real one-node Slurm run: scripts/slurm/one_node_check.sh.)

use drillvision::detect::Method;
use drillvision::sim::Category;
use drillvision::uncertainty::detector_study::{
    detector_study, detector_study_frames, merge_detector_shards, DetectorShard,
    DETECTOR_SHARD_FORMAT,
};
use drillvision::uncertainty::slurm::{shard_from_env, shard_path};
use std::collections::HashMap;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_drillvision");
const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");

fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
    let m: HashMap<String, String> = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    move |k| m.get(k).cloned()
}

/// The variables Slurm sets in task `id` of `--array=min-max` (as printed by a real
/// slurm-wlm 22.05 array job: ID, MIN, MAX, COUNT, STEP).
fn task(id: u64, min: u64, max: u64) -> Vec<(&'static str, String)> {
    vec![
        ("SLURM_ARRAY_TASK_ID", id.to_string()),
        ("SLURM_ARRAY_TASK_MIN", min.to_string()),
        ("SLURM_ARRAY_TASK_MAX", max.to_string()),
        ("SLURM_ARRAY_TASK_COUNT", (max - min + 1).to_string()),
        ("SLURM_ARRAY_TASK_STEP", "1".to_string()),
    ]
}

#[test]
fn slurm_array_variables_map_to_shards() {
    //= spec/budget-evidence.md#campaigns-on-a-cluster
    //= type=test
    //# Without an explicit index, a shard MUST take its index as SLURM_ARRAY_TASK_ID minus
    //# SLURM_ARRAY_TASK_MIN plus one and its count as SLURM_ARRAY_TASK_COUNT, and MUST refuse an
    //# array with a step other than 1, with missing or inconsistent variables, or outside an array.
    let map = |t: Vec<(&str, String)>| {
        let pairs: Vec<(&str, &str)> = t.iter().map(|(k, v)| (*k, v.as_str())).collect();
        shard_from_env(&env(&pairs))
    };
    // --array=0-7 and --array=1-8 both give shards 1..8 of 8.
    assert_eq!(map(task(0, 0, 7)), Ok((1, 8)));
    assert_eq!(map(task(7, 0, 7)), Ok((8, 8)));
    assert_eq!(map(task(1, 1, 8)), Ok((1, 8)));
    assert_eq!(map(task(8, 1, 8)), Ok((8, 8)));
    assert_eq!(map(task(12, 10, 13)), Ok((3, 4)));
    // Not an array task.
    let e = shard_from_env(&env(&[])).unwrap_err();
    assert!(e.contains("SLURM_ARRAY_TASK_ID"), "{e}");
    // A step.
    let mut t = task(2, 0, 4);
    t[4].1 = "2".into();
    assert!(map(t).unwrap_err().contains("STEP=2"));
    // Gaps (--array=1,3,5: MIN 1, MAX 5, COUNT 3).
    let mut t = task(3, 1, 5);
    t[3].1 = "3".into();
    assert!(map(t).unwrap_err().contains("disagree"));
    // Missing MIN or COUNT, garbage, outside.
    let mut t = task(1, 1, 4);
    t.remove(1);
    assert!(map(t).unwrap_err().contains("SLURM_ARRAY_TASK_MIN"));
    let mut t = task(1, 1, 4);
    t.remove(3);
    assert!(map(t).unwrap_err().contains("SLURM_ARRAY_TASK_COUNT"));
    let mut t = task(1, 1, 4);
    t[0].1 = "x".into();
    assert!(map(t).unwrap_err().contains("not a whole number"));
    let mut t = task(1, 1, 4);
    t[0].1 = "9".into();
    assert!(map(t).unwrap_err().contains("outside"));
    assert_eq!(shard_path("out/s{shard}.shard", 3, 12), "out/s03.shard");
    assert_eq!(shard_path("s{shard}", 7, 8), "s7");
}

#[test]
fn budget_shards_from_slurm_variables_merge_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let single = Command::new(BIN)
        .args([
            "budget", PAPER, "--trials", "20000", "--seed", "4", "--format", "json",
        ])
        .output()
        .unwrap();
    assert!(single.status.success());
    let pattern = dir.path().join("s{shard}.shard");
    for id in 0..3 {
        let out = Command::new(BIN)
            .args([
                "budget",
                PAPER,
                "--trials",
                "20000",
                "--seed",
                "4",
                "--threads",
                "1",
                "--shard",
                "--out",
            ])
            .arg(&pattern)
            .envs(task(id, 0, 2))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let files: Vec<_> = (1..=3)
        .map(|i| dir.path().join(format!("s{i}.shard")))
        .collect();
    let merged = Command::new(BIN)
        .args(["budget", PAPER, "--format", "json", "--merge"])
        .args(&files)
        .output()
        .unwrap();
    assert!(
        merged.status.success(),
        "{}",
        String::from_utf8_lossy(&merged.stderr)
    );
    assert_eq!(
        merged.stdout, single.stdout,
        "merged shards differ from the single run"
    );
    // Outside an array, --shard without I/N is a usage error naming the variable.
    let out = Command::new(BIN)
        .args([
            "budget", PAPER, "--trials", "20000", "--shard", "--out", "x.shard",
        ])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn detector_study_shards_merge_bit_for_bit() {
    //= spec/budget-evidence.md#campaigns-on-a-cluster
    //= type=test
    //# A merge of the shards of a detector-study campaign MUST give the same statistics, bit for bit,
    //# as the single run, and MUST refuse shards with a frame missing or repeated or of another
    //# campaign.
    let cats = [Category::Clean, Category::HeavyNoise];
    let m = Method::SaliencySnakeSubpixel;
    let frames = 2;
    let single = detector_study(&cats, frames, m, 5, 2).unwrap();
    let shard = |i: u64, r: std::ops::Range<usize>| DetectorShard {
        format: DETECTOR_SHARD_FORMAT.into(),
        seed: 5,
        frames,
        categories: cats.iter().map(|c| format!("{c:?}")).collect(),
        method: format!("{m:?}"),
        shard: i,
        shards: 2,
        records: detector_study_frames(&cats, r, m, 5, 1),
    };
    // Through JSON, as the files are.
    let trip = |s: DetectorShard| -> DetectorShard {
        serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap()
    };
    let (a, b) = (trip(shard(1, 0..1)), trip(shard(2, 1..2)));
    let (_, merged) = merge_detector_shards(&[b.clone(), a.clone()], &cats).unwrap();
    assert_eq!(
        serde_json::to_string(&merged).unwrap(),
        serde_json::to_string(&single).unwrap()
    );
    for st in &merged {
        for j in 0..2 {
            assert_eq!(
                st.mean_px[j].to_bits(),
                single
                    .iter()
                    .find(|s| s.category == st.category)
                    .unwrap()
                    .mean_px[j]
                    .to_bits()
            );
        }
    }
    let e = merge_detector_shards(std::slice::from_ref(&a), &cats).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    let e = merge_detector_shards(&[a.clone(), a.clone(), b.clone()], &cats).unwrap_err();
    assert!(e.to_string().contains("two shards"), "{e}");
    let mut other = b.clone();
    other.seed = 6;
    let e = merge_detector_shards(&[a, other], &cats).unwrap_err();
    assert!(e.to_string().contains("not of the campaign"), "{e}");
}
