//! `wmr sweep FILE --slurm TASKS`: the job scripts it writes, run here without Slurm exactly as a
//! node would run them; the merge that names missing shards and the commands it prints, run as
//! printed; `--submit` against fake `sbatch` commands (missing, refusing, accepting). The real
//! cluster is exercised by scripts/slurm/ci-check.sh.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wmr(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr")).args(args).current_dir(dir).output().unwrap()
}

/// `wmr` with `PATH` replaced (to hide or fake `sbatch`).
fn wmr_path(args: &[&str], dir: &Path, path: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr")).args(args).current_dir(dir).env("PATH", path).output().unwrap()
}

fn bash(script: &Path, task: Option<u64>) -> Output {
    let mut c = Command::new("bash");
    c.arg(script).env_remove("SLURM_ARRAY_TASK_ID");
    if let Some(i) = task {
        c.env("SLURM_ARRAY_TASK_ID", i.to_string());
    }
    c.output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-slurm-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d.canonicalize().unwrap()
}

fn say(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// 6 episodes under 2 laws: 3 shards of 2 episodes, 4 results each.
const SWEEP: &str = r#"
base = "paper"
episodes = 6
seed = 4
laws = ["paper", "enhanced"]
[set]
"simulation.duration" = 2.0
[[vary]]
key = "robot.mass"
dist = "uniform"
low = 8.0
high = 14.0
"#;

fn setup(name: &str) -> PathBuf {
    let d = tmp(name);
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
    d
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The merged folder holds what the single-machine sweep wrote, byte for byte.
fn assert_same_as_single(d: &Path, merged: &Path) {
    let one = wmr(&["sweep", "s.toml", "--out", "single"], d);
    assert!(one.status.success(), "{}", say(&one));
    for f in ["episodes.csv", "aggregate.json", "aggregate.md", "sweep.json"] {
        assert_eq!(read(merged.join(f)), read(d.join("single").join(f)), "{f}");
    }
    assert!(merged.join("report.html").is_file());
}

#[test]
fn scripts_hold_absolute_paths_and_the_options() {
    let d = setup("scripts");
    let exe = Path::new(env!("CARGO_BIN_EXE_wmr")).canonicalize().unwrap();
    let o = wmr(
        &[
            "sweep",
            "s.toml",
            "--slurm",
            "3",
            "--out",
            "res",
            "--partition",
            "short",
            "--time",
            "00:10:00",
            "--threads",
            "2",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", say(&o));
    let res = d.join("res");
    let array = std::fs::read_to_string(res.join("slurm/array.sh")).unwrap();
    let merge = std::fs::read_to_string(res.join("slurm/merge.sh")).unwrap();
    for l in [
        "#SBATCH --array=0-2",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --partition=short",
        "#SBATCH --time=00:10:00",
        &format!("#SBATCH --output={}/slurm/shard-%a-job-%A.out", res.display()),
        &format!("wmr={}", exe.display()),
        &format!("sweep={}", d.join("s.toml").display()),
        &format!("out={}", res.display()),
        "exec \"$wmr\" sweep \"$sweep\" --shard \"$i/3\" --threads 2 --out \"$out/shards/shard-$i-of-3\"",
    ] {
        assert!(array.lines().any(|a| a == l), "array.sh lacks `{l}`:\n{array}");
    }
    for l in [
        "#SBATCH --partition=short",
        "#SBATCH --cpus-per-task=1",
        &format!("#SBATCH --output={}/slurm/merge-job-%j.out", res.display()),
        "for ((i = 0; i < 3; i++)); do shards+=(\"$out/shards/shard-$i-of-3\"); done",
        "exec \"$wmr\" merge \"$sweep\" \"${shards[@]}\" --out \"$out\"",
    ] {
        assert!(merge.lines().any(|m| m == l), "merge.sh lacks `{l}`:\n{merge}");
    }
    // the #SBATCH lines come before the first command, or sbatch ignores them
    let lines: Vec<&str> = array.lines().collect();
    let first_command = lines.iter().position(|l| !l.starts_with('#')).unwrap();
    assert!(lines.iter().rposition(|l| l.starts_with("#SBATCH")).unwrap() < first_command);
    // the exact command to type, with absolute paths
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = format!(
        "  jid=$(sbatch --parsable {0}/slurm/array.sh) && sbatch --dependency=afterany:${{jid%%;*}} {0}/slurm/merge.sh",
        res.display()
    );
    assert!(stdout.lines().any(|l| l == line), "{stdout}");
    // another binary, a folder with a space (quoted for the shell and for #SBATCH)
    let o = wmr(&["sweep", "s.toml", "--slurm", "2", "--out", "a b", "--wmr", "s.toml"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let array = std::fs::read_to_string(d.join("a b/slurm/array.sh")).unwrap();
    assert!(array.contains(&format!("\nwmr={}\n", d.join("s.toml").display())), "{array}");
    assert!(array.contains(&format!("\nout='{}/a b'\n", d.display())), "{array}");
    assert!(array.contains(&format!("#SBATCH --output=\"{}/a b/slurm/shard-%a-job-%A.out\"", d.display())), "{array}");
}

#[test]
fn the_scripts_run_the_sweep_and_merge_it_byte_for_byte() {
    let d = setup("run");
    let o = wmr(&["sweep", "s.toml", "--slurm", "3", "--out", "res"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let res = d.join("res");
    for i in 0..3 {
        let t = bash(&res.join("slurm/array.sh"), Some(i));
        assert!(t.status.success(), "task {i}: {}", say(&t));
        assert!(res.join(format!("shards/shard-{i}-of-3/episodes.csv")).is_file());
    }
    let m = bash(&res.join("slurm/merge.sh"), None);
    assert!(m.status.success(), "{}", say(&m));
    assert_same_as_single(&d, &res);
    // outside an array job the task script says what is wrong
    let t = bash(&res.join("slurm/array.sh"), None);
    assert!(!t.status.success());
    assert!(say(&t).contains("submit this script with sbatch"), "{}", say(&t));
}

#[test]
fn a_missing_shard_is_named_and_the_printed_commands_complete_the_sweep() {
    let d = setup("missing");
    let o = wmr(&["sweep", "s.toml", "--slurm", "3", "--out", "res"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let res = d.join("res");
    // task 0 finished; task 1 was cancelled after one result (its journal holds one line, its
    // episodes.csv is not written); task 2 never started (no folder)
    for i in [0, 1] {
        assert!(bash(&res.join("slurm/array.sh"), Some(i)).status.success());
    }
    let s1 = res.join("shards/shard-1-of-3");
    let csv = std::fs::read_to_string(s1.join("episodes.csv")).unwrap();
    std::fs::write(s1.join("episodes.journal.csv"), format!("{}\n", csv.lines().nth(1).unwrap())).unwrap();
    std::fs::remove_file(s1.join("episodes.csv")).unwrap();
    let m = bash(&res.join("slurm/merge.sh"), None);
    assert_eq!(m.status.code(), Some(1), "{}", say(&m));
    let err = String::from_utf8_lossy(&m.stderr).to_string();
    assert!(err.contains("2 shards missing"), "{err}");
    // 2 of the 6 episodes, under 2 laws, belong to shard 1
    assert!(err.contains(&format!("shard 1/3 ({}: not finished (1 of 4 results))", s1.display())), "{err}");
    assert!(err.contains(&format!("shard 2/3 ({}/shards/shard-2-of-3: not started)", res.display())), "{err}");
    let slurm = format!(
        "    jid=$(sbatch --parsable --array=1,2 {0}/slurm/array.sh) && sbatch --dependency=afterany:${{jid%%;*}} {0}/slurm/merge.sh",
        res.display()
    );
    assert!(err.lines().any(|l| l == slurm), "{err}");
    // run the commands printed for this machine, as printed
    let here: Vec<&str> = err
        .lines()
        .skip_while(|l| *l != "  on this machine:")
        .skip(1)
        .take_while(|l| l.starts_with("    "))
        .map(str::trim)
        .collect();
    assert_eq!(here.len(), 3, "{err}");
    assert!(here[0].ends_with(&format!("sweep {}/s.toml --shard 1/3 --out {}", d.display(), s1.display())), "{err}");
    for (n, c) in here.iter().enumerate() {
        let r = Command::new("sh").arg("-c").arg(c).current_dir(&d).output().unwrap();
        assert!(r.status.success(), "{c}: {}", say(&r));
        if n == 0 {
            assert!(say(&r).contains("resuming: 1 of 4 results"), "{}", say(&r));
        }
    }
    assert_same_as_single(&d, &res);
}

#[test]
fn a_hand_run_merge_names_shards_it_was_not_given() {
    let d = setup("notgiven");
    for i in 0..3 {
        let o = wmr(&["sweep", "s.toml", "--shard", &format!("{i}/3")], &d);
        assert!(o.status.success(), "{}", say(&o));
    }
    let m = wmr(&["merge", "s.toml", "out/sweep-s/shard-0-of-3", "out/sweep-s/shard-2-of-3", "--out", "m"], &d);
    assert_eq!(m.status.code(), Some(1), "{}", say(&m));
    let err = String::from_utf8_lossy(&m.stderr);
    assert!(err.contains("1 shard missing: shard 1/3 (out/sweep-s/shard-1-of-3: not given)"), "{err}");
    assert!(!err.contains("on Slurm"), "no job scripts, no sbatch line: {err}");
    assert!(err.contains(" sweep s.toml --shard 1/3 --out out/sweep-s/shard-1-of-3\n"), "{err}");
    assert!(!d.join("m/episodes.csv").exists());
}

/// A folder holding one executable `sbatch` with this body.
fn fake_sbatch(d: &Path, body: &str) -> String {
    let bin = d.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let p = bin.join("sbatch");
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    format!("{}:/usr/bin:/bin", bin.display())
}

#[test]
fn submit_without_sbatch_says_so_and_how_to_submit() {
    let d = setup("nosbatch");
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = wmr_path(&["sweep", "s.toml", "--slurm", "2", "--submit", "--out", "res"], &d, empty.to_str().unwrap());
    assert_eq!(o.status.code(), Some(1), "{}", say(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("error: cannot run sbatch: it is not on PATH"), "{err}");
    assert!(err.contains(&format!("jid=$(sbatch --parsable {}/res/slurm/array.sh)", d.display())), "{err}");
    assert!(d.join("res/slurm/array.sh").is_file() && d.join("res/slurm/merge.sh").is_file());
}

#[test]
fn submit_shows_what_sbatch_refused() {
    let d = setup("refused");
    let path = fake_sbatch(
        &d,
        "echo 'sbatch: error: Batch job submission failed: Invalid partition name specified' >&2\nexit 1",
    );
    let o =
        wmr_path(&["sweep", "s.toml", "--slurm", "2", "--submit", "--partition", "nope", "--out", "res"], &d, &path);
    assert_eq!(o.status.code(), Some(1), "{}", say(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    let want = format!(
        "error: sbatch refused {}/res/slurm/array.sh (exit status 1): sbatch: error: Batch job submission failed: \
         Invalid partition name specified",
        d.display()
    );
    assert!(err.contains(&want), "{err}");
}

#[test]
fn submit_passes_the_array_id_to_the_merge_and_prints_both() {
    let d = setup("submit");
    let log = d.join("calls");
    // sbatch that logs its arguments and answers the first call and the second differently
    let two_calls = |first: &str, second: &str| {
        std::fs::remove_file(&log).ok();
        let body = format!(
            "echo \"$@\" >> {0}\nif [ \"$(wc -l < {0})\" = 1 ]; then {first}; else {second}; fi",
            log.display()
        );
        fake_sbatch(&d, &body)
    };
    // job 41, then `42;cluster` (as on a federation)
    let path = two_calls("echo 41", "echo '42;cluster'");
    let o = wmr_path(&["sweep", "s.toml", "--slurm", "2", "--submit", "--out", "res"], &d, &path);
    assert!(o.status.success(), "{}", say(&o));
    let calls = std::fs::read_to_string(&log).unwrap();
    let res = d.join("res");
    assert_eq!(
        calls,
        format!(
            "--parsable {0}/slurm/array.sh\n--parsable --dependency=afterany:41 {0}/slurm/merge.sh\n",
            res.display()
        )
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("submitted the array job 41 (2 tasks) and the merge job 42"), "{out}");
    assert!(out.contains("squeue -j 41,42") && out.contains("scontrol show job 42"), "{out}");
    assert!(out.contains(&format!("{}/slurm/merge-job-42.out", res.display())), "{out}");

    // the array accepted, the merge refused: the queued array is named
    let path = two_calls("echo 51", "echo 'no more' >&2; exit 3");
    let o = wmr_path(&["sweep", "s.toml", "--slurm", "2", "--submit", "--out", "res"], &d, &path);
    assert_eq!(o.status.code(), Some(1), "{}", say(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("merge.sh (exit status 3): no more"), "{err}");
    assert!(err.contains("the array job 51 is queued without its merge: cancel it with `scancel 51`"), "{err}");
}

#[test]
fn usage_errors_write_nothing() {
    let d = setup("usage");
    std::fs::write(d.join("bad.toml"), "base = \"paper\"\nepisodes = 2\nlaws = [\"nope\"]\n").unwrap();
    for (args, want) in [
        (vec!["--slurm", "0"], "--slurm 0: expected at least one task"),
        (vec!["--slurm", "2", "--shard", "0/2"], "cannot be used with"),
        (vec!["--submit"], "--slurm"),
        (vec!["--slurm", "2", "--set", "robot.mass=12"], "--set cannot be combined with --slurm"),
        (vec!["--slurm", "2", "--partition", "a b"], "--partition `a b`: expected one word"),
        (vec!["--slurm", "2", "--wmr", "no/such/wmr"], "--wmr no/such/wmr"),
    ] {
        let mut a = vec!["sweep", "s.toml", "--out", "res"];
        a.extend(args.iter());
        let o = wmr(&a, &d);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", say(&o));
        assert!(say(&o).contains(want), "{a:?}: {}", say(&o));
    }
    let o = wmr(&["sweep", "bad.toml", "--slurm", "2", "--out", "res"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", say(&o));
    assert!(say(&o).contains("nope"), "{}", say(&o));
    assert!(!d.join("res").exists(), "nothing is written for a bad command or sweep file");
}
