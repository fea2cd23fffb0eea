//! The image-level Monte Carlo of the detector: scenes sampled through the simulator
//! (`sim::reference_case`: exposure, noise, tilt, burrs, dust) and measured by the real
//! detector (`detect::detect`), giving the centre noise and bias that the budget's
//! `detector_noise_*` and `detector_bias_*` inputs describe.
//!
//! Frame `i` of category `c` uses the simulator seed `seed + 1000 c + i`, so the study is
//! reproducible and independent of the number of threads.

use super::{BudgetError, UncertaintyError};
use crate::detect::{self, DetectorConfig, Method};
use crate::sim::{reference_case, Category};
use serde::{Deserialize, Serialize};

/// One frame's centre error, or why the detector failed.
type FrameResult = Result<[f64; 2], String>;

/// The centre errors of one category (detected minus true image-ellipse centre, px).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CategoryStats {
    /// The simulator category.
    pub category: String,
    /// Frames rendered.
    pub frames: usize,
    /// Frames where the detector returned an error.
    pub failures: usize,
    /// Mean error along u and v (bias).
    pub mean_px: [f64; 2],
    /// Standard deviation along u and v (noise), n - 1 denominator.
    pub sd_px: [f64; 2],
    /// Largest |error| over both axes.
    pub max_abs_px: f64,
}

/// One frame of the study: its category (index into the study's list), its index within the
/// category, and the centre error (px) or why the detector failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Index of the category in the study's list.
    pub category: usize,
    /// Frame index within the category (simulator seed = seed + 1000 category + frame).
    pub frame: usize,
    /// Detected minus true centre, px, if the detector succeeded. In shard files as the f64
    /// bit patterns (`f64::to_bits`), so that a merge reproduces a single run bit for bit
    /// (decimal JSON numbers need not parse back to the same double).
    #[serde(with = "f64_bits")]
    pub error_px: Option<[f64; 2]>,
    /// The detector's error, if it failed.
    pub failure: Option<String>,
}

mod f64_bits {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<[f64; 2]>, s: S) -> Result<S::Ok, S::Error> {
        v.map(|e| [e[0].to_bits(), e[1].to_bits()]).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
        Ok(Option::<[u64; 2]>::deserialize(d)?
            .map(|b| [f64::from_bits(b[0]), f64::from_bits(b[1])]))
    }
}

/// Runs the frames `range` (indices within each category) of every category on `threads`
/// threads: the frames of one shard of a campaign (the whole study for `0..frames`).
pub fn detector_study_frames(
    categories: &[Category],
    range: std::ops::Range<usize>,
    method: Method,
    seed: u64,
    threads: usize,
) -> Vec<FrameRecord> {
    let cfg = DetectorConfig::default();
    let mut out = Vec::new();
    for (ci, &cat) in categories.iter().enumerate() {
        let jobs: Vec<u64> = range
            .clone()
            .map(|i| seed + 1000 * ci as u64 + i as u64)
            .collect();
        if jobs.is_empty() {
            continue;
        }
        let threads = threads.max(1).min(jobs.len());
        let mut results: Vec<Option<FrameResult>> = vec![None; jobs.len()];
        std::thread::scope(|s| {
            let chunks: Vec<(usize, &mut [Option<FrameResult>])> = results
                .chunks_mut(jobs.len().div_ceil(threads))
                .enumerate()
                .collect();
            let per = jobs.len().div_ceil(threads);
            for (t, slot) in chunks {
                let jobs = &jobs;
                let cfg = &cfg;
                s.spawn(move || {
                    for (k, r) in slot.iter_mut().enumerate() {
                        let seed = jobs[t * per + k];
                        *r = Some(frame_error(cat, seed, method, cfg));
                    }
                });
            }
        });
        for (k, r) in results.into_iter().enumerate() {
            let r = r.unwrap_or_else(|| Err("not run".into()));
            out.push(FrameRecord {
                category: ci,
                frame: range.start + k,
                error_px: r.as_ref().ok().copied(),
                failure: r.err(),
            });
        }
    }
    out
}

/// The statistics per category of the frame records of a whole study (`frames` per category;
/// records in any order).
pub fn stats_from_frames(
    categories: &[Category],
    frames: usize,
    records: &[FrameRecord],
) -> Vec<CategoryStats> {
    let mut out = Vec::new();
    for (ci, &cat) in categories.iter().enumerate() {
        let mut mine: Vec<&FrameRecord> = records.iter().filter(|r| r.category == ci).collect();
        mine.sort_by_key(|r| r.frame);
        let errs: Vec<[f64; 2]> = mine.iter().filter_map(|r| r.error_px).collect();
        let failures = frames - errs.len();
        let n = errs.len() as f64;
        let mean = [
            errs.iter().map(|e| e[0]).sum::<f64>() / n,
            errs.iter().map(|e| e[1]).sum::<f64>() / n,
        ];
        let sd = [0, 1].map(|j| {
            if errs.len() < 2 {
                f64::NAN
            } else {
                (errs.iter().map(|e| (e[j] - mean[j]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            }
        });
        let max_abs = errs
            .iter()
            .flat_map(|e| [e[0].abs(), e[1].abs()])
            .fold(0.0, f64::max);
        out.push(CategoryStats {
            category: format!("{cat:?}"),
            frames,
            failures,
            mean_px: mean,
            sd_px: sd,
            max_abs_px: max_abs,
        });
    }
    out
}

/// Runs `frames` frames per category with `method` (the simulator's truth is the edge without
/// burrs or dust). Frames run on `threads` threads.
pub fn detector_study(
    categories: &[Category],
    frames: usize,
    method: Method,
    seed: u64,
    threads: usize,
) -> Result<Vec<CategoryStats>, BudgetError> {
    if frames < 2 {
        return Err(UncertaintyError::Setting {
            setting: "detector_study.frames",
            message: format!(
                "{frames} frames per category: at least 2 are needed for a standard deviation"
            ),
        }
        .into());
    }
    let records = detector_study_frames(categories, 0..frames, method, seed, threads);
    Ok(stats_from_frames(categories, frames, &records))
}

/// The format tag of a detector-study shard file.
pub const DETECTOR_SHARD_FORMAT: &str = "drillvision-detector-shard/1";

/// A shard of a detector-study campaign (a JSON file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorShard {
    /// [`DETECTOR_SHARD_FORMAT`].
    pub format: String,
    /// The seed.
    pub seed: u64,
    /// Frames per category of the whole campaign.
    pub frames: usize,
    /// The categories, by name, in the study's order.
    pub categories: Vec<String>,
    /// The detector method.
    pub method: String,
    /// 1-based shard index.
    pub shard: u64,
    /// Number of shards.
    pub shards: u64,
    /// The frame records of this shard.
    pub records: Vec<FrameRecord>,
}

/// Merges detector-study shards (any order) into the statistics of the whole study, checking
/// that they belong to one campaign and hold every frame of every category exactly once.
//= spec/budget-evidence.md#campaigns-on-a-cluster
//# A merge of the shards of a detector-study campaign MUST give the same statistics, bit for bit,
//# as the single run, and MUST refuse shards with a frame missing or repeated or of another
//# campaign.
pub fn merge_detector_shards(
    shards: &[DetectorShard],
    categories: &[Category],
) -> Result<(DetectorShard, Vec<CategoryStats>), BudgetError> {
    let bad = |m: String| BudgetError::Shard(m);
    let first = shards
        .first()
        .ok_or_else(|| bad("no shard files given".into()))?;
    let names: Vec<String> = categories.iter().map(|c| format!("{c:?}")).collect();
    for s in shards {
        if s.format != DETECTOR_SHARD_FORMAT {
            return Err(bad(format!(
                "shard {}/{}: format `{}`",
                s.shard, s.shards, s.format
            )));
        }
        if (s.seed, s.frames, s.shards, &s.method, &s.categories)
            != (
                first.seed,
                first.frames,
                first.shards,
                &first.method,
                &names,
            )
        {
            return Err(bad(format!(
                "shard {}/{} (seed {}, {} frames, {} shards, {}, {:?}) is not of the campaign of shard {}/{} (seed {}, {} frames, {} shards, {}, categories {:?})",
                s.shard, s.shards, s.seed, s.frames, s.shards, s.method, s.categories,
                first.shard, first.shards, first.seed, first.frames, first.shards, first.method, names
            )));
        }
    }
    let mut seen = vec![false; categories.len() * first.frames];
    let mut all = Vec::new();
    for s in shards {
        for r in &s.records {
            if r.category >= categories.len() || r.frame >= first.frames {
                return Err(bad(format!(
                    "shard {}/{}: frame {} of category {} is outside the campaign",
                    s.shard, s.shards, r.frame, r.category
                )));
            }
            let k = r.category * first.frames + r.frame;
            if seen[k] {
                return Err(bad(format!(
                    "frame {} of {} is in two shards",
                    r.frame, names[r.category]
                )));
            }
            seen[k] = true;
            all.push(r.clone());
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(bad(format!(
            "frame {} of {} is in no shard (a shard is missing)",
            k % first.frames,
            names[k / first.frames]
        )));
    }
    Ok((
        first.clone(),
        stats_from_frames(categories, first.frames, &all),
    ))
}

fn frame_error(cat: Category, seed: u64, method: Method, cfg: &DetectorConfig) -> FrameResult {
    let r = reference_case(cat, seed).map_err(|e| e.to_string())?;
    let truth = r.holes.first().ok_or("no hole rendered")?.ellipse.centre;
    let d = detect::detect(&r.image, method, cfg).map_err(|e| e.to_string())?;
    Ok([d.center.u - truth.u, d.center.v - truth.v])
}

/// Budget-file lines for the detector inputs from the study: noise = the largest per-axis
/// standard deviation over the categories (normal), bias = the largest |mean| over the
/// categories plus two standard errors (rectangular ± that).
pub fn budget_suggestion(stats: &[CategoryStats]) -> String {
    let mut sd: f64 = 0.0;
    let mut bias: f64 = 0.0;
    for s in stats {
        let n = (s.frames - s.failures) as f64;
        for j in 0..2 {
            if s.sd_px[j].is_finite() {
                sd = sd.max(s.sd_px[j]);
                bias = bias.max(s.mean_px[j].abs() + 2.0 * s.sd_px[j] / n.sqrt());
            }
        }
    }
    let cats: Vec<&str> = stats.iter().map(|s| s.category.as_str()).collect();
    let src = format!("image-level Monte Carlo over {}", cats.join(", "));
    let mut out = String::new();
    for axis in ["u", "v"] {
        out.push_str(&format!(
            "[[input]]\nname = \"detector_noise_{axis}\"\ndistribution = \"normal\"\nmean = 0.0\nsd = {sd:.4}\nunit = \"px\"\nsource = \"{src}: largest per-axis sd\"\n\n"
        ));
    }
    for axis in ["u", "v"] {
        out.push_str(&format!(
            "[[input]]\nname = \"detector_bias_{axis}\"\ndistribution = \"rectangular\"\na = {:.4}\nb = {bias:.4}\nunit = \"px\"\nsource = \"{src}: largest |mean| + 2 standard errors\"\n\n",
            -bias
        ));
    }
    out
}
