//! Runs that survive being killed: a Monte Carlo run writes each finished chunk of cases into a
//! checkpoint folder beside its output folder (`.<out>.railimpact-partial/`, marked as the tool's
//! like an output folder, [`crate::io::output_dir`]), and a run started again with the same
//! arguments reads the chunks it finds instead of computing them again.
//!
//! - `args.json` holds what decides the cases (the study's model digest, seed, samples, shard,
//!   sampling, level, thresholds, target CoV); a run with other arguments is refused, naming what
//!   differs, and nothing is overwritten.
//! - `args.json` also holds the engine's build identity ([`crate::build_id`]): a partial run
//!   left by other code is refused, since its cases would not be the ones this build computes.
//! - A chunk is `chunk-<first case id>.parquet`, written atomically (a temporary name, then a
//!   rename), so a file under that name is always complete; a chunk cut short by a kill is
//!   simply absent and is computed again. Beside it, `chunk-<first case id>.json` (written after
//!   the chunk) records everything that makes the chunk's bytes: the build, the study digest,
//!   the seed, the sample count, the sampling, the shard and the case range, the digest of the
//!   chunk's bytes, and a digest over the record itself. A chunk without its record was cut short
//!   between the two writes and is computed again; a chunk whose bytes or record differ from
//!   each other or from this run (a flipped bit, an edited value, a truncated file, a chunk of
//!   another seed copied in, an `args.json` edited to another seed) is refused, naming the file
//!   and the field: the run stops with nothing written, and removing the folder starts it
//!   afresh. Last, the inputs of three of the chunk's cases are drawn again from this run's seed
//!   and design and compared ([`super::provenance`]), so a chunk of another seed is refused
//!   however its record reads.
//! - The chunks hold exactly the rows the uninterrupted run computes, and the final files are
//!   made from them in the same way, so they are byte-identical to those of a run never
//!   interrupted.
//! - The folder is removed once the run's outputs are in place.

use crate::error::{Error, InputError, Result};
use crate::io::output::write_atomic_uncounted;
use crate::io::table::{read_parquet, to_parquet};
use crate::io::Table;
use crate::sampling::design::Design;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a resumed run must share with the run that wrote the checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunArgs {
    /// The build that computed the chunks ([`crate::build_id::build_id`]).
    #[serde(default)]
    pub build_id: String,
    pub model_digest: String,
    pub seed: u64,
    pub samples: usize,
    pub shard: Option<(usize, usize)>,
    pub sampling: String,
    pub level: f64,
    pub quantities: Vec<(String, Vec<f64>)>,
    pub target_cov: Option<f64>,
}

impl RunArgs {
    /// The first field in which `self` differs from `other`.
    fn differs(&self, other: &RunArgs) -> Option<&'static str> {
        [
            ("engine build (the code was changed or rebuilt since)", self.build_id == other.build_id),
            (
                "study (model digest: parameters, distributions, --set values, curve file, solver settings)",
                self.model_digest == other.model_digest,
            ),
            ("--seed", self.seed == other.seed),
            ("--samples", self.samples == other.samples),
            ("--shard", self.shard == other.shard),
            ("sampling method", self.sampling == other.sampling),
            ("--level", self.level == other.level),
            ("quantities and thresholds", self.quantities == other.quantities),
            ("--target-cov", self.target_cov == other.target_cov),
        ]
        .into_iter()
        .find_map(first_difference)
    }
}

/// What `chunk-<first case id>.json` records of its chunk: everything that makes its bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ChunkRecord {
    first_id: u64,
    rows: u64,
    /// [`crate::digest::digest`] of the chunk file's bytes.
    bytes_digest: String,
    build_id: String,
    model_digest: String,
    seed: u64,
    samples: usize,
    sampling: String,
    shard: Option<(usize, usize)>,
    /// [`crate::digest::digest`] of the record's other fields ([`ChunkRecord::body_digest`]).
    record_digest: String,
}

impl ChunkRecord {
    /// The digest of every field but `record_digest`.
    fn body_digest(&self) -> String {
        let body = ChunkRecord { record_digest: String::new(), ..self.clone() };
        crate::digest::digest(serde_json::to_string(&body).expect("record serialises").as_bytes())
    }

    /// The first field in which the record differs from run `args`'s chunk at `first_id` of
    /// `rows` cases, with the two values.
    fn differs(&self, args: &RunArgs, first_id: u64, rows: u64) -> Option<(&'static str, String, String)> {
        let show = |v: &dyn std::fmt::Debug| format!("{v:?}").trim_matches('"').to_string();
        let pair = |a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| (show(a), show(b));
        let fields: [(&'static str, bool, (String, String)); 8] = [
            ("record_digest", self.record_digest == self.body_digest(), pair(&self.record_digest, &self.body_digest())),
            ("build_id", self.build_id == args.build_id, pair(&self.build_id, &args.build_id)),
            ("model_digest", self.model_digest == args.model_digest, pair(&self.model_digest, &args.model_digest)),
            ("seed", self.seed == args.seed, pair(&self.seed, &args.seed)),
            ("samples", self.samples == args.samples, pair(&self.samples, &args.samples)),
            ("sampling", self.sampling == args.sampling, pair(&self.sampling, &args.sampling)),
            ("shard", self.shard == args.shard, pair(&self.shard, &args.shard)),
            (
                "case range",
                (self.first_id, self.rows) == (first_id, rows),
                pair(&(self.first_id..self.first_id + self.rows), &(first_id..first_id + rows)),
            ),
        ];
        fields.into_iter().find(|(_, same, _)| !same).map(|(name, _, (a, b))| (name, a, b))
    }
}

/// For `find_map` over `(what, same)` checks: the name of a check that failed.
pub fn first_difference((what, same): (&'static str, bool)) -> Option<&'static str> {
    (!same).then_some(what)
}

/// A run's checkpoint folder.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    dir: PathBuf,
    /// The run's arguments (its build and study digest are checked against each chunk's record).
    args: RunArgs,
    /// Chunks written by this process (for the test hook).
    written: std::cell::Cell<usize>,
}

/// The checkpoint folder of output folder `out`: `.<name>.railimpact-partial` beside it (`out`
/// resolved first, so that `--out .` has a name and a parent).
pub fn folder_for(out: &Path) -> Result<PathBuf> {
    crate::io::output_dir::beside_output(out, "partial")
}

impl Checkpoint {
    /// Opens (or starts) the checkpoint in `dir` for a run with `args`; refuses one left by a run
    /// with other arguments, and a folder of that name the tool did not make.
    pub fn open(dir: &Path, args: &RunArgs) -> Result<Checkpoint> {
        let io = |source| Error::Io { path: dir.to_path_buf(), source };
        let file = dir.join("args.json");
        let marked = dir.join(crate::io::output_dir::MARKER).is_file();
        if dir.exists() && !marked {
            return Err(Error::OutputPath {
                path: dir.to_path_buf(),
                problem: crate::error::OutputProblem::InTheWay { path: dir.to_path_buf() },
            });
        }
        if file.exists() {
            let text = crate::limits::read_text(&file, crate::limits::TEXT_FILE_MAX_BYTES)
                .map_err(|problem| InputError::File { file: file.display().to_string(), problem })?;
            let theirs: RunArgs = serde_json::from_str(&text).map_err(|e| InputError::BadShard {
                shard: dir.display().to_string(),
                reason: format!("args.json: {e}"),
            })?;
            if let Some(what) = args.differs(&theirs) {
                return Err(InputError::BadShard {
                    shard: dir.display().to_string(),
                    reason: format!(
                        "holds a partial run whose {what} differs from this one: run with the same arguments and the same build to resume it, or remove the folder to start afresh"
                    ),
                }
                .into());
            }
        } else {
            std::fs::create_dir_all(dir).map_err(io)?;
            crate::io::output_dir::mark_new(dir).map_err(io)?;
            let json = serde_json::to_string_pretty(args).expect("arguments serialise");
            write_atomic_uncounted(&file, json.as_bytes())?;
        }
        Ok(Checkpoint { dir: dir.to_path_buf(), args: args.clone(), written: std::cell::Cell::new(0) })
    }

    /// The file of the chunk starting at case `first_id`.
    pub fn chunk_path(&self, first_id: u64) -> PathBuf {
        self.dir.join(format!("chunk-{first_id:020}.parquet"))
    }

    /// The record beside the chunk starting at case `first_id`.
    fn record_path(&self, first_id: u64) -> PathBuf {
        self.dir.join(format!("chunk-{first_id:020}.json"))
    }

    /// The chunk starting at case `first_id`, if a previous run finished it (its file and its
    /// record both there), after checking it against its record and this run: `rows` cases, the
    /// bytes its record's digest was taken of, computed by this build for this study, seed and
    /// shard, and holding the inputs `design` draws for three of its cases.
    pub fn load(&self, first_id: u64, rows: u64, design: &Design) -> Result<Option<Table>> {
        let (p, r) = (self.chunk_path(first_id), self.record_path(first_id));
        if !p.is_file() || !r.is_file() {
            return Ok(None);
        }
        let refuse = |what: String| -> Error {
            InputError::BadShard {
                shard: p.display().to_string(),
                reason: format!(
                    "checkpoint chunk refused: {what}; nothing was written: remove {} to start the run afresh",
                    self.dir.display()
                ),
            }
            .into()
        };
        let text = crate::limits::read_text(&r, crate::limits::TEXT_FILE_MAX_BYTES)
            .map_err(|problem| InputError::File { file: r.display().to_string(), problem })?;
        let record: ChunkRecord = serde_json::from_str(&text)
            .map_err(|e| refuse(format!("its record {} is unreadable ({e})", r.display())))?;
        if let Some((field, theirs, ours)) = record.differs(&self.args, first_id, rows) {
            let what = match field {
                "record_digest" => {
                    format!("its record {} was altered (record_digest {theirs}, its fields give {ours})", r.display())
                }
                "build_id" => format!("it was computed by engine build {theirs}, this is build {ours} (build_id)"),
                "model_digest" => {
                    format!("it was computed for study digest {theirs}, this run's is {ours} (model_digest)")
                }
                _ => format!("its record's {field} is {theirs}, this run's is {ours}"),
            };
            return Err(refuse(what));
        }
        let digest = crate::digest::digest_file(&p).map_err(|source| Error::Io { path: p.clone(), source })?;
        if digest != record.bytes_digest {
            return Err(refuse(format!(
                "its bytes (digest {digest}) are not those its record was written with ({}): altered, truncated or damaged",
                record.bytes_digest
            )));
        }
        let table = read_parquet(&p).map_err(|e| refuse(format!("unreadable ({e})")))?;
        if table.rows() as u64 != rows {
            return Err(refuse(format!("it holds {} cases, {rows} expected", table.rows())));
        }
        super::provenance::check_inputs(&table, design).map_err(refuse)?;
        Ok(Some(table))
    }

    /// Stores a finished chunk. The test hook `RAILIMPACT_TEST_ABORT_AFTER_CHUNKS=k` aborts the
    /// process right after its k-th chunk, as a kill would.
    pub fn store(&self, first_id: u64, chunk: &Table) -> Result<()> {
        let path = self.chunk_path(first_id);
        let bytes = to_parquet(chunk).map_err(|source| Error::Parquet { path: path.clone(), source })?;
        write_atomic_uncounted(&path, &bytes)?;
        let mut record = ChunkRecord {
            first_id,
            rows: chunk.rows() as u64,
            bytes_digest: crate::digest::digest(&bytes),
            build_id: self.args.build_id.clone(),
            model_digest: self.args.model_digest.clone(),
            seed: self.args.seed,
            samples: self.args.samples,
            sampling: self.args.sampling.clone(),
            shard: self.args.shard,
            record_digest: String::new(),
        };
        record.record_digest = record.body_digest();
        let json = serde_json::to_string_pretty(&record).expect("record serialises");
        write_atomic_uncounted(&self.record_path(first_id), json.as_bytes())?;
        self.written.set(self.written.get() + 1);
        if std::env::var("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS").ok().and_then(|v| v.parse().ok())
            == Some(self.written.get())
        {
            std::process::abort();
        }
        Ok(())
    }
}

/// Removes checkpoint folder `dir` once the run's outputs are in place (nothing if absent; a
/// folder of that name without the tool's marker is refused, not removed).
pub fn remove(dir: &Path) -> Result<()> {
    crate::io::output_dir::remove_marked(dir, dir)
}
