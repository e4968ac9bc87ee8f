//! Aggregates of a sweep, per law: success rate with a Wilson score interval, and percentiles
//! of the metrics. Computed from the records' text, so a merged sweep and a single run give the
//! same numbers.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use crate::run::{Record, FAILURES, INVALID};

/// The metrics whose distribution is summarised.
pub const DISTRIBUTED: [(&str, &str); 8] = [
    ("final_e_xy", "m"),
    ("max_e_xy", "m"),
    ("rms_e_x", "m"),
    ("min_clearance", "m"),
    ("time_in_detection", "s"),
    ("jitter", "N m/s"),
    ("effort", "N^2 m^2 s"),
    ("max_abs_tau", "N m"),
];

/// Two-sided 95 % normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// Percentiles and mean of one metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Distribution {
    /// Unit of the metric.
    pub unit: &'static str,
    /// Number of values (episodes with a value).
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub p50: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

/// The aggregate of one law over the sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LawAggregate {
    /// Law name.
    pub law: String,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes whose scenario could not be built (excluded from the rates).
    pub invalid: usize,
    /// Episodes that diverged.
    pub diverged: usize,
    /// Episodes with a collision.
    pub collisions: usize,
    /// Episodes that entered an avoidance region.
    pub avoidance_violations: usize,
    /// Episodes that stopped making progress along the reference (the summary's `stuck`).
    pub stuck: usize,
    /// Successful episodes (the sweep's criteria).
    pub successes: usize,
    /// `successes / valid episodes`.
    pub success_rate: f64,
    /// 95 % Wilson score interval of the success rate, `[low, high]`.
    pub success_interval: [f64; 2],
    /// Distributions of the metrics over valid episodes.
    pub metrics: BTreeMap<String, Distribution>,
    /// The navigation benchmark's numbers (a sweep with a goal; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub navigation: Option<NavAggregate>,
    /// Contacts with obstacles (a sweep with a goal or with people; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contacts: Option<Contacts>,
}

/// The navigation benchmark's aggregate of one law, over its valid episodes
/// (`docs/navigation-benchmark.md`). Rates come with their 95 % Wilson score interval; means
/// without a value (no success) are NaN, written `null` in `aggregate.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NavAggregate {
    /// Valid episodes.
    pub valid: usize,
    /// Successes (the `success` column: the goal reached without a collision, with the
    /// sweep's `[success]` criteria).
    pub successes: usize,
    /// `successes / valid`.
    pub success_rate: f64,
    /// Its 95 % interval.
    pub success_interval: [f64; 2],
    /// Episodes with a collision (reached or not).
    pub collisions: usize,
    /// `collisions / valid`.
    pub collision_rate: f64,
    /// Its 95 % interval.
    pub collision_interval: [f64; 2],
    /// Timeouts: not reached by `simulation.duration`, no collision, not diverged.
    pub timeouts: usize,
    /// `timeouts / valid`.
    pub timeout_rate: f64,
    /// Its 95 % interval.
    pub timeout_interval: [f64; 2],
    /// Episodes that diverged.
    pub diverged: usize,
    /// Mean time to the goal over the successes, s.
    pub mean_time_to_goal: f64,
    /// Mean of `time_to_goal / t_opt` over the successes.
    pub mean_time_ratio: f64,
    /// Mean score over the valid episodes (a failure scores 0).
    pub mean_score: f64,
    /// A 95 % interval of the mean score (normal: mean +- 1.96 standard errors).
    pub score_interval: [f64; 2],
    /// Mean `t_opt`, s.
    pub mean_t_opt: f64,
    /// Mean narrowest gap of the worlds, m (NaN without a cellular world).
    pub mean_narrowest_gap: f64,
}

/// Contacts with obstacles of one law over its valid episodes: contact events while the robot
/// drove (|v| >= 0.05 m/s) and while it stood (the obstacle came to it), counted apart.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contacts {
    /// Episodes with the counts (the others' summaries have none: no moving obstacle).
    pub episodes: usize,
    /// Contact events while the robot drove, in all.
    pub driving: u64,
    /// Contact events while the robot stood, in all.
    pub at_rest: u64,
    /// Episodes with at least one contact while driving.
    pub episodes_driving: usize,
    /// Episodes with at least one contact while standing.
    pub episodes_at_rest: usize,
}

/// Wilson score interval for `k` successes in `n` trials at 95 %.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let n = n as f64;
    let p = k as f64 / n;
    let z2 = Z95 * Z95;
    let den = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / den;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / den;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Linear-interpolation percentile (Hyndman-Fan type 7) of sorted values.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The mean of some values (NaN without any).
fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The navigation aggregate of some valid records (`None` without a `score` column).
fn navigation(header: &[String], valid: &[&Record]) -> Option<NavAggregate> {
    let col = |name: &str| header.iter().position(|h| h == name);
    col("score")?;
    fn text<'r>(header: &[String], r: &'r Record, name: &str) -> &'r str {
        header.iter().position(|h| h == name).and_then(|i| r.fields.get(i)).map_or("", |s| s.as_str())
    }
    let flag = |r: &Record, name: &str| text(header, r, name) == "true";
    let number = |r: &Record, name: &str| text(header, r, name).parse::<f64>().ok().filter(|x| x.is_finite());
    let n = valid.len();
    let count = |f: &dyn Fn(&Record) -> bool| valid.iter().filter(|r| f(r)).count();
    let successes = count(&|r| flag(r, "success"));
    let collisions = count(&|r| flag(r, "collided"));
    let timeouts = count(&|r| flag(r, "timeout"));
    let rate = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let won: Vec<&&Record> = valid.iter().filter(|r| flag(r, "success")).collect();
    let times: Vec<f64> = won.iter().filter_map(|r| number(r, "time_to_goal")).collect();
    let ratios: Vec<f64> = won.iter().filter_map(|r| Some(number(r, "time_to_goal")? / number(r, "t_opt")?)).collect();
    let scores: Vec<f64> = valid.iter().filter_map(|r| number(r, "score")).collect();
    let m = mean(&scores);
    let half = if scores.len() > 1 {
        let var = scores.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (scores.len() - 1) as f64;
        Z95 * (var / scores.len() as f64).sqrt()
    } else {
        f64::NAN
    };
    Some(NavAggregate {
        valid: n,
        successes,
        success_rate: rate(successes),
        success_interval: wilson(successes, n),
        collisions,
        collision_rate: rate(collisions),
        collision_interval: wilson(collisions, n),
        timeouts,
        timeout_rate: rate(timeouts),
        timeout_interval: wilson(timeouts, n),
        diverged: count(&|r| text(header, r, "status") == "diverged"),
        mean_time_to_goal: mean(&times),
        mean_time_ratio: mean(&ratios),
        mean_score: m,
        // one score has no interval (NaN, which `max` and `min` would hide)
        score_interval: if half.is_nan() { [f64::NAN; 2] } else { [(m - half).max(0.0), (m + half).min(0.5)] },
        mean_t_opt: mean(&valid.iter().filter_map(|r| number(r, "t_opt")).collect::<Vec<_>>()),
        mean_narrowest_gap: mean(&valid.iter().filter_map(|r| number(r, "narrowest_gap")).collect::<Vec<_>>()),
    })
}

/// The contacts of some valid records (`None` without the contact columns, or when no record
/// has the counts: no world with moving obstacles).
fn contacts(header: &[String], valid: &[&Record]) -> Option<Contacts> {
    let (d, s) =
        (header.iter().position(|h| h == "contacts_driving")?, header.iter().position(|h| h == "contacts_at_rest")?);
    let counts: Vec<(u64, u64)> =
        valid.iter().filter_map(|r| Some((r.fields.get(d)?.parse().ok()?, r.fields.get(s)?.parse().ok()?))).collect();
    if counts.is_empty() {
        // no summary had the counts: no world with moving obstacles
        return None;
    }
    Some(Contacts {
        episodes: counts.len(),
        driving: counts.iter().map(|c| c.0).sum(),
        at_rest: counts.iter().map(|c| c.1).sum(),
        episodes_driving: counts.iter().filter(|c| c.0 > 0).count(),
        episodes_at_rest: counts.iter().filter(|c| c.1 > 0).count(),
    })
}

/// Aggregate records per law (in `laws` order).
pub fn aggregate(header: &[String], records: &[Record], laws: &[String]) -> Vec<LawAggregate> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (status, success) = (col("status"), col("success"));
    let flag = |r: &Record, name: &str| col(name).and_then(|i| r.fields.get(i)).is_some_and(|v| v == "true");
    laws.iter()
        .enumerate()
        .map(|(li, law)| {
            let rows: Vec<&Record> = records.iter().filter(|r| r.law_index == li).collect();
            let st = |r: &Record| status.and_then(|i| r.fields.get(i)).map_or("", |s| s.as_str()).to_string();
            let valid: Vec<&&Record> = rows.iter().filter(|r| st(r) != INVALID).collect();
            let successes =
                valid.iter().filter(|r| success.and_then(|i| r.fields.get(i)).is_some_and(|v| v == "true")).count();
            let mut metrics = BTreeMap::new();
            for (name, unit) in DISTRIBUTED {
                let Some(i) = col(name) else { continue };
                let mut v: Vec<f64> = valid
                    .iter()
                    .filter_map(|r| r.fields.get(i)?.parse::<f64>().ok())
                    .filter(|x| x.is_finite())
                    .collect();
                v.sort_by(f64::total_cmp);
                let mean = if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
                metrics.insert(
                    name.to_string(),
                    Distribution {
                        unit,
                        n: v.len(),
                        mean,
                        p5: percentile(&v, 0.05),
                        p25: percentile(&v, 0.25),
                        p50: percentile(&v, 0.5),
                        p75: percentile(&v, 0.75),
                        p95: percentile(&v, 0.95),
                        max: v.last().copied().unwrap_or(f64::NAN),
                    },
                );
            }
            LawAggregate {
                law: law.clone(),
                episodes: rows.len(),
                invalid: rows.len() - valid.len(),
                diverged: valid.iter().filter(|r| st(r) == "diverged").count(),
                collisions: valid.iter().filter(|r| flag(r, "collided")).count(),
                avoidance_violations: valid.iter().filter(|r| flag(r, "avoidance_violated")).count(),
                stuck: valid.iter().filter(|r| flag(r, "stuck")).count(),
                successes,
                success_rate: if valid.is_empty() { 0.0 } else { successes as f64 / valid.len() as f64 },
                success_interval: wilson(successes, valid.len()),
                metrics,
                navigation: navigation(header, &valid.iter().map(|r| **r).collect::<Vec<_>>()),
                contacts: contacts(header, &valid.iter().map(|r| **r).collect::<Vec<_>>()),
            }
        })
        .collect()
}

/// One of the worst episodes of a law, as the sweep's report lists them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Worst {
    /// Episode index.
    pub episode: u64,
    /// The `failure` column: one of [`FAILURES`], or empty for a success.
    pub failure: String,
    /// `final_e_xy`, m (NaN when there is none).
    pub final_e_xy: f64,
    /// `min_clearance`, m (NaN when there is none: no obstacle).
    pub min_clearance: f64,
    /// `max_abs_tau`, N m (NaN when there is none).
    pub max_abs_tau: f64,
    /// `max_e_xy`, m (NaN when there is none).
    pub max_e_xy: f64,
    /// The number of obstacles of the episode.
    pub obstacles: String,
    /// Why the run stopped early (empty when it did not).
    pub reason: String,
}

/// The `n` worst valid episodes of each law (in `laws` order): failures first, in the order
/// of [`FAILURES`] (diverged, collided, violated, stuck, final error), then successes; within
/// each, the largest final error first (none counts as the largest), then the lowest episode
/// index. Invalid episodes, which cannot be run, are not listed.
pub fn worst(header: &[String], records: &[Record], laws: &[String], n: usize) -> Vec<Vec<Worst>> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (status, failure) = (col("status"), col("failure"));
    let text = |r: &Record, c: Option<usize>| c.and_then(|i| r.fields.get(i)).cloned().unwrap_or_default();
    let number = |r: &Record, name: &str| text(r, col(name)).parse::<f64>().unwrap_or(f64::NAN);
    (0..laws.len())
        .map(|li| {
            let mut rows: Vec<Worst> = records
                .iter()
                .filter(|r| r.law_index == li && text(r, status) != INVALID)
                .map(|r| Worst {
                    episode: r.episode,
                    failure: text(r, failure),
                    final_e_xy: number(r, "final_e_xy"),
                    min_clearance: number(r, "min_clearance"),
                    max_abs_tau: number(r, "max_abs_tau"),
                    max_e_xy: number(r, "max_e_xy"),
                    obstacles: text(r, col("obstacles")),
                    reason: text(r, col("reason")),
                })
                .collect();
            let rank = |w: &Worst| FAILURES.iter().position(|f| *f == w.failure).unwrap_or(FAILURES.len());
            let size = |w: &Worst| if w.final_e_xy.is_nan() { f64::INFINITY } else { w.final_e_xy };
            rows.sort_by(|a, b| {
                rank(a).cmp(&rank(b)).then(size(b).total_cmp(&size(a))).then(a.episode.cmp(&b.episode))
            });
            rows.truncate(n);
            rows
        })
        .collect()
}

/// One of the worst episodes of a law in the navigation benchmark.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NavWorst {
    /// Episode index.
    pub episode: u64,
    /// Its score (NaN when there is none).
    pub score: f64,
    /// `success`, `collided`, `diverged`, `timeout`, or the `failure` column for another failure.
    pub outcome: String,
    /// Time to the goal, s (NaN when not reached).
    pub time_to_goal: f64,
    /// `t_opt`, s.
    pub t_opt: f64,
    /// The world's narrowest gap, m (NaN without a cellular world).
    pub narrowest_gap: f64,
    /// Contacts while driving and while standing (empty without moving obstacles).
    pub contacts: String,
    /// Why the run stopped early (empty when it did not).
    pub reason: String,
}

/// The rank of a benchmark outcome among equal scores: collisions first, then divergences,
/// timeouts, other failures, and successes last.
fn outcome_rank(o: &str) -> usize {
    ["collided", "diverged", "timeout"].iter().position(|x| *x == o).unwrap_or(if o == "success" { 4 } else { 3 })
}

/// The benchmark outcome of a record: `success`, else `collided` if it collided, else
/// `diverged`, else `timeout`, else its `failure`.
pub fn outcome(header: &[String], r: &Record) -> String {
    let text =
        |name: &str| header.iter().position(|h| h == name).and_then(|i| r.fields.get(i)).cloned().unwrap_or_default();
    if text("success") == "true" {
        "success".into()
    } else if text("collided") == "true" {
        "collided".into()
    } else if text("status") == "diverged" {
        "diverged".into()
    } else if text("timeout") == "true" {
        "timeout".into()
    } else {
        text("failure")
    }
}

/// The `n` worst valid episodes of each law in the navigation benchmark (in `laws` order):
/// the lowest score first; among equal scores collisions first, then divergences, timeouts and
/// other failures; then the slowest (`time_to_goal / t_opt`), then the lowest episode index.
/// Empty lists when the records have no `score` column.
pub fn worst_navigation(header: &[String], records: &[Record], laws: &[String], n: usize) -> Vec<Vec<NavWorst>> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let text = |r: &Record, name: &str| col(name).and_then(|i| r.fields.get(i)).cloned().unwrap_or_default();
    let number = |r: &Record, name: &str| text(r, name).parse::<f64>().unwrap_or(f64::NAN);
    (0..laws.len())
        .map(|li| {
            if col("score").is_none() {
                return Vec::new();
            }
            let mut rows: Vec<NavWorst> = records
                .iter()
                .filter(|r| r.law_index == li && text(r, "status") != INVALID)
                .map(|r| {
                    let (d, s) = (text(r, "contacts_driving"), text(r, "contacts_at_rest"));
                    NavWorst {
                        episode: r.episode,
                        score: number(r, "score"),
                        outcome: outcome(header, r),
                        time_to_goal: number(r, "time_to_goal"),
                        t_opt: number(r, "t_opt"),
                        narrowest_gap: number(r, "narrowest_gap"),
                        contacts: if d.is_empty() && s.is_empty() { String::new() } else { format!("{d} / {s}") },
                        reason: text(r, "reason"),
                    }
                })
                .collect();
            let key = |w: &NavWorst| if w.score.is_nan() { -1.0 } else { w.score };
            let slow = |w: &NavWorst| {
                let x = w.time_to_goal / w.t_opt;
                if x.is_nan() {
                    f64::INFINITY
                } else {
                    x
                }
            };
            rows.sort_by(|a, b| {
                key(a)
                    .total_cmp(&key(b))
                    .then(outcome_rank(&a.outcome).cmp(&outcome_rank(&b.outcome)))
                    .then(slow(b).total_cmp(&slow(a)))
                    .then(a.episode.cmp(&b.episode))
            });
            rows.truncate(n);
            rows
        })
        .collect()
}

/// The aggregate as a Markdown report.
pub fn markdown(title: &str, aggs: &[LawAggregate]) -> String {
    let mut md = format!("# {title}\n\n| law | episodes | invalid | success rate | 95 % interval | collisions | violations | diverged | stuck |\n|---|---:|---:|---:|---|---:|---:|---:|---:|\n");
    for a in aggs {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.1} % | [{:.1} %, {:.1} %] | {} | {} | {} | {} |",
            a.law,
            a.episodes,
            a.invalid,
            100.0 * a.success_rate,
            100.0 * a.success_interval[0],
            100.0 * a.success_interval[1],
            a.collisions,
            a.avoidance_violations,
            a.diverged,
            a.stuck
        );
    }
    if aggs.iter().any(|a| a.navigation.is_some()) {
        md.push_str(&navigation_markdown(aggs));
    }
    if aggs.iter().any(|a| a.contacts.is_some()) {
        let _ = write!(md, "\n## Contacts with obstacles\n\n| law | episodes | while driving | episodes | while standing | episodes |\n|---|---:|---:|---:|---:|---:|\n");
        for a in aggs {
            if let Some(c) = &a.contacts {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} |",
                    a.law, c.episodes, c.driving, c.episodes_driving, c.at_rest, c.episodes_at_rest
                );
            }
        }
    }
    for (name, unit) in DISTRIBUTED {
        let _ = write!(md, "\n## {name} ({unit})\n\n| law | n | mean | p5 | p25 | median | p75 | p95 | max |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for a in aggs {
            if let Some(d) = a.metrics.get(name) {
                let _ = writeln!(
                    md,
                    "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                    a.law, d.n, d.mean, d.p5, d.p25, d.p50, d.p75, d.p95, d.max
                );
            }
        }
    }
    md
}

/// The navigation benchmark's table in Markdown.
pub fn navigation_markdown(aggs: &[LawAggregate]) -> String {
    let mut md = String::from(
        "\n## Navigation benchmark\n\nSuccess: the goal reached without a collision. Score: t_opt / clip(t, 2 t_opt, 8 t_opt) for a success, 0 otherwise (at most 0.5).\n\n| law | valid | success | collision | timeout | diverged | mean time to goal (s) | time / t_opt | mean score | 95 % interval | mean t_opt (s) | mean narrowest gap (m) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|\n",
    );
    let pct = |r: f64, i: [f64; 2]| format!("{:.1} % [{:.1}, {:.1}]", 100.0 * r, 100.0 * i[0], 100.0 * i[1]);
    let num = |x: f64, d: usize| if x.is_finite() { format!("{x:.d$}") } else { "\u{2013}".into() };
    for a in aggs {
        let Some(n) = &a.navigation else { continue };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | [{}, {}] | {} | {} |",
            a.law,
            n.valid,
            pct(n.success_rate, n.success_interval),
            pct(n.collision_rate, n.collision_interval),
            pct(n.timeout_rate, n.timeout_interval),
            n.diverged,
            num(n.mean_time_to_goal, 2),
            num(n.mean_time_ratio, 2),
            num(n.mean_score, 4),
            num(n.score_interval[0], 4),
            num(n.score_interval[1], 4),
            num(n.mean_t_opt, 2),
            num(n.mean_narrowest_gap, 3),
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_hand_values() {
        // n = 10, k = 5: centre 0.5, half-width z sqrt(0.025 + z^2/400) / (1 + z^2/10)
        let [lo, hi] = wilson(5, 10);
        let z2 = Z95 * Z95;
        let half = Z95 * (0.025 + z2 / 400.0).sqrt() / (1.0 + z2 / 10.0);
        assert!((lo - (0.5 - half)).abs() < 1e-12 && (hi - (0.5 + half)).abs() < 1e-12);
        assert!((lo - 0.2366).abs() < 1e-4, "{lo}");
        // all successes: the upper bound is 1 and the lower one n/(n + z^2)
        let [lo, hi] = wilson(20, 20);
        assert!((hi - 1.0).abs() < 1e-12);
        assert!((lo - 20.0 / (20.0 + z2)).abs() < 1e-12);
    }

    #[test]
    fn worst_episodes_come_failures_first() {
        let header: Vec<String> =
            ["episode", "law", "status", "reason", "obstacles", "final_e_xy", "min_clearance", "success", "failure"]
                .map(String::from)
                .to_vec();
        // (episode, law, status, final_e_xy, failure)
        let rows = [
            (0, 0, "completed", "0.01", ""),
            (1, 0, "completed", "0.30", "final_error"),
            (2, 0, "completed", "2.0", "stuck"),
            (3, 0, "diverged", "", "diverged"),
            (4, 0, "completed", "0.02", "collided"),
            (5, 0, "completed", "0.9", "collided"),
            (6, 0, "invalid", "", "invalid"),
            (7, 0, "completed", "0.04", ""),
            (8, 0, "completed", "0.03", "violated"),
            (0, 1, "completed", "0.5", "final_error"),
        ];
        let records: Vec<Record> = rows
            .iter()
            .map(|&(e, l, st, fe, f)| Record {
                episode: e,
                law_index: l,
                fields: [
                    e.to_string(),
                    format!("law{l}"),
                    st.into(),
                    String::new(),
                    "3".into(),
                    fe.into(),
                    "0.1".into(),
                    f.is_empty().to_string(),
                    f.into(),
                ]
                .to_vec(),
            })
            .collect();
        let laws = ["law0".to_string(), "law1".to_string()];
        let w = worst(&header, &records, &laws, 10);
        let order: Vec<(u64, &str)> = w[0].iter().map(|w| (w.episode, w.failure.as_str())).collect();
        assert_eq!(
            order,
            [
                (3, "diverged"),
                (5, "collided"),
                (4, "collided"),
                (8, "violated"),
                (2, "stuck"),
                (1, "final_error"),
                (7, ""),
                (0, "")
            ]
        );
        assert!(w[0][0].final_e_xy.is_nan() && w[0][1].final_e_xy == 0.9 && w[0][0].obstacles == "3");
        assert_eq!(w[1].len(), 1);
        assert_eq!(worst(&header, &records, &laws, 2)[0].len(), 2);
    }

    /// Hand-made navigation records: `(episode, law, status, success, collided, timeout,
    /// time_to_goal, t_opt, score, contacts (driving, at rest), narrowest_gap)`.
    #[allow(clippy::type_complexity)]
    fn nav_records(
        rows: &[(u64, usize, &str, bool, bool, bool, &str, &str, &str, (&str, &str), &str)],
    ) -> (Vec<String>, Vec<Record>) {
        let header: Vec<String> = [
            "episode",
            "law",
            "status",
            "reason",
            "obstacles",
            "collided",
            "success",
            "failure",
            "reached",
            "time_to_goal",
            "t_opt",
            "score",
            "timeout",
            "contacts_driving",
            "contacts_at_rest",
            "narrowest_gap",
        ]
        .map(String::from)
        .to_vec();
        let records = rows
            .iter()
            .map(|&(e, l, st, ok, hit, late, t, t_opt, score, (d, r), gap)| {
                let failure = if ok {
                    ""
                } else if st == "invalid" {
                    "invalid"
                } else if hit {
                    "collided"
                } else if late {
                    "timeout"
                } else {
                    "diverged"
                };
                Record {
                    episode: e,
                    law_index: l,
                    fields: [
                        e.to_string(),
                        format!("law{l}"),
                        st.into(),
                        String::new(),
                        "300".into(),
                        hit.to_string(),
                        ok.to_string(),
                        failure.into(),
                        (st == "reached_goal").to_string(),
                        t.into(),
                        t_opt.into(),
                        score.into(),
                        late.to_string(),
                        d.into(),
                        r.into(),
                        gap.into(),
                    ]
                    .to_vec(),
                }
            })
            .collect();
        (header, records)
    }

    #[test]
    fn navigation_aggregates_hand_values() {
        // law 0: two successes (scores 0.5 and 0.25), a collision after reaching, a timeout, a
        // divergence, an invalid episode; law 1: one success
        let (header, records) = nav_records(&[
            (0, 0, "reached_goal", true, false, false, "8.0", "4.0", "0.5", ("0", "0"), "0.45"),
            (1, 0, "reached_goal", true, false, false, "16.0", "4.0", "0.25", ("0", "1"), "0.60"),
            (2, 0, "reached_goal", false, true, false, "9.0", "4.0", "0.0", ("2", "0"), "0.39"),
            (3, 0, "completed", false, false, true, "", "4.0", "0.0", ("0", "0"), "0.39"),
            (4, 0, "diverged", false, false, false, "", "4.0", "0.0", ("0", "0"), "0.50"),
            (5, 0, "invalid", false, false, false, "", "", "", ("", ""), ""),
            (0, 1, "reached_goal", true, false, false, "12.0", "4.0", "0.3333333333333333", ("", ""), "0.45"),
        ]);
        let aggs = aggregate(&header, &records, &["law0".into(), "law1".into()]);
        let n = aggs[0].navigation.as_ref().unwrap();
        assert_eq!((n.valid, n.successes, n.collisions, n.timeouts, n.diverged), (5, 2, 1, 1, 1));
        assert_eq!((n.success_rate, n.collision_rate, n.timeout_rate), (0.4, 0.2, 0.2));
        assert_eq!(n.success_interval, wilson(2, 5));
        assert_eq!(n.mean_time_to_goal, 12.0, "over the successes only: (8 + 16) / 2");
        assert_eq!(n.mean_time_ratio, 3.0);
        assert_eq!(n.mean_score, 0.15, "(0.5 + 0.25 + 0 + 0 + 0) / 5");
        // sample standard deviation of [0.5, 0.25, 0, 0, 0] about 0.15: sqrt((0.35^2 + 0.1^2 + 3 * 0.15^2) / 4) = sqrt(0.2 / 4)
        let half = Z95 * (0.2f64 / 4.0 / 5.0).sqrt();
        assert!(
            (n.score_interval[1] - (0.15 + half)).abs() < 1e-12 && n.score_interval[0] == 0.0,
            "{:?}",
            n.score_interval
        );
        assert_eq!(n.mean_t_opt, 4.0);
        assert!((n.mean_narrowest_gap - (0.45 + 0.60 + 0.39 + 0.39 + 0.50) / 5.0).abs() < 1e-12);
        let c = aggs[0].contacts.as_ref().unwrap();
        assert_eq!((c.episodes, c.driving, c.at_rest, c.episodes_driving, c.episodes_at_rest), (5, 2, 1, 1, 1));
        // law 1: no success is lost, no contact counted (none has the counts)
        let n = aggs[1].navigation.as_ref().unwrap();
        assert_eq!((n.valid, n.successes, n.mean_score), (1, 1, 0.3333333333333333));
        assert!(n.score_interval[0].is_nan() || n.score_interval[1].is_nan(), "one value: no interval");
        assert!(aggs[1].contacts.is_none());
        // the markdown has the benchmark's table and the contacts
        let md = markdown("t", &aggs);
        assert!(
            md.contains("## Navigation benchmark") && md.contains("| law0 | 5 | 40.0 % [") && md.contains("0.1500"),
            "{md}"
        );
        assert!(md.contains("## Contacts with obstacles") && md.contains("| law0 | 5 | 2 | 1 | 1 | 1 |"), "{md}");
        // a sweep without the columns has neither, and its markdown is as it was
        let plain = aggregate(&header[..8], &records, &["law0".into()]);
        assert!(plain[0].navigation.is_none() && plain[0].contacts.is_none());
        let md = markdown("t", &plain);
        assert!(!md.contains("Navigation") && !md.contains("Contacts"), "{md}");
        let j = serde_json::to_string(&plain).unwrap();
        assert!(!j.contains("navigation") && !j.contains("contacts"), "{j}");
    }

    #[test]
    fn worst_navigation_episodes_lowest_score_then_collisions() {
        let (header, records) = nav_records(&[
            (0, 0, "reached_goal", true, false, false, "8.0", "4.0", "0.5", ("", ""), ""),
            (1, 0, "reached_goal", true, false, false, "16.0", "4.0", "0.25", ("", ""), ""),
            (2, 0, "completed", false, false, true, "", "4.0", "0.0", ("", ""), ""),
            (3, 0, "reached_goal", false, true, false, "9.0", "4.0", "0.0", ("", ""), ""),
            (4, 0, "diverged", false, false, false, "", "4.0", "0.0", ("", ""), ""),
            (5, 0, "invalid", false, false, false, "", "", "", ("", ""), ""),
            (6, 0, "completed", false, true, false, "", "4.0", "0.0", ("", ""), ""),
            (7, 0, "reached_goal", true, false, false, "20.0", "4.0", "0.2", ("", ""), ""),
        ]);
        let w = worst_navigation(&header, &records, &["law0".into()], 10);
        let order: Vec<(u64, &str)> = w[0].iter().map(|w| (w.episode, w.outcome.as_str())).collect();
        // the collisions first (the one that never reached the goal is the slower), then the
        // divergence, the timeout, then the successes by score
        assert_eq!(
            order,
            [
                (6, "collided"),
                (3, "collided"),
                (4, "diverged"),
                (2, "timeout"),
                (7, "success"),
                (1, "success"),
                (0, "success")
            ]
        );
        assert_eq!(worst_navigation(&header, &records, &["law0".into()], 3)[0].len(), 3);
        // without a score column there is no list
        assert!(worst_navigation(&header[..8], &records, &["law0".into()], 3)[0].is_empty());
    }

    #[test]
    fn percentile_hand_values() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&v, 0.5), 3.0);
        assert_eq!(percentile(&v, 0.25), 2.0);
        assert!((percentile(&v, 0.05) - 1.2).abs() < 1e-12);
        assert_eq!(percentile(&v, 1.0), 5.0);
    }
}
