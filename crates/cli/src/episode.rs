//! `wmr sweep FILE --episode N [--law L] [--out DIR]`: one episode of a sweep, built by the
//! same [`wmr_sweep::Plan::scenario`] the sweep runs, written as `wmr run` writes a run.

use std::path::{Path, PathBuf};

use wmr_sweep::Plan;

use crate::fail::Fail;
use crate::input::plan;
use crate::places::{default_dir, episode_dir, shell_word};

/// The law an episode runs under: `law` if the sweep has it, else its first law.
fn pick_law<'p>(plan: &'p Plan, file: &Path, law: Option<&str>) -> Result<&'p str, Fail> {
    match law {
        None => Ok(&plan.laws[0]),
        Some(l) => plan.laws.iter().find(|x| *x == l).map(String::as_str).ok_or_else(|| {
            Fail::Usage(format!(
                "--law {l}: {} does not run that law; its laws are {}",
                file.display(),
                plan.laws.join(", ")
            ))
        }),
    }
}

/// `wmr sweep FILE --episode N [--law L] [--out DIR] [--set K=V]...`
pub fn episode_command(
    file: &Path,
    episode: u64,
    law: Option<&str>,
    out: Option<PathBuf>,
    set: &[String],
) -> Result<(), Fail> {
    let law_fn = wmr_scenario::laws::apply_law;
    let plan = plan(file, set, &law_fn, None)?;
    let episodes = plan.spec.episodes;
    if episode >= episodes {
        return Err(Fail::Usage(format!(
            "--episode {episode}: {} has {episodes} episode(s), numbered 0 to {}",
            file.display(),
            episodes - 1
        )));
    }
    let law = pick_law(&plan, file, law)?;
    let (mut scenario, world) = plan.episode(episode, law).map_err(|m| {
        Fail::Usage(format!("episode {episode} under {law} cannot be built (the sweep records it as invalid): {m}"))
    })?;
    // the name and description say where the run comes from; neither changes the run
    scenario.name = format!("{}-episode-{episode}-{law}", scenario.name);
    scenario.description =
        format!("Episode {episode} of the sweep {} under law {law}. {}", file.display(), scenario.description);
    let dir = out.unwrap_or_else(|| episode_dir(&default_dir(file, None), episode, law));
    let result = crate::run::run_to_dir(&scenario, &dir)?;
    let what = format!("{} --episode {episode} --law {law}", file.display());
    println!("{}", crate::run::describe(&what, &dir, &result.summary).replacen("wmr run ", "wmr sweep ", 1));
    let goal = plan.has_goal();
    match plan.failure_of(&result.summary, goal) {
        None => println!("  in the sweep: a success"),
        Some(f) => println!("  in the sweep: failed ({f})"),
    }
    if let Some(w) = &world.cellular {
        println!(
            "  the world: fill {:.3}, {} smoothing iteration(s), {} cylinders; narrowest gap {:.3} m, shortest way {:.3} m",
            w.fill,
            w.smoothing,
            world.drawn,
            w.narrowest_gap,
            w.path_length
        );
    }
    if let Some(n) = world.people {
        println!("  people: {n}");
    }
    if goal {
        let t_opt = wmr_sweep::run::t_opt(&scenario, &world);
        let success = plan.failure_of(&result.summary, true).is_none();
        let t = result.summary.time_to_goal.unwrap_or(f64::NAN);
        println!(
            "  benchmark: t_opt {t_opt:.3} s, score {:.4} (t_opt / clip(t, 2 t_opt, 8 t_opt) for a success)",
            wmr_sweep::navigation::score(success, t, t_opt)
        );
    }
    println!("  rerun it: wmr run {}", shell_word(&dir.join("scenario.toml").display().to_string()));
    match result.summary.failure(&scenario) {
        Some(m) => Err(Fail::Run(m)),
        None => Ok(()),
    }
}
