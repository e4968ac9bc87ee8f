//! The closed loop in a plain Rust program built with this crate's dependencies and profile:
//! `cargo run --release --example native -- SCENARIO [REPEATS] [--csv FILE]`. Prints the
//! median time of a run without logging, for comparing the extension's speed with native code,
//! and writes the trajectory as the CLI does when `--csv` is given.

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().cloned().unwrap_or_else(|| "paper".into());
    let repeats: usize = args.get(1).and_then(|r| r.parse().ok()).unwrap_or(5).max(1);
    let scenario = match wmr_scenario::load::load(&name, &[], None) {
        Ok(l) => l.scenario,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Some(i) = args.iter().position(|a| a == "--csv") {
        let path = args.get(i + 1).expect("--csv FILE");
        let file = std::io::BufWriter::new(std::fs::File::create(path).expect("create the CSV file"));
        let mut sink = wmr_sim::CsvSink::new(file).expect("write the header");
        wmr_sim::Simulation::new(&scenario).run(&mut sink).expect("write the CSV");
        sink.into_inner().expect("flush the CSV");
    }
    let mut times = Vec::new();
    for _ in 0..repeats {
        let t = Instant::now();
        let s = wmr_sim::Simulation::new(&scenario).run(&mut wmr_sim::NullSink).expect("NullSink cannot fail");
        times.push(t.elapsed().as_secs_f64());
        assert_eq!(s.steps, scenario.ticks());
    }
    times.sort_by(f64::total_cmp);
    println!("{name}: median {:.4} s, min {:.4} s over {repeats} runs", times[times.len() / 2], times[0]);
}
