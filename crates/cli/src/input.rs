//! What the user points the command at: scenarios (a shipped name, a file, `-` for standard
//! input, with `--set` overrides and a law preset) and sweep files.

use std::io::Read;
use std::path::Path;

use wmr_sweep::run::PlanError;
use wmr_sweep::Plan;

use crate::fail::Fail;

/// Read standard input if a scenario argument is `-`.
pub fn stdin_if(names: &[&str]) -> Result<Option<String>, Fail> {
    if names.contains(&"-") {
        let mut s = String::new();
        std::io::stdin().read_to_string(&mut s).map_err(|e| Fail::Usage(format!("cannot read standard input: {e}")))?;
        Ok(Some(s))
    } else {
        Ok(None)
    }
}

/// Load a scenario, printing its warnings to stderr.
pub fn load(name: &str, set: &[String], quiet: bool) -> Result<wmr_scenario::load::Loaded, Fail> {
    let stdin = stdin_if(&[name])?;
    let loaded = wmr_scenario::load::load(name, set, stdin.as_deref()).map_err(Fail::Scenario)?;
    if !quiet {
        for w in &loaded.warnings {
            eprintln!("{}", wmr_scenario::load::render(&loaded.origin, &loaded.source, w));
        }
    }
    Ok(loaded)
}

/// [`load`], then the law preset `law` replaces the scenario's `[controller]` and `[observer]`
/// (as `wmr run --law` always has: the overrides apply to the scenario, the preset to its
/// controller).
pub fn load_with_law(
    name: &str,
    law: Option<&str>,
    set: &[String],
    quiet: bool,
) -> Result<wmr_scenario::load::Loaded, Fail> {
    let mut loaded = load(name, set, quiet)?;
    if let Some(law) = law {
        wmr_scenario::laws::apply_law(&mut loaded.scenario, law).map_err(Fail::Usage)?;
    }
    Ok(loaded)
}

/// Read a sweep file and its base scenario into a plan.
pub fn plan<'a>(
    path: &Path,
    set: &[String],
    law_fn: &'a wmr_sweep::run::LawFn,
    shard: Option<(u64, u64)>,
) -> Result<Plan<'a>, Fail> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Fail::Usage(format!("cannot read the sweep file {}: {e}", path.display())))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let (plan, warning) =
        Plan::from_text(&text, &path.display().to_string(), dir, set, law_fn, shard).map_err(|e| match e {
            PlanError::Usage(m) | PlanError::Law(m) => Fail::Usage(m),
            PlanError::Scenario(e) => Fail::Scenario(e),
        })?;
    // every varied key must exist: episode 0 says what is wrong
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }
    Ok(plan)
}
