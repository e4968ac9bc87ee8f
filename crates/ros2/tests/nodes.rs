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

/// sweeps/jackal.toml (a lidar, nothing known but scans, a goal 8 m ahead) among a few posts,
/// `duration` s, written to a file of its own.
fn jackal_among_posts(duration: f64, name: &str) -> std::path::PathBuf {
    let posts = "obstacles = [\n  { kind = \"circle\", center = [0.3, 2.0], radius = 0.15 },\n  \
                 { kind = \"circle\", center = [-0.5, 3.5], radius = 0.2 },\n  \
                 { kind = \"rectangle\", center = [0.6, 5.0], size = [0.6, 0.3] },\n]\n";
    let text = include_str!("../../../sweeps/jackal.toml").replacen("obstacles = []", posts, 1);
    let text = text.replacen("duration = 100.0", &format!("duration = {duration:?}"), 1);
    let dir = std::env::temp_dir().join(format!("wmr-ros2-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// `wmr run`'s last logged row of a scenario file or shipped name with `set` and `law`.
fn last_row(text: &str, name: &str, set: &[&str], law: Option<&str>) -> wmr_sim::Row {
    struct Last(Option<wmr_sim::Row>);
    impl wmr_sim::Sink for Last {
        fn row(&mut self, row: &wmr_sim::Row) -> std::io::Result<()> {
            self.0 = Some(*row);
            Ok(())
        }
    }
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let mut s = load::from_str(text, name, &set).unwrap().scenario;
    if let Some(l) = law {
        wmr_scenario::laws::apply_law(&mut s, l).unwrap();
    }
    let mut last = Last(None);
    Simulation::new(&s).run(&mut last).unwrap();
    last.0.unwrap()
}

fn assert_final_state(r: &Output, row: &wmr_sim::Row) {
    for (k, v) in [("t", row.t), ("x", row.x), ("y", row.y), ("theta", row.theta), ("v", row.v), ("omega", row.omega)] {
        assert_eq!(number(r, k).to_bits(), v.to_bits(), "{k}: {} != {v}", number(r, k));
    }
}

#[test]
fn lockstep_with_the_lidar_ends_at_the_simulators_state() {
    // the scans as LaserScan on /scan (reliable here: lockstep waits for each), the state as
    // the exact-state message, which announces each tick's scan and its f64 geometry
    let d = domain(3);
    let file = jackal_among_posts(3.0, "jackal-posts.toml");
    let f = file.to_str().unwrap();
    let qos = ["--state-qos", "reliable:100", "--scan-qos", "reliable:10"];
    let ctrl = spawn(
        &[
            &["controller", "--scenario", f, "--law", "enhanced", "--exact-state", "--timeout", "10"][..],
            &["--exit-after-idle", "1", "--max-wait", "30"][..],
            &qos[..],
        ]
        .concat(),
        &d,
    );
    let robot = spawn(&[&["robot", "--scenario", f, "--lockstep"][..], &qos[..]].concat(), &d);
    let r = robot.wait_with_output().unwrap();
    let c = ctrl.wait_with_output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&file).unwrap();
    let row = last_row(&text, "jackal", &[], Some("enhanced"));
    assert_final_state(&r, &row);
    let (r, c) = (summary(&r), summary(&c));
    assert_eq!(r["ticks"], 3001);
    assert_eq!(r["scans_published"], 61, "{r}"); // 20 Hz over 3 s, from t = 0
    assert_eq!(c["scans_received"], 61, "{c}");
    assert_eq!(c["scans_used"], 61, "{c}");
    assert_eq!((c["scans_refused"].as_u64(), c["stale_scan_answers"].as_u64()), (Some(0), Some(0)), "{c}");
    assert_eq!(c["zero_efforts_sent"], 0, "{c}");
}

/// A lockstep run of `paper` driven by velocity commands, `Twist` or `TwistStamped`.
fn velocity_lockstep(test: u32, stamped: bool) {
    let d = domain(test);
    let set = ["--set", "robot.drive=\"velocity\"", "--set", "simulation.duration=2"];
    let mut flags = vec!["--state-qos", "reliable:100"];
    if stamped {
        flags.push("--stamped");
    }
    let ctrl = spawn(
        &[
            &["controller", "--scenario", "paper", "--output", "twist", "--exact-state", "--timeout", "10"][..],
            &["--exit-after-idle", "1", "--max-wait", "30"][..],
            &set[..],
            &flags[..],
        ]
        .concat(),
        &d,
    );
    let robot = spawn(&[&["robot", "--scenario", "paper", "--lockstep"][..], &set[..], &flags[..]].concat(), &d);
    let r = robot.wait_with_output().unwrap();
    let c = ctrl.wait_with_output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = wmr_scenario::shipped::find("paper").unwrap().text;
    let row = last_row(text, "paper", &["robot.drive=\"velocity\"", "simulation.duration=2"], None);
    assert_final_state(&r, &row);
    let (r, c) = (summary(&r), summary(&c));
    assert_eq!(r["ticks"], 2001);
    // 20 Hz over 2 s: the instants 0, 0.05, ..., 2.0 s are waited for (the last, 2 s, is not
    // applied: no tick follows it), so the controller has answered every instant
    assert_eq!(r["velocity_commands"], 41, "{r}");
    assert_eq!(c["control_steps"], 41, "{c}");
    assert_eq!(c["commands_sent"], 41, "{c}");
    assert_eq!(c["output"], if stamped { "twist_stamped" } else { "twist" });
    assert_eq!(c["zero_efforts_sent"], 0, "{c}");
}

#[test]
fn lockstep_with_twist_ends_at_the_simulators_state() {
    velocity_lockstep(4, false);
}

#[test]
fn lockstep_with_twist_stamped_ends_at_the_simulators_state() {
    velocity_lockstep(5, true);
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    let run = |args: &[&str]| Command::new(BIN).args(args).output().unwrap();
    let o = run(&["controller", "--scenario", "paper", "--laser-pose", "0.1,0"]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("the laser pose is `x,y,yaw`"), "{o:?}");
    let o = run(&["controller", "--scenario", "paper", "--laser-pose", "0.1,0,nan"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a finite number"), "{o:?}");
    let o = run(&["controller", "--scenario", "paper", "--output", "twist"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--output twist needs a velocity-driven robot"), "{o:?}");
    let o = run(&["controller", "--scenario", "paper", "--set", "robot.drive=\"velocity\"", "--output", "efforts"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("use --output twist"), "{o:?}");
    let o = run(&["controller", "--scenario", "paper", "--scan-timeout", "0"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--scan-timeout 0"), "{o:?}");
}
