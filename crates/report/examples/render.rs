//! Render the report of a shipped scenario: `cargo run -p wmr-report --example render -- paper out/paper`.
//! (The `wmr run` command does the same and also writes the trajectory and summary.)

use wmr_scenario::load;

use wmr_sim::{Decimator, Simulation};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper".into());
    let dir = args.next().unwrap_or_else(|| format!("out/{name}"));
    let scenario = match load::from_shipped(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{name}: {:?}", e.diagnostics);
            std::process::exit(2);
        }
    };
    let mut sim = Simulation::new(&scenario);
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
    match wmr_report::write_report(std::path::Path::new(&dir), &input) {
        Ok(files) => files.iter().for_each(|f| println!("{}", f.display())),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
