//! A sweep's folder: `sweep.json` (what was run), `episodes.journal.csv` (records appended as
//! they finish, so an interrupted sweep resumes where it stopped), and, once complete,
//! `episodes.csv`, `aggregate.json` and `aggregate.md`, all written atomically.

use std::collections::HashSet;
use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use wmr_sim::output::write_atomic;

use crate::aggregate::{aggregate, markdown, LawAggregate};
use crate::run::{record_line, Plan, Record};

/// What a finished sweep produced.
pub struct SweepOutput {
    /// All records, sorted by (episode, law).
    pub records: Vec<Record>,
    /// The columns of the records.
    pub header: Vec<String>,
    /// Per-law aggregates.
    pub aggregates: Vec<LawAggregate>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Records that were already done (resumed) and not rerun.
    pub resumed: usize,
}

/// An error of a sweep folder, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
    /// The folder or the shards are inconsistent.
    #[error("{0}")]
    Inconsistent(String),
    /// A merge lacks shards that have not started, not finished, or were not given.
    #[error("{}", incomplete_message(.0))]
    Incomplete(Vec<MissingShard>),
}

/// A shard that a merge needs and cannot use yet: rerun it with `wmr sweep FILE --shard
/// INDEX/COUNT --out DIR` (it resumes from whatever it finished) and merge again.
#[derive(Clone, Debug, PartialEq)]
pub struct MissingShard {
    /// `I` of `--shard I/N`.
    pub index: u64,
    /// `N` of `--shard I/N`.
    pub count: u64,
    /// Its folder: as given to the merge, or, for a shard not given, beside the others.
    pub dir: PathBuf,
    /// What is wrong with it, e.g. `not finished (12 of 50 results)`.
    pub why: String,
}

fn incomplete_message(missing: &[MissingShard]) -> String {
    let list: Vec<String> =
        missing.iter().map(|m| format!("shard {}/{} ({}: {})", m.index, m.count, m.dir.display(), m.why)).collect();
    format!(
        "the sweep is incomplete, {} shard{} missing: {}",
        missing.len(),
        if missing.len() == 1 { "" } else { "s" },
        list.join(", ")
    )
}

/// The folder name of shard `I` of `N`, `shard-I-of-N`: where `wmr sweep --shard I/N` writes by
/// default and where the merge looks for a shard it was not given (`index` may be a shell
/// variable such as `$i` in a job script).
pub fn shard_dir_name(index: impl std::fmt::Display, count: u64) -> String {
    format!("shard-{index}-of-{count}")
}

/// `(I, N)` of a folder named by [`shard_dir_name`].
fn shard_of_dir_name(dir: &Path) -> Option<(u64, u64)> {
    let name = dir.file_name()?.to_str()?.strip_prefix("shard-")?;
    let (i, n) = name.split_once("-of-")?;
    let (i, n) = (i.parse().ok()?, n.parse().ok()?);
    (i < n).then_some((i, n))
}

/// `(I, N)` of a manifest's `shard` field (`"I/N"`; `None` for a whole sweep).
fn shard_of_manifest(m: &serde_json::Value) -> Option<(u64, u64)> {
    let (i, n) = m["shard"].as_str()?.split_once('/')?;
    Some((i.parse().ok()?, n.parse().ok()?))
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> SweepError + '_ {
    move |source| SweepError::Io { path: path.to_path_buf(), source }
}

/// FNV-1a of a text, as hex: identifies the base scenario in the manifest.
fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The manifest of a plan: everything that determines its records.
pub fn manifest(plan: &Plan, shard: Option<(u64, u64)>) -> serde_json::Value {
    serde_json::json!({
        "spec": serde_json::to_value(&plan.spec).unwrap_or_default(),
        "base": plan.base_origin,
        "base_fingerprint": fingerprint(&plan.base_text),
        "laws": plan.laws,
        "header": plan.header(),
        "shard": shard.map(|(i, n)| format!("{i}/{n}")),
        "wmr_version": env!("CARGO_PKG_VERSION"),
    })
}

/// Parse CSV records (no header) written by [`record_line`]; an incomplete last line (an
/// interrupted write) is dropped. Returns the records and the byte length of the complete part.
pub fn parse_records(text: &str, plan: &Plan) -> Result<(Vec<Record>, usize), String> {
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(&text.as_bytes()[..complete]);
    let width = plan.header().len();
    let mut out = Vec::new();
    for (n, row) in rdr.records().enumerate() {
        let row = row.map_err(|e| format!("record {}: {e}", n + 1))?;
        let fields: Vec<String> = row.iter().map(String::from).collect();
        if fields.len() != width {
            return Err(format!("record {} has {} fields, expected {width}", n + 1, fields.len()));
        }
        let episode = fields[0].parse().map_err(|_| format!("record {}: bad episode `{}`", n + 1, fields[0]))?;
        let law_index = plan
            .laws
            .iter()
            .position(|l| *l == fields[1])
            .ok_or_else(|| format!("record {}: unknown law `{}`", n + 1, fields[1]))?;
        out.push(Record { episode, law_index, fields });
    }
    Ok((out, complete))
}

/// Write `episodes.csv`, `aggregate.json`, `aggregate.md` from sorted records.
pub fn finalize(dir: &Path, plan: &Plan, records: &[Record]) -> Result<(Vec<LawAggregate>, Vec<PathBuf>), SweepError> {
    let header = plan.header();
    let mut csv = header.iter().map(|h| crate::run::csv_field(h)).collect::<Vec<_>>().join(",");
    csv.push('\n');
    for r in records {
        csv.push_str(&record_line(r));
    }
    let episodes = dir.join("episodes.csv");
    write_atomic(&episodes, csv.as_bytes()).map_err(io_err(&episodes))?;
    let aggs = aggregate(&header, records, &plan.laws);
    let json = dir.join("aggregate.json");
    let mut text = serde_json::to_string_pretty(
        &serde_json::json!({ "base": plan.base_origin, "episodes": plan.spec.episodes, "laws": aggs }),
    )
    .unwrap_or_default();
    text.push('\n');
    write_atomic(&json, text.as_bytes()).map_err(io_err(&json))?;
    let md = dir.join("aggregate.md");
    write_atomic(
        &md,
        markdown(&format!("wmr sweep: {} ({} episodes)", plan.base_origin, plan.spec.episodes), &aggs).as_bytes(),
    )
    .map_err(io_err(&md))?;
    Ok((aggs, vec![episodes, json, md]))
}

/// Run a plan into `dir`, resuming from what the folder already holds.
pub fn run_dir(
    plan: &Plan,
    dir: &Path,
    progress: &(dyn Fn() + Sync),
    on_start: &dyn Fn(usize, usize),
) -> Result<SweepOutput, SweepError> {
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let man_path = dir.join("sweep.json");
    let man = manifest(plan, plan.shard);
    if let Ok(old) = fs::read_to_string(&man_path) {
        let old: serde_json::Value = serde_json::from_str(&old).unwrap_or_default();
        if old != man {
            return Err(SweepError::Inconsistent(format!(
                "{} holds the results of a different sweep (its sweep.json differs); choose another --out or delete the folder",
                dir.display()
            )));
        }
    } else {
        let mut t = serde_json::to_string_pretty(&man).unwrap_or_default();
        t.push('\n');
        write_atomic(&man_path, t.as_bytes()).map_err(io_err(&man_path))?;
    }
    let journal_path = dir.join("episodes.journal.csv");
    let episodes_path = dir.join("episodes.csv");
    let mut existing = Vec::new();
    if let Ok(text) = fs::read_to_string(&episodes_path) {
        let body = text.split_once('\n').map_or("", |(_, b)| b);
        existing = parse_records(body, plan)
            .map_err(|m| SweepError::Inconsistent(format!("{}: {m}", episodes_path.display())))?
            .0;
    } else if let Ok(text) = fs::read_to_string(&journal_path) {
        let (recs, complete) = parse_records(&text, plan)
            .map_err(|m| SweepError::Inconsistent(format!("{}: {m}", journal_path.display())))?;
        existing = recs;
        if complete < text.len() {
            // drop the partial line left by an interruption
            let f = OpenOptions::new().write(true).open(&journal_path).map_err(io_err(&journal_path))?;
            f.set_len(complete as u64).map_err(io_err(&journal_path))?;
        }
    }
    let wanted: HashSet<(u64, usize)> =
        plan.episodes().into_iter().flat_map(|e| (0..plan.laws.len()).map(move |l| (e, l))).collect();
    existing.retain(|r| wanted.contains(&(r.episode, r.law_index)));
    existing.sort_by_key(|r| (r.episode, r.law_index));
    existing.dedup_by_key(|r| (r.episode, r.law_index));
    let done: HashSet<(u64, usize)> = existing.iter().map(|r| (r.episode, r.law_index)).collect();
    on_start(done.len(), wanted.len());
    let journal = OpenOptions::new().create(true).append(true).open(&journal_path).map_err(io_err(&journal_path))?;
    let journal: Mutex<Box<dyn Write + Send>> = Mutex::new(Box::new(journal));
    let new = plan.run(&done, Some(&journal), progress).map_err(io_err(&journal_path))?;
    drop(journal);
    let resumed = existing.len();
    let mut records = existing;
    records.extend(new);
    records.sort_by_key(|r| (r.episode, r.law_index));
    let (aggregates, mut files) = finalize(dir, plan, &records)?;
    fs::remove_file(&journal_path).ok();
    files.insert(0, man_path);
    Ok(SweepOutput { records, header: plan.header(), aggregates, files, resumed })
}

/// Merge the folders of the shards of one sweep into `out`, giving the files a single run
/// would have written.
pub fn merge(plan: &Plan, dirs: &[PathBuf], out: &Path) -> Result<SweepOutput, SweepError> {
    let mut records = Vec::new();
    let base = manifest(plan, None);
    // shards that cannot be used yet are collected, so that one message names all of them
    let mut missing = Vec::new();
    // (I, N) of every shard given, finished or not; None for a folder of a whole sweep
    let mut given = Vec::new();
    for d in dirs {
        let mp = d.join("sweep.json");
        let text = match fs::read_to_string(&mp) {
            Ok(t) => t,
            Err(e) => match (e.kind(), shard_of_dir_name(d)) {
                // a task that never started (cancelled while pending) leaves no folder or an empty one
                (io::ErrorKind::NotFound, Some((index, count))) => {
                    missing.push(MissingShard { index, count, dir: d.clone(), why: "not started".into() });
                    given.push(Some((index, count)));
                    continue;
                }
                _ => return Err(SweepError::Io { path: mp, source: e }),
            },
        };
        let mut m: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| SweepError::Inconsistent(format!("{}: {e}", mp.display())))?;
        let shard = shard_of_manifest(&m);
        m["shard"] = serde_json::Value::Null;
        if m != base {
            return Err(SweepError::Inconsistent(format!("{} is a shard of a different sweep", d.display())));
        }
        given.push(shard);
        let ep = d.join("episodes.csv");
        let text = match fs::read_to_string(&ep) {
            Ok(t) => t,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let done = fs::read_to_string(d.join("episodes.journal.csv")).map_or(0, |t| t.matches('\n').count());
                let (index, count) = shard.unwrap_or((0, 1));
                let wanted = (plan.spec.episodes + count - 1 - index) / count * plan.laws.len() as u64;
                let why = format!("not finished ({done} of {wanted} results)");
                missing.push(MissingShard { index, count, dir: d.clone(), why });
                continue;
            }
            Err(e) => return Err(SweepError::Io { path: ep.clone(), source: e }),
        };
        let body = text.split_once('\n').map_or("", |(_, b)| b);
        records.extend(
            parse_records(body, plan).map_err(|m| SweepError::Inconsistent(format!("{}: {m}", ep.display())))?.0,
        );
    }
    // shards of one split that were not given at all: named, with the folder beside the others
    if let [Some((_, n)), ..] = given[..] {
        if given.iter().all(|g| matches!(g, Some((_, c)) if *c == n)) {
            let beside = dirs[0].parent().unwrap_or(Path::new("."));
            for index in (0..n).filter(|i| !given.iter().any(|g| matches!(g, Some((j, _)) if j == i))) {
                let dir = beside.join(shard_dir_name(index, n));
                missing.push(MissingShard { index, count: n, dir, why: "not given".into() });
            }
        }
    }
    if !missing.is_empty() {
        missing.sort_by_key(|m| (m.count, m.index));
        return Err(SweepError::Incomplete(missing));
    }
    records.sort_by_key(|r| (r.episode, r.law_index));
    let before = records.len();
    records.dedup_by_key(|r| (r.episode, r.law_index));
    if records.len() != before {
        return Err(SweepError::Inconsistent("the shards overlap: an episode appears in more than one".into()));
    }
    let expected = plan.spec.episodes as usize * plan.laws.len();
    if records.len() != expected {
        return Err(SweepError::Inconsistent(format!(
            "the shards hold {} of the {expected} (episode, law) results; a shard is missing",
            records.len()
        )));
    }
    fs::create_dir_all(out).map_err(io_err(out))?;
    let man_path = out.join("sweep.json");
    let mut t = serde_json::to_string_pretty(&base).unwrap_or_default();
    t.push('\n');
    write_atomic(&man_path, t.as_bytes()).map_err(io_err(&man_path))?;
    let (aggregates, mut files) = finalize(out, plan, &records)?;
    files.insert(0, man_path);
    Ok(SweepOutput { records, header: plan.header(), aggregates, files, resumed: 0 })
}
