//! `wmr study FILE --densities D1,D2,... [--out DIR] [--threads N] [--set K=V]...`: a sweep
//! run at each density of its random field, and the rates per law against density.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use wmr_sim::output::write_atomic;
use wmr_sweep::output::run_dir;
use wmr_sweep::study::{at_density, check_densities, folder_name, points, write_tables};
use wmr_sweep::{Plan, SweepSpec};

use crate::fail::Fail;

/// The sweep file of one density, written into its folder so that
/// `wmr sweep DIR/sweep.toml --episode N` replays an episode of it: the spec as TOML, its
/// `base` made absolute when it is a file (so that it resolves from the new folder).
fn sweep_file(spec: &SweepSpec, base_origin: &str) -> Result<String, Fail> {
    let mut spec = spec.clone();
    if wmr_scenario::shipped::find(&spec.base).is_none() {
        let abs = std::fs::canonicalize(base_origin)
            .map_err(|e| Fail::Run(format!("cannot find the base scenario {base_origin}: {e}")))?;
        spec.base = abs.display().to_string();
    }
    let text = toml::to_string(&spec).map_err(|e| Fail::Run(format!("cannot write the sweep file: {e}")))?;
    Ok(format!("# One density of a `wmr study`: run alone with `wmr sweep` (e.g. `--episode N --law L`).\n{text}"))
}

/// `wmr study FILE --densities D1,D2,... [--out DIR] [--threads N] [--set K=V]...`
pub fn study_command(
    file: &Path,
    densities: &[f64],
    out: Option<PathBuf>,
    threads: Option<usize>,
    set: &[String],
) -> Result<(), Fail> {
    check_densities(densities).map_err(|m| Fail::Usage(format!("--densities: {m}")))?;
    let law_fn = wmr_scenario::laws::apply_law;
    let base = crate::input::plan(file, set, &law_fn, None)?;
    if base.spec.random_obstacles.is_none() {
        return Err(Fail::Usage(format!(
            "{}: a density study varies the density of [random_obstacles], and this sweep has none",
            file.display()
        )));
    }
    let stem = file.file_stem().map_or("study".into(), |s| s.to_string_lossy().to_string());
    let dir = out.unwrap_or_else(|| Path::new("out").join(format!("study-{stem}")));
    crate::places::create_dir(&dir)?;
    let pool = crate::workers::pool(threads)?;
    let mut all = Vec::new();
    for &d in densities {
        let spec = at_density(&base.spec, d).map_err(|m| Fail::Usage(format!("{}: {m}", file.display())))?;
        let plan = Plan {
            spec,
            base_text: base.base_text.clone(),
            base_origin: base.base_origin.clone(),
            laws: base.laws.clone(),
            law_fn: &law_fn,
            shard: None,
        };
        if let Err(m) = plan.scenario(0, &plan.laws[0]) {
            eprintln!("warning: density {d}: episode 0 cannot be built: {m}");
        }
        let folder = folder_name(d);
        let sub = dir.join(&folder);
        crate::places::create_dir(&sub)?;
        let toml_path = sub.join("sweep.toml");
        write_atomic(&toml_path, sweep_file(&plan.spec, &plan.base_origin)?.as_bytes())
            .map_err(|e| Fail::Run(format!("cannot write {}: {e}", toml_path.display())))?;
        let pb = Mutex::new(None::<indicatif::ProgressBar>);
        let result = pool.install(|| {
            run_dir(
                &plan,
                &sub,
                &|| {
                    if let Some(p) = pb.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
                        p.inc(1);
                    }
                },
                &|done, total| {
                    let b = crate::workers::bar(total as u64, &format!("runs at density {d}"));
                    b.set_position(done as u64);
                    *pb.lock().unwrap_or_else(|e| e.into_inner()) = Some(b);
                },
            )
        });
        if let Some(p) = pb.lock().unwrap_or_else(|e| e.into_inner()).take() {
            p.finish_and_clear();
        }
        let swept = result.map_err(|e| Fail::Run(e.to_string()))?;
        crate::many::sweep_figures(&plan, &swept, &sub, &crate::places::replay_prefix(&toml_path, &[]))?;
        for a in &swept.aggregates {
            eprintln!(
                "  density {d:<6} {:<14} success {:5.1} % ({} collided, {} violated, {} diverged, {} stuck, {} invalid)",
                a.law,
                100.0 * a.success_rate,
                a.collisions,
                a.avoidance_violations,
                a.diverged,
                a.stuck,
                a.invalid
            );
        }
        all.extend(points(&plan.spec, &folder, &swept.aggregates));
    }
    let title = format!("wmr study: {} ({} episodes per density)", file.display(), base.spec.episodes);
    write_tables(&dir, &title, &base.spec, &all).map_err(|e| Fail::Run(e.to_string()))?;
    wmr_report::write_study_report(&dir, &title, &all).map_err(|e| Fail::Run(e.to_string()))?;
    println!("wrote {} (open {})", dir.display(), dir.join("report.html").display());
    Ok(())
}
