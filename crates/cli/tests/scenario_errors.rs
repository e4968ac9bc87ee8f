//! What a user sees at the terminal for bad scenarios: `wmr check`, `wmr run` and `wmr show`
//! print every error at its line and exit with status 2; `wmr show NAME | wmr run -` gives
//! the same trajectory as `wmr run NAME`, byte for byte.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn wmr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wmr"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wmr-cli-scenario-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run_with_stdin(args: &[&str], stdin: &[u8]) -> Output {
    let mut child =
        wmr().args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn check_reports_every_error_of_every_file_with_exit_status_2() {
    let a = write("a.toml", "[robot]\nmas = 10.0\nmass = \"heavy\"\n");
    let b = write("b.toml", "[[obstacles]]\nkind = \"circel\"\ncenter = [3.0, 1.8]\nradius = 0.2\n");
    let o = wmr().arg("check").arg(&a).arg(&b).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    for want in [
        "a.toml:2:1: `robot.mas`: unknown key `mas` in `[robot]`; did you mean `mass`?",
        "2 | mas = 10.0",
        "a.toml:3:8: `robot.mass`: expected a number, found the string \"heavy\"",
        "b.toml:2:8: `obstacles[0].kind`: unknown kind `circel`; did you mean `circle`?",
    ] {
        assert!(e.contains(want), "lacks {want:?}:\n{e}");
    }
}

#[test]
fn check_accepts_the_shipped_scenarios_and_prints_warnings() {
    let o = wmr().args(["check", "paper", "paper-pd", "table1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let w = write("warn.toml", "[robot]\nfootprint_radius = 0.35\n");
    let o = wmr().arg("check").arg(&w).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("avoidance cannot prevent contact"), "{}", stderr(&o));
}

#[test]
fn run_refuses_a_bad_scenario_before_running() {
    let f = write("nan.toml", "[robot]\nmass = nan\n");
    let out = tmp("never");
    let o = wmr().arg("run").arg(&f).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("nan.toml:2:8: `robot.mass`: must be a finite number, got nan"), "{}", stderr(&o));
    assert!(!out.join("trajectory.csv").exists());
}

#[test]
fn a_bad_set_gets_the_same_did_you_mean() {
    let o = wmr().args(["run", "paper", "--set", "robot.mas=12"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("in `--set robot.mas=12`: `robot.mas`: unknown key `mas` in `[robot]`; did you mean `mass`?"),
        "{e}"
    );
    let o = wmr().args(["show", "paper", "--set", "simulation.step=0.007"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("does not divide the duration"), "{}", stderr(&o));
    let o = wmr().args(["check", "paper", "--set", "controller.law=pdd"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("did you mean `pd`?"), "{}", stderr(&o));
}

#[test]
fn unknown_scenario_name_suggests_a_shipped_one() {
    let o = wmr().args(["check", "papr"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("did you mean `paper`?"), "{}", stderr(&o));
}

fn trajectory(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("trajectory.csv")).unwrap()
}

#[test]
fn show_piped_into_run_reproduces_run_byte_for_byte() {
    for name in ["paper", "paper-pd", "table1"] {
        let set = "simulation.duration=3.0";
        let direct = tmp(&format!("direct-{name}"));
        let o = wmr().args(["run", name, "-q", "--set", set, "--out"]).arg(&direct).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let shown = wmr().args(["show", name, "--set", set]).output().unwrap();
        assert_eq!(shown.status.code(), Some(0), "{}", stderr(&shown));
        let piped = tmp(&format!("piped-{name}"));
        let piped_s = piped.to_string_lossy().into_owned();
        let o = run_with_stdin(&["run", "-", "-q", "--out", &piped_s], &shown.stdout);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let (a, b) = (trajectory(&direct), trajectory(&piped));
        assert!(a.len() > 1000);
        assert!(a == b, "{name}: `wmr show | wmr run -` differs from `wmr run`");
        // Showing the shown file again prints the same text.
        let again = run_with_stdin(&["show", "-"], &shown.stdout);
        assert_eq!(again.stdout, shown.stdout, "{name}: show is not idempotent");
    }
}
