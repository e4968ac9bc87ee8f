//! Random worlds as a user meets them: one episode of a sweep replayed alone, and the sweep's
//! list of its worst episodes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wmr(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr")).args(args).current_dir(dir).output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-worlds-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn say(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Mixed shapes, a kept-clear end and a torque limit: some episodes fail, and each fails in
/// its own way.
const SWEEP: &str = r#"
base = "paper"
episodes = 4
seed = 3
laws = ["enhanced", "kanayama"]
[set]
"simulation.duration" = 30.0
"robot.torque_limit" = 1.5
[random_obstacles]
density = 0.3
region = [[1.5, 0.5], [6.0, 5.0]]
radius = [0.1, 0.3]
keep_base = false
shapes = ["circle", "polygon", "wall"]
keep_clear_end = true
[success]
max_final_error = 0.05
"#;

/// The rows of a CSV file as maps from column to text.
fn rows(text: &str) -> Vec<Vec<(String, String)>> {
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    rdr.records().map(|r| header.iter().cloned().zip(r.unwrap().iter().map(String::from)).collect()).collect()
}

#[test]
fn one_episode_replays_exactly_as_the_sweep_ran_it() {
    let d = tmp("episode");
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
    let o = wmr(&["sweep", "s.toml", "--out", "sweep", "--threads", "2"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let csv = std::fs::read_to_string(d.join("sweep/episodes.csv")).unwrap();
    for (episode, law) in [(0u64, "kanayama"), (3, "kanayama"), (1, "enhanced")] {
        let out = format!("ep-{episode}-{law}");
        let e = episode.to_string();
        let o = wmr(&["sweep", "s.toml", "--episode", &e, "--law", law, "--out", &out], &d);
        assert!(o.status.success(), "{}", say(&o));
        let json = std::fs::read_to_string(d.join(&out).join("summary.json")).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&json).unwrap();
        // a top-level number as written (serde_json's own parse may be off by an ulp)
        let raw = |col: &str| {
            let at = json.find(&format!("\n  \"{col}\": ")).unwrap() + col.len() + 7;
            json[at..].split([',', '\n']).next().unwrap().to_string()
        };
        let row = rows(&csv)
            .into_iter()
            .find(|r| r[0].1 == e && r[1].1 == law)
            .unwrap_or_else(|| panic!("no record of episode {episode} under {law}"));
        let mut compared = 0;
        for (col, text) in &row {
            let Some(v) = summary.get(col) else { continue };
            match v {
                serde_json::Value::Number(n) if n.is_f64() => {
                    let x: f64 = text.parse().unwrap_or_else(|_| panic!("{col}: {text}"));
                    let y: f64 = raw(col).parse().unwrap();
                    assert_eq!(x.to_bits(), y.to_bits(), "{col}: csv {text}, summary {}", raw(col));
                }
                serde_json::Value::Null => assert_eq!(text, "", "{col}"),
                serde_json::Value::String(s) => assert_eq!(text, s, "{col}"),
                other => assert_eq!(text, &other.to_string(), "{col}"),
            }
            compared += 1;
        }
        assert!(compared >= 20, "only {compared} columns compared");
        // the run says what the sweep made of it
        let failure = &row.iter().find(|(c, _)| c == "failure").unwrap().1;
        let verdict =
            if failure.is_empty() { "in the sweep: a success".to_string() } else { format!("failed ({failure})") };
        assert!(say(&o).contains(&verdict), "{}", say(&o));
        // the episode's scenario.toml reruns it byte for byte
        let again = format!("again-{episode}");
        let r = wmr(&["run", &format!("{out}/scenario.toml"), "--out", &again, "-q"], &d);
        assert!(r.status.success(), "{}", say(&r));
        let a = std::fs::read(d.join(&out).join("trajectory.csv")).unwrap();
        let b = std::fs::read(d.join(&again).join("trajectory.csv")).unwrap();
        assert!(a == b, "wmr run of the episode's scenario.toml gives another trajectory.csv");
        for f in ["report.html", "fig5_path.png", "fig5_path.svg", "scenario.toml"] {
            assert!(d.join(&out).join(f).is_file(), "{f}");
        }
        let scenario = std::fs::read_to_string(d.join(&out).join("scenario.toml")).unwrap();
        assert!(scenario.contains("name = \"random 1\""));
    }
    // mixed shapes reach the scenario as the existing kinds
    let scenario = std::fs::read_to_string(d.join("ep-0-kanayama/scenario.toml")).unwrap();
    for kind in ["circle", "polygon", "segment"] {
        assert!(scenario.contains(&format!("kind = \"{kind}\"")), "{kind}");
    }
    // the default folder, and usage errors
    let o = wmr(&["sweep", "s.toml", "--episode", "0"], &d);
    assert!(o.status.success(), "{}", say(&o));
    assert!(d.join("out/sweep-s/episode-0-enhanced/summary.json").is_file());
    let o = wmr(&["sweep", "s.toml", "--episode", "4"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(say(&o).contains("has 4 episode(s), numbered 0 to 3"), "{}", say(&o));
    let o = wmr(&["sweep", "s.toml", "--episode", "0", "--law", "pd"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(say(&o).contains("its laws are enhanced, kanayama"), "{}", say(&o));
    let o = wmr(&["sweep", "s.toml", "--law", "pd"], &d);
    assert_eq!(o.status.code(), Some(2), "--law needs --episode");
}

#[test]
fn the_report_lists_the_worst_episodes_with_their_commands() {
    let d = tmp("worst");
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
    let o = wmr(&["sweep", "s.toml", "--out", "sweep", "--set", "simulation.duration=20.0"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let html = std::fs::read_to_string(d.join("sweep/report.html")).unwrap();
    let csv = std::fs::read_to_string(d.join("sweep/episodes.csv")).unwrap();
    let worst = &html[html.find("id=\"worst\"").expect("a worst-episodes section")..];
    for law in ["enhanced", "kanayama"] {
        // every episode of the law is listed (4 < 10), failures first
        let section = &worst[worst.find(&format!("id=\"worst-{law}\"")).unwrap()..];
        let section = &section[..section.find("</table>").unwrap()];
        let listed: Vec<u64> = section
            .match_indices("--episode ")
            .map(|(i, _)| section[i + 10..].split(' ').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(listed.len(), 4, "{law}: {listed:?}");
        let failed: Vec<u64> = rows(&csv)
            .iter()
            .filter(|r| r[1].1 == law && !r.iter().find(|(c, _)| c == "failure").unwrap().1.is_empty())
            .map(|r| r[0].1.parse().unwrap())
            .collect();
        let mut first: Vec<u64> = listed[..failed.len()].to_vec();
        first.sort_unstable();
        let mut failed_sorted = failed.clone();
        failed_sorted.sort_unstable();
        assert_eq!(first, failed_sorted, "{law}: the failures come first");
        // the command is exact: the sweep's own --set, the episode, the law, a folder beside the sweep
        let e = listed[0];
        let cmd = format!(
            "wmr sweep s.toml --set simulation.duration=20.0 --episode {e} --law {law} --out sweep/episode-{e}-{law}"
        );
        assert!(section.contains(&cmd), "{law}: no `{cmd}` in\n{section}");
        let args: Vec<&str> = cmd.split(' ').skip(1).collect();
        let o = wmr(&args, &d);
        assert!(o.status.success(), "{}", say(&o));
        assert!(d.join(format!("sweep/episode-{e}-{law}/report.html")).is_file());
    }
}

#[test]
fn a_density_study_is_the_same_whatever_the_threads() {
    let study = |threads: &str| {
        let d = tmp(&format!("study-{threads}"));
        std::fs::write(d.join("s.toml"), SWEEP.replace("episodes = 4", "episodes = 3")).unwrap();
        let o = wmr(
            &[
                "study",
                "s.toml",
                "--densities",
                "0.1,0.3",
                "--threads",
                threads,
                "--out",
                "st",
                "--set",
                "simulation.duration=12.0",
            ],
            &d,
        );
        assert!(o.status.success(), "{}", say(&o));
        d
    };
    let (a, b) = (study("1"), study("2"));
    let files = [
        "study.csv",
        "study.md",
        "study.json",
        "study_rates.svg",
        "study_rates.png",
        "report.html",
        "density-0.1/episodes.csv",
        "density-0.3/episodes.csv",
        "density-0.3/aggregate.json",
        "density-0.3/report.html",
        "density-0.3/sweep.toml",
    ];
    for f in files {
        let (x, y) = (std::fs::read(a.join("st").join(f)).unwrap(), std::fs::read(b.join("st").join(f)).unwrap());
        assert!(x == y, "{f} differs between --threads 1 and 2");
    }
    // a row per (density, law), and its counts are those of the density's own sweep
    let table = rows(&std::fs::read_to_string(a.join("st/study.csv")).unwrap());
    assert_eq!(table.len(), 2 * 2);
    let get = |r: &[(String, String)], c: &str| r.iter().find(|(k, _)| k == c).unwrap().1.clone();
    for r in &table {
        let folder = format!("density-{}", get(r, "density"));
        let episodes = rows(&std::fs::read_to_string(a.join("st").join(&folder).join("episodes.csv")).unwrap());
        let law = get(r, "law");
        let mine: Vec<_> = episodes.iter().filter(|e| get(e, "law") == law).collect();
        let count = |c: &str| mine.iter().filter(|e| get(e, c) == "true").count().to_string();
        assert_eq!(get(r, "episodes"), "3");
        assert_eq!(get(r, "success"), count("success"), "{folder} {law}");
        assert_eq!(get(r, "collided"), count("collided"), "{folder} {law}");
        assert_eq!(get(r, "violated"), count("avoidance_violated"), "{folder} {law}");
        assert_eq!(get(r, "stuck"), count("stuck"), "{folder} {law}");
        let n: f64 = get(r, "valid").parse().unwrap();
        let k: f64 = get(r, "success").parse().unwrap();
        assert_eq!(get(r, "success_rate").parse::<f64>().unwrap(), k / n);
        // 0.1 and 0.3 per m² over 4.5 m x 4.5 m: 2 and 6 obstacles per episode
        let obstacles = if folder == "density-0.1" { "2" } else { "6" };
        assert_eq!(get(r, "obstacles"), obstacles);
        assert!(mine.iter().all(|e| get(e, "obstacles") == obstacles));
    }
    // each density's sweep file replays its episodes
    let o = wmr(&["sweep", "st/density-0.3/sweep.toml", "--episode", "2", "--law", "kanayama", "--out", "ep"], &a);
    assert!(o.status.success(), "{}", say(&o));
    let html = std::fs::read_to_string(a.join("st/density-0.3/report.html")).unwrap();
    assert!(
        html.contains("wmr sweep st/density-0.3/sweep.toml --episode "),
        "the replay commands name the density's file"
    );
    let page = std::fs::read_to_string(a.join("st/report.html")).unwrap();
    assert!(page.contains("href=\"density-0.1/report.html\"") && page.contains("study_rates.svg"));
    // usage errors
    let o = wmr(&["study", "s.toml", "--densities", "0.1,0.1"], &a);
    assert_eq!(o.status.code(), Some(2), "{}", say(&o));
    assert!(say(&o).contains("given twice"));
    let o = wmr(&["study", "s.toml"], &a);
    assert_eq!(o.status.code(), Some(2), "{}", say(&o));
    std::fs::write(a.join("plain.toml"), "base = \"paper\"\nepisodes = 2\n").unwrap();
    let o = wmr(&["study", "plain.toml", "--densities", "0.1"], &a);
    assert_eq!(o.status.code(), Some(2), "{}", say(&o));
    assert!(say(&o).contains("has none"), "{}", say(&o));
}

/// The world in which a velocity-driven box broke `d_s` (issue 24; docs/velocity.md, "The lag in
/// the safety layer"): episode 957 of `sweeps/velocity-clutter-box-velocity.toml` (0.42 m x
/// 0.33 m, 20 Hz commands through the wheel-speed loop, `d_s` 5 cm from the box's edge). Backing
/// at 0.74 m/s, allowed because a 3 rad/s turn kept a corner clear, then told to stop turning,
/// the box came to 2.4 cm of an obstacle while its loop followed. With the speed taken at every
/// rate between the measured and the commanded turn it keeps more than `d_s`.
#[test]
fn a_velocity_driven_box_keeps_d_s_while_its_turn_lags() {
    let d = tmp("box-lag");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps/velocity-clutter-box-velocity.toml");
    let o = wmr(&["sweep", file.to_str().unwrap(), "--episode", "957", "--out", "ep"], &d);
    assert!(o.status.success(), "{}", say(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("ep/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["collided"], false, "{summary}");
    assert_eq!(summary["avoidance_violated"], false, "{summary}");
    let clearance = summary["min_clearance"].as_f64().unwrap();
    assert!(clearance >= 0.05, "min clearance {clearance} m, d_s 0.05 m");
}
