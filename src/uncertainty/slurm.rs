//! Campaigns as Slurm job arrays (spec/budget-evidence.md, "Campaigns on a cluster"): the shard
//! index and count of an array task from Slurm's environment, and the shard file name.

/// The 1-based shard index and the shard count of a Slurm array task, from the environment
/// variables Slurm sets (`lookup` reads one; `std::env::var(..).ok()` in the program):
/// `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_MAX`,
/// `SLURM_ARRAY_TASK_COUNT` and `SLURM_ARRAY_TASK_STEP`. Index = ID - MIN + 1, so `--array=0-7`
/// and `--array=1-8` both give shards 1..8 of 8.
//= spec/budget-evidence.md#campaigns-on-a-cluster
//# Without an explicit index, a shard MUST take its index as SLURM_ARRAY_TASK_ID minus
//# SLURM_ARRAY_TASK_MIN plus one and its count as SLURM_ARRAY_TASK_COUNT, and MUST refuse an
//# array with a step other than 1, with missing or inconsistent variables, or outside an array.
pub fn shard_from_env(lookup: &dyn Fn(&str) -> Option<String>) -> Result<(u64, u64), String> {
    let get = |name: &str| -> Result<Option<u64>, String> {
        match lookup(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<u64>()
                .map(Some)
                .map_err(|_| format!("{name}={v} is not a whole number")),
        }
    };
    let id = get("SLURM_ARRAY_TASK_ID")?.ok_or_else(|| {
        "--shard without I/N needs a Slurm array task (SLURM_ARRAY_TASK_ID is not set); give I/N"
            .to_string()
    })?;
    if let Some(step) = get("SLURM_ARRAY_TASK_STEP")? {
        if step != 1 {
            return Err(format!(
                "SLURM_ARRAY_TASK_STEP={step}: a campaign needs consecutive array indices (--array=A-B without :step)"
            ));
        }
    }
    let min = get("SLURM_ARRAY_TASK_MIN")?
        .ok_or("SLURM_ARRAY_TASK_MIN is not set (Slurm sets it in array tasks)")?;
    let count = get("SLURM_ARRAY_TASK_COUNT")?
        .ok_or("SLURM_ARRAY_TASK_COUNT is not set (Slurm sets it in array tasks)")?;
    if let Some(max) = get("SLURM_ARRAY_TASK_MAX")? {
        if max < min || max - min + 1 != count {
            return Err(format!(
                "SLURM_ARRAY_TASK_MIN={min}, MAX={max} and COUNT={count} disagree (an array with gaps, e.g. --array=1,3,5, cannot be a campaign)"
            ));
        }
    }
    if id < min || id - min >= count {
        return Err(format!(
            "SLURM_ARRAY_TASK_ID={id} is outside the array {min}..{}",
            min + count.saturating_sub(1)
        ));
    }
    Ok((id - min + 1, count))
}

/// The shard file name: `{shard}` in `pattern` replaced by the 1-based index, zero-padded to
/// the width of the count (so that `ls` lists the shards in order).
pub fn shard_path(pattern: &str, index: u64, count: u64) -> String {
    let w = count.to_string().len();
    pattern.replace("{shard}", &format!("{index:0w$}"))
}
