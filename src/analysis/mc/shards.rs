//! The merge of a run's shards: every shard's `run.json` checked against the first's, each of
//! `1..=M` there once, each shard's `cases.parquet` the file its `run.json` was written with and
//! holding exactly its range of case ids; then the second pass over all of them, which gives the
//! unsharded run's files.

use super::case_stream::CaseChunks;
use super::checkpoint;
use super::extent::Extent;
use super::facts::{McRun, RunFacts};
use super::plan::shard_range;
use crate::error::{Error, InputError, Result};
use crate::io::table::ParquetGroups;
use crate::io::Table;
use std::path::Path;

/// The first fact in which shard `f` differs from shard `first` of the same run, if any.
fn differs(f: &RunFacts, first: &RunFacts) -> Option<&'static str> {
    let checks: [(&'static str, bool); 13] = [
        ("engine build (rerun the shard with the same build as the others)", f.build_id == first.build_id),
        (
            "model digest (the resolved study: parameters, distributions, --set values, curve file, solver settings)",
            f.model_digest == first.model_digest,
        ),
        ("seed", f.seed == first.seed),
        ("--samples", f.samples == first.samples),
        ("sampling method", f.sampling == first.sampling),
        ("random inputs", f.random_inputs == first.random_inputs),
        ("rank correlations", f.correlations == first.correlations),
        ("confidence level", f.level == first.level),
        ("quantities and thresholds", f.quantities == first.quantities),
        ("step size", f.step_s == first.step_s),
        ("friction switching speed", f.friction_switching_speed_m_s == first.friction_switching_speed_m_s),
        ("shard count", f.shard.map(|s| s.1) == first.shard.map(|s| s.1)),
        ("design", f.design == first.design),
    ];
    checks.into_iter().find_map(checkpoint::first_difference)
}

/// Checks shard `d`'s cases against its `run.json` as it reads them into `extent`: the file is
/// the one that run wrote (digest), and it holds exactly the case ids of the shard's range, once
/// each, in order, with the columns of `template`.
fn shard_cases(d: &Path, f: &RunFacts, template: &Table, extent: &mut Extent) -> Result<std::path::PathBuf> {
    let bad = |reason: String| -> Error { InputError::BadShard { shard: d.display().to_string(), reason }.into() };
    let path = d.join("cases.parquet");
    crate::limits::check_input_file(&path, u64::MAX)
        .map_err(|problem| InputError::File { file: path.display().to_string(), problem })?;
    let digest = crate::digest::digest_file(&path).map_err(|source| Error::Io { path: path.clone(), source })?;
    if digest != f.cases_digest {
        return Err(bad("cases.parquet is not the file this shard's run.json was written with (another shard's, another run's, or altered)".into()));
    }
    let (k, m) = f.shard.expect("checked to be a shard");
    let (first, end) = shard_range(f.samples as u64, Some((k, m)));
    if f.case_range != (first, end) {
        return Err(bad(format!(
            "run.json gives case ids {:?}, shard {k}/{m} of {} cases is [{first}, {end})",
            f.case_range, f.samples
        )));
    }
    let groups = ParquetGroups::open(&path, u64::MAX)?;
    if groups.template().names != template.names {
        return Err(bad("cases.parquet has other columns than the first shard's".into()));
    }
    let spec = f.design.as_ref().ok_or_else(|| bad("run.json holds no design (written by an older build)".into()))?;
    let design = spec.design(f.seed, f.samples).map_err(|e| bad(format!("run.json's design: {e}")))?;
    let mut want = first;
    let wrong = |rows: u64| bad(format!("cases.parquet does not hold case ids {first}..{end} once each ({rows} rows)"));
    groups.for_each(|t| {
        let ids = t.f64_column("case_id").unwrap_or_default();
        if ids.iter().zip(want..).any(|(&i, w)| i != w as f64) || want + ids.len() as u64 > end {
            return Err(wrong(groups.rows()));
        }
        want += ids.len() as u64;
        super::provenance::check_inputs(&t, &design)
            .map_err(|what| bad(format!("cases.parquet does not hold the cases run.json claims: {what}")))?;
        extent.add(&t);
        Ok(())
    })?;
    if want != end {
        return Err(wrong(groups.rows()));
    }
    Ok(path)
}

/// Combines the shard folders of one run into the outputs of the unsharded run. Every shard must
/// come from the same resolved study and options, each of `1..=M` must be there once, and each
/// shard's cases must be the ones its `run.json` describes.
pub fn merge(dirs: &[&Path]) -> Result<McRun> {
    let name = |d: &Path| d.display().to_string();
    let mut shards: Vec<(RunFacts, &Path)> = Vec::new();
    for &d in dirs {
        let path = d.join("run.json");
        let text = crate::limits::read_text(&path, crate::limits::TEXT_FILE_MAX_BYTES)
            .map_err(|problem| InputError::File { file: path.display().to_string(), problem })?;
        let facts: RunFacts = serde_json::from_str(&text)
            .map_err(|e| InputError::BadShard { shard: name(d), reason: format!("run.json: {e}") })?;
        if facts.shard.is_none() {
            return Err(
                InputError::BadShard { shard: name(d), reason: "not a shard (run without --shard)".into() }.into()
            );
        }
        shards.push((facts, d));
    }
    let Some((first, first_dir)) = shards.first().cloned() else {
        return Err(InputError::BadArgument { arg: "merge".into(), reason: "no shard folders given".into() }.into());
    };
    for (f, d) in &shards {
        if let Some(what) = differs(f, &first) {
            return Err(InputError::ShardMismatch { shard: name(d), what, first: name(first_dir) }.into());
        }
    }
    crate::analysis::build_check::same_build_as_shards(&first.build_id, &name(first_dir))?;
    let m = first.shard.map_or(0, |s| s.1);
    shards.sort_by_key(|(f, _)| f.shard.map(|s| s.0));
    let ks: Vec<usize> = shards.iter().filter_map(|(f, _)| f.shard.map(|s| s.0)).collect();
    if ks != (1..=m).collect::<Vec<_>>() {
        let missing: Vec<usize> = (1..=m).filter(|k| !ks.contains(k)).collect();
        return Err(InputError::BadArgument {
            arg: "merge".into(),
            reason: format!("shards {ks:?} given, need each of 1..={m} exactly once (missing: {missing:?})"),
        }
        .into());
    }
    let template = ParquetGroups::open(&shards[0].1.join("cases.parquet"), u64::MAX)?.template();
    let inputs: Vec<String> = first.random_inputs.iter().map(|(n, _)| n.clone()).collect();
    let mut extent = Extent::new(&first.quantities, &inputs);
    let mut cases = CaseChunks::new(template.clone());
    for (f, d) in &shards {
        cases.push_file(shard_cases(d, f, &template, &mut extent)?);
    }
    let facts = RunFacts {
        shard: None,
        case_range: (0, first.samples as u64),
        wall_time_s: shards.iter().map(|(f, _)| f.wall_time_s).sum(),
        case_steps: shards.iter().map(|(f, _)| f.case_steps).sum(),
        cases_digest: String::new(),
        ..first
    };
    McRun::from_cases(facts, cases, extent)
}
