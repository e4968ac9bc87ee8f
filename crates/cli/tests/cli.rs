//! The `wmr` binary as a user runs it: outputs of `run`, Table I from `compare`, the exit codes
//! and messages of failures, and the `show | run -` round trip.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn wmr(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr")).args(args).current_dir(dir).output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-cli-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn run_paper_writes_every_output() {
    let d = tmp("run");
    let o = wmr(&["run"], &d);
    assert!(o.status.success(), "{}", text(&o));
    let out = d.join("out/paper");
    for f in [
        "trajectory.csv",
        "summary.json",
        "scenario.toml",
        "report.html",
        "fig5_path.png",
        "fig5_path.svg",
        "fig6_errors.png",
        "fig7_eso_distance.png",
        "torques.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.starts_with("t,x,y,theta,v,omega,x_ref,y_ref,theta_ref,e_x,e_y,e_theta,v_r,omega_r,tau_r,tau_l,eso_v,eso_omega,eso_f_v,eso_f_omega,clearance"));
    assert_eq!(csv.lines().count(), 60_002);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "rms_e_x",
        "rms_e_y",
        "rms_e_theta",
        "max_e_xy",
        "final_e_x",
        "final_e_y",
        "final_abs_e_theta",
        "min_clearance",
        "collided",
        "avoidance_violated",
        "time_in_detection",
        "jitter",
        "max_abs_tau",
        "effort",
        "eso_rms_error_v",
        "eso_rms_error_omega",
        "eso_rms_error_f_v",
        "eso_rms_error_f_omega",
        "steps",
        "wall_seconds",
    ] {
        assert!(s.get(k).is_some(), "summary.json lacks {k}");
    }
    assert!((s["final_e_x"].as_f64().unwrap() + 0.4).abs() < 0.005);
    assert_eq!(s["scenario"]["name"], "paper");
    let said = text(&o);
    assert!(said.contains("final e_x -0.4001 m"), "{said}");
    // no temporary files are left behind
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
}

#[test]
fn unknown_scenario_lists_the_shipped_names() {
    let d = tmp("unknown");
    let o = wmr(&["run", "no-such-name"], &d);
    assert_eq!(o.status.code(), Some(2));
    let t = text(&o);
    assert!(t.contains("no shipped scenario named `no-such-name`") && t.contains("paper, paper-pd"), "{t}");
}

#[test]
fn output_folder_that_cannot_be_created_is_a_clear_error() {
    let d = tmp("badout");
    std::fs::write(d.join("a-file"), "x").unwrap();
    let o = wmr(&["run", "paper", "--out", "a-file/sub"], &d);
    assert_eq!(o.status.code(), Some(1));
    let t = text(&o);
    assert!(t.contains("cannot create the output folder a-file/sub"), "{t}");
    assert!(!t.contains("panicked"), "{t}");
}

#[test]
fn diverged_run_exits_1_and_says_so_in_the_summary() {
    let d = tmp("diverge");
    let o = wmr(&["run", "paper", "--set", "controller.eso.k3=5e4", "--out", "div"], &d);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("div/summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "diverged");
    assert!(s["reason"].as_str().unwrap().contains("beyond the physical bound"));
    assert!(s["stopped_at"].as_f64().unwrap() > 0.0);
    // what was logged up to the divergence is there
    let rows = std::fs::read_to_string(d.join("div/trajectory.csv")).unwrap().lines().count();
    assert!(rows > 10 && rows < 60_002, "{rows}");
}

#[test]
fn compare_table1_has_the_papers_numbers_beside_ours() {
    let d = tmp("table1");
    let o = wmr(&["compare", "table1", "--out", "t1"], &d);
    assert!(o.status.success(), "{}", text(&o));
    let md = std::fs::read_to_string(d.join("t1/compare.md")).unwrap();
    assert!(md.contains("## Table I") && md.contains("| PD (paper) | 0.447 | 0.446 | 3.1400 | Yes"), "{md}");
    assert!(md.contains("This paper (paper) | 0.400 | 0.400"), "{md}");
    let csv = std::fs::read_to_string(d.join("t1/compare.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
    let jitter = |law: &str| -> f64 {
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let i = header.iter().position(|h| *h == "jitter").unwrap();
        let row = csv.lines().find(|l| l.split(',').nth(1) == Some(law)).unwrap();
        row.split(',').nth(i).unwrap().parse().unwrap()
    };
    // with velocity noise both laws jitter; PD several times more (measured: 402 against 117 N m/s)
    assert!(jitter("pd") > 2.0 * jitter("paper"), "{csv}");
    assert!(d.join("t1/compare.html").is_file());
}

#[test]
fn show_then_run_from_stdin_is_byte_identical() {
    let d = tmp("roundtrip");
    let shown = wmr(&["show", "paper"], &d);
    assert!(shown.status.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_wmr"))
        .args(["run", "-", "--out", "from-stdin", "-q"])
        .current_dir(&d)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(&shown.stdout).unwrap();
    assert!(child.wait().unwrap().success());
    assert!(wmr(&["run", "paper", "--out", "direct", "-q"], &d).status.success());
    for f in ["trajectory.csv", "scenario.toml", "fig5_path.png", "fig5_path.svg", "torques.svg"] {
        assert_eq!(
            std::fs::read(d.join("from-stdin").join(f)).unwrap(),
            std::fs::read(d.join("direct").join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn scenarios_lists_the_shipped_ones() {
    let d = tmp("list");
    let o = wmr(&["scenarios"], &d);
    assert!(o.status.success());
    let t = text(&o);
    for n in ["paper ", "paper-pd", "table1"] {
        assert!(t.contains(n), "{t}");
    }
}

#[test]
fn laws_are_listed_and_replace_the_controller() {
    let d = tmp("laws");
    let o = wmr(&["laws"], &d);
    assert!(o.status.success());
    let t = text(&o);
    for n in ["paper", "pd", "enhanced", "kanayama", "fierro-lewis", "ladrc"] {
        assert!(t.lines().any(|l| l.starts_with(n)), "{n} missing from:\n{t}");
    }
    let o = wmr(&["run", "paper", "--law", "enhanced", "-q"], &d);
    assert!(o.status.success(), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/paper-enhanced/summary.json")).unwrap()).unwrap();
    let e = s["final_e_x"].as_f64().unwrap().hypot(s["final_e_y"].as_f64().unwrap());
    assert!(e < 1e-3, "final error {e}");
    assert_eq!(s["scenario"]["controller"]["kinematic"]["heading"], "forward");
    let o = wmr(&["run", "paper", "--law", "enhancd"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("did you mean `enhanced`"), "{}", text(&o));
}

#[test]
fn avoidance_violation_is_reported_and_fails_the_run_when_asked() {
    // with a detection range of 1 cm the controller learns of the obstacle only when it is
    // already inside its avoidance region
    let d = tmp("violation");
    let o = wmr(&["run", "paper", "--set", "sensors.detection_range=0.01", "--out", "warn"], &d);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("avoidance region (L <= d_s) was entered"), "{}", text(&o));
    let o = wmr(
        &[
            "run",
            "paper",
            "--set",
            "sensors.detection_range=0.01",
            "--set",
            "simulation.fail_on_avoidance_violation=true",
            "--out",
            "fail",
            "-q",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("fail_on_avoidance_violation"), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("fail/summary.json")).unwrap()).unwrap();
    assert_eq!(s["avoidance_violated"], true);
    assert!(d.join("fail/trajectory.csv").is_file(), "the outputs are written before the run fails");
}

#[test]
fn velocity_driven_run_writes_every_output_and_its_scenario_reruns_identically() {
    // issue 24: a Jackal-sized robot taking (v, omega) at 20 Hz under the enhanced law
    let d = tmp("velocity");
    let sets = [
        "robot.mass=17.0",
        "robot.inertia=0.4",
        "robot.com_offset=0.0",
        "robot.half_track=0.1875",
        "robot.wheel_radius=0.098",
        "robot.torque_limit=8.0",
        "robot.drive=velocity",
        "robot.command_rate=20.0",
    ];
    let mut args = vec!["run", "paper", "-q", "--law", "enhanced", "--out", "a"];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let o = wmr(&args, &d);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["trajectory.csv", "summary.json", "scenario.toml", "report.html", "fig5_path.png", "torques.png"] {
        assert!(d.join("a").join(f).is_file(), "missing {f}");
    }
    let toml = std::fs::read_to_string(d.join("a/scenario.toml")).unwrap();
    assert!(toml.contains("drive = \"velocity\"") && toml.contains("command_rate = 20.0"), "{toml}");
    // the written scenario runs to the same trajectory
    let o = wmr(&["run", "a/scenario.toml", "-q", "--out", "b"], &d);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) =
        (std::fs::read(d.join("a/trajectory.csv")).unwrap(), std::fs::read(d.join("b/trajectory.csv")).unwrap());
    assert!(a == b, "the written scenario ran differently");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("a/summary.json")).unwrap()).unwrap();
    assert_eq!(s["collided"], false);
    assert!(s["final_e_x"].as_f64().unwrap().hypot(s["final_e_y"].as_f64().unwrap()) < 0.01, "{s}");
    // a law that ends in a torque law is refused with a usage error
    let mut args = vec!["run", "paper", "-q", "--law", "pd", "--out", "c"];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let o = wmr(&args, &d);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("the law `pd` ends in a torque law"), "{}", text(&o));
}
