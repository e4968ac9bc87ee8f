//! `wmr sweep FILE --slurm TASKS [--submit]`: a sweep as a Slurm array job (one task per shard,
//! `wmr sweep FILE --shard I/TASKS`) and a merge job (`wmr merge`) that runs once every task has
//! ended and writes into the output folder what a single-machine sweep would have written; and
//! the commands that complete a sweep whose merge found shards missing.
//!
//! The folder `DIR` (`--out`, default `out/sweep-<stem>`) gets:
//! - `slurm/array.sh`, `slurm/merge.sh`: the two job scripts, with absolute paths to the sweep
//!   file, to `DIR` and to the `wmr` binary (the one that wrote them, or `--wmr PATH`);
//! - `slurm/shard-I-job-J.out`, `slurm/merge-job-J.out`: the jobs' logs;
//! - `shards/shard-I-of-N/`: each task's shard (resumable, as any sweep folder);
//! - `episodes.csv`, `aggregate.*`, `report.html`, `sweep.json`: the merged result.
//!
//! The merge job depends on the array with `afterany`, not `afterok`: it runs whether the tasks
//! succeeded or not, so that a failed or cancelled task ends in a failed merge whose log names
//! the missing shards and the commands to rerun them, on every cluster (with `afterok` it would
//! stay pending forever unless the cluster sets `DependencyParameters=kill_invalid_depend`, and
//! then vanish without a word). The merge itself is [`wmr_sweep::output::merge`], the one rule
//! that decides whether a sweep is complete.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use wmr_sim::output::write_atomic;
use wmr_sweep::output::{shard_dir_name, MissingShard, SweepError};

use crate::fail::Fail;

/// The options of `wmr sweep` that run it on Slurm.
#[derive(Debug, Clone, clap::Args)]
pub struct SlurmArgs {
    /// Write a Slurm array job of TASKS shards (each task with --threads CPUs, default 1) and a
    /// merge job into the output folder (slurm/array.sh, slurm/merge.sh), and print the sbatch
    /// line that submits them (docs/many-runs.md).
    #[arg(long, value_name = "TASKS", conflicts_with = "shard")]
    pub slurm: Option<u64>,
    /// With --slurm: submit both jobs with sbatch and print their ids and how to watch them.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: the partition both jobs run in (sbatch --partition).
    #[arg(long, value_name = "P", requires = "slurm")]
    pub partition: Option<String>,
    /// With --slurm: the time limit of each task and of the merge (sbatch --time, e.g. 01:00:00).
    #[arg(long, value_name = "T", requires = "slurm")]
    pub time: Option<String>,
    /// With --slurm: the wmr binary the jobs run (default: this one); it must be reachable from
    /// the compute nodes.
    #[arg(long, value_name = "PATH", requires = "slurm")]
    pub wmr: Option<PathBuf>,
}

/// Quote a word for a POSIX shell (unchanged when it needs no quoting).
fn sh(word: &str) -> String {
    shlex::try_quote(word).map_or_else(|_| word.replace('\0', ""), |q| q.into_owned())
}

/// A path as UTF-8 text, or a usage error naming what it is.
fn text<'a>(what: &str, p: &'a Path) -> Result<&'a str, Fail> {
    p.to_str().ok_or_else(|| Fail::Usage(format!("{what} {} is not valid UTF-8; Slurm scripts need text", p.display())))
}

/// A value for an `#SBATCH --key=value` line: one printable word.
fn sbatch_value(flag: &str, v: &str) -> Result<String, Fail> {
    if v.is_empty() || v.chars().any(|c| c.is_whitespace() || c.is_control() || c == '"' || c == '\'') {
        return Err(Fail::Usage(format!("{flag} `{v}`: expected one word without spaces or quotes")));
    }
    Ok(v.to_string())
}

/// A file name pattern for `#SBATCH --output`: `%` is Slurm's escape, and a path with spaces is
/// double-quoted (sbatch reads quoted `#SBATCH` arguments).
fn sbatch_path(p: &str) -> Result<String, Fail> {
    if p.contains(['"', '\n']) {
        return Err(Fail::Usage(format!(
            "the output folder {p} holds a quote or a line break, which #SBATCH lines cannot carry"
        )));
    }
    Ok(if p.contains(char::is_whitespace) { format!("\"{p}\"") } else { p.to_string() })
}

/// Everything the two job scripts are made of.
struct Jobs {
    /// Shard count (array tasks 0..tasks).
    tasks: u64,
    /// Worker threads of each task (its `--cpus-per-task`).
    threads: usize,
    /// The `wmr` binary the jobs run (absolute).
    wmr: String,
    /// The sweep file (absolute).
    sweep: String,
    /// The output folder (absolute).
    dir: String,
    /// Slurm job name of the array (the merge's gets `-merge`).
    name: String,
    /// `#SBATCH --partition`, if given.
    partition: Option<String>,
    /// `#SBATCH --time`, if given.
    time: Option<String>,
}

impl Jobs {
    fn array_script(&self) -> PathBuf {
        Path::new(&self.dir).join("slurm").join("array.sh")
    }

    fn merge_script(&self) -> PathBuf {
        Path::new(&self.dir).join("slurm").join("merge.sh")
    }

    fn directives(&self, name: &str, log: &str, cpus: usize) -> Result<String, Fail> {
        let mut d = format!(
            "#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --output={}\n",
            sbatch_path(&format!("{}/slurm/{log}", self.dir.replace('%', "%%")))?
        );
        if let Some(p) = &self.partition {
            d.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        if let Some(t) = &self.time {
            d.push_str(&format!("#SBATCH --time={t}\n"));
        }
        Ok(d)
    }

    fn paths(&self) -> String {
        format!("wmr={}\nsweep={}\nout={}\n", sh(&self.wmr), sh(&self.sweep), sh(&self.dir))
    }

    /// The array job: task I runs shard I of N into `DIR/shards/shard-I-of-N` (resuming it if it
    /// ran before).
    fn array(&self) -> Result<String, Fail> {
        let n = self.tasks;
        Ok(format!(
            "#!/bin/bash\n\
             # Written by `wmr sweep {sweep} --slurm {n}`: task I of this array runs shard I/{n} of the\n\
             # sweep into {dir}/shards/{example}. Submit it with the merge job:\n\
             #   {submit}\n\
             # Rerun some shards only (each resumes from the results it has): sbatch --array=I,J {me}\n\
             #SBATCH --array=0-{last}\n\
             {directives}\
             set -eu\n\
             : \"${{SLURM_ARRAY_TASK_ID:?submit this script with sbatch: it is an array job}}\"\n\
             {paths}\
             i=$SLURM_ARRAY_TASK_ID\n\
             exec \"$wmr\" sweep \"$sweep\" --shard \"$i/{n}\" --threads {threads} --out \"$out/shards/{pattern}\"\n",
            sweep = self.sweep,
            dir = self.dir,
            example = shard_dir_name("I", n),
            submit = self.submit_line(None),
            me = sh(text("", &self.array_script())?),
            last = n - 1,
            directives = self.directives(&self.name, "shard-%a-job-%A.out", self.threads)?,
            paths = self.paths(),
            threads = self.threads,
            pattern = shard_dir_name("$i", n),
        ))
    }

    /// The merge job: `wmr merge` of every shard into `DIR`; it fails, naming the missing shards
    /// and how to rerun them, when a task did not finish.
    fn merge(&self) -> Result<String, Fail> {
        let n = self.tasks;
        Ok(format!(
            "#!/bin/bash\n\
             # Written by `wmr sweep {sweep} --slurm {n}`: merges the {n} shards in {dir}/shards into\n\
             # {dir} (episodes.csv, aggregate.*, report.html). Submitted to run after the array job:\n\
             #   sbatch --dependency=afterany:ARRAY_JOB_ID {me}\n\
             # It runs without Slurm too: bash {me}\n\
             {directives}\
             set -eu\n\
             {paths}\
             shards=()\n\
             for ((i = 0; i < {n}; i++)); do shards+=(\"$out/shards/{pattern}\"); done\n\
             exec \"$wmr\" merge \"$sweep\" \"${{shards[@]}}\" --out \"$out\"\n",
            sweep = self.sweep,
            dir = self.dir,
            me = sh(text("", &self.merge_script())?),
            directives = self.directives(&format!("{}-merge", self.name), "merge-job-%j.out", 1)?,
            paths = self.paths(),
            pattern = shard_dir_name("$i", n),
        ))
    }

    fn submit_line(&self, tasks: Option<&str>) -> String {
        submit_line(&self.array_script(), &self.merge_script(), tasks)
    }
}

/// The shell line that submits the array job (or only `tasks` of it, e.g. `2,3`) and the merge
/// job after it.
fn submit_line(array: &Path, merge: &Path, tasks: Option<&str>) -> String {
    format!(
        "jid=$(sbatch --parsable{} {}) && sbatch --dependency=afterany:${{jid%%;*}} {}",
        tasks.map(|t| format!(" --array={t}")).unwrap_or_default(),
        sh(&array.to_string_lossy()),
        sh(&merge.to_string_lossy()),
    )
}

/// The default output folder of a sweep, as `wmr sweep` without `--shard` uses it.
fn default_dir(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or("sweep".into(), |s| s.to_string_lossy().to_string());
    Path::new("out").join(format!("sweep-{stem}"))
}

/// `wmr sweep FILE --slurm TASKS [--submit] [--partition P] [--time T] [--wmr PATH] [--out DIR]`
pub fn sweep_command(
    file: &Path,
    out: Option<PathBuf>,
    threads: Option<usize>,
    set: &[String],
    args: &SlurmArgs,
) -> Result<(), Fail> {
    let tasks = args.slurm.unwrap_or(1);
    if tasks == 0 {
        return Err(Fail::Usage("--slurm 0: expected at least one task".into()));
    }
    if !set.is_empty() {
        return Err(Fail::Usage(format!(
            "--set cannot be combined with --slurm: the tasks and the merge must run the same sweep; \
             put the overrides into the [set] table of {}",
            file.display()
        )));
    }
    if threads == Some(0) {
        return Err(Fail::Usage("--threads 0: a task needs at least one thread".into()));
    }
    let partition = args.partition.as_deref().map(|p| sbatch_value("--partition", p)).transpose()?;
    let time = args.time.as_deref().map(|t| sbatch_value("--time", t)).transpose()?;
    // the sweep file must be valid before anything is written or submitted
    let law_fn = wmr_scenario::laws::apply_law;
    let plan = crate::input::plan(file, &[], &law_fn, None)?;
    if tasks > plan.spec.episodes {
        eprintln!(
            "warning: {tasks} tasks for {} episodes: {} of the shards will be empty",
            plan.spec.episodes,
            tasks - plan.spec.episodes
        );
    }
    let sweep = std::fs::canonicalize(file)
        .map_err(|e| Fail::Usage(format!("cannot find the sweep file {}: {e}", file.display())))?;
    let wmr = match &args.wmr {
        Some(p) => {
            let abs = std::fs::canonicalize(p).map_err(|e| Fail::Usage(format!("--wmr {}: {e}", p.display())))?;
            if !abs.is_file() {
                return Err(Fail::Usage(format!("--wmr {}: not a file", p.display())));
            }
            abs
        }
        None => std::env::current_exe()
            .map_err(|e| Fail::Run(format!("cannot tell where this wmr binary is ({e}); give it with --wmr PATH")))?,
    };
    let dir = out.unwrap_or_else(|| default_dir(file));
    let slurm_dir = dir.join("slurm");
    crate::places::create_dir(&slurm_dir)?;
    let dir = std::fs::canonicalize(&dir)
        .map_err(|e| Fail::Run(format!("cannot find the output folder {}: {e}", dir.display())))?;
    let stem: String = sweep
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().to_string())
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' })
        .collect();
    let jobs = Jobs {
        tasks,
        threads: threads.unwrap_or(1),
        wmr: text("the wmr binary", &wmr)?.to_string(),
        sweep: text("the sweep file", &sweep)?.to_string(),
        dir: text("the output folder", &dir)?.to_string(),
        name: format!("wmr-{stem}"),
        partition,
        time,
    };
    let write = |p: &Path, body: &str| -> Result<(), Fail> {
        write_atomic(p, body.as_bytes()).map_err(|e| Fail::Run(format!("cannot write {}: {e}", p.display())))?;
        executable(p).map_err(|e| Fail::Run(format!("cannot make {} executable: {e}", p.display())))
    };
    let (array, merge) = (jobs.array_script(), jobs.merge_script());
    write(&array, &jobs.array()?)?;
    write(&merge, &jobs.merge()?)?;
    println!("wrote {} ({tasks} tasks) and {}", array.display(), merge.display());
    if !args.submit {
        println!("submit both (the merge runs once every task has ended):");
        println!("  {}", jobs.submit_line(None));
        println!("or let wmr submit them: add --submit");
        return Ok(());
    }
    let array_id = sbatch(&[], &array).map_err(|e| e.with_commands(&jobs))?;
    let merge_id = sbatch(&[OsString::from(format!("--dependency=afterany:{array_id}"))], &merge).map_err(|e| {
        Fail::Run(format!(
            "{}\nthe array job {array_id} is queued without its merge: cancel it with `scancel {array_id}`, or \
             submit the merge by hand:\n  sbatch --dependency=afterany:{array_id} {}",
            e.message,
            sh(&merge.to_string_lossy())
        ))
    })?;
    let logs = dir.join("slurm");
    let logs = logs.display();
    println!("submitted the array job {array_id} ({tasks} tasks) and the merge job {merge_id} (runs once every task has ended)");
    println!("  watch them:  squeue -j {array_id},{merge_id}");
    println!("  in detail:   scontrol show job {merge_id}");
    println!("  logs:        {logs}/shard-I-job-{array_id}.out, {logs}/merge-job-{merge_id}.out");
    println!(
        "  the result:  {}/episodes.csv, aggregate.md, report.html, once job {merge_id} has COMPLETED;",
        dir.display()
    );
    println!("               if a task fails, the merge fails and its log names the shards to rerun");
    Ok(())
}

#[cfg(unix)]
fn executable(p: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755))
}

#[cfg(not(unix))]
fn executable(_: &Path) -> std::io::Result<()> {
    Ok(())
}

/// A failed sbatch call.
struct SbatchError {
    message: String,
}

impl SbatchError {
    /// As a failure of `--submit` that says how to submit by hand.
    fn with_commands(self, jobs: &Jobs) -> Fail {
        Fail::Run(format!(
            "{}\nthe job scripts are written; submit them where Slurm runs with:\n  {}",
            self.message,
            jobs.submit_line(None)
        ))
    }
}

/// `sbatch --parsable ARGS SCRIPT`: the job id it printed.
fn sbatch(args: &[OsString], script: &Path) -> Result<String, SbatchError> {
    let out = Command::new("sbatch").arg("--parsable").args(args).arg(script).output().map_err(|e| SbatchError {
        message: match e.kind() {
            std::io::ErrorKind::NotFound => {
                "cannot run sbatch: it is not on PATH (Slurm's client commands are needed to submit)".to_string()
            }
            _ => format!("cannot run sbatch: {e}"),
        },
    })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        let status = out.status.code().map_or("killed by a signal".to_string(), |c| format!("exit status {c}"));
        return Err(SbatchError {
            message: format!("sbatch refused {} ({status}): {}", script.display(), stderr.trim()),
        });
    }
    // --parsable prints `ID` or `ID;CLUSTER`
    let id = stdout.lines().next().unwrap_or("").split(';').next().unwrap_or("").trim();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(SbatchError {
            message: format!("sbatch accepted {} but printed no job id: `{}`", script.display(), stdout.trim()),
        });
    }
    Ok(id.to_string())
}

/// The failure of `wmr merge`: for a sweep with shards missing, the message names them and adds
/// the commands that rerun them (on Slurm when the merge's folder holds the job scripts, and on
/// this machine) and merge again.
pub fn merge_failure(file: &Path, out: &Path, e: SweepError) -> Fail {
    let SweepError::Incomplete(missing) = &e else {
        return Fail::Run(e.to_string());
    };
    let mut m = format!("{e}\nrerun the missing shards (each resumes from the results it has), then merge again:");
    if let Some(line) = slurm_rerun(out, missing) {
        m.push_str(&format!("\n  on Slurm:\n    {line}"));
    }
    let argv: Vec<String> = std::env::args().collect();
    let me = argv.first().map_or("wmr".to_string(), |a| sh(a));
    m.push_str("\n  on this machine:");
    for s in missing {
        m.push_str(&format!(
            "\n    {me} sweep {} --shard {}/{} --out {}",
            sh(&file.to_string_lossy()),
            s.index,
            s.count,
            sh(&s.dir.to_string_lossy())
        ));
    }
    m.push_str(&format!("\n    {}", argv.iter().map(|a| sh(a)).collect::<Vec<_>>().join(" ")));
    Fail::Run(m)
}

/// The sbatch line that reruns the missing shards and the merge, when `out` holds the job
/// scripts of `wmr sweep --slurm` and the missing shards are theirs.
fn slurm_rerun(out: &Path, missing: &[MissingShard]) -> Option<String> {
    let (array, merge) = (out.join("slurm").join("array.sh"), out.join("slurm").join("merge.sh"));
    let shards = std::fs::canonicalize(out.join("shards")).ok()?;
    let ours =
        missing.iter().all(|s| s.dir.parent().and_then(|p| std::fs::canonicalize(p).ok()) == Some(shards.clone()));
    if !(array.is_file() && merge.is_file() && ours) {
        return None;
    }
    let indices: Vec<String> = missing.iter().map(|s| s.index.to_string()).collect();
    let (array, merge) = (std::fs::canonicalize(&array).ok()?, std::fs::canonicalize(&merge).ok()?);
    Some(submit_line(&array, &merge, Some(&indices.join(","))))
}
