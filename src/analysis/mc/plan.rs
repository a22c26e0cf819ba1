//! What a Monte Carlo run covers, settled before any case runs: the quantities reported and their
//! explicit thresholds, the per-case output columns, the case ids of a shard, and whether the
//! case table fits on a disk and the Latin hypercube in memory.

use crate::error::InputError;
use crate::kernel::CaseOutputs;
use crate::study::{topology, Study};

/// The quantities reported: each lading's slip to the car, each stacked lading's slip on the one
/// below, the peak coupler force, and anything with thresholds; explicit thresholds attached.
pub fn quantities(study: &Study, extra: &[(String, f64)]) -> Result<Vec<(String, Vec<f64>)>, InputError> {
    let outputs = output_names(study);
    let mut q: Vec<(String, Vec<f64>)> = Vec::new();
    for (j, l) in study.ladings.iter().enumerate() {
        q.push((format!("slip_lading_{}_m", j + 1), vec![]));
        if l.support >= study.n_cars() {
            q.push((format!("slip_on_support_{}_m", j + 1), vec![]));
        }
    }
    q.push(("peak_coupler_force_n".into(), vec![]));
    // The peak force of every lashing and blocking: what the restraint must carry.
    q.extend(outputs.iter().filter(|n| n.starts_with("peak_force_")).map(|n| (n.clone(), vec![])));
    let given = study.thresholds.iter().flat_map(|(n, v)| v.iter().map(move |x| (n.clone(), *x, true)));
    let cli = extra.iter().map(|(n, x)| (n.clone(), *x, false));
    for (name, value, in_file) in given.chain(cli) {
        if !outputs.contains(&name) {
            let (file, key) = if in_file {
                (study.file.clone(), format!("thresholds.{name}"))
            } else {
                ("--threshold".into(), name.clone())
            };
            return Err(InputError::Unknown {
                file,
                key,
                hint: format!(" (a threshold names a per-case output: {})", outputs.join(", ")),
            });
        }
        match q.iter_mut().find(|(n, _)| *n == name) {
            Some((_, v)) => v.push(value),
            None => q.push((name, vec![value])),
        }
    }
    for (_, v) in &mut q {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    Ok(q)
}

/// The per-case output columns of `study`.
pub fn output_names(study: &Study) -> Vec<String> {
    CaseOutputs::column_names(&topology(study))
}

/// Case ids `[first, end)` of shard `k` of `m` (1-based) of a run of `n` cases.
pub fn shard_range(n: u64, shard: Option<(usize, usize)>) -> (u64, u64) {
    match shard {
        Some((k, m)) => {
            let part = |k: u64| ((k as u128 * n as u128) / m as u128) as u64;
            (part(k as u64 - 1), part(k as u64))
        }
        None => (0, n),
    }
}

/// Disk one run may fill with its case table (bytes, before compression): the checkpoint chunks
/// and `cases.parquet`. Beyond it, ask for shards.
pub const CASE_TABLE_DISK_BYTES: u64 = 1 << 40;
/// Memory the Latin hypercube permutations may take (bytes): they span the whole run.
pub const LHS_BYTES: u64 = 8 << 30;

/// Refuses a run whose case table would not fit on a machine's disk, or whose Latin hypercube
/// would not fit in memory.
pub fn check_size(study: &Study, cases: u64, samples: usize) -> Result<(), InputError> {
    let per_case = 8 * (output_names(study).len() + study.random.len() + 2) as u64 + 32;
    let refuse = |reason: String| -> Result<(), InputError> {
        Err(InputError::BadArgument { arg: format!("--samples {samples}"), reason })
    };
    if cases.checked_mul(2 * per_case).is_none_or(|b| b > CASE_TABLE_DISK_BYTES) {
        return refuse(format!(
            "{cases} cases of about {per_case} bytes each, in the checkpoint and in cases.parquet, are more than the {} TiB one run may write; split the run with --shard K/M",
            CASE_TABLE_DISK_BYTES >> 40
        ));
    }
    let lhs = (samples as u64).checked_mul(4 * study.random.len() as u64);
    if study.sampling.latin_hypercube && !lhs.is_some_and(|b| b <= LHS_BYTES && samples <= u32::MAX as usize) {
        return refuse(format!(
            "a Latin hypercube of {samples} cases holds a permutation of every case id per input, more than the {} GiB it may take; use random sampling with --shard K/M",
            LHS_BYTES >> 30
        ));
    }
    Ok(())
}
