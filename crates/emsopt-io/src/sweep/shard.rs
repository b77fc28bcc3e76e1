//! Shards: `--shard K/N`, `auto` from the scheduler's environment (Slurm, Kubernetes).

/// `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> std::result::Result<(usize, usize), String> {
    shard_from(s, &|name| std::env::var(name).ok())
}

/// [`parse_shard`] with the environment given: `K/N`, or `auto` (a Slurm job array's
/// `SLURM_ARRAY_TASK_ID` within `SLURM_ARRAY_TASK_MIN`..`MAX`, `N` its
/// `SLURM_ARRAY_TASK_COUNT`), or `auto/N` (also a Kubernetes Indexed Job's 0-based
/// `JOB_COMPLETION_INDEX`, whose count the pod is not told).
pub fn shard_from(
    s: &str,
    env: &dyn Fn(&str) -> Option<String>,
) -> std::result::Result<(usize, usize), String> {
    let t = s.trim();
    if t == "auto" || t.starts_with("auto/") {
        let given = match t.strip_prefix("auto/") {
            Some(n) => Some(n.trim().parse::<usize>().ok().filter(|&n| n >= 1).ok_or_else(|| {
                format!("'{s}': expected auto or auto/N with N ≥ 1 the number of shards, e.g. auto/16")
            })?),
            None => None,
        };
        return shard_of_scheduler(s, given, env);
    }
    let bad = || {
        format!("'{s}': expected K/N with 1 ≤ K ≤ N, e.g. 3/8, or auto (a Slurm array task) or auto/N (a Kubernetes Indexed Job)")
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k >= 1 && k <= n {
        Ok((k, n))
    } else {
        Err(bad())
    }
}

/// The shard a scheduler's array index names (see [`shard_from`]).
pub(super) fn shard_of_scheduler(
    s: &str,
    given: Option<usize>,
    env: &dyn Fn(&str) -> Option<String>,
) -> std::result::Result<(usize, usize), String> {
    let num = |name: &str| -> std::result::Result<Option<usize>, String> {
        env(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("--shard {s}: {name} = '{v}' is not a whole number ≥ 0"))
            })
            .transpose()
    };
    if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let (min, max, count) = (
            num("SLURM_ARRAY_TASK_MIN")?,
            num("SLURM_ARRAY_TASK_MAX")?,
            num("SLURM_ARRAY_TASK_COUNT")?,
        );
        let (Some(min), Some(max), Some(count)) = (min, max, count) else {
            return Err(format!("--shard {s}: SLURM_ARRAY_TASK_ID = {id} but SLURM_ARRAY_TASK_MIN, _MAX or _COUNT is not set; run it as an array task (sbatch --array=1-N) or give --shard K/N"));
        };
        let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        if step != 1 || max < min || (max - min).checked_add(1) != Some(count) {
            return Err(format!("--shard {s}: the job array is not one contiguous range (min {min}, max {max}, step {step}, count {count}); submit --array={min}-{} so every shard runs, or give --shard K/N", min.saturating_add(count.max(1) - 1)));
        }
        if !(min..=max).contains(&id) {
            return Err(format!(
                "--shard {s}: SLURM_ARRAY_TASK_ID = {id} is outside {min}..{max}"
            ));
        }
        if let Some(n) = given.filter(|&n| n != count) {
            return Err(format!("--shard {s}: the job array has {count} tasks, not {n}; give --shard auto, or submit --array={min}-{}", min.saturating_add(n - 1)));
        }
        return Ok((id - min + 1, count));
    }
    if let Some(index) = num("JOB_COMPLETION_INDEX")? {
        let n = given.ok_or_else(|| format!("--shard {s}: JOB_COMPLETION_INDEX = {index} (a Kubernetes Indexed Job) names this shard but not how many there are: give --shard auto/N with N the Job's completions"))?;
        if index >= n {
            return Err(format!("--shard {s}: JOB_COMPLETION_INDEX = {index} is not below the {n} shards given; N must be the Job's completions"));
        }
        return Ok((index + 1, n));
    }
    Err(format!("--shard {s}: no scheduler's array index in the environment (SLURM_ARRAY_TASK_ID of a Slurm job array, JOB_COMPLETION_INDEX of a Kubernetes Indexed Job); outside a scheduler give --shard K/N"))
}
