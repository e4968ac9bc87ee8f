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

    #[test]
    fn percentile_hand_values() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&v, 0.5), 3.0);
        assert_eq!(percentile(&v, 0.25), 2.0);
        assert!((percentile(&v, 0.05) - 1.2).abs() < 1e-12);
        assert_eq!(percentile(&v, 1.0), 5.0);
    }
}
