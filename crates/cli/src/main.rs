//! The `wmr` command-line tool: run scenarios, reproduce Table I, validate and show scenario
//! files. Exit codes: 0 success, 1 a run that failed (diverged, output not writable, avoidance
//! violated when the scenario asks to fail on it), 2 usage and scenario errors.

mod compare;
mod episode;
mod fail;
mod input;
mod many;
mod places;
mod run;
mod slurm;
mod study;
mod workers;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use fail::Fail;

/// Trajectory tracking and obstacle avoidance of a nonholonomic wheeled mobile robot, at the
/// torque level with an extended state observer.
#[derive(Debug, Parser)]
#[command(name = "wmr", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// Options shared by the commands that load a scenario.
#[derive(Debug, Clone, clap::Args)]
struct ScenarioArgs {
    /// Override a scenario key, e.g. `--set robot.mass=12.5` (repeatable; validated like the file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario and write trajectory.csv, summary.json, figures and report.html.
    Run {
        /// A shipped scenario name, a scenario file (.toml), or `-` for standard input.
        #[arg(default_value = "paper")]
        scenario: String,
        /// Output folder (default: out/<scenario name>).
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
        /// Replace the scenario's controller with a named law preset (`wmr laws` lists them).
        #[arg(long, value_name = "NAME")]
        law: Option<String>,
        #[command(flatten)]
        args: ScenarioArgs,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
        /// Also write run.mcap, a recording for Foxglove or Lichtblick (docs/recordings.md).
        #[arg(long)]
        mcap: bool,
        /// Record every N-th logged row in run.mcap (default: every one; the last is always kept).
        #[arg(long, value_name = "N", requires = "mcap", value_parser = clap::value_parser!(u64).range(1..))]
        mcap_every: Option<u64>,
    },
    /// List the shipped scenarios.
    Scenarios,
    /// List the control-law presets that `--law` and `compare --laws` accept.
    Laws,
    /// Run scenarios under several laws with the same seeds and tabulate the results
    /// (`wmr compare table1` reproduces the paper's Table I).
    Compare {
        /// Shipped names or files (default: table1).
        scenarios: Vec<String>,
        /// Laws to compare, comma-separated (default: the scenario's `[compare] laws`, else every law).
        #[arg(long, value_delimiter = ',')]
        laws: Vec<String>,
        /// Output folder (default: out/compare-<names>).
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
        #[command(flatten)]
        args: ScenarioArgs,
    },
    /// Print the fully resolved scenario as TOML (running the output gives identical results).
    Show {
        /// A shipped scenario name, a file, or `-`.
        scenario: String,
        #[command(flatten)]
        args: ScenarioArgs,
    },
    /// Monte Carlo sweep: a base scenario, distributions over its keys, episodes, laws; in
    /// parallel, resumable, byte-identical whatever the thread count.
    Sweep {
        /// The sweep file (TOML).
        file: std::path::PathBuf,
        /// Output folder (default: out/sweep-<file stem>, or .../shard-I-of-N).
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Run only the deterministic slice I of N (episodes with index % N == I).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Fixed override for every episode, e.g. `--set simulation.duration=30` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[command(flatten)]
        slurm: slurm::SlurmArgs,
        /// Run only episode N, exactly as the sweep runs it, and write what `wmr run` writes
        /// (default folder: out/sweep-<file stem>/episode-N-<law>).
        #[arg(long, value_name = "N", conflicts_with = "shard")]
        episode: Option<u64>,
        /// With --episode: the law to run it under (default: the sweep's first law).
        #[arg(long, value_name = "NAME", requires = "episode")]
        law: Option<String>,
    },
    /// A density study: the sweep run at each density of its random field, and the rates of
    /// success, collision, violation, divergence and stuck runs per law against density.
    Study {
        /// The sweep file (TOML); it must have a [random_obstacles] table.
        file: std::path::PathBuf,
        /// The densities, obstacles per m² of the region, comma-separated (e.g. 0.1,0.15,0.2,0.25).
        #[arg(long, value_delimiter = ',', required = true, value_name = "D1,D2,...")]
        densities: Vec<f64>,
        /// Output folder (default: out/study-<file stem>); each density's sweep goes in density-<D>/.
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Fixed override for every episode, e.g. `--set robot.torque_limit=1.5` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Merge the folders of a sharded sweep into the result a single run would give.
    Merge {
        /// The sweep file the shards ran.
        file: std::path::PathBuf,
        /// The shard folders.
        #[arg(required = true)]
        shards: Vec<std::path::PathBuf>,
        /// Output folder (default: out/sweep-<file stem>).
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
    },
    /// Tune gains over a sweep's episodes with a configurable cost (argmin).
    Tune {
        /// The tune file (TOML).
        file: std::path::PathBuf,
        /// Output folder (default: out/tune-<file stem>).
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Ticks per second of the closed loop, with and without logging, and sweep throughput.
    Bench {
        /// A shipped scenario name or a file.
        #[arg(default_value = "paper")]
        scenario: String,
        /// Print one JSON object (top-level `ticks_per_second`: the loop without logging).
        #[arg(long)]
        json: bool,
        /// Timed runs per configuration (after one warm-up run).
        #[arg(long, default_value_t = 7)]
        repeats: usize,
        /// Episodes of the sweep-throughput measurement.
        #[arg(long, default_value_t = 40)]
        episodes: usize,
        /// Replace the scenario's controller with a named law preset (`wmr laws` lists them).
        #[arg(long)]
        law: Option<String>,
        #[command(flatten)]
        args: ScenarioArgs,
    },
    /// Write the browser playground: one self-contained page with the simulator inlined (WebAssembly).
    Playground {
        /// Output folder (default: out/playground); the page is DIR/index.html.
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
    },
    /// Validate scenario files without running them; reports every error at once.
    Check {
        /// Files (or shipped names) to check.
        #[arg(required = true)]
        files: Vec<String>,
        #[command(flatten)]
        args: ScenarioArgs,
    },
}

fn real_main() -> Result<(), Fail> {
    let cli = Cli::try_parse().map_err(Fail::Clap)?;
    match cli.command.unwrap_or(Command::Run {
        scenario: "paper".into(),
        out: None,
        law: None,
        args: ScenarioArgs { set: vec![] },
        quiet: false,
        mcap: false,
        mcap_every: None,
    }) {
        Command::Run { scenario, out, law, args, quiet, mcap, mcap_every } => {
            let mcap = mcap.then(|| wmr_record::McapOptions { every: mcap_every.unwrap_or(1) });
            run::run_command(&scenario, out, law.as_deref(), &args.set, quiet, mcap)
        }
        Command::Laws => {
            let width = wmr_scenario::laws::LAWS.iter().map(|l| l.name.len()).max().unwrap_or(0);
            for l in wmr_scenario::laws::LAWS {
                println!("{:width$}  {}", l.name, l.description);
            }
            Ok(())
        }
        Command::Scenarios => {
            let width = wmr_scenario::shipped::SHIPPED.iter().map(|s| s.name.len()).max().unwrap_or(0);
            for s in wmr_scenario::shipped::SHIPPED {
                println!("{:width$}  {}", s.name, s.summary);
            }
            Ok(())
        }
        Command::Compare { scenarios, laws, out, args } => compare::compare_command(&scenarios, &laws, out, &args.set),
        Command::Sweep { file, out, set, episode: Some(n), law, .. } => {
            episode::episode_command(&file, n, law.as_deref(), out, &set)
        }
        Command::Sweep { file, out, threads, set, slurm, .. } if slurm.slurm.is_some() => {
            slurm::sweep_command(&file, out, threads, &set, &slurm)
        }
        Command::Sweep { file, out, threads, shard, set, .. } => many::sweep_command(&file, out, threads, shard, &set),
        Command::Study { file, densities, out, threads, set } => {
            study::study_command(&file, &densities, out, threads, &set)
        }
        Command::Merge { file, shards, out } => many::merge_command(&file, &shards, out),
        Command::Tune { file, out, threads } => many::tune_command(&file, out, threads),
        Command::Bench { scenario, json, repeats, episodes, law, args } => {
            many::bench_command(&scenario, json, repeats, episodes, law.as_deref(), &args.set)
        }
        Command::Playground { out } => {
            let dir = out.unwrap_or_else(|| std::path::PathBuf::from("out/playground"));
            places::create_dir(&dir)?;
            let page = wmr_playground::write_playground(&dir).map_err(|e| Fail::Run(e.to_string()))?;
            println!("open {}", page.display());
            Ok(())
        }
        Command::Show { scenario, args } => {
            let loaded = input::load(&scenario, &args.set, false)?;
            print!("{}", loaded.scenario.to_toml());
            Ok(())
        }
        Command::Check { files, args } => {
            let mut failed = 0;
            for f in &files {
                match input::load(f, &args.set, false) {
                    Ok(l) => println!(
                        "ok: {} ({} warning{})",
                        f,
                        l.warnings.len(),
                        if l.warnings.len() == 1 { "" } else { "s" }
                    ),
                    Err(e) => {
                        e.report();
                        failed += 1;
                    }
                }
            }
            if failed > 0 {
                Err(Fail::Quiet(2))
            } else {
                Ok(())
            }
        }
    }
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => f.report(),
    }
}
