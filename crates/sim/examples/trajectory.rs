//! Write the trajectory of a shipped scenario as CSV to standard output, with no figures:
//! `cargo run --release -p wmr-sim --example trajectory -- paper > paper.csv`.

use std::io::Write;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "paper".into());
    let scenario = match wmr_scenario::load::from_shipped(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let stdout = std::io::stdout().lock();
    let mut sink = wmr_sim::CsvSink::new(stdout).expect("stdout");
    wmr_sim::Simulation::new(&scenario).run(&mut sink).expect("write");
    sink.into_inner().and_then(|mut w| w.flush()).expect("flush");
}
