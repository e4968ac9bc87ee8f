//! Write one run's rows once, as `trajectory.csv` or as `run.mcap`, into memory: the program
//! to count instructions per row with callgrind, which (unlike a wall-clock benchmark) does not
//! depend on the load of a shared machine. The rows are simulated first and the writing is
//! the function `write`, so callgrind can count it alone:
//!
//! ```sh
//! cargo build --release -p wmr-record --example write_once
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*write_once::write*' \
//!     target/release/examples/write_once paper mcap 1
//! ```
//!
//! Arguments: a shipped scenario (`paper`), `csv` or `mcap`, and for `mcap` the decimation
//! (`1`: every row). Prints the rows and the bytes written. The bytes go to `io::sink()`, as
//! in the benchmark's `write_paper` group.
//!
//! `write_once paper race N [EVERY]` instead writes the CSV and the recording alternately, N
//! times each, and prints the fastest and the median time of each: on a machine shared with
//! other jobs both see the same load, and the fastest of many is the least disturbed.

use std::io;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use wmr_record::{write_rows, McapOptions};
use wmr_scenario::{load, Scenario};
use wmr_sim::{CsvSink, Row, Simulation, Sink};

/// Writes the rows; kept out of line so that callgrind can count it alone.
#[inline(never)]
fn write(format: &str, scenario: &Scenario, rows: &[Row], every: u64) -> io::Result<u64> {
    let mut out = Counter(0);
    if format == "csv" {
        let mut sink = CsvSink::new(&mut out)?;
        for r in rows {
            sink.row(r)?;
        }
        sink.finish()?;
        sink.into_inner()?;
    } else {
        write_rows(&mut out, scenario, rows.iter().copied(), &McapOptions { every })?;
    }
    Ok(out.0)
}

/// Counts the bytes written and drops them.
struct Counter(u64);

impl io::Write for Counter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The fastest and the median of `times`.
fn fastest_and_median(mut times: Vec<Duration>) -> (f64, f64) {
    times.sort_unstable();
    (times[0].as_secs_f64() * 1e3, times[times.len() / 2].as_secs_f64() * 1e3)
}

/// Write the CSV and the recording alternately, `n` times each.
fn race(scenario: &Scenario, rows: &[Row], n: usize, every: u64) -> io::Result<()> {
    let (mut csv, mut mcap) = (Vec::new(), Vec::new());
    for _ in 0..n.max(1) {
        for (format, times) in [("csv", &mut csv), ("mcap", &mut mcap)] {
            let t = Instant::now();
            write(format, scenario, rows, every)?;
            times.push(t.elapsed());
        }
    }
    for (name, times) in [("trajectory.csv", csv), ("run.mcap", mcap)] {
        let (fastest, median) = fastest_and_median(times);
        println!("{name}: fastest {fastest:.1} ms, median {median:.1} ms of {n}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(name), Some(format)) = (args.first(), args.get(1)) else {
        eprintln!("usage: write_once SCENARIO csv|mcap [EVERY] | write_once SCENARIO race N [EVERY]");
        return ExitCode::from(2);
    };
    let n = match (format.as_str(), args.get(2).map(|n| n.parse::<usize>())) {
        ("race", Some(Ok(n))) if n >= 1 => n,
        ("race", _) => {
            eprintln!("write_once: race N needs a whole number N of at least 1");
            return ExitCode::from(2);
        }
        _ => 0,
    };
    let every_at = if format == "race" { 3 } else { 2 };
    let every = match args.get(every_at).map(|e| e.parse::<u64>()) {
        None => 1,
        Some(Ok(e)) if e >= 1 => e,
        Some(_) => {
            eprintln!("write_once: EVERY must be a whole number of at least 1");
            return ExitCode::from(2);
        }
    };
    if !["csv", "mcap", "race"].contains(&format.as_str()) {
        eprintln!("write_once: the format is csv, mcap or race, not {format}");
        return ExitCode::from(2);
    }
    let scenario = match load::from_shipped(name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("write_once: {e}");
            return ExitCode::from(2);
        }
    };
    struct Keep(Vec<Row>);
    impl Sink for Keep {
        fn row(&mut self, row: &Row) -> io::Result<()> {
            self.0.push(*row);
            Ok(())
        }
    }
    let mut sim = Simulation::new(&scenario);
    let mut keep = Keep(Vec::new());
    if let Err(e) = sim.run(&mut keep) {
        eprintln!("write_once: {}", e.0);
        return ExitCode::from(1);
    }
    let done = if format == "race" {
        race(&sim.scenario, &keep.0, n, every).map(|()| None)
    } else {
        write(format, &sim.scenario, &keep.0, every).map(Some)
    };
    match done {
        Ok(bytes) => {
            if let Some(bytes) = bytes {
                println!("{name} {format} every {every}: {} rows, {bytes} bytes", keep.0.len());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("write_once: {e}");
            ExitCode::from(1)
        }
    }
}
