//! `wmr bench`: ticks per second of the closed loop (median of repeated runs after a warm-up),
//! with and without CSV logging, sweep throughput on all cores, and the machine it ran on.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use wmr_scenario::Scenario;
use wmr_sim::{CsvSink, NullSink, Simulation};

/// Timing of one configuration.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// Median ticks per second over the timed runs.
    pub median: f64,
    /// Every timed run's ticks per second.
    pub runs: Vec<f64>,
}

/// Sweep throughput.
#[derive(Clone, Debug, Serialize)]
pub struct SweepTiming {
    /// Episodes run.
    pub episodes: usize,
    /// Worker threads.
    pub threads: usize,
    /// Wall time, s.
    pub seconds: f64,
    /// Episodes per second.
    pub episodes_per_second: f64,
    /// Ticks per second over all threads.
    pub ticks_per_second: f64,
}

/// The machine.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    /// CPU model (from /proc/cpuinfo where available).
    pub cpu: String,
    /// Logical cores.
    pub cores: usize,
    /// Operating system and architecture.
    pub os: String,
}

/// A whole benchmark report; `ticks_per_second` is the closed loop without logging.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Scenario benchmarked.
    pub scenario: String,
    /// Ticks of one run (`N + 1`).
    pub ticks: u64,
    /// Median ticks per second without logging.
    pub ticks_per_second: f64,
    /// Without logging.
    pub no_logging: Timing,
    /// Logging every tick to a CSV file.
    pub csv_logging: Timing,
    /// Sweep throughput.
    pub sweep: SweepTiming,
    /// The machine.
    pub machine: Machine,
    /// wmr's version.
    pub wmr_version: &'static str,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn time_runs(s: &Scenario, repeats: usize, mut one: impl FnMut(&Scenario)) -> Timing {
    one(s); // warm-up
    let ticks = (s.ticks() + 1) as f64;
    let runs: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            one(s);
            ticks / t.elapsed().as_secs_f64()
        })
        .collect();
    let m = median(&mut runs.clone());
    Timing { median: m, runs }
}

/// The machine's description.
pub fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    Machine {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
    }
}

/// One timed run without logging. Never inlined, so that a profiler attributes the run to it
/// (`valgrind --tool=callgrind wmr bench paper --repeats 1 --episodes 1`: its inclusive count
/// over its two calls, the warm-up and the timed run).
#[inline(never)]
pub fn closed_loop(s: &Scenario) -> u64 {
    Simulation::new(s).run(&mut NullSink).map_or(0, |summary| summary.steps)
}

/// One timed run logging every tick to a CSV file at `path`.
#[inline(never)]
fn closed_loop_csv(s: &Scenario, path: &std::path::Path) -> std::io::Result<()> {
    let f = std::fs::File::create(path)?;
    let mut sink = CsvSink::new(std::io::BufWriter::with_capacity(1 << 16, f))?;
    Simulation::new(s).run(&mut sink).map_err(|e| e.0)?;
    sink.into_inner().map(drop)
}

/// Benchmark a scenario: `repeats` timed runs of each configuration, and a sweep of
/// `sweep_episodes` copies of the scenario (distinct seeds) on the current rayon pool.
pub fn bench(
    name: &str,
    s: &Scenario,
    repeats: usize,
    sweep_episodes: usize,
    tmp: &std::path::Path,
) -> std::io::Result<BenchReport> {
    let no_logging = time_runs(s, repeats, |s| {
        closed_loop(s);
    });
    let path = tmp.join("wmr-bench-trajectory.csv");
    let mut io_err = None;
    let csv_logging = time_runs(s, repeats, |s| {
        if let Err(e) = closed_loop_csv(s, &path) {
            io_err = Some(e);
        }
    });
    std::fs::remove_file(&path).ok();
    if let Some(e) = io_err {
        return Err(e);
    }
    let t = Instant::now();
    let ticks: u64 = (0..sweep_episodes)
        .into_par_iter()
        .map(|i| {
            let mut e = s.clone();
            e.simulation.seed = i as u64;
            Simulation::new(&e).run(&mut NullSink).map(|x| x.steps + 1).unwrap_or(0)
        })
        .sum();
    let secs = t.elapsed().as_secs_f64();
    Ok(BenchReport {
        scenario: name.to_string(),
        ticks: s.ticks() + 1,
        ticks_per_second: no_logging.median,
        no_logging,
        csv_logging,
        sweep: SweepTiming {
            episodes: sweep_episodes,
            threads: rayon::current_num_threads(),
            seconds: secs,
            episodes_per_second: sweep_episodes as f64 / secs,
            ticks_per_second: ticks as f64 / secs,
        },
        machine: machine(),
        wmr_version: env!("CARGO_PKG_VERSION"),
    })
}
