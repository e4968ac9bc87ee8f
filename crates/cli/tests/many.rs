//! `wmr sweep`, `merge`, `tune` and `bench` as a user runs them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wmr(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr")).args(args).current_dir(dir).output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-many-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn say(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

const SWEEP: &str = r#"
base = "paper"
episodes = 6
seed = 2
laws = ["paper", "enhanced"]
[set]
"simulation.duration" = 2.0
[[vary]]
key = "robot.mass"
dist = "uniform"
low = 8.0
high = 14.0
"#;

#[test]
fn sweep_threads_shards_and_merge_agree() {
    let d = tmp("sweep");
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
    let one = wmr(&["sweep", "s.toml", "--threads", "1", "--out", "one"], &d);
    assert!(one.status.success(), "{}", say(&one));
    let two = wmr(&["sweep", "s.toml", "--threads", "2", "--out", "two"], &d);
    assert!(two.status.success(), "{}", say(&two));
    let read = |p: &str| std::fs::read(d.join(p)).unwrap();
    assert_eq!(read("one/episodes.csv"), read("two/episodes.csv"));
    assert_eq!(read("one/aggregate.json"), read("two/aggregate.json"));
    assert!(d.join("one/report.html").is_file() && d.join("one/sweep_final_error_hist.png").is_file());
    for i in 0..3 {
        let o = wmr(&["sweep", "s.toml", "--shard", &format!("{i}/3"), "--out", &format!("shard{i}")], &d);
        assert!(o.status.success(), "{}", say(&o));
    }
    let m = wmr(&["merge", "s.toml", "shard0", "shard1", "shard2", "--out", "merged"], &d);
    assert!(m.status.success(), "{}", say(&m));
    assert_eq!(read("merged/episodes.csv"), read("one/episodes.csv"));
    assert_eq!(read("merged/aggregate.md"), read("one/aggregate.md"));
    // a second run of the same sweep reruns nothing
    let again = wmr(&["sweep", "s.toml", "--out", "one"], &d);
    assert!(say(&again).contains("resuming: 12 of 12"), "{}", say(&again));
    // a bad shard is a usage error
    let bad = wmr(&["sweep", "s.toml", "--shard", "3/3"], &d);
    assert_eq!(bad.status.code(), Some(2), "{}", say(&bad));
}

#[test]
fn tune_writes_a_runnable_scenario() {
    let d = tmp("tune");
    std::fs::write(d.join("s.toml"), SWEEP.replace("laws = [\"paper\", \"enhanced\"]", "laws = [\"enhanced\"]"))
        .unwrap();
    std::fs::write(
        d.join("t.toml"),
        "sweep = \"s.toml\"\niterations = 3\n[[param]]\nkey = \"controller.eso.k3\"\nlow = 2.0\nhigh = 10.0\n",
    )
    .unwrap();
    let o = wmr(&["tune", "t.toml", "--out", "tuned"], &d);
    assert!(o.status.success(), "{}", say(&o));
    assert!(d.join("tuned/convergence.png").is_file());
    let tuned = std::fs::read_to_string(d.join("tuned/tuned.toml")).unwrap();
    assert!(tuned.contains("heading = \"forward\""), "the enhanced preset is kept");
    let r = wmr(&["run", "tuned/tuned.toml", "--out", "run", "-q"], &d);
    assert!(r.status.success(), "{}", say(&r));
}

#[test]
fn bench_json_has_ticks_per_second() {
    let d = tmp("bench");
    let o =
        wmr(&["bench", "paper", "--json", "--repeats", "1", "--episodes", "2", "--set", "simulation.duration=1"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["ticks_per_second"].as_f64().unwrap() > 1e4);
    assert!(v["csv_logging"]["median"].as_f64().unwrap() > 1e3);
    assert_eq!(v["ticks"], 1001);
    assert!(v["machine"]["cores"].as_u64().unwrap() >= 1);
}
