//! Sweeps: byte-identical whatever the thread count, shards merge into the single run's
//! files, an interrupted sweep resumes without rerunning finished episodes.

use std::path::{Path, PathBuf};

use wmr_scenario::scenario::LawKind;
use wmr_scenario::Scenario;
use wmr_sweep::output::{merge, run_dir};
use wmr_sweep::{Plan, SweepSpec};

fn law(s: &mut Scenario, name: &str) -> Result<(), String> {
    s.controller.law = match name {
        "paper" => LawKind::Eso,
        "pd" => LawKind::Pd,
        _ => return Err(format!("unknown law {name}")),
    };
    Ok(())
}

const SWEEP: &str = r#"
base = "paper"
episodes = 12
seed = 5
laws = ["paper", "pd"]

[set]
"simulation.duration" = 2.0
"sensors.noise_std_v" = 0.002

[[vary]]
key = "robot.mass"
dist = "uniform"
low = 8.0
high = 14.0

[[vary]]
key = "observer.beta01"
dist = "grid"
values = [40.0, 60.0]

[random_obstacles]
count = 3
region = [[2.0, 0.5], [5.0, 3.5]]
radius = [0.1, 0.2]
"#;

fn plan(shard: Option<(u64, u64)>) -> Plan<'static> {
    Plan {
        spec: SweepSpec::parse(SWEEP).unwrap(),
        base_text: wmr_scenario::shipped::find("paper").unwrap().text.to_string(),
        base_origin: "paper".into(),
        laws: vec!["paper".into(), "pd".into()],
        law_fn: &law,
        shard,
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-sweep-test-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn run_with_threads(threads: usize, dir: &Path) -> String {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| run_dir(&plan(None), dir, &|| {}, &|_, _| {})).unwrap();
    std::fs::read_to_string(dir.join("episodes.csv")).unwrap()
}

#[test]
fn identical_whatever_the_thread_count() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    let one = run_with_threads(1, &a);
    let two = run_with_threads(2, &b);
    assert_eq!(one, two);
    assert_eq!(one.lines().count(), 1 + 12 * 2);
    assert_eq!(std::fs::read(a.join("aggregate.json")).unwrap(), std::fs::read(b.join("aggregate.json")).unwrap());
    // every episode carries 1 base obstacle + 3 random ones
    assert!(one.lines().skip(1).all(|l| l.contains(",4,")), "{one}");
}

#[test]
fn shards_merge_into_the_single_run() {
    let single = tmp("single");
    let whole = run_with_threads(2, &single);
    let dirs: Vec<PathBuf> = (0..3).map(|i| tmp(&format!("shard{i}"))).collect();
    for (i, d) in dirs.iter().enumerate() {
        run_dir(&plan(Some((i as u64, 3))), d, &|| {}, &|_, _| {}).unwrap();
    }
    let merged = tmp("merged");
    merge(&plan(None), &dirs, &merged).unwrap();
    assert_eq!(std::fs::read_to_string(merged.join("episodes.csv")).unwrap(), whole);
    for f in ["aggregate.json", "aggregate.md", "sweep.json"] {
        assert_eq!(std::fs::read(merged.join(f)).unwrap(), std::fs::read(single.join(f)).unwrap(), "{f}");
    }
    // a missing shard is refused
    let err = merge(&plan(None), &dirs[..2], &tmp("bad")).err().unwrap().to_string();
    assert!(err.contains("missing"), "{err}");
}

#[test]
fn resume_skips_finished_episodes() {
    let full = tmp("full");
    let whole = run_with_threads(2, &full);
    // simulate an interruption: a journal with 5 finished records and a torn sixth line
    let dir = tmp("resume");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(full.join("sweep.json"), dir.join("sweep.json")).unwrap();
    let body: Vec<&str> = whole.lines().skip(1).collect();
    let mut journal: String = body[..5].iter().map(|l| format!("{l}\n")).collect();
    journal.push_str(&body[5][..10]);
    std::fs::write(dir.join("episodes.journal.csv"), journal).unwrap();
    let ran = std::sync::atomic::AtomicUsize::new(0);
    let out = run_dir(
        &plan(None),
        &dir,
        &|| {
            ran.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(out.resumed, 5);
    assert_eq!(ran.load(std::sync::atomic::Ordering::SeqCst), 24 - 5);
    assert_eq!(std::fs::read_to_string(dir.join("episodes.csv")).unwrap(), whole);
    assert!(!dir.join("episodes.journal.csv").exists());
    // a different sweep in the same folder is refused
    let mut other = plan(None);
    other.spec.seed = 6;
    assert!(run_dir(&other, &dir, &|| {}, &|_, _| {}).is_err());
}

#[test]
fn overrides_apply_on_top_of_the_law_preset() {
    // a preset sets the gains; a sweep (or the tuner) must be able to vary them
    let mut spec =
        SweepSpec::parse("base = 'paper'\nepisodes = 1\nlaws = ['pd']\n[set]\n'controller.pd.kp' = 9.5\n").unwrap();
    spec.laws = vec!["pd".into()];
    let law = |s: &mut Scenario, _: &str| -> Result<(), String> {
        s.controller.law = LawKind::Pd;
        s.controller.pd.kp = 1.0;
        Ok(())
    };
    let plan = Plan {
        spec,
        base_text: wmr_scenario::shipped::find("paper").unwrap().text.to_string(),
        base_origin: "paper".into(),
        laws: vec!["pd".into()],
        law_fn: &law,
        shard: None,
    };
    let (s, _) = plan.scenario(0, "pd").unwrap();
    assert_eq!(s.controller.law, LawKind::Pd);
    assert_eq!(s.controller.pd.kp, 9.5);
}

#[test]
fn a_law_set_applies_to_its_law_alone_and_names_a_law_of_the_sweep() {
    let dir = std::env::temp_dir();
    let text = "base = 'paper'\nepisodes = 1\nlaws = ['paper', 'pd']\n[set]\n'simulation.duration' = 2.0\n\
                [law_set.pd]\n'controller.pd.kp' = 9.5\n'simulation.duration' = 3.0\n";
    let (plan, warning) = Plan::from_text(text, "s.toml", &dir, &[], &wmr_scenario::laws::apply_law, None).unwrap();
    assert!(warning.is_none(), "{warning:?}");
    let (pd, _) = plan.scenario(0, "pd").unwrap();
    let (paper, _) = plan.scenario(0, "paper").unwrap();
    // the law's own overrides win over [set] for that law, and leave the other as it was
    assert_eq!((pd.controller.pd.kp, pd.simulation.duration), (9.5, 3.0));
    let preset = wmr_scenario::laws::preset("paper").unwrap().0;
    assert_eq!((paper.controller.pd.kp, paper.simulation.duration), (preset.pd.kp, 2.0));
    // a law that is not in `laws`, and a key that does not exist, are refused before any run
    let stray = text.replace("[law_set.pd]", "[law_set.dwa]");
    match Plan::from_text(&stray, "s.toml", &dir, &[], &wmr_scenario::laws::apply_law, None) {
        Err(wmr_sweep::run::PlanError::Usage(m)) => {
            assert!(m.contains("law_set.dwa") && m.contains("paper, pd"), "{m}")
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    let typo = text.replace("controller.pd.kp'", "controller.pd.kpp'");
    match Plan::from_text(&typo, "s.toml", &dir, &[], &wmr_scenario::laws::apply_law, None) {
        Err(wmr_sweep::run::PlanError::Usage(m)) => {
            assert!(m.contains("[law_set.pd]") && m.contains("kpp") && m.contains("did you mean `kp`"), "{m}")
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
}

/// Every sweep file the repository ships (`sweeps/*.toml`) plans as `wmr sweep` plans it: it
/// parses, its base loads with its `[set]` overrides, its laws are presets, and episode 0
/// builds. A key renamed in a scenario table would otherwise leave a shipped sweep that fails
/// only when somebody runs it.
#[test]
fn every_shipped_sweep_file_plans() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut sweeps = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        // the folder also holds the scenarios sweeps start from (jackal.toml): a sweep has a base
        let table: toml::Table = toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        if !table.contains_key("base") {
            continue;
        }
        sweeps += 1;
        let origin = f.display().to_string();
        match Plan::from_text(&text, &origin, &dir, &[], &wmr_scenario::laws::apply_law, None) {
            Ok((_, None)) => {}
            Ok((_, Some(warning))) => panic!("{origin}: episode 0 does not build: {warning}"),
            Err(wmr_sweep::run::PlanError::Scenario(e)) => panic!("{origin}: its base with its [set]:\n{e}"),
            Err(e) => panic!("{origin}: {e:?}"),
        }
    }
    assert!(sweeps >= 20, "{sweeps} sweep files in {}", dir.display());
}
