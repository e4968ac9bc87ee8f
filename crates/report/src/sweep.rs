//! The figures of a sweep (histograms of the final error and of the clearance per law, one
//! scatter plot per varied key) and of a tuning run (convergence), from the records of
//! `episodes.csv` and the evaluation history.
//!
//! Values that span decades go on a log axis; a linear axis whose range a few outliers would
//! set is cut to the bulk of the data. Either is said in the figure's title.

use plotters::coord::Shift;
use plotters::prelude::*;
use wmr_sweep::aggregate::percentile;
use wmr_sweep::Record;

use crate::figures::{num, parts, TITLE};
use crate::plot::{
    colour, dashed, entry, extent, figure_title, line, message_panel, padded, panel_scaled, Axes, Chart, Drawn, Entry,
    Scale, Swatch, HIST_FILL,
};

/// Values whose largest is at least this many times their smallest (all positive) go on a
/// log axis.
const LOG_RATIO: f64 = 100.0;
/// A log axis shows at most this many decades below the largest value.
const MAX_DECADES: f64 = 12.0;
/// A linear axis is cut to this many interquartile ranges beyond the quartiles...
const FENCE: f64 = 3.0;
/// ... when that shows the bulk of the values at least this many times larger.
const MIN_GAIN: f64 = 2.0;

/// One valid episode of one law, as the figures need it.
#[derive(Clone, Debug)]
pub(crate) struct Episode {
    /// Episode index.
    pub episode: u64,
    /// Index into [`SweepData::laws`].
    pub law: usize,
    /// The run diverged.
    pub diverged: bool,
    /// The footprint hit an obstacle.
    pub collided: bool,
    /// `final_e_xy`, m (NaN if none).
    pub final_e: f64,
    /// `min_clearance`, m (NaN if none).
    pub clearance: f64,
    /// Per varied key: the value, or the category index (NaN if none).
    pub keys: Vec<f64>,
}

/// A varied key of the sweep.
#[derive(Clone, Debug)]
pub(crate) struct Key {
    /// The scenario key, e.g. `robot.mass`.
    pub name: String,
    /// Its values' names if they are categories (strings, booleans, arrays, or a grid or choice
    /// of numbers), in order; `None` for a continuous number.
    pub categories: Option<Vec<String>>,
    /// Smallest and largest value, for a continuous number.
    pub range: Option<(f64, f64)>,
}

/// The records of a sweep, read once for all its figures.
#[derive(Clone, Debug, Default)]
pub(crate) struct SweepData {
    /// Law names, in table order (colours follow it).
    pub laws: Vec<String>,
    /// The varied keys, in the columns' order.
    pub keys: Vec<Key>,
    /// Valid episodes (not `invalid`).
    pub episodes: Vec<Episode>,
    /// Invalid episodes per law (excluded from every figure).
    pub invalid: Vec<usize>,
    /// Records read.
    pub records: usize,
}

/// A category's display name: a TOML string without its quotes.
fn display(v: &str) -> String {
    let t = v.trim();
    match t.strip_prefix('"').and_then(|t| t.strip_suffix('"')) {
        Some(inner) => inner.to_string(),
        None => t.to_string(),
    }
}

impl SweepData {
    /// Read `records` (fields aligned with `header`, as `wmr_sweep::Plan::header` gives it);
    /// a record whose law is not in `laws` adds its law by name.
    pub(crate) fn new(header: &[String], records: &[Record], laws: &[String]) -> Self {
        let col = |name: &str| header.iter().position(|h| h == name);
        let key_cols: Vec<usize> = match (col("reason"), col("obstacles")) {
            (Some(r), Some(o)) if r < o => (r + 1..o).collect(),
            _ => Vec::new(),
        };
        fn field(r: &Record, c: Option<usize>) -> &str {
            c.and_then(|i| r.fields.get(i)).map_or("", |s| s.as_str())
        }
        let number = |r: &Record, c: Option<usize>| field(r, c).trim().parse::<f64>().unwrap_or(f64::NAN);
        let (status, law_col) = (col("status"), col("law"));
        let (fe, cl, co) = (col("final_e_xy"), col("min_clearance"), col("collided"));
        let mut d = SweepData { laws: laws.to_vec(), records: records.len(), ..Default::default() };
        let mut valid: Vec<&Record> = Vec::new();
        let mut law_of: Vec<usize> = Vec::new();
        for r in records {
            let law = if r.law_index < laws.len() {
                r.law_index
            } else {
                let name = field(r, law_col);
                let name = if name.is_empty() { format!("law {}", r.law_index) } else { name.to_string() };
                match d.laws.iter().position(|l| *l == name) {
                    Some(i) => i,
                    None => {
                        d.laws.push(name);
                        d.laws.len() - 1
                    }
                }
            };
            d.invalid.resize(d.laws.len(), 0);
            let st = field(r, status);
            if st == "invalid" {
                d.invalid[law] += 1;
                continue;
            }
            valid.push(r);
            law_of.push(law);
            d.episodes.push(Episode {
                episode: r.episode,
                law,
                diverged: st == "diverged",
                collided: field(r, co) == "true",
                final_e: number(r, fe),
                clearance: number(r, cl),
                keys: Vec::with_capacity(key_cols.len()),
            });
        }
        d.invalid.resize(d.laws.len(), 0);
        for &c in &key_cols {
            let texts: Vec<&str> = valid.iter().map(|r| field(r, Some(c)).trim()).collect();
            let key = Key::new(header[c].clone(), &texts, &law_of);
            for (e, t) in d.episodes.iter_mut().zip(&texts) {
                e.keys.push(key.coordinate(t));
            }
            d.keys.push(key);
        }
        d
    }

    /// Valid episodes of law `law`.
    fn of_law(&self, law: usize) -> impl Iterator<Item = &Episode> {
        self.episodes.iter().filter(move |e| e.law == law)
    }

    /// Invalid episodes in all.
    pub(crate) fn invalid_total(&self) -> usize {
        self.invalid.iter().sum()
    }

    /// "N invalid episodes excluded" (empty if none).
    fn invalid_note(&self) -> String {
        match self.invalid_total() {
            0 => String::new(),
            1 => "1 invalid episode excluded".into(),
            n => format!("{n} invalid episodes excluded"),
        }
    }
}

impl Key {
    /// A key from its values' texts (one per valid episode; `law` of each): categories if any
    /// value is not a finite number, or if a value repeats within one law (a grid or choice).
    fn new(name: String, texts: &[&str], law: &[usize]) -> Self {
        let present: Vec<&str> = texts.iter().copied().filter(|t| !t.is_empty()).collect();
        let numbers: Option<Vec<f64>> =
            present.iter().map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite())).collect();
        let mut distinct: Vec<&str> = present.clone();
        distinct.sort_unstable();
        distinct.dedup();
        let repeats = || {
            let mut seen: Vec<(usize, &str)> = texts.iter().zip(law).map(|(t, l)| (*l, *t)).collect();
            seen.retain(|p| !p.1.is_empty());
            let n = seen.len();
            seen.sort_unstable();
            seen.dedup();
            seen.len() < n
        };
        match numbers {
            Some(v) if distinct.len() > 24 || !repeats() => Key { name, categories: None, range: extent(v) },
            Some(_) => {
                let mut d: Vec<(f64, &str)> = distinct.iter().map(|t| (t.parse().unwrap_or(f64::NAN), *t)).collect();
                d.sort_by(|a, b| a.0.total_cmp(&b.0));
                d.dedup_by(|a, b| a.0 == b.0);
                Key { name, categories: Some(d.iter().map(|p| p.1.to_string()).collect()), range: None }
            }
            None => Key { name, categories: Some(distinct.iter().map(|t| t.to_string()).collect()), range: None },
        }
    }

    /// The plotted coordinate of a value's text: the number, or the category's index.
    fn coordinate(&self, t: &str) -> f64 {
        match &self.categories {
            None => t.parse().unwrap_or(f64::NAN),
            Some(c) => {
                let num = t.parse::<f64>().ok();
                c.iter()
                    .position(|v| v == t || (num.is_some() && v.parse::<f64>().ok() == num))
                    .map_or(f64::NAN, |i| i as f64)
            }
        }
    }

    /// What the report says of the key's values.
    pub(crate) fn describe(&self) -> String {
        match (&self.categories, self.range) {
            (Some(c), _) => {
                let shown: Vec<String> = c.iter().take(8).map(|v| display(v)).collect();
                let more = if c.len() > 8 { format!(", \u{2026} ({} in all)", c.len()) } else { String::new() };
                format!("categories: {}{more}", shown.join(", "))
            }
            (None, Some((lo, hi))) => format!("from {} to {}", num(lo), num(hi)),
            (None, None) => "no values".into(),
        }
    }
}

/// Colour of the `i`-th law.
fn law_colour(i: usize) -> RGBColor {
    colour::SERIES[i % colour::SERIES.len()]
}

/// How an axis shows some values: its scale, the range of the values in axis coordinates
/// (before padding), and whether that range was cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Fit {
    /// A log10 axis.
    pub log: bool,
    /// Range in axis coordinates.
    pub range: (f64, f64),
    /// The range leaves some values out (they are drawn at its edges).
    pub cut: bool,
}

impl Fit {
    /// The axis for `values` (non-finite ones ignored): log10 when all are positive and span
    /// two decades or more (at most [`MAX_DECADES`] shown), else linear, cut to [`FENCE`]
    /// interquartile ranges beyond the quartiles when outliers would stretch the axis more
    /// than [`MIN_GAIN`] times.
    /// `None` without a finite value.
    pub(crate) fn of(values: impl IntoIterator<Item = f64>) -> Option<Fit> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let (lo, hi) = (v[0], v[v.len() - 1]);
        if lo > 0.0 && hi / lo >= LOG_RATIO {
            let (a, b) = (lo.log10(), hi.log10());
            let cut = b - a > MAX_DECADES;
            return Some(Fit { log: true, range: (if cut { b - MAX_DECADES } else { a }, b), cut });
        }
        let (q1, q3) = (percentile(&v, 0.25), percentile(&v, 0.75));
        let iqr = q3 - q1;
        let fences = ((q1 - FENCE * iqr).max(lo), (q3 + FENCE * iqr).min(hi));
        if iqr > 0.0 && hi - lo > MIN_GAIN * (fences.1 - fences.0) {
            return Some(Fit { log: false, range: fences, cut: true });
        }
        Some(Fit { log: false, range: (lo, hi), cut: false })
    }

    /// The plotters scale of this axis.
    pub(crate) fn scale(&self) -> Scale<'static> {
        if self.log {
            Scale::Log10
        } else {
            Scale::Linear
        }
    }

    /// A value in axis coordinates (NaN if a log axis cannot show it).
    pub(crate) fn at(&self, v: f64) -> f64 {
        self.scale().to_axis(v)
    }

    /// The limits of the axis as values (for titles).
    fn limits(&self) -> (f64, f64) {
        if self.log {
            (10f64.powf(self.range.0), 10f64.powf(self.range.1))
        } else {
            self.range
        }
    }

    /// What the title says about the axis, e.g. " (log x axis: values span 3.2 decades)".
    fn note(&self, axis: &str, unit: &str) -> String {
        let (lo, hi) = self.limits();
        let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
        match (self.log, self.cut) {
            (true, false) => format!(" (log {axis} axis: values span {:.1} decades)", self.range.1 - self.range.0),
            (true, true) => format!(" (log {axis} axis, cut at {}{unit})", num(lo)),
            (false, true) => format!(" ({axis} axis cut to {} \u{2013} {}{unit})", num(lo), num(hi)),
            (false, false) => String::new(),
        }
    }

    /// How many of the finite `values` fall outside the axis.
    fn outside(&self, values: impl IntoIterator<Item = f64>) -> usize {
        let (lo, hi) = self.range;
        let eps = 1e-9 * (hi - lo).abs().max(1e-300);
        values
            .into_iter()
            .filter(|v| v.is_finite())
            .map(|v| self.at(v))
            .filter(|a| !(*a >= lo - eps && *a <= hi + eps))
            .count()
    }
}

/// "k value(s) beyond the axis, {what}" (empty if none).
fn beyond(k: usize, what: &str) -> String {
    match k {
        0 => String::new(),
        1 => format!("1 value beyond the axis {what}"),
        k => format!("{k} values beyond the axis {what}"),
    }
}

/// The quantity a histogram shows.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Hist {
    /// `final_e_xy`.
    FinalError,
    /// `min_clearance`.
    Clearance,
}

impl Hist {
    fn value(self, e: &Episode) -> f64 {
        match self {
            Hist::FinalError => e.final_e,
            Hist::Clearance => e.clearance,
        }
    }
}

/// Counts per bin of each law's values (in axis coordinates), over `range` cut into `n`
/// bins; values outside go to the end bins.
fn bin_counts(values: &[Vec<f64>], range: (f64, f64), n: usize) -> Vec<Vec<usize>> {
    let w = (range.1 - range.0) / n as f64;
    values
        .iter()
        .map(|v| {
            let mut c = vec![0usize; n];
            for x in v.iter().filter(|x| x.is_finite()) {
                let i = ((x - range.0) / w).floor();
                c[if i.is_nan() { 0 } else { i.clamp(0.0, (n - 1) as f64) as usize }] += 1;
            }
            c
        })
        .collect()
}

/// A histogram of one metric per law, overlaid: translucent bars with a solid outline, and
/// each law's median as a dashed line.
pub(crate) fn histogram<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &SweepData, h: Hist) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let (what, x_label, about) = match h {
        Hist::FinalError => (
            "Final position error per law",
            "final |e| (m)",
            "|e| = hypot(final_e_x, final_e_y), the mean errors over the last 5 s",
        ),
        Hist::Clearance => (
            "Smallest clearance per law",
            "min clearance (m)",
            "distance to the nearest obstacle minus the footprint radius; below 0: collision",
        ),
    };
    let values: Vec<Vec<f64>> =
        (0..d.laws.len()).map(|l| d.of_law(l).map(|e| h.value(e)).filter(|v| v.is_finite()).collect()).collect();
    let missing = d.episodes.len() - values.iter().map(Vec::len).sum::<usize>();
    let missing = match (missing, h) {
        (0, _) => String::new(),
        (m, Hist::FinalError) => format!("{m} episode(s) without a finite value (diverged) left out"),
        (m, Hist::Clearance) => format!("{m} episode(s) without a value (no obstacle, or diverged) left out"),
    };
    let Some(fit) = Fit::of(values.iter().flatten().copied()) else {
        figure_title(&top, what, &parts(&[about, &d.invalid_note()]))?;
        let why = if d.records == 0 { "no episodes" } else { "no finite values" };
        return message_panel(&body, "", why);
    };
    figure_title(
        &top,
        &format!("{what}{}", fit.note("x", "m")),
        &parts(&[
            about,
            &d.invalid_note(),
            &missing,
            &beyond(fit.outside(values.iter().flatten().copied()), "counted in the end bins"),
        ]),
    )?;
    let axis: Vec<Vec<f64>> = values.iter().map(|v| v.iter().map(|x| fit.at(*x)).collect()).collect();
    let most = values.iter().map(Vec::len).max().unwrap_or(0);
    let n = ((2.0 * (most as f64).sqrt()).round() as usize).clamp(6, 60);
    let range = padded(Some(fit.range), 0.0);
    let counts = bin_counts(&axis, range, n);
    let w = (range.1 - range.0) / n as f64;
    let top_count = counts.iter().flatten().copied().max().unwrap_or(0).max(1) as f64;
    let x = padded(Some(range), 0.03);
    let y = (0.0, top_count * 1.08);
    let r = (x, y);
    let mut legend: Vec<Entry> = Vec::new();
    for (l, v) in values.iter().enumerate() {
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        let median = if s.is_empty() { String::new() } else { format!(", median {} m", num(percentile(&s, 0.5))) };
        legend.push(entry(format!("{} (n = {}{median})", d.laws[l], v.len()), Swatch::Block(law_colour(l))));
    }
    let zero = matches!(h, Hist::Clearance) && !fit.log && x.0 < 0.0 && x.1 > 0.0;
    let s_zero = colour::RED.stroke_width(2);
    if zero {
        legend.push(entry("0 m: collision below", Swatch::Dashed(s_zero)));
    }
    if values.iter().any(|v| !v.is_empty()) {
        legend.push(entry("median (dashed, colour of the law)", Swatch::Dashed(colour::GREY.stroke_width(2))));
    }
    let ax = Axes { title: "", x_label, y_label: "episodes", x, y, legend: &legend };
    let mut c = panel_scaled(&body, &ax, (fit.scale(), Scale::Linear))?;
    if zero {
        dashed(&mut c, &[(0.0, y.0), (0.0, y.1)], s_zero, None, r)?;
    }
    // the first law on top
    for (l, counts) in counts.iter().enumerate().rev() {
        let col = law_colour(l);
        let bars = counts.iter().enumerate().filter(|(_, &k)| k > 0).map(|(i, &k)| {
            let x0 = range.0 + i as f64 * w;
            Rectangle::new([(x0, 0.0), (x0 + w, k as f64)], col.mix(HIST_FILL).filled())
        });
        c.draw_series(bars)?;
        line(&mut c, &outline(counts, range.0, w), col.stroke_width(2), None, r)?;
    }
    for (l, v) in values.iter().enumerate().rev().filter(|(_, v)| !v.is_empty()) {
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        let m = fit.at(percentile(&s, 0.5));
        if m >= x.0 && m <= x.1 {
            dashed(&mut c, &[(m, y.0), (m, y.1)], law_colour(l).stroke_width(2), None, r)?;
        }
    }
    Ok(())
}

/// The outline of a histogram: a staircase over the bars of `counts` (bins of width `w` from
/// `x0`), down to zero between non-empty runs of bins.
fn outline(counts: &[usize], x0: f64, w: f64) -> Vec<(f64, f64)> {
    let mut pts = Vec::with_capacity(2 * counts.len() + 2);
    let mut last = 0.0;
    for (i, &k) in counts.iter().enumerate() {
        let (a, k) = (x0 + i as f64 * w, k as f64);
        if k != last {
            pts.push((a, last));
            pts.push((a, k));
        }
        last = k;
    }
    if last != 0.0 {
        pts.push((x0 + counts.len() as f64 * w, last));
        pts.push((x0 + counts.len() as f64 * w, 0.0));
    }
    // runs at zero are the axis: leave them out of the line
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        let flat_zero = p.1 == 0.0 && i + 1 < pts.len() && pts[i + 1].1 == 0.0;
        out.push(*p);
        if flat_zero {
            out.push((f64::NAN, f64::NAN));
        }
    }
    out
}

/// A deterministic spread in [-0.5, 0.5) from an episode and a law (no randomness: the
/// figure is the same on every run).
fn jitter(episode: u64, law: usize) -> f64 {
    let mut z = episode.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (law as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 31;
    z = z.wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 29;
    (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// Points of a scatter plot: the ones inside, and the ones drawn at the top edge (off the
/// axis or without a value), each with the index of its episode.
type Placed = (Vec<((f64, f64), usize)>, Vec<((f64, f64), usize)>);

/// Scatter plot of varied key `k` against the final position error, coloured by law, with
/// collisions ringed and the episodes without a final error (diverged) at the top edge.
pub(crate) fn scatter<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &SweepData, k: usize) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let Some(key) = d.keys.get(k) else {
        figure_title(&top, "Final position error against a varied key", "")?;
        return message_panel(&body, "", "no such varied key");
    };
    let about = "one dot per valid episode and law; red rings: collisions";
    let yfit = Fit::of(d.episodes.iter().filter(|e| !e.diverged).map(|e| e.final_e));
    let xs: Vec<f64> = d.episodes.iter().map(|e| e.keys.get(k).copied().unwrap_or(f64::NAN)).collect();
    let xfit = if key.categories.is_some() { None } else { Fit::of(xs.iter().copied()) };
    let no_x = xs.iter().filter(|x| !x.is_finite()).count();
    let no_x = if no_x > 0 { format!("{no_x} without a value of the key left out") } else { String::new() };
    let ynote = yfit.map_or(String::new(), |f| f.note("y", "m"));
    let xnote = xfit.map_or(String::new(), |f| f.note("x", ""));
    let title = format!("Final position error against {}{ynote}{xnote}", key.name);
    let (Some(yfit), true) = (yfit, xs.iter().any(|x| x.is_finite())) else {
        figure_title(&top, &title, &parts(&[about, &d.invalid_note()]))?;
        let why = if d.records == 0 { "no episodes" } else { "no finite values" };
        return message_panel(&body, "", why);
    };
    figure_title(&top, &title, &parts(&[about, &d.invalid_note(), &no_x]))?;
    let (xscale, x) = match (&key.categories, xfit) {
        (Some(c), _) => (Scale::Categories(c), (-0.5, c.len().max(1) as f64 - 0.5)),
        (None, Some(f)) => (f.scale(), padded(Some(f.range), 0.04)),
        (None, None) => (Scale::Linear, padded(None, 0.04)),
    };
    // a norm: a linear axis does not go below zero
    let yr = padded(Some(yfit.range), 0.05);
    let y = if yfit.log { yr } else { (yr.0.max(0.0).min(yfit.range.0), yr.1) };
    let laws = d.laws.len().max(1) as f64;
    let place = |e: &Episode, xv: f64| -> f64 {
        match key.categories {
            // side by side per law within the category, spread a little
            Some(_) => xv - 0.4 + 0.8 * (e.law as f64 + 0.5 + 0.6 * jitter(e.episode, e.law)) / laws,
            None => xfit.map_or(xv, |f| f.at(xv)).clamp(x.0, x.1),
        }
    };
    let mut placed: Placed = (Vec::new(), Vec::new());
    for (i, (e, xv)) in d.episodes.iter().zip(&xs).enumerate() {
        if !xv.is_finite() {
            continue;
        }
        let px = place(e, *xv);
        let py = yfit.at(e.final_e);
        if e.diverged || !py.is_finite() || py > y.1 {
            placed.1.push(((px, y.1), i));
        } else if py >= y.0 {
            placed.0.push(((px, py), i));
        } else {
            placed.1.push(((px, y.0), i));
        }
    }
    let collisions = d.episodes.iter().zip(&xs).filter(|(e, x)| e.collided && x.is_finite()).count();
    let mut legend: Vec<Entry> = (0..d.laws.len())
        .map(|l| {
            let n = placed.0.iter().chain(&placed.1).filter(|(_, i)| d.episodes[*i].law == l).count();
            entry(format!("{} ({n})", d.laws[l]), Swatch::Dot(law_colour(l)))
        })
        .collect();
    legend.push(entry(format!("collision ({collisions})"), Swatch::Ring(colour::RED)));
    if !placed.1.is_empty() {
        let what = if yfit.cut {
            format!("diverged (at the top) or beyond the axis ({}), at the edge", placed.1.len())
        } else {
            format!("diverged or no final error ({}), at the top", placed.1.len())
        };
        legend.push(entry(what, Swatch::Triangle(colour::GREY)));
    }
    let ax = Axes { title: "", x_label: &key.name, y_label: "final |e| (m)", x, y, legend: &legend };
    let mut c = panel_scaled(&body, &ax, (xscale, yfit.scale()))?;
    draw_points(&mut c, d, &placed)?;
    Ok(())
}

/// The dots (the first law on top), the collision rings, and the triangles at the top edge.
/// Many points are drawn smaller and fainter, so that the crowd keeps its shape.
fn draw_points<'a, DB: DrawingBackend + 'a>(c: &mut Chart<'a, DB>, d: &SweepData, placed: &Placed) -> Drawn {
    let (dot, alpha, ring, width) = match placed.0.len() {
        0..=2000 => (4, 0.75, 8, 2),
        2001..=10_000 => (3, 0.55, 6, 1),
        _ => (2, 0.4, 5, 1),
    };
    for l in (0..d.laws.len()).rev() {
        let style = law_colour(l).mix(alpha).filled();
        let dots = placed.0.iter().filter(|(_, i)| d.episodes[*i].law == l).map(|(p, _)| Circle::new(*p, dot, style));
        c.draw_series(dots)?;
        let tri: Vec<(f64, f64)> = placed.1.iter().filter(|(_, i)| d.episodes[*i].law == l).map(|p| p.0).collect();
        edge_marks(c, &tri, law_colour(l))?;
    }
    let style = colour::RED.stroke_width(width);
    let rings = placed.0.iter().filter(|(_, i)| d.episodes[*i].collided);
    c.draw_series(rings.map(|(p, _)| Circle::new(*p, ring, style)))?;
    // around a triangle at the edge, where edge_marks puts it
    let top = c.plotting_area().get_y_range().end;
    let rings = placed.1.iter().filter(|(_, i)| d.episodes[*i].collided);
    c.draw_series(rings.map(|(p, _)| EmptyElement::at(*p) + Circle::new((0, edge_offset(p.1, top)), 11, style)))?;
    Ok(())
}

/// Triangles for points drawn at the top or bottom edge of the plot (off the axis, or without
/// a value), just inside it.
fn edge_marks<'a, DB: DrawingBackend + 'a>(c: &mut Chart<'a, DB>, pts: &[(f64, f64)], col: RGBColor) -> Drawn {
    let top = c.plotting_area().get_y_range().end;
    let style = col.stroke_width(2);
    c.draw_series(
        pts.iter().map(|p| EmptyElement::at(*p) + TriangleMarker::new((0, edge_offset(p.1, top)), 7, style)),
    )?;
    Ok(())
}

/// Pixels from the edge to a mark drawn at the edge: down from the top, up from the bottom.
fn edge_offset(y: f64, top: f64) -> i32 {
    if y >= top {
        9
    } else {
        -9
    }
}

/// The convergence of a tuning run: the cost of every evaluation (dots) and the best so far
/// (a staircase) against the evaluation number.
pub(crate) fn convergence<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, history: &[(f64, f64, f64)]) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let mut h: Vec<(f64, f64, f64)> = history.iter().copied().filter(|p| p.0.is_finite()).collect();
    h.sort_by(|a, b| a.0.total_cmp(&b.0));
    let lost = history.len() - h.iter().filter(|p| p.1.is_finite()).count();
    let lost = if lost > 0 { format!("{lost} evaluation(s) without a finite cost not shown") } else { String::new() };
    let fit = Fit::of(h.iter().flat_map(|p| [p.1, p.2]));
    let best = h.iter().filter(|p| p.1.is_finite()).min_by(|a, b| a.1.total_cmp(&b.1)).copied();
    let about = match best {
        Some(b) => format!("{} evaluations; the lowest cost {} at evaluation {}", h.len(), num(b.1), num(b.0)),
        None => format!("{} evaluations", h.len()),
    };
    let what = "Tuning convergence: cost against evaluation";
    let (Some(fit), Some(best)) = (fit, best) else {
        figure_title(&top, what, &parts(&[&about, &lost]))?;
        return message_panel(&body, "", if h.is_empty() { "no evaluations" } else { "no finite costs" });
    };
    let out = beyond(fit.outside(h.iter().map(|p| p.1)), "drawn at the edge");
    figure_title(&top, &format!("{what}{}", fit.note("y", "")), &parts(&[&about, &lost, &out]))?;
    let x = padded(extent(h.iter().map(|p| p.0)).map(|(a, b)| (a.min(0.0), b)), 0.02);
    let y = padded(Some(fit.range), 0.05);
    let r = (x, y);
    let s_best = colour::VERMILLION.stroke_width(3);
    let legend = [
        entry("cost of an evaluation", Swatch::Dot(colour::BLUE)),
        entry("best so far", Swatch::Line(s_best)),
        entry(format!("best: {} at evaluation {}", num(best.1), num(best.0)), Swatch::Ring(colour::VERMILLION)),
    ];
    let ax = Axes { title: "", x_label: "evaluation", y_label: "cost", x, y, legend: &legend };
    let mut c = panel_scaled(&body, &ax, (Scale::Linear, fit.scale()))?;
    // the best so far as a staircase: it holds until the next evaluation improves on it
    let mut stairs: Vec<(f64, f64)> = Vec::with_capacity(2 * h.len());
    for p in h.iter().filter(|p| p.2.is_finite()) {
        let b = fit.at(p.2).clamp(y.0, y.1);
        if let Some(&(_, prev)) = stairs.last() {
            stairs.push((p.0, prev));
        }
        stairs.push((p.0, b));
    }
    let dot = colour::BLUE.mix(0.6).filled();
    let costs: Vec<(f64, f64)> = h.iter().filter(|p| p.1.is_finite()).map(|p| (p.0, fit.at(p.1))).collect();
    let (inside, edge): (Vec<_>, Vec<_>) = costs.into_iter().partition(|p| p.1 >= y.0 && p.1 <= y.1);
    c.draw_series(inside.iter().map(|p| Circle::new(*p, 4, dot)))?;
    let edge: Vec<(f64, f64)> = edge.iter().map(|p| (p.0, p.1.clamp(y.0, y.1))).collect();
    edge_marks(&mut c, &edge, colour::BLUE)?;
    line(&mut c, &stairs, s_best, None, r)?;
    let b = (best.0, fit.at(best.1).clamp(y.0, y.1));
    c.draw_series(std::iter::once(Circle::new(b, 9, colour::VERMILLION.stroke_width(3))))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_fit_the_values() {
        // decades apart: log
        let f = Fit::of([1e-4, 2e-4, 0.5, 0.6]).unwrap();
        assert!(f.log && !f.cut && (f.range.0 + 4.0).abs() < 1e-12);
        assert!(f.note("x", "m").contains("log x axis"));
        assert_eq!(f.outside([1e-5, 1e-4, 0.6, f64::NAN, -1.0]), 2);
        // close together: linear, uncut
        let f = Fit::of([1.0, 2.0, 3.0, f64::NAN]).unwrap();
        assert_eq!(f, Fit { log: false, range: (1.0, 3.0), cut: false });
        // one outlier with a negative value: linear, cut
        let mut v: Vec<f64> = (0..100).map(|i| 0.1 + 0.001 * i as f64).collect();
        v.push(-50.0);
        let f = Fit::of(v).unwrap();
        assert!(!f.log && f.cut && f.range.0 > -1.0, "{f:?}");
        // too many decades: cut
        let f = Fit::of([1e-300, 1.0]).unwrap();
        assert!(f.log && f.cut && f.range.0 == -MAX_DECADES);
        assert!(Fit::of([f64::NAN, f64::INFINITY]).is_none());
    }

    #[test]
    fn bins_and_outline() {
        let c = bin_counts(&[vec![0.0, 0.1, 0.95, 5.0, -3.0, f64::NAN]], (0.0, 1.0), 4);
        assert_eq!(c, vec![vec![3, 0, 0, 2]]);
        let o = outline(&c[0], 0.0, 0.25);
        assert_eq!(o[..3], [(0.0, 0.0), (0.0, 3.0), (0.25, 3.0)]);
        assert!(o[4].0.is_nan(), "{o:?}");
        assert_eq!(o.last(), Some(&(1.0, 0.0)));
    }

    #[test]
    fn keys_become_categories_when_they_repeat() {
        let law = [0, 0, 1, 1];
        let k = Key::new("k".into(), &["40.0", "60.0", "40.0", "60.0"], &law);
        assert!(k.categories.is_none(), "no repeat within a law: continuous");
        let k = Key::new("k".into(), &["40.0", "40.0", "60.0", "60.0"], &law);
        assert_eq!(k.categories.as_deref(), Some(&["40.0".to_string(), "60.0".to_string()][..]));
        assert_eq!(k.coordinate("60"), 1.0);
        let k = Key::new("k".into(), &["\"b\"", "\"a\"", "", "\"b\""], &law);
        assert_eq!(k.coordinate("\"b\""), 1.0);
        assert!(k.coordinate("").is_nan());
        assert_eq!(k.describe(), "categories: a, b");
        assert!((jitter(3, 1) - jitter(3, 1)).abs() == 0.0 && jitter(3, 1).abs() <= 0.5);
    }
}
