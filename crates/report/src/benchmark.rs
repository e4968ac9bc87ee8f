//! The navigation benchmark in a sweep's report: a figure per law (the score of every episode
//! against the world's difficulty, and the share of each outcome per band of difficulty), a
//! table of the per-law numbers, and the worst episodes by score with the commands that replay
//! them. Only for sweeps whose records have the navigation columns
//! (`wmr_sweep::navigation::NAV_COLUMNS`).

use std::fmt::Write as _;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use wmr_sweep::aggregate::{outcome, percentile, LawAggregate, NavWorst};
use wmr_sweep::Record;

use crate::figures::{num, parts, TITLE};
use crate::html::{escape, number};
use crate::plot::{
    colour, entry, figure_title, line, message_panel, padded, panel_scaled, text, Axes, Drawn, Entry, Scale, Swatch,
};

/// The outcomes of a benchmark episode, in the order the figures stack them.
pub(crate) const OUTCOMES: [&str; 5] = ["success", "collided", "timeout", "diverged", "other"];

/// The colour of an outcome.
fn outcome_colour(i: usize) -> RGBColor {
    [colour::GREEN, colour::RED, colour::ORANGE, colour::PURPLE, colour::GREY][i.min(4)]
}

/// What the x axis of the benchmark's figures measures.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Difficulty {
    /// The column, e.g. `narrowest_gap`.
    pub column: &'static str,
    /// The axis label, with its unit.
    pub label: &'static str,
}

/// One valid episode of one law.
#[derive(Clone, Debug)]
pub(crate) struct NavEpisode {
    /// Index into the laws.
    pub law: usize,
    /// Episode index.
    pub episode: u64,
    /// Its score (NaN when there is none).
    pub score: f64,
    /// Index into [`OUTCOMES`].
    pub outcome: usize,
    /// Its difficulty (NaN when there is none).
    pub x: f64,
}

/// The benchmark's records, read once for its figures.
#[derive(Clone, Debug)]
pub(crate) struct Benchmark {
    /// Law names, in table order.
    pub laws: Vec<String>,
    /// Valid episodes.
    pub episodes: Vec<NavEpisode>,
    /// The x axis.
    pub difficulty: Difficulty,
    /// The bands of difficulty of the outcome bars: `[lo, hi]` each (one value each when there
    /// are few), and their labels.
    pub bands: Vec<([f64; 2], String)>,
}

/// At most this many bands of difficulty (quantiles of the values, when they are more).
const BANDS: usize = 6;

impl Benchmark {
    /// Read the records; `None` without the navigation columns.
    pub(crate) fn new(header: &[String], records: &[Record], laws: &[String]) -> Option<Self> {
        let col = |name: &str| header.iter().position(|h| h == name);
        col("score")?;
        let field = |r: &Record, name: &str| col(name).and_then(|i| r.fields.get(i)).cloned().unwrap_or_default();
        let number = |r: &Record, name: &str| field(r, name).parse::<f64>().unwrap_or(f64::NAN);
        let valid: Vec<&Record> =
            records.iter().filter(|r| r.law_index < laws.len() && field(r, "status") != "invalid").collect();
        let any = |name: &str| valid.iter().any(|r| number(r, name).is_finite());
        let difficulty = if any("narrowest_gap") {
            Difficulty { column: "narrowest_gap", label: "narrowest gap of the world (m)" }
        } else if any("people") {
            Difficulty { column: "people", label: "people" }
        } else {
            Difficulty { column: "t_opt", label: "t_opt (s)" }
        };
        let episodes: Vec<NavEpisode> = valid
            .iter()
            .map(|r| {
                let o = outcome(header, r);
                NavEpisode {
                    law: r.law_index,
                    episode: r.episode,
                    score: number(r, "score"),
                    outcome: OUTCOMES.iter().position(|x| *x == o).unwrap_or(4),
                    x: number(r, difficulty.column),
                }
            })
            .collect();
        let bands = bands(episodes.iter().map(|e| e.x));
        Some(Benchmark { laws: laws.to_vec(), episodes, difficulty, bands })
    }

    /// The band of a difficulty value (none for NaN).
    fn band(&self, x: f64) -> Option<usize> {
        if x.is_nan() {
            return None;
        }
        self.bands.iter().position(|(r, _)| x <= r[1]).or(Some(self.bands.len().saturating_sub(1)))
    }
}

/// The bands of some values: one per value when there are at most [`BANDS`] distinct ones,
/// else [`BANDS`] quantile bands (`[q_k, q_k+1]`, a value on an edge in the lower band).
pub(crate) fn bands(values: impl Iterator<Item = f64>) -> Vec<([f64; 2], String)> {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let mut distinct = v.clone();
    distinct.dedup();
    if distinct.len() <= BANDS {
        return distinct.iter().map(|&x| ([x, x], short(x))).collect();
    }
    let mut edges: Vec<f64> = (0..=BANDS).map(|k| percentile(&v, k as f64 / BANDS as f64)).collect();
    edges.dedup();
    edges
        .windows(2)
        .map(|w| {
            let (a, b) = (short(w[0]), short(w[1]));
            // edges that two decimals cannot tell apart get three
            let (a, b) = if a == b { (format!("{:.3}", w[0]), format!("{:.3}", w[1])) } else { (a, b) };
            ([w[0], w[1]], format!("{a}\u{2013}{b}"))
        })
        .collect()
}

/// A band's edge as its label shows it: a whole number as it is, else two decimals.
fn short(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e9 {
        format!("{x:.0}")
    } else {
        format!("{x:.2}")
    }
}

/// A deterministic spread in [0, 1) from an episode and a law.
fn spread(episode: u64, law: usize) -> f64 {
    let mut z = episode.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (law as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
    z ^= z >> 29;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 32;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// The figure of law `law`: the score of every episode against the difficulty (failures, which
/// score 0, spread in a band below the axis), the mean score per band, and beside it the share
/// of each outcome per band.
pub(crate) fn figure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &Benchmark, law: usize) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let name = b.laws.get(law).map_or("?", |s| s.as_str());
    let mine: Vec<&NavEpisode> = b.episodes.iter().filter(|e| e.law == law).collect();
    let n = mine.len();
    let count = |o: usize| mine.iter().filter(|e| e.outcome == o).count();
    let share = |o: usize| if n == 0 { 0.0 } else { 100.0 * count(o) as f64 / n as f64 };
    let scores: Vec<f64> = mine.iter().map(|e| e.score).filter(|s| s.is_finite()).collect();
    let mean = if scores.is_empty() { f64::NAN } else { scores.iter().sum::<f64>() / scores.len() as f64 };
    let about = format!(
        "{n} valid episodes; success {:.1} %, collision {:.1} %, timeout {:.1} %; mean score {}",
        share(0),
        share(1),
        share(2),
        if mean.is_finite() { format!("{mean:.3}") } else { "\u{2013}".into() }
    );
    figure_title(&top, &format!("Navigation benchmark: {name}"), &about)?;
    if n == 0 {
        return message_panel(&body, "", "no valid episode");
    }
    let (left, right) = body.split_horizontally((body.dim_in_pixel().0 as f64 * 0.56) as u32);
    // the scores against the difficulty
    let xs: Vec<f64> = mine.iter().map(|e| e.x).filter(|x| x.is_finite()).collect();
    let fit = crate::sweep::Fit::of(xs.iter().copied());
    let missing = n - xs.len();
    let missing = if missing > 0 { format!("{missing} without a value of the axis left out") } else { String::new() };
    let x = fit.map_or((0.0, 1.0), |f| padded(Some(f.range), 0.04));
    let y = (-0.06, 0.52);
    let mut legend: Vec<Entry> = (0..OUTCOMES.len())
        .filter(|&o| count(o) > 0)
        .map(|o| entry(format!("{} ({})", OUTCOMES[o], count(o)), Swatch::Dot(outcome_colour(o))))
        .collect();
    legend.push(entry("mean score per band", Swatch::Line(colour::INK.stroke_width(3))));
    let title = parts(&["score (failures: 0, spread below the line)", &missing]);
    let scale = fit.map_or(Scale::Linear, |f| f.scale());
    let ax = Axes { title: &title, x_label: b.difficulty.label, y_label: "score", x, y, legend: &legend };
    let mut c = panel_scaled(&left, &ax, (scale, Scale::Linear))?;
    let r = (x, y);
    line(&mut c, &[(x.0, 0.0), (x.1, 0.0)], colour::GREY.stroke_width(1), None, r)?;
    for o in (0..OUTCOMES.len()).rev() {
        let style = outcome_colour(o).mix(0.7).filled();
        let dots = mine.iter().filter(|e| e.outcome == o && e.x.is_finite()).filter_map(|e| {
            let px = fit.map_or(e.x, |f| f.at(e.x)).clamp(x.0, x.1);
            let py =
                if o == 0 && e.score.is_finite() { e.score } else { -0.05 * (0.1 + 0.9 * spread(e.episode, e.law)) };
            px.is_finite().then(|| Circle::new((px, py), 4, style))
        });
        c.draw_series(dots)?;
    }
    let means: Vec<(f64, f64)> = b
        .bands
        .iter()
        .enumerate()
        .filter_map(|(k, (range, _))| {
            let s: Vec<&NavEpisode> =
                mine.iter().filter(|e| b.band(e.x) == Some(k) && e.score.is_finite()).copied().collect();
            if s.is_empty() {
                return None;
            }
            let mut xs: Vec<f64> = s.iter().map(|e| e.x).collect();
            xs.sort_by(f64::total_cmp);
            let at = if range[0] == range[1] { range[0] } else { percentile(&xs, 0.5) };
            let m = s.iter().map(|e| e.score).sum::<f64>() / s.len() as f64;
            Some((fit.map_or(at, |f| f.at(at)), m))
        })
        .collect();
    line(&mut c, &means, colour::INK.stroke_width(3), None, r)?;
    c.draw_series(means.iter().map(|p| Circle::new(*p, 6, colour::INK.filled())))?;
    // the outcomes per band
    let labels: Vec<String> = b.bands.iter().map(|(_, l)| l.clone()).collect();
    let legend: Vec<Entry> = Vec::new();
    let bx = (-0.5, labels.len().max(1) as f64 - 0.5);
    let ax = Axes {
        title: "outcomes per band of difficulty (%)",
        x_label: b.difficulty.label,
        y_label: "episodes (%)",
        x: bx,
        y: (0.0, 100.0),
        legend: &legend,
    };
    let mut c = panel_scaled(&right, &ax, (Scale::Categories(&labels), Scale::Linear))?;
    for k in 0..b.bands.len() {
        let s: Vec<&&NavEpisode> = mine.iter().filter(|e| b.band(e.x) == Some(k)).collect();
        if s.is_empty() {
            continue;
        }
        let mut base = 0.0;
        for o in 0..OUTCOMES.len() {
            let h = 100.0 * s.iter().filter(|e| e.outcome == o).count() as f64 / s.len() as f64;
            if h > 0.0 {
                let (x0, x1) = (k as f64 - 0.38, k as f64 + 0.38);
                c.draw_series(std::iter::once(Rectangle::new(
                    [(x0, base), (x1, base + h)],
                    outcome_colour(o).mix(0.75).filled(),
                )))?;
                base += h;
            }
        }
        // the number of episodes of the band, inside the top of its bar
        c.draw_series(std::iter::once(
            EmptyElement::at((k as f64, 100.0))
                + Text::new(format!("n = {}", s.len()), (0, 14), text(15, &WHITE, HPos::Center, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// The caption of law `law`'s figure.
pub(crate) fn caption(b: &Benchmark, law: usize) -> String {
    format!(
        "Navigation benchmark, law {}: left, the score of every valid episode against the {} (successes at their \
         score, failures spread below the zero line, coloured by outcome) and the mean score per band; right, the \
         share of each outcome per band of the same axis.",
        b.laws.get(law).map_or("?", |s| s.as_str()),
        b.difficulty.label
    )
}

/// A rate with its interval, as a cell.
fn rate(r: f64, i: [f64; 2], bad: bool) -> String {
    format!(
        "<td class=\"num{}\">{:.1} %<div class=\"meaning\">[{:.1}, {:.1}]</div></td>",
        if bad && r > 0.0 { " bad" } else { "" },
        100.0 * r,
        100.0 * i[0],
        100.0 * i[1]
    )
}

/// A number as a cell (a dash when there is none).
fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("<td class=\"num\">{}</td>", escape(&number(x)))
    } else {
        "<td class=\"num\">\u{2013}</td>".into()
    }
}

/// The benchmark's section of the sweep's page: what it measures, the table per law, and
/// the worst episodes by score with their replay commands.
pub(crate) fn section(
    b: &Benchmark,
    aggs: &[LawAggregate],
    worst: &[Vec<NavWorst>],
    replay: Option<crate::ReplayCommand>,
) -> String {
    let mut h = String::from("<h2 id=\"benchmark\">Navigation benchmark</h2>\n");
    h.push_str(
        "<p class=\"facts\">Success: the goal reached with no collision (and the sweep's other <code>[success]</code> \
         criteria). Score: <code>t_opt / clip(t, 2 t_opt, 8 t_opt)</code> for a success that took <code>t</code> \
         seconds, 0 for a failure (at most 0.5). <code>t_opt</code> is the shortest way through the world at 2 m/s \
         (a cellular world's), or the straight line from the start to the goal at 2 m/s. A timeout: the goal not \
         reached by the end of the run, no collision, not diverged. docs/navigation-benchmark.md says more.</p>\n",
    );
    h.push_str(
        "<table class=\"aggregate\">\n<thead><tr><th>law</th><th>valid</th><th>success</th><th>collision</th>\
         <th>timeout</th><th>diverged</th><th>mean time to goal (s)</th><th>time / t_opt</th><th>mean score</th>\
         <th>mean t_opt (s)</th><th>mean narrowest gap (m)</th><th>contacts driving / at rest</th></tr></thead>\n<tbody>\n",
    );
    for a in aggs {
        let Some(n) = &a.navigation else { continue };
        let contacts = a.contacts.as_ref().map_or("\u{2013}".to_string(), |c| {
            format!(
                "{} / {} <div class=\"meaning\">in {} / {} episodes</div>",
                c.driving, c.at_rest, c.episodes_driving, c.episodes_at_rest
            )
        });
        let score = if n.mean_score.is_finite() {
            format!(
                "<td class=\"num\">{:.4}<div class=\"meaning\">[{}, {}]</div></td>",
                n.mean_score,
                num(n.score_interval[0]),
                num(n.score_interval[1])
            )
        } else {
            "<td class=\"num\">\u{2013}</td>".into()
        };
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td class=\"num\">{}</td>{}{}{}<td class=\"num{}\">{}</td>{}{}{score}{}{}<td class=\"num\">{contacts}</td></tr>",
            escape(&a.law),
            n.valid,
            rate(n.success_rate, n.success_interval, false),
            rate(n.collision_rate, n.collision_interval, true),
            rate(n.timeout_rate, n.timeout_interval, true),
            if n.diverged > 0 { " bad" } else { "" },
            n.diverged,
            cell(n.mean_time_to_goal),
            cell(n.mean_time_ratio),
            cell(n.mean_t_opt),
            cell(n.mean_narrowest_gap),
        );
    }
    h.push_str("</tbody>\n</table>\n");
    let figs: Vec<String> =
        (0..b.laws.len()).map(|l| format!("<a href=\"#sweep_benchmark_{l}\">sweep_benchmark_{l}</a>")).collect();
    let _ = writeln!(h, "<p class=\"facts\">Figures per law: {}.</p>", figs.join(", "));
    h.push_str("<h3 id=\"benchmark-worst\">Worst episodes by score</h3>\n<p class=\"facts\">Per law, the lowest score first; among equal scores the collisions first, then divergences, timeouts and other failures, then the slowest.");
    if replay.is_some() {
        h.push_str(" Each command reruns that episode exactly as the sweep ran it, with all of <code>wmr run</code>'s outputs.");
    }
    h.push_str("</p>\n");
    for (li, rows) in worst.iter().enumerate() {
        let Some(law) = b.laws.get(li) else { continue };
        let _ = writeln!(h, "<h4><code>{}</code></h4>", escape(law));
        if rows.is_empty() {
            h.push_str("<p class=\"facts\">No valid episode.</p>\n");
            continue;
        }
        h.push_str(
            "<table class=\"worst\">\n<thead><tr><th>episode</th><th>score</th><th>outcome</th><th>time to goal (s)</th>\
             <th>t_opt (s)</th><th>narrowest gap (m)</th><th>contacts driving / at rest</th>",
        );
        if replay.is_some() {
            h.push_str("<th>replay</th>");
        }
        h.push_str("</tr></thead>\n<tbody>\n");
        for w in rows {
            let what = if w.reason.is_empty() { w.outcome.clone() } else { format!("{}: {}", w.outcome, w.reason) };
            let _ = write!(
                h,
                "<tr><td class=\"num\">{}</td>{}<td{}>{}</td>{}{}{}<td class=\"num\">{}</td>",
                w.episode,
                cell(w.score),
                if w.outcome == "success" { "" } else { " class=\"bad\"" },
                escape(&what),
                cell(w.time_to_goal),
                cell(w.t_opt),
                cell(w.narrowest_gap),
                escape(&w.contacts),
            );
            if let Some(replay) = replay {
                let _ = write!(h, "<td><code>{}</code></td>", escape(&replay(w.episode, law)));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody>\n</table>\n");
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_are_values_or_quantiles() {
        let b = bands([2.0, 3.0, 2.0, 6.0, f64::NAN].into_iter());
        assert_eq!(b.iter().map(|x| x.0).collect::<Vec<_>>(), vec![[2.0, 2.0], [3.0, 3.0], [6.0, 6.0]]);
        let b = bands((0..120).map(|i| i as f64));
        assert_eq!(b.len(), BANDS);
        assert_eq!(b[0].0, [0.0, percentile(&(0..120).map(|i| i as f64).collect::<Vec<_>>(), 1.0 / 6.0)]);
        assert_eq!(b[BANDS - 1].0[1], 119.0);
    }
}
