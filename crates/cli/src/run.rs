//! `wmr run`: one scenario into an output folder (SPEC S11).

use std::path::{Path, PathBuf};

use wmr_record::{McapOptions, McapSink};
use wmr_scenario::Scenario;
use wmr_sim::output::{write_atomic, AtomicFile};
use wmr_sim::sink::Tee;
use wmr_sim::{CsvSink, Decimator, NullSink, Row, ScanKeeper, Simulation, Sink, Status, Summary};

use crate::fail::Fail;
use crate::places::create_dir;

/// Most rows kept in memory for the figures, however long the run.
pub const FIGURE_ROWS: u64 = 20_000;

/// Most lidar scans kept in memory for Fig. 5 and the replay, however long the run.
pub const KEPT_SCANS: u64 = 300;

/// Most beams of each kept scan (evenly spaced over the fan).
pub const KEPT_BEAMS: usize = 240;

/// What one run produced.
pub struct RunOutput {
    /// The metrics.
    pub summary: Summary,
    /// The decimated trajectory used for the figures.
    pub rows: Vec<Row>,
}

/// `summary.json`: the S9 metrics under their names, then the resolved scenario.
pub fn summary_json(summary: &Summary, scenario: &Scenario) -> String {
    let mut v = serde_json::to_value(summary).unwrap_or_default();
    if let serde_json::Value::Object(m) = &mut v {
        m.insert("wmr_version".into(), env!("CARGO_PKG_VERSION").into());
        m.insert("scenario".into(), serde_json::to_value(scenario).unwrap_or_default());
    }
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// Run a (loaded, validated) scenario, writing every S11 output into `dir`.
pub fn run_to_dir(scenario: &Scenario, dir: &Path) -> Result<RunOutput, Fail> {
    run_to_dir_with(scenario, dir, None)
}

/// [`run_to_dir`], and with `mcap` also the recording `run.mcap` (wmr-record).
pub fn run_to_dir_with(scenario: &Scenario, dir: &Path, mcap: Option<McapOptions>) -> Result<RunOutput, Fail> {
    create_dir(dir)?;
    let io = |what: &Path, e: std::io::Error| Fail::Run(format!("cannot write {}: {e}", what.display()));
    let traj = dir.join("trajectory.csv");
    let file = AtomicFile::create(&traj).map_err(|e| io(&traj, e))?;
    let mut csv = CsvSink::new(file).map_err(|e| io(&traj, e))?;
    let mut sim = Simulation::new(scenario);
    let logged = sim.steps() / scenario.simulation.log_every.max(1) + 2;
    let mut keep = Decimator::for_rows(logged, FIGURE_ROWS);
    let expected_scans =
        scenario.sensors.lidar.map_or(0, |l| (l.rate * scenario.simulation.duration).floor().max(0.0) as u64 + 1);
    let mut scans = ScanKeeper::for_scans(expected_scans, KEPT_SCANS, KEPT_BEAMS);
    let rec_path = dir.join(wmr_record::FILE_NAME);
    let mut rec = match mcap {
        Some(o) => {
            let file = AtomicFile::create(&rec_path).map_err(|e| io(&rec_path, e))?;
            Some(McapSink::new(file, &sim.scenario, &o).map_err(|e| io(&rec_path, e))?)
        }
        None => None,
    };
    let mut none = NullSink;
    let extra: &mut dyn Sink = match &mut rec {
        Some(r) => r,
        None => &mut none,
    };
    let summary =
        sim.run(&mut Tee(&mut csv, &mut Tee(&mut Tee(&mut keep, &mut scans), extra))).map_err(|e| match &rec {
            Some(_) => Fail::Run(format!("cannot write {} or {}: {}", traj.display(), rec_path.display(), e.0)),
            None => io(&traj, e.0),
        })?;
    csv.into_inner().and_then(AtomicFile::commit).map_err(|e| io(&traj, e))?;
    if let Some(r) = rec {
        r.into_inner().and_then(AtomicFile::commit).map_err(|e| io(&rec_path, e))?;
    }
    let resolved = &sim.scenario;
    let summary_path = dir.join("summary.json");
    write_atomic(&summary_path, summary_json(&summary, resolved).as_bytes()).map_err(|e| io(&summary_path, e))?;
    let toml = resolved.to_toml();
    let scenario_path = dir.join("scenario.toml");
    write_atomic(&scenario_path, toml.as_bytes()).map_err(|e| io(&scenario_path, e))?;
    let input = wmr_report::ReportInput {
        title: &resolved.name,
        scenario: resolved,
        summary: &summary,
        rows: &keep.rows,
        scenario_toml: &toml,
        scans: &scans.scans,
    };
    wmr_report::write_report(dir, &input).map_err(|e| Fail::Run(e.to_string()))?;
    Ok(RunOutput { summary, rows: keep.rows })
}

/// A number with its unit, or `none`.
fn opt(x: Option<f64>, unit: &str) -> String {
    x.map_or("none".to_string(), |v| format!("{v:.4} {unit}"))
}

/// The short human summary printed after a run.
pub fn describe(name: &str, dir: &Path, s: &Summary) -> String {
    let yes = |b: bool| if b { "yes" } else { "no" };
    let status = match s.status {
        Status::Completed => format!("completed {} steps in {:.2} s", s.steps, s.wall_seconds),
        Status::Diverged => format!(
            "DIVERGED at t = {:.3} s: {}",
            s.stopped_at.unwrap_or(f64::NAN),
            s.reason.as_deref().unwrap_or("unknown reason")
        ),
        Status::ReachedGoal => format!(
            "reached the goal at t = {:.3} s ({} steps in {:.2} s)",
            s.time_to_goal.unwrap_or(f64::NAN),
            s.steps,
            s.wall_seconds
        ),
    };
    format!(
        "wmr run {name} -> {dir}\n  {status}\n  final e_x {:.4} m, e_y {:.4} m, |e_theta| {:.4} rad (means over the last 5 s)\n  min clearance {}, collided {}, avoidance violated {}, time in detection {:.3} s\n  jitter {:.4} N m/s, max |tau| {:.4} N m, effort {:.4} N^2 m^2 s\n  open {}",
        s.final_e_x,
        s.final_e_y,
        s.final_abs_e_theta,
        opt(s.min_clearance, "m"),
        yes(s.collided),
        yes(s.avoidance_violated),
        s.time_in_detection,
        s.jitter,
        s.max_abs_tau,
        s.effort,
        dir.join("report.html").display(),
        dir = dir.display(),
    )
}

/// `wmr run SCENARIO [--out DIR] [--law NAME] [--set k=v]... [--mcap [--mcap-every N]]`
pub fn run_command(
    name: &str,
    out: Option<PathBuf>,
    law: Option<&str>,
    set: &[String],
    quiet: bool,
    mcap: Option<McapOptions>,
) -> Result<(), Fail> {
    let loaded = crate::input::load_with_law(name, law, set, quiet)?;
    let scenario = loaded.scenario;
    let default_dir = match law {
        Some(l) => Path::new("out").join(format!("{}-{l}", scenario.name)),
        None => Path::new("out").join(&scenario.name),
    };
    let dir = out.unwrap_or(default_dir);
    let result = run_to_dir_with(&scenario, &dir, mcap)?;
    if !quiet {
        println!("{}", describe(name, &dir, &result.summary));
    }
    if result.summary.avoidance_violated && !quiet {
        eprintln!("warning: the avoidance region (L <= d_s) was entered during the run (see summary.json)");
    }
    match result.summary.failure(&scenario) {
        Some(m) => Err(Fail::Run(m)),
        None => Ok(()),
    }
}
