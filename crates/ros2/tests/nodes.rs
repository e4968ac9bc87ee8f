//! The two nodes over DDS on loopback (`--network 127.0.0.1`), each test on a DDS domain of
//! its own so that nothing else on the machine takes part.

use std::process::{Child, Command, Output, Stdio};

use wmr_scenario::load;

use wmr_sim::{NullSink, Simulation};

const BIN: &str = env!("CARGO_BIN_EXE_wmr-ros2");

/// A domain id for this test: distinct per process and per test.
fn domain(test: u32) -> String {
    (100 + (std::process::id() % 40) * 3 + test).to_string()
}

fn spawn(args: &[&str], domain: &str) -> Child {
    Command::new(BIN)
        .args(args)
        .args(["--network", "127.0.0.1", "--domain", domain])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// A number of the summary, read exactly (serde_json's parser may be an ulp off without its
/// `float_roundtrip` feature; Rust's `f64::from_str` is exact).
fn number(o: &Output, key: &str) -> f64 {
    let out = String::from_utf8_lossy(&o.stdout);
    let at = out.rfind(&format!("\"{key}\":")).unwrap_or_else(|| panic!("no {key} in {out}")) + key.len() + 3;
    let end = out[at..].find([',', '}']).unwrap() + at;
    out[at..end].parse().unwrap()
}

fn summary(o: &Output) -> serde_json::Value {
    let out = String::from_utf8_lossy(&o.stdout);
    let line =
        out.lines().last().unwrap_or_else(|| panic!("no summary; stderr: {}", String::from_utf8_lossy(&o.stderr)));
    serde_json::from_str(line).unwrap()
}

#[test]
fn lockstep_over_dds_ends_at_the_simulators_state() {
    let d = domain(0);
    let set = ["--set", "simulation.duration=0.5"];
    let ctrl =
        spawn(
            &[
                &[
                    "controller",
                    "--scenario",
                    "paper",
                    "--exact-state",
                    "--state-qos",
                    "reliable:100",
                    "--timeout",
                    "10",
                ][..],
                &["--exit-after-idle", "1", "--max-wait", "30"][..],
                &set[..],
            ]
            .concat(),
            &d,
        );
    let robot = spawn(
        &[&["robot", "--scenario", "paper", "--lockstep", "--state-qos", "reliable:100"][..], &set[..]].concat(),
        &d,
    );
    let r = robot.wait_with_output().unwrap();
    let c = ctrl.wait_with_output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s = load::from_str(
        wmr_scenario::shipped::find("paper").unwrap().text,
        "paper",
        &["simulation.duration=0.5".into()],
    )
    .unwrap()
    .scenario;
    let mut sim = Simulation::new(&s);
    sim.run(&mut NullSink).unwrap();
    let st = sim.state();
    for (k, v) in [("x", st.x), ("y", st.y), ("theta", st.theta), ("v", st.v), ("omega", st.omega)] {
        assert_eq!(number(&r, k), v, "{k}");
    }
    let (r, c) = (summary(&r), summary(&c));
    assert_eq!(r["ticks"], 501);
    assert_eq!(c["stepped"], 501, "{c}");
    assert_eq!(c["zero_efforts_sent"], 0);
}

#[test]
fn a_qos_the_peer_cannot_match_is_reported() {
    // a best-effort odometry writer and a reliable reader never match
    let d = domain(1);
    let ctrl = spawn(&["controller", "--scenario", "paper", "--state-qos", "reliable:10", "--max-wait", "4"], &d);
    let robot = spawn(&["robot", "--scenario", "paper", "--state-qos", "best-effort:10", "--wait-peer", "3"], &d);
    let r = robot.wait_with_output().unwrap();
    let c = ctrl.wait_with_output().unwrap();
    let r_err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success());
    assert!(r_err.contains("no controller discovered within 3 s (odometry matched: false"), "{r_err}");
    assert!(r_err.contains("QoS mismatch on /odom"), "{r_err}");
    assert!(!c.status.success()); // no state came
    let s = summary(&c);
    assert!(s["qos_mismatches"].as_u64().unwrap() >= 1, "{s}");
    let p = s["problems"][0].as_str().unwrap();
    assert!(p.contains("QoS mismatch on /odom") && p.contains("it offers best-effort"), "{p}");
    assert!(p.contains("we request reliable keep-last 10"), "{p}");
}

#[test]
fn real_time_robot_and_controller_close_the_loop() {
    // the wheel rates from the joint states, the pose from the odometry
    let d = domain(2);
    let set = ["--set", "simulation.duration=0.3"];
    let ctrl =
        spawn(
            &[
                &[
                    "controller",
                    "--scenario",
                    "paper",
                    "--joint-states",
                    "--exit-after-idle",
                    "0.5",
                    "--max-wait",
                    "30",
                ][..],
                &set[..],
            ]
            .concat(),
            &d,
        );
    let robot = spawn(&[&["robot", "--scenario", "paper"][..], &set[..]].concat(), &d);
    let r = robot.wait_with_output().unwrap();
    let c = ctrl.wait_with_output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (r, c) = (summary(&r), summary(&c));
    assert_eq!(r["ticks"], 301);
    assert!(r["wall_s"].as_f64().unwrap() >= 0.3, "{r}");
    // most states answered (a loaded machine may delay a few past the tick)
    assert!(c["stepped"].as_u64().unwrap() >= 200, "{c}");
    assert_eq!(r["bad_commands"], 0);
}
