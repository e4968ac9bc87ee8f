//! `wmr sweep`, `wmr merge`, `wmr tune`, `wmr bench`: many runs.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use wmr_sim::output::write_atomic;
use wmr_sweep::output::{merge, run_dir, SweepOutput};
use wmr_sweep::run::OWN_LAW;
use wmr_sweep::tune::{Evaluation, Problem, TuneSpec};
use wmr_sweep::Plan;

use crate::fail::Fail;
use crate::input::plan;
use crate::places::{create_dir, default_dir, episode_dir, replay_prefix, shell_word};
use crate::workers::{bar, pool};

fn parse_shard(s: &str) -> Result<(u64, u64), Fail> {
    let bad = || Fail::Usage(format!("--shard {s}: expected I/N with 0 <= I < N"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

fn report(out: &SweepOutput, dir: &Path) {
    for a in &out.aggregates {
        eprintln!(
            "  {:<14} success {:5.1} % [{:.1}, {:.1}] of {} ({} collisions, {} violations, {} invalid)",
            a.law,
            100.0 * a.success_rate,
            100.0 * a.success_interval[0],
            100.0 * a.success_interval[1],
            a.episodes - a.invalid,
            a.collisions,
            a.avoidance_violations,
            a.invalid
        );
        if let Some(n) = &a.navigation {
            let time =
                if n.mean_time_to_goal.is_finite() { format!("{:.1} s", n.mean_time_to_goal) } else { "-".into() };
            eprintln!(
                "  {:<14} benchmark: success {:.1} %, collision {:.1} %, timeout {:.1} %, mean time to goal {time}, mean score {:.3}",
                "",
                100.0 * n.success_rate,
                100.0 * n.collision_rate,
                100.0 * n.timeout_rate,
                n.mean_score
            );
        }
        if let Some(c) = &a.contacts {
            eprintln!("  {:<14} contacts: {} while driving, {} at rest", "", c.driving, c.at_rest);
        }
    }
    println!("wrote {}", dir.display());
}

/// The sweep's figures and report; `replay` starts the command that replays an episode
/// ([`replay_prefix`]).
pub fn sweep_figures(plan: &Plan, out: &SweepOutput, dir: &Path, replay: &str) -> Result<(), Fail> {
    let command = |n: u64, law: &str| {
        let out = shell_word(&episode_dir(dir, n, law).display().to_string());
        format!("{replay} --episode {n} --law {law} --out {out}")
    };
    let sweep = wmr_report::SweepReport {
        title: &plan.base_origin,
        header: &out.header,
        records: &out.records,
        laws: &plan.laws,
        aggregates: &out.aggregates,
        replay: Some(&command),
    };
    wmr_report::write_sweep_report_with(dir, &sweep).map(|_| ()).map_err(|e| Fail::Run(e.to_string()))
}

/// `wmr sweep SWEEP.toml [--out DIR] [--threads N] [--shard I/N]`
pub fn sweep_command(
    file: &Path,
    out: Option<PathBuf>,
    threads: Option<usize>,
    shard: Option<String>,
    set: &[String],
) -> Result<(), Fail> {
    let shard = shard.as_deref().map(parse_shard).transpose()?;
    let law_fn = wmr_scenario::laws::apply_law;
    let plan = plan(file, set, &law_fn, shard)?;
    let dir = out.unwrap_or_else(|| default_dir(file, shard));
    let pool = pool(threads)?;
    let pb = Mutex::new(None::<indicatif::ProgressBar>);
    let result = pool.install(|| {
        run_dir(
            &plan,
            &dir,
            &|| {
                if let Some(p) = pb.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
                    p.inc(1);
                }
            },
            &|done, total| {
                if done > 0 {
                    eprintln!("resuming: {done} of {total} results already in {}", dir.display());
                }
                let b = bar(total as u64, "runs");
                b.set_position(done as u64);
                *pb.lock().unwrap_or_else(|e| e.into_inner()) = Some(b);
            },
        )
    });
    if let Some(p) = pb.lock().unwrap_or_else(|e| e.into_inner()).take() {
        p.finish_and_clear();
    }
    let out = result.map_err(|e| Fail::Run(e.to_string()))?;
    if shard.is_none() {
        sweep_figures(&plan, &out, &dir, &replay_prefix(file, set))?;
    }
    report(&out, &dir);
    Ok(())
}

/// `wmr merge SWEEP.toml SHARD_DIR... --out DIR`
pub fn merge_command(file: &Path, dirs: &[PathBuf], out: Option<PathBuf>) -> Result<(), Fail> {
    let law_fn = wmr_scenario::laws::apply_law;
    let plan = plan(file, &[], &law_fn, None)?;
    let dir = out.unwrap_or_else(|| default_dir(file, None));
    let out = merge(&plan, dirs, &dir).map_err(|e| crate::slurm::merge_failure(file, &dir, e))?;
    sweep_figures(&plan, &out, &dir, &replay_prefix(file, &[]))?;
    report(&out, &dir);
    Ok(())
}

/// `wmr tune TUNE.toml [--out DIR] [--threads N]`
pub fn tune_command(file: &Path, out: Option<PathBuf>, threads: Option<usize>) -> Result<(), Fail> {
    let text =
        std::fs::read_to_string(file).map_err(|e| Fail::Usage(format!("cannot read {}: {e}", file.display())))?;
    let spec = TuneSpec::parse(&text).map_err(|m| Fail::Usage(format!("{}: {m}", file.display())))?;
    let sweep_path = file.parent().unwrap_or(Path::new(".")).join(&spec.sweep);
    let law_fn = wmr_scenario::laws::apply_law;
    let plan = plan(&sweep_path, &[], &law_fn, None)?;
    for p in &spec.param {
        let o = vec![format!("{}={}", p.key, p.low)];
        wmr_scenario::load::from_str(&plan.base_text, &plan.base_origin, &o).map_err(Fail::Scenario)?;
    }
    let stem = file.file_stem().map_or("tune".into(), |s| s.to_string_lossy().to_string());
    let dir = out.unwrap_or_else(|| Path::new("out").join(format!("tune-{stem}")));
    create_dir(&dir)?;
    let pool = pool(threads)?;
    let expected = match spec.method.as_str() {
        "particle-swarm" => spec.iterations * spec.particles as u64 + spec.particles as u64 + 1,
        _ => spec.iterations * (spec.param.len() as u64 + 2) + spec.param.len() as u64 + 2,
    };
    let pb = bar(expected, "evaluations");
    let history = Mutex::new(Vec::new());
    let progress = |e: &Evaluation| {
        pb.inc(1);
        pb.set_message(format!("best {:.4}", e.best));
    };
    let problem = Problem { plan: &plan, spec: &spec, history: &history, progress: &progress };
    let result = pool.install(|| wmr_sweep::tune::tune(problem)).map_err(Fail::Run)?;
    pb.finish_and_clear();
    // the tuned scenario: the base with the fixed overrides and the tuned gains
    let mut o: Vec<String> =
        plan.spec.set.iter().map(|(k, v)| format!("{k}={}", wmr_sweep::episode::value_text(v))).collect();
    o.extend(spec.param.iter().zip(&result.best).map(|(p, x)| format!("{}={x:?}", p.key)));
    let mut tuned =
        wmr_scenario::load::from_str(&plan.base_text, &plan.base_origin, &o).map_err(Fail::Scenario)?.scenario;
    if plan.laws[0] != OWN_LAW {
        law_fn(&mut tuned, &plan.laws[0]).map_err(Fail::Usage)?;
        // re-apply the tuned gains on top of the preset
        let text = tuned.to_toml();
        let g: Vec<String> = spec.param.iter().zip(&result.best).map(|(p, x)| format!("{}={x:?}", p.key)).collect();
        tuned = wmr_scenario::load::from_str(&text, "tuned", &g).map_err(Fail::Scenario)?.scenario;
    }
    tuned.name = format!("{}-tuned", tuned.name);
    tuned.description = format!(
        "{} — gains tuned by `wmr tune {}` (cost {:.6} from {:.6})",
        tuned.description,
        file.display(),
        result.best_cost,
        result.initial_cost
    );
    let io = |p: &Path, e: std::io::Error| Fail::Run(format!("cannot write {}: {e}", p.display()));
    let tuned_path = dir.join("tuned.toml");
    write_atomic(&tuned_path, tuned.to_toml().as_bytes()).map_err(|e| io(&tuned_path, e))?;
    let json_path = dir.join("tune.json");
    let mut j = serde_json::to_string_pretty(&serde_json::json!({
        "params": spec.param.iter().map(|p| &p.key).collect::<Vec<_>>(),
        "result": result,
    }))
    .unwrap_or_default();
    j.push('\n');
    write_atomic(&json_path, j.as_bytes()).map_err(|e| io(&json_path, e))?;
    let figs = wmr_report::write_convergence(
        &dir,
        &result.history.iter().map(|e| (e.n as f64, e.cost, e.best)).collect::<Vec<_>>(),
    )
    .map_err(|e| Fail::Run(e.to_string()))?;
    println!("cost {:.6} -> {:.6} after {} evaluations", result.initial_cost, result.best_cost, result.history.len());
    for (p, x) in spec.param.iter().zip(&result.best) {
        println!("  {} = {x:.6}", p.key);
    }
    println!("wrote {}, {} and {} figures", tuned_path.display(), json_path.display(), figs.len());
    Ok(())
}

/// `wmr bench [SCENARIO] [--json] [--repeats N] [--episodes N]`
pub fn bench_command(
    name: &str,
    json: bool,
    repeats: usize,
    episodes: usize,
    law: Option<&str>,
    set: &[String],
) -> Result<(), Fail> {
    let loaded = crate::input::load_with_law(name, law, set, json)?;
    let r = wmr_sweep::bench::bench(name, &loaded.scenario, repeats, episodes, &std::env::temp_dir())
        .map_err(|e| Fail::Run(format!("benchmark failed: {e}")))?;
    if json {
        println!("{}", serde_json::to_string(&r).unwrap_or_default());
    } else {
        println!("wmr bench {name} ({} ticks per run) on {} ({} cores)", r.ticks, r.machine.cpu, r.machine.cores);
        println!(
            "  closed loop, no logging:  {:>12.0} ticks/s (median of {})",
            r.no_logging.median,
            r.no_logging.runs.len()
        );
        println!(
            "  closed loop, CSV logging: {:>12.0} ticks/s (median of {})",
            r.csv_logging.median,
            r.csv_logging.runs.len()
        );
        println!(
            "  sweep: {} episodes on {} threads in {:.2} s = {:.1} episodes/s ({:.0} ticks/s)",
            r.sweep.episodes, r.sweep.threads, r.sweep.seconds, r.sweep.episodes_per_second, r.sweep.ticks_per_second
        );
    }
    Ok(())
}
