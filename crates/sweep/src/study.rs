//! A density study: the same sweep at several densities of its random field
//! (`[random_obstacles]`), and per law the rates of success, collision, avoidance violation,
//! divergence and stuck runs against density, each with its 95 % Wilson score interval.
//!
//! Each density is an ordinary sweep ([`at_density`]) with its own folder, so it resumes,
//! shards and merges like any other; the study's tables ([`write_tables`]) are computed from
//! the sweeps' aggregates alone. Every density uses the sweep's `seed`, so an episode draws the
//! same random stream at every density: its world at a lower density is (up to the draws the
//! start and end rules reject) the first obstacles of its world at a higher one.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::aggregate::{wilson, LawAggregate};
use crate::episode::value_text;
use crate::output::SweepError;
use crate::spec::SweepSpec;

/// The rates a study reports, as `(column, what it counts)`.
pub const RATES: [(&str, &str); 5] = [
    ("success", "successful episodes (the sweep's [success] criteria)"),
    ("collided", "episodes whose footprint hit an obstacle"),
    ("violated", "episodes that entered an avoidance region (L <= d_s)"),
    ("diverged", "episodes that diverged (stopped early)"),
    ("stuck", "episodes that stopped making progress along the reference"),
];

/// A count of valid episodes with its rate and 95 % Wilson score interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// Episodes counted.
    pub count: usize,
    /// `count / valid episodes` (0 when none is valid).
    pub rate: f64,
    /// 95 % Wilson score interval of the rate, `[low, high]`.
    pub interval: [f64; 2],
}

impl Rate {
    fn of(count: usize, valid: usize) -> Self {
        Rate { count, rate: if valid == 0 { 0.0 } else { count as f64 / valid as f64 }, interval: wilson(count, valid) }
    }
}

/// One law at one density.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Obstacles per square metre of the region, 1/m².
    pub density: f64,
    /// Obstacles drawn per episode (`density` times the region's area, rounded).
    pub obstacles: u64,
    /// The law.
    pub law: String,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes whose scenario could be built (the rates' denominator).
    pub valid: usize,
    /// Episodes whose scenario could not be built.
    pub invalid: usize,
    /// Successful episodes.
    pub success: Rate,
    /// Episodes with a collision.
    pub collided: Rate,
    /// Episodes that entered an avoidance region.
    pub violated: Rate,
    /// Episodes that diverged.
    pub diverged: Rate,
    /// Episodes that got stuck.
    pub stuck: Rate,
    /// The density's sweep folder, relative to the study's.
    pub folder: String,
}

impl Point {
    /// The rate called `name` (one of [`RATES`]).
    pub fn rate(&self, name: &str) -> Option<&Rate> {
        match name {
            "success" => Some(&self.success),
            "collided" => Some(&self.collided),
            "violated" => Some(&self.violated),
            "diverged" => Some(&self.diverged),
            "stuck" => Some(&self.stuck),
            _ => None,
        }
    }
}

/// Check the densities of a study: at least one, each finite and >= 0, no two equal.
pub fn check_densities(densities: &[f64]) -> Result<(), String> {
    if densities.is_empty() {
        return Err("give at least one density".into());
    }
    for (i, d) in densities.iter().enumerate() {
        if !(d.is_finite() && *d >= 0.0) {
            return Err(format!("density {d}: must be a finite number >= 0 (obstacles per m\u{b2})"));
        }
        if densities[..i].contains(d) {
            return Err(format!("density {d} is given twice"));
        }
    }
    Ok(())
}

/// The sweep at one density: `spec` with its random field's `density` set (and `count`
/// dropped); an error if the sweep has no `[random_obstacles]`.
pub fn at_density(spec: &SweepSpec, density: f64) -> Result<SweepSpec, String> {
    let mut s = spec.clone();
    let Some(r) = s.random_obstacles.as_mut().and_then(|r| r.field_mut()) else {
        return Err(
            "a density study varies the density of the sweep's [random_obstacles] field, and it has none (a cellular \
             world has no density: vary its `fill` instead)"
                .into(),
        );
    };
    r.count = None;
    r.density = Some(density);
    s.check()?;
    Ok(s)
}

/// The folder of one density's sweep inside the study's: `density-<value>`.
pub fn folder_name(density: f64) -> String {
    format!("density-{}", value_text(&toml::Value::Float(density)))
}

/// The points of one density, one per law, from its sweep's aggregates.
pub fn points(spec: &SweepSpec, folder: &str, aggs: &[LawAggregate]) -> Vec<Point> {
    let density = spec.random_obstacles.as_ref().and_then(|r| r.field()).and_then(|r| r.density).unwrap_or(f64::NAN);
    let obstacles = spec.random_obstacles.as_ref().and_then(|r| r.field()).map_or(0, |r| r.count());
    aggs.iter()
        .map(|a| {
            let valid = a.episodes - a.invalid;
            Point {
                density,
                obstacles,
                law: a.law.clone(),
                episodes: a.episodes,
                valid,
                invalid: a.invalid,
                success: Rate::of(a.successes, valid),
                collided: Rate::of(a.collisions, valid),
                violated: Rate::of(a.avoidance_violations, valid),
                diverged: Rate::of(a.diverged, valid),
                stuck: Rate::of(a.stuck, valid),
                folder: folder.to_string(),
            }
        })
        .collect()
}

/// A rate as a table shows it: `97.0 % [93.6, 98.6]`.
fn percent(r: &Rate) -> String {
    format!("{:.1} % [{:.1}, {:.1}]", 100.0 * r.rate, 100.0 * r.interval[0], 100.0 * r.interval[1])
}

/// The study as Markdown: one row per (density, law), each rate with its interval.
pub fn markdown(title: &str, points: &[Point]) -> String {
    let mut md = format!(
        "# {title}\n\nRates over the valid episodes, with 95 % Wilson score intervals in brackets (%).\n\n\
         | density (1/m\u{b2}) | obstacles | law | valid | success | collided | violated | diverged | stuck | invalid |\n\
         |---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for p in points {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            value_text(&toml::Value::Float(p.density)),
            p.obstacles,
            p.law,
            p.valid,
            percent(&p.success),
            percent(&p.collided),
            percent(&p.violated),
            percent(&p.diverged),
            percent(&p.stuck),
            p.invalid
        );
    }
    md
}

/// The study as CSV: per (density, law), the counts, rates and interval bounds of every rate.
pub fn csv(points: &[Point]) -> String {
    let mut out = String::from("density,obstacles,law,episodes,valid,invalid");
    for (name, _) in RATES {
        let _ = write!(out, ",{name},{name}_rate,{name}_low,{name}_high");
    }
    out.push('\n');
    for p in points {
        let _ = write!(
            out,
            "{},{},{},{},{},{}",
            value_text(&toml::Value::Float(p.density)),
            p.obstacles,
            crate::run::csv_field(&p.law),
            p.episodes,
            p.valid,
            p.invalid
        );
        for (name, _) in RATES {
            if let Some(r) = p.rate(name) {
                let _ = write!(out, ",{},{:?},{:?},{:?}", r.count, r.rate, r.interval[0], r.interval[1]);
            }
        }
        out.push('\n');
    }
    out
}

/// Write `study.md`, `study.csv` and `study.json` into `dir`; returns the files.
pub fn write_tables(dir: &Path, title: &str, spec: &SweepSpec, points: &[Point]) -> Result<Vec<PathBuf>, SweepError> {
    let write = |name: &str, text: &str| -> Result<PathBuf, SweepError> {
        let p = dir.join(name);
        wmr_sim::output::write_atomic(&p, text.as_bytes())
            .map_err(|source| SweepError::Io { path: p.clone(), source })?;
        Ok(p)
    };
    let mut json = serde_json::to_string_pretty(&serde_json::json!({
        "title": title,
        "spec": spec,
        "rates": RATES.iter().map(|(n, what)| serde_json::json!({"name": n, "counts": what})).collect::<Vec<_>>(),
        "points": points,
        "wmr_version": env!("CARGO_PKG_VERSION"),
    }))
    .unwrap_or_default();
    json.push('\n');
    Ok(vec![
        write("study.md", &markdown(title, points))?,
        write("study.csv", &csv(points))?,
        write("study.json", &json)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn agg(law: &str, episodes: usize, invalid: usize, counts: [usize; 5]) -> LawAggregate {
        let [successes, collisions, avoidance_violations, diverged, stuck] = counts;
        let valid = episodes - invalid;
        LawAggregate {
            law: law.into(),
            episodes,
            invalid,
            diverged,
            collisions,
            avoidance_violations,
            stuck,
            successes,
            success_rate: successes as f64 / valid as f64,
            success_interval: wilson(successes, valid),
            metrics: Default::default(),
            navigation: None,
            contacts: None,
        }
    }

    const SWEEP: &str = "base='paper'\nepisodes=100\n[random_obstacles]\ncount=9\nregion=[[0.0, 0.0], [10.0, 4.0]]\nradius=[0.1, 0.2]\n";

    #[test]
    fn a_density_is_a_sweep_with_that_density() {
        let spec = SweepSpec::parse(SWEEP).unwrap();
        let s = at_density(&spec, 0.25).unwrap();
        let r = s.random_obstacles.as_ref().and_then(|r| r.field()).unwrap();
        assert_eq!((r.count, r.density, r.count()), (None, Some(0.25), 10), "0.25 / m² over 40 m²");
        assert_eq!(s.episodes, spec.episodes);
        assert!(at_density(&SweepSpec::parse("base='paper'\nepisodes=1\n").unwrap(), 0.1).is_err());
        assert_eq!(folder_name(0.15), "density-0.15");
        assert_eq!(folder_name(1.0), "density-1.0");
        assert!(check_densities(&[0.1, 0.2]).is_ok());
        assert!(check_densities(&[]).unwrap_err().contains("at least one"));
        assert!(check_densities(&[0.1, 0.1]).unwrap_err().contains("twice"));
        assert!(check_densities(&[-0.1]).unwrap_err().contains(">= 0"));
        assert!(check_densities(&[f64::NAN]).is_err());
    }

    #[test]
    fn rates_and_tables() {
        let spec = at_density(&SweepSpec::parse(SWEEP).unwrap(), 0.2).unwrap();
        // 100 episodes, 4 invalid: rates over 96
        let p = points(&spec, "density-0.2", &[agg("enhanced", 100, 4, [90, 2, 3, 0, 5])]);
        assert_eq!(p.len(), 1);
        let p = &p[0];
        assert_eq!((p.density, p.obstacles, p.valid), (0.2, 8, 96));
        assert_eq!(p.success.count, 90);
        assert!((p.success.rate - 90.0 / 96.0).abs() < 1e-15);
        assert_eq!(p.collided.interval, wilson(2, 96));
        assert_eq!(p.diverged.rate, 0.0);
        // zero of 96: the upper bound is z² / (n + z²)
        let z2 = 1.959_963_984_540_054_f64.powi(2);
        assert!((p.diverged.interval[1] - z2 / (96.0 + z2)).abs() < 1e-12);
        let md = markdown("t", std::slice::from_ref(p));
        assert!(md.contains("| 0.2 | 8 | enhanced | 96 | 93.8 % ["), "{md}");
        let csv = csv(std::slice::from_ref(p));
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 2);
        let header: Vec<&str> = lines[0].split(',').collect();
        let row: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(header.len(), row.len());
        let at = |h: &str| row[header.iter().position(|x| *x == h).unwrap()];
        assert_eq!((at("density"), at("law"), at("stuck"), at("invalid")), ("0.2", "enhanced", "5", "4"));
        assert_eq!(at("success_rate").parse::<f64>().unwrap(), 90.0 / 96.0);
    }
}
