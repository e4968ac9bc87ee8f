//! `wmr compare`: every chosen law on every chosen scenario, with the same seeds, as a Markdown
//! and CSV table with overlaid figures. `wmr compare table1` is the paper's Table I, with the
//! published numbers beside ours.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use wmr_scenario::Scenario;
use wmr_sim::output::write_atomic;
use wmr_sim::Summary;

use crate::fail::Fail;
use crate::run::{run_to_dir, RunOutput};

/// Table I of the paper: law, e_x (m), e_y (m), e_theta (rad), jitter. The 3.1400 is the
/// paper's printed value, not an approximation of pi.
#[allow(clippy::approx_constant)]
pub const PAPER_TABLE1: [(&str, f64, f64, f64, &str); 2] =
    [("PD", 0.447, 0.446, 3.1400, "Yes"), ("This paper", 0.400, 0.400, 3.1400, "No")];

/// One finished run of the comparison.
struct Entry {
    group: usize,
    scenario: String,
    law: String,
    resolved: Scenario,
    out: RunOutput,
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or_else(|| "".to_string(), |v| format!("{v}"))
}

/// The CSV columns of the comparison table.
const CSV_HEADER: &str = "scenario,law,status,final_e_x,final_e_y,final_abs_e_theta,final_e_xy,rms_e_x,rms_e_y,rms_e_xy,rms_e_theta,max_e_xy,min_clearance,collided,avoidance_violated,time_in_detection,jitter,effort,max_abs_tau,stuck,stuck_at";

fn csv_row(e: &Entry) -> String {
    let s = &e.out.summary;
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        e.scenario,
        e.law,
        serde_json::to_value(&s.status).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
        s.final_e_x,
        s.final_e_y,
        s.final_abs_e_theta,
        s.final_e_x.hypot(s.final_e_y),
        s.rms_e_x,
        s.rms_e_y,
        s.rms_e_x.hypot(s.rms_e_y),
        s.rms_e_theta,
        s.max_e_xy,
        fmt_opt(s.min_clearance),
        s.collided,
        s.avoidance_violated,
        s.time_in_detection,
        s.jitter,
        s.effort,
        s.max_abs_tau,
        s.stuck,
        fmt_opt(s.stuck_at)
    )
}

fn markdown(entries: &[Entry]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "| scenario | law | final e_x (m) | final e_y (m) | final \\|e_θ\\| (rad) | final \\|e\\| (m) | RMS \\|e\\| (m) | max \\|e\\| (m) | min clearance (m) | collided | avoidance violated | time in detection (s) | jitter (N m/s) | effort (N² m² s) | max \\|τ\\| (N m) | stuck |");
    let _ = writeln!(md, "|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|---:|---:|---:|---:|---|");
    for e in entries {
        let s = &e.out.summary;
        let yes = |b: bool| if b { "**yes**" } else { "no" };
        let _ = writeln!(
            md,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {} | {} | {:.3} | {:.4} | {:.3} | {:.3} | {} |",
            e.scenario,
            e.law,
            s.final_e_x,
            s.final_e_y,
            s.final_abs_e_theta,
            s.final_e_x.hypot(s.final_e_y),
            s.rms_e_x.hypot(s.rms_e_y),
            s.max_e_xy,
            s.min_clearance.map_or("–".to_string(), |c| format!("{c:.4}")),
            yes(s.collided),
            yes(s.avoidance_violated),
            s.time_in_detection,
            s.jitter,
            s.effort,
            s.max_abs_tau,
            s.stuck_at.map_or("no".to_string(), |t| format!("**at {t:.1} s**"))
        );
    }
    md
}

/// Table I: the paper's published rows beside ours.
fn table1_markdown(entries: &[Entry]) -> String {
    let mut md = String::from(
        "## Table I\n\nThe paper reports magnitudes of the final errors; wmr's signed means over the last 5 s are in the CSV \
         (both are negative: the robot lags behind the reference, SPEC S6). Jitter is the total variation of the wheel \
         torques per second (SPEC S9); the paper gives only Yes/No.\n\n\
         | | e_x (m) | e_y (m) | e_θ (rad) | Jitter | min clearance (m) | max \\|τ\\| (N m) |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for (law, ex, ey, et, jit) in PAPER_TABLE1 {
        let ours = entries.iter().find(|e| e.law == if law == "PD" { "pd" } else { "paper" });
        let _ = writeln!(md, "| {law} (paper) | {ex:.3} | {ey:.3} | {et:.4} | {jit} | | |");
        if let Some(e) = ours {
            let s: &Summary = &e.out.summary;
            let _ = writeln!(
                md,
                "| {law} (wmr, `{}`) | {:.3} | {:.3} | {:.4} | {:.3} N m/s | {} | {:.3} |",
                e.law,
                s.final_e_x.abs(),
                s.final_e_y.abs(),
                s.final_abs_e_theta,
                s.jitter,
                s.min_clearance.map_or("–".to_string(), |c| format!("{c:.4}")),
                s.max_abs_tau
            );
        }
    }
    md
}

/// `wmr compare [SCENARIO...] [--laws ...] [--out DIR]`
pub fn compare_command(names: &[String], laws: &[String], out: Option<PathBuf>, set: &[String]) -> Result<(), Fail> {
    let names: Vec<String> = if names.is_empty() { vec!["table1".into()] } else { names.to_vec() };
    let dir =
        out.unwrap_or_else(|| Path::new("out").join(format!("compare-{}", names.join("-").replace(['/', '.'], "_"))));
    crate::places::create_dir(&dir)?;
    let mut entries = Vec::new();
    for (group, name) in names.iter().enumerate() {
        let loaded = crate::input::load(name, set, false)?;
        let base = loaded.scenario;
        let laws: Vec<String> = if !laws.is_empty() {
            laws.to_vec()
        } else if let Some(c) = &base.compare {
            c.laws.clone()
        } else {
            wmr_scenario::laws::names().into_iter().map(String::from).collect()
        };
        for law in &laws {
            let mut s = base.clone();
            wmr_scenario::laws::apply_law(&mut s, law).map_err(Fail::Usage)?;
            let run_dir = dir.join(format!("{}-{}", base.name, law));
            let out = run_to_dir(&s, &run_dir)?;
            eprintln!("  {} under {}: done ({})", base.name, law, run_dir.display());
            entries.push(Entry { group, scenario: base.name.clone(), law: law.clone(), resolved: s.resolve(), out });
        }
    }
    let mut md = format!("# wmr compare: {}\n\n", names.join(", "));
    md.push_str(&markdown(&entries));
    if names.iter().any(|n| n == "table1") {
        md.push('\n');
        md.push_str(&table1_markdown(&entries));
    }
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    for e in &entries {
        csv.push_str(&csv_row(e));
        csv.push('\n');
    }
    let io = |p: &Path, e: std::io::Error| Fail::Run(format!("cannot write {}: {e}", p.display()));
    let md_path = dir.join("compare.md");
    write_atomic(&md_path, md.as_bytes()).map_err(|e| io(&md_path, e))?;
    let csv_path = dir.join("compare.csv");
    write_atomic(&csv_path, csv.as_bytes()).map_err(|e| io(&csv_path, e))?;
    let mut figures = Vec::new();
    for (g, name) in names.iter().enumerate() {
        let group: Vec<&Entry> = entries.iter().filter(|e| e.group == g).collect();
        let stem = group.first().map_or(name.as_str(), |e| e.scenario.as_str()).to_string();
        let runs: Vec<wmr_report::CompareRun> = group
            .iter()
            .map(|e| wmr_report::CompareRun {
                label: &e.law,
                scenario: &e.resolved,
                rows: &e.out.rows,
                summary: &e.out.summary,
            })
            .collect();
        figures.extend(wmr_report::write_compare_figures(&dir, &stem, &runs).map_err(|e| Fail::Run(e.to_string()))?);
    }
    let html = wmr_report::write_compare_report(&dir, &format!("wmr compare: {}", names.join(", ")), &md, &figures)
        .map_err(|e| Fail::Run(e.to_string()))?;
    print!("{md}");
    println!("\nwrote {} and {}; open {}", md_path.display(), csv_path.display(), html.display());
    Ok(())
}
