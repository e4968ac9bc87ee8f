//! What the figures of a run cost in a big world: render time and file sizes.
//!
//! `cargo run --release -p wmr-report --example figure-cost -- SCENARIO.toml [DIR]` runs the
//! scenario, then times `write_figures` (Fig. 5-7 and the torques), `write_report` (the same
//! and `report.html` with its replay) and `write_compare_figures` (two copies of the run), and
//! prints the size of every file written. E.g., for 10,000 circles:
//! `wmr sweep sweeps/big-world.toml --episode 0 --out /tmp/big` then
//! `cargo run --release -p wmr-report --example figure-cost -- /tmp/big/scenario.toml`.

use std::time::Instant;

use wmr_sim::{Decimator, Simulation};

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(file) = args.next() else {
        eprintln!("usage: figure-cost SCENARIO.toml [DIR]");
        std::process::exit(2);
    };
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "out/figure-cost".into()));
    let loaded = match wmr_scenario::load::load(&file, &[], None) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut sim = Simulation::new(&loaded.scenario);
    let mut keep = Decimator::for_rows(sim.steps() + 1, 20_000);
    let summary = match sim.run(&mut keep) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let resolved = &sim.scenario;
    let toml = resolved.to_toml();
    let input = wmr_report::ReportInput {
        title: &resolved.name,
        scenario: resolved,
        summary: &summary,
        rows: &keep.rows,
        scenario_toml: &toml,
        scans: &[],
    };
    println!("{file}: {} obstacles, {} rows", resolved.obstacles.len(), keep.rows.len());
    let timed = |what: &str, f: &dyn Fn() -> Result<Vec<std::path::PathBuf>, wmr_report::ReportError>| {
        let t = Instant::now();
        match f() {
            Ok(files) => {
                println!("{what}: {:.2} s", t.elapsed().as_secs_f64());
                for p in files {
                    let size = std::fs::metadata(&p).map_or(0, |m| m.len());
                    println!("  {:>12} bytes  {}", size, p.display());
                }
            }
            Err(e) => {
                eprintln!("{what}: {e}");
                std::process::exit(1);
            }
        }
    };
    timed("write_figures", &|| wmr_report::write_figures(&dir.join("figures"), &input));
    timed("write_report", &|| wmr_report::write_report(&dir.join("report"), &input));
    let run = wmr_report::CompareRun { label: "run", scenario: resolved, rows: &keep.rows, summary: &summary };
    timed("write_compare_figures", &|| {
        wmr_report::write_compare_figures(
            &dir.join("compare"),
            "big",
            &[run, wmr_report::CompareRun { label: "again", ..run }],
        )
    });
}
