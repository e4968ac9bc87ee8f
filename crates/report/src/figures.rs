//! The figures: the paper's Fig. 5 (path), Fig. 6 (tracking errors), Fig. 7 (observer errors and
//! obstacle distance), the wheel torques, and the overlays of `wmr compare`. Each is drawn on
//! any plotters backend, so PNG and SVG come from the same code.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use wmr_scenario::Scenario;
use wmr_sim::{Row, Status, Summary};

use crate::geometry::{bbox, bounds, circle, outline, outline_with, SEGMENTS};
use crate::plot::{
    break_jumps, clip_polygon, colour, corner_counts, dashed, entry, extent, figure_title, finite, hline, join, legend,
    line, mark_stop, message_panel, note_if_empty, padded, panel, plot_dims, quiet_corner, stride, text, thin, tick,
    time_range, Axes, Chart, Drawn, Entry, PlotError, Swatch,
};
use crate::{CompareRun, ReportInput};

/// Points per time series after thinning (min and max per bucket: about one bucket per pixel).
const BUCKETS: usize = 1200;
/// Points per path after thinning.
const PATH_POINTS: usize = 6000;
/// Height of a figure's title strip, px.
pub(crate) const TITLE: u32 = 72;

/// Most obstacles in view whose names a path figure writes; with more, none is named.
const MAX_NAMES: usize = 12;
/// With more obstacles than this in view, their outlines are drawn as coarse as their size in
/// pixels allows (about one segment per 4 px, at least 6) and their regions without borders,
/// so that a big world stays a small file.
const DETAIL_LIMIT: usize = 100;
/// A world fits a path figure when it reaches no further beyond the paths' box than this
/// fraction of the box's larger side: the figure then shows the whole world, as it always did.
const FIT_MARGIN: f64 = 0.5;
/// A world that does not fit is cut to the paths' box grown by this fraction of its larger side.
const CUT_MARGIN: f64 = 0.15;

/// A rectangle in data coordinates: x range, y range.
type Ranges = ((f64, f64), (f64, f64));
/// An x extent and a y extent, each possibly unknown.
type Extents = (Option<(f64, f64)>, Option<(f64, f64)>);

/// One obstacle as the figures need it.
struct Ob {
    name: String,
    shape: wmr_core::Shape,
    d_s: f64,
    d_d: f64,
}

fn obstacles(s: &Scenario) -> Vec<Ob> {
    s.obstacles
        .iter()
        .map(|o| {
            let (d_s, d_d) = o.radii(&s.avoidance);
            Ob { name: o.name().to_string(), shape: o.shape(), d_s, d_d }
        })
        .collect()
}

/// A time series of rows, thinned for drawing.
fn series(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    thin(&rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>(), BUCKETS)
}

/// A number for legends and titles: four significant digits, trailing zeros dropped.
pub(crate) fn num(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{x:.2e}");
    }
    let d = if a == 0.0 { 0 } else { (3 - a.log10().floor() as i32).clamp(0, 6) as usize };
    let mut s = format!("{x:.d$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// True if the run diverged (a goal run that stopped at its goal did not).
fn diverged(s: &Summary) -> bool {
    s.stopped_at.is_some() && s.status == Status::Diverged
}

/// "diverged at t = ..." for a run that stopped early.
fn stop_label(s: &Summary) -> Option<(f64, String)> {
    let t = s.stopped_at.filter(|_| diverged(s))?;
    Some((t, format!("diverged at t = {} s", num(t))))
}

/// What the curves are drawn from, when the rows are a decimated trajectory.
fn rows_note(rows: &[Row], s: &Summary) -> String {
    let ticks = s.steps.saturating_add(1);
    if rows.is_empty() {
        "no trajectory rows".into()
    } else if (rows.len() as u64) < ticks {
        format!("curves from {} of {} ticks", rows.len(), ticks)
    } else {
        String::new()
    }
}

/// Join non-empty parts with "; ".
pub(crate) fn parts(p: &[&str]) -> String {
    p.iter().filter(|s| !s.is_empty()).copied().collect::<Vec<_>>().join("; ")
}

/// The y range of some series, widened a little; `extra` values are included (zero lines,
/// thresholds).
fn y_range(sets: &[&[(f64, f64)]], extra: &[f64]) -> (f64, f64) {
    let e = sets.iter().fold(None, |acc, s| join(acc, extent(s.iter().map(|p| p.1))));
    padded(join(e, extent(extra.iter().copied())), 0.06)
}

/// Every point of some series (for placing a legend).
fn all<'a>(sets: &'a [&'a [(f64, f64)]]) -> impl Iterator<Item = (f64, f64)> + 'a {
    sets.iter().flat_map(|s| s.iter().copied())
}

/// The footprint interval: a round number of seconds giving about a dozen footprints.
fn heading_interval(duration: f64) -> f64 {
    let raw = duration / 12.0;
    [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 60.0, 120.0, 300.0, 600.0, 1800.0, 3600.0]
        .into_iter()
        .find(|&s| s >= raw)
        .unwrap_or(if raw.is_finite() { raw.max(1.0) } else { 1.0 })
}

/// Equal aspect ratio: widen the shorter side of the data box so 1 m is as long on x as on y.
fn equal_aspect(x: (f64, f64), y: (f64, f64), (w, h): (u32, u32)) -> Ranges {
    let (w, h) = (w.max(1) as f64, h.max(1) as f64);
    let scale = (w / (x.1 - x.0)).min(h / (y.1 - y.0)); // px per m
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    let (hw, hh) = (0.5 * w / scale, 0.5 * h / scale);
    ((cx - hw, cx + hw), (cy - hh, cy + hh))
}

fn inside(p: (f64, f64), (x, y): Ranges) -> bool {
    p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1
}

/// Colours of the obstacle regions.
const DETECT: RGBColor = RGBColor(255, 214, 140);
const AVOID: RGBColor = RGBColor(245, 140, 120);
const BODY: RGBColor = RGBColor(85, 85, 85);

/// Obstacles with their detection and avoidance regions; legend entries if `legend`, names if `names`.
/// `path` is used to put each name where the path is not; `px_per_m` scales that search.
fn draw_obstacles<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    obs: &[&Ob],
    r: Ranges,
    legend: bool,
    names: bool,
    path: &[(f64, f64)],
    px_per_m: f64,
) -> Drawn {
    let mut seen = [!legend; 3];
    let coarse = obs.len() > DETAIL_LIMIT;
    let shape_of = |ob: &Ob, off: f64| {
        if coarse {
            // about one segment per 4 px of the curve
            let r_px = bbox(&ob.shape, off).map_or(0.0, |((x0, x1), (y0, y1))| 0.5 * (x1 - x0).max(y1 - y0)) * px_per_m;
            let n = (std::f64::consts::TAU * r_px / 4.0).ceil();
            outline_with(&ob.shape, off, if n.is_finite() { (n as usize).clamp(6, SEGMENTS) } else { 6 })
        } else {
            outline(&ob.shape, off)
        }
    };
    // all detection regions first, so that no region covers another obstacle's body
    for (layer, fill, border, name) in [
        (0, DETECT.mix(0.45), colour::ORANGE, "detection region (L < d_d)"),
        (1, AVOID.mix(0.55), colour::VERMILLION, "avoidance region (L < d_s)"),
    ] {
        for ob in obs {
            let off = if layer == 0 { ob.d_d } else { ob.d_s };
            let pts = clip_polygon(&shape_of(ob, off), r.0, r.1);
            if pts.len() < 3 {
                continue;
            }
            let ann = chart.draw_series(std::iter::once(Polygon::new(pts.clone(), fill.filled())))?;
            if !seen[layer] {
                seen[layer] = true;
                let f = fill.filled();
                ann.label(name).legend(move |(x, y)| Rectangle::new([(x, y - 7), (x + 26, y + 7)], f));
            }
            let mut closed = pts;
            closed.extend(closed.first().copied());
            // many small regions: the fill alone, no border
            if !coarse {
                dashed(chart, &closed, border.stroke_width(1), None, r)?;
            }
        }
    }
    for ob in obs {
        let pts = shape_of(ob, 0.0);
        if pts.len() >= 3 {
            // the outline too, so that a shape without area (a wall of no thickness) shows
            let flat = matches!(ob.shape, wmr_core::Shape::Segment(seg) if seg.radius() <= 0.0);
            if !coarse || flat {
                line(chart, &pts, BODY.stroke_width(2), None, r)?;
            }
            let pts = clip_polygon(&pts, r.0, r.1);
            if pts.len() >= 3 {
                let ann = chart.draw_series(std::iter::once(Polygon::new(pts, BODY.filled())))?;
                if !seen[2] {
                    seen[2] = true;
                    ann.label("obstacle")
                        .legend(move |(x, y)| Rectangle::new([(x, y - 7), (x + 26, y + 7)], BODY.filled()));
                }
            }
        } else if let Some(&c) = pts.first().filter(|c| inside(**c, r)) {
            // a point obstacle
            let ann = chart.draw_series(std::iter::once(Cross::new(c, 7, BODY.stroke_width(3))))?;
            if !seen[2] {
                seen[2] = true;
                ann.label("obstacle (point)").legend(move |(x, y)| Cross::new((x + 13, y), 6, BODY.stroke_width(3)));
            }
        }
    }
    for ob in obs.iter().filter(|_| names && obs.len() <= MAX_NAMES) {
        name_obstacle(chart, ob, r, path, px_per_m)?;
    }
    Ok(())
}

/// Write an obstacle's name beside its detection region, on the side the path is least near.
fn name_obstacle<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    ob: &Ob,
    r: Ranges,
    path: &[(f64, f64)],
    px_per_m: f64,
) -> Drawn {
    let Some(((x0, x1), (y0, y1))) = bounds(&outline(&ob.shape, ob.d_d.max(0.0))) else {
        return Ok(());
    };
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let reach = 50.0 / px_per_m.max(1e-12); // about the label's half width, m
    let candidates = [
        ((cx, y1), (0, -4), HPos::Center, VPos::Bottom, (cx, y1 + 0.4 * reach)),
        ((cx, y0), (0, 4), HPos::Center, VPos::Top, (cx, y0 - 0.4 * reach)),
        ((x1, cy), (6, 0), HPos::Left, VPos::Center, (x1 + reach, cy)),
        ((x0, cy), (-6, 0), HPos::Right, VPos::Center, (x0 - reach, cy)),
    ];
    let crowd = |c: (f64, f64)| path.iter().filter(|p| (p.0 - c.0).hypot(p.1 - c.1) < reach).count();
    let best = candidates.iter().filter(|c| inside(c.4, r)).min_by_key(|c| crowd(c.4));
    if let Some(&(at, off, h, v, _)) = best {
        chart
            .plotting_area()
            .draw(&(EmptyElement::at(at) + Text::new(ob.name.clone(), off, text(16, &colour::INK, h, v))))?;
    }
    Ok(())
}

/// The extent of a world: obstacles with their detection regions.
fn world_bounds(obs: &[Ob]) -> Extents {
    let mut bx = None;
    let mut by = None;
    for ob in obs {
        if let Some((x, y)) = bounds(&outline(&ob.shape, ob.d_d.max(0.0))) {
            bx = join(bx, Some(x));
            by = join(by, Some(y));
        }
    }
    (bx, by)
}

/// The data box of a path figure, and whether it shows the whole world: paths, references and
/// the world plus a margin of `pad` m when the world fits ([`FIT_MARGIN`]) or there is no path,
/// else the paths and references alone with a margin of `pad` m plus [`CUT_MARGIN`] of their
/// box's larger side.
fn frame(paths: &[&[(f64, f64)]], world: Extents, pad: f64) -> (Ranges, bool) {
    let has_path = paths.iter().any(|p| p.iter().any(|q| finite(*q)));
    let ((x0, x1), (y0, y1)) = path_box(paths, (None, None), pad);
    let side = (x1 - x0).max(y1 - y0);
    let m = FIT_MARGIN * side;
    let fits = match world {
        (Some(wx), Some(wy)) => wx.0 >= x0 - m && wx.1 <= x1 + m && wy.0 >= y0 - m && wy.1 <= y1 + m,
        _ => true,
    };
    if fits || !has_path {
        (path_box(paths, world, pad), true)
    } else {
        (path_box(paths, (None, None), pad + CUT_MARGIN * side), false)
    }
}

/// The indices of the obstacles of a run that Fig. 5's frame shows (with the margin the
/// replay needs, [`CUT_MARGIN`] more), or `None` when the world fits and every one is shown.
pub(crate) fn obstacles_near_path(input: &ReportInput) -> Option<Vec<usize>> {
    let s = input.scenario;
    let obs = obstacles(s);
    let path: Vec<(f64, f64)> = input.rows.iter().map(|r| (r.x, r.y)).collect();
    let reference: Vec<(f64, f64)> = input.rows.iter().map(|r| (r.x_ref, r.y_ref)).collect();
    let foot = if s.robot.footprint_radius.is_finite() { s.robot.footprint_radius.max(0.0) } else { 0.0 };
    let (((x0, x1), (y0, y1)), whole) = frame(&[&path, &reference], world_bounds(&obs), foot * 1.8);
    if whole {
        return None;
    }
    let m = CUT_MARGIN * (x1 - x0).max(y1 - y0);
    Some(in_view_at(&obs, ((x0 - m, x1 + m), (y0 - m, y1 + m))))
}

/// The indices of the obstacles whose detection region reaches into the ranges `r`.
fn in_view_at(obs: &[Ob], r: Ranges) -> Vec<usize> {
    (0..obs.len())
        .filter(|&i| {
            bbox(&obs[i].shape, obs[i].d_d.max(0.0))
                .is_some_and(|((x0, x1), (y0, y1))| x1 >= r.0 .0 && x0 <= r.0 .1 && y1 >= r.1 .0 && y0 <= r.1 .1)
        })
        .collect()
}

/// The obstacles whose detection region reaches into the ranges `r`.
fn in_view(obs: &[Ob], r: Ranges) -> Vec<&Ob> {
    in_view_at(obs, r).into_iter().map(|i| &obs[i]).collect()
}

/// "obstacles within the figure: N of M" when some are left out (empty when none is).
fn shown_note(shown: usize, all: usize) -> String {
    if shown == all {
        String::new()
    } else {
        format!("{shown} of {all} obstacles in view (the frame follows the path)")
    }
}

/// Data box of a path figure: paths, references and worlds, plus a margin of `pad` m.
fn path_box(paths: &[&[(f64, f64)]], world: Extents, pad: f64) -> Ranges {
    let mut bx = world.0;
    let mut by = world.1;
    for p in paths {
        bx = join(bx, extent(p.iter().filter(|p| finite(**p)).map(|p| p.0)));
        by = join(by, extent(p.iter().filter(|p| finite(**p)).map(|p| p.1)));
    }
    let pad = if pad.is_finite() { pad.max(0.0) } else { 0.0 };
    let grow = |r: Option<(f64, f64)>| r.map(|(a, b)| (a - pad, b + pad));
    (padded(grow(bx), 0.04), padded(grow(by), 0.04))
}

/// The robot's footprint and heading at some ticks, with time tags that do not overlap.
struct Footprints<'r> {
    rows: &'r [Row],
    radius: f64,
    every: f64,
    /// Minimal distance between two time tags, m (0: no tags).
    tag_gap: f64,
    /// A footprint closer than this to the last one drawn is left out, m (0: none).
    min_gap: f64,
    /// Legend label of the first footprint.
    label: Option<String>,
    /// The footprint polygon in the robot's frame about P0 (`robot.footprint`), m; `None`: the
    /// circle of `radius`.
    polygon: Option<&'r [[f64; 2]]>,
}

/// The footprint `f` at `c` with heading `theta`: its polygon turned and moved, closed, or the
/// circle of its radius.
fn footprint_outline(f: &Footprints, c: (f64, f64), theta: f64) -> Vec<(f64, f64)> {
    match f.polygon {
        Some(p) if p.len() > 2 => {
            let (ct, st) = (theta.cos(), theta.sin());
            let mut ring: Vec<(f64, f64)> =
                p.iter().map(|v| (c.0 + ct * v[0] - st * v[1], c.1 + st * v[0] + ct * v[1])).collect();
            ring.push(ring[0]);
            ring
        }
        _ => circle(c, f.radius),
    }
}

fn draw_footprints<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, f: &Footprints, r: Ranges) -> Drawn {
    let mut next = f64::NEG_INFINITY;
    let mut label = f.label.clone();
    // time tags: (anchor, theta, first time, last time of the footprints left out after it)
    let mut tags: Vec<((f64, f64), f64, f64, f64)> = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    let foot = f.radius;
    let (x, _) = r;
    let every = if f.every > 0.0 && f.every.is_finite() { f.every } else { 1.0 };
    for row in f.rows.iter().filter(|r| r.t.is_finite() && r.x.is_finite() && r.y.is_finite() && r.theta.is_finite()) {
        if row.t + 1e-9 < next {
            continue;
        }
        next = (row.t / every + 1e-9).floor() * every + every;
        let c = (row.x, row.y);
        if !inside(c, r) {
            continue;
        }
        if last.is_some_and(|l| (l.0 - c.0).hypot(l.1 - c.1) < f.min_gap) {
            // (nearly) where the last one is: say so in its time tag instead
            if let Some(t) = tags.last_mut() {
                t.3 = row.t;
            }
            continue;
        }
        last = Some(c);
        let ring = footprint_outline(f, c, row.theta);
        if ring.len() > 2 {
            let body = clip_polygon(&ring, r.0, r.1);
            if body.len() > 2 {
                chart.draw_series(std::iter::once(Polygon::new(body, colour::SKY.mix(0.18).filled())))?;
            }
            line(chart, &ring, colour::INK.stroke_width(1), None, r)?;
        }
        let len = if foot > 0.0 { 1.5 * foot } else { 0.04 * (x.1 - x.0) };
        let (ct, st) = (row.theta.cos(), row.theta.sin());
        let tip = (c.0 + len * ct, c.1 + len * st);
        let head = 0.45 * len;
        let wing = |a: f64| (tip.0 - head * (row.theta + a).cos(), tip.1 - head * (row.theta + a).sin());
        let arrow = colour::INK.stroke_width(2);
        line(chart, &[c, tip], arrow, label.take().as_deref(), r)?;
        line(chart, &[wing(0.45), tip, wing(-0.45)], arrow, None, r)?;
        // the tag goes on the side away from the heading arrow
        let d = foot.max(0.02 * (x.1 - x.0)) * 1.1;
        tags.push(((c.0 - d * ct, c.1 - d * st), row.theta, row.t, row.t));
    }
    if f.tag_gap <= 0.0 {
        return Ok(());
    }
    // a tag that stands for several footprints goes first
    tags.sort_by_key(|t| t.3 <= t.2);
    let mut placed: Vec<(f64, f64)> = Vec::new();
    for (tag, theta, t0, t1) in tags {
        if !inside(tag, r) || placed.iter().any(|p| (p.0 - tag.0).hypot(p.1 - tag.1) < f.tag_gap) {
            continue;
        }
        placed.push(tag);
        let (ct, st) = (theta.cos(), theta.sin());
        let h = if ct > 0.3 {
            HPos::Right
        } else if ct < -0.3 {
            HPos::Left
        } else {
            HPos::Center
        };
        let v = if st > 0.3 {
            VPos::Top
        } else if st < -0.3 {
            VPos::Bottom
        } else {
            VPos::Center
        };
        let words = if t1 > t0 { format!("{}\u{2013}{} s", num(t0), num(t1)) } else { format!("{} s", num(t0)) };
        chart
            .plotting_area()
            .draw(&(EmptyElement::at(tag) + Text::new(words, (0, 0), text(14, &colour::GREY, h, v))))?;
    }
    Ok(())
}

/// The extent of a polygon along its frame's x and y axes, m.
fn polygon_size(p: &[[f64; 2]]) -> (f64, f64) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in p {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (hi[0] - lo[0], hi[1] - lo[1])
}

/// How many of the kept scans Fig. 5 draws.
const FIG5_SCANS: usize = 5;

/// The indices of `k` of `n` items evenly spread, first and last included.
fn spread(n: usize, k: usize) -> Vec<usize> {
    match (n, k) {
        (0, _) | (_, 0) => Vec::new(),
        _ if n <= k => (0..n).collect(),
        (_, 1) => vec![n - 1],
        _ => {
            let mut idx: Vec<usize> = (0..k).map(|j| (j * (n - 1) + (k - 1) / 2) / (k - 1)).collect();
            idx.dedup();
            idx
        }
    }
}

/// The hit points of a few lidar scans evenly spread in time (light dots), each scan's sensor
/// position marked; a legend entry giving their times. Nothing without scans.
fn draw_scans<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, scans: &[wmr_sim::KeptScan], r: Ranges) -> Drawn {
    let picked = spread(scans.len(), FIG5_SCANS);
    if picked.is_empty() {
        return Ok(());
    }
    let hit = colour::VERMILLION.mix(0.35).filled();
    let times: Vec<String> = picked.iter().map(|&i| num(scans[i].t)).collect();
    let label = format!("lidar hits of {} scans (t = {} s)", picked.len(), times.join(", "));
    let mut labelled = false;
    for &i in &picked {
        let sc = &scans[i];
        let pts: Vec<(f64, f64)> = sc.hits.iter().map(|p| (p[0], p[1])).filter(|p| inside(*p, r)).collect();
        let ann = chart.draw_series(pts.iter().map(|p| Circle::new(*p, 2, hit)))?;
        if !labelled {
            ann.label(label.clone()).legend(|(x, y)| Circle::new((x + 13, y), 3, colour::VERMILLION.mix(0.6).filled()));
            labelled = true;
        }
        let o = (sc.origin[0], sc.origin[1]);
        if inside(o, r) {
            chart.draw_series(std::iter::once(Cross::new(o, 4, colour::VERMILLION.stroke_width(1))))?;
        }
    }
    Ok(())
}

/// Start and end markers; legend entries if `labels`.
fn draw_ends<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    rows: &[Row],
    diverged: bool,
    labels: bool,
    r: Ranges,
) -> Drawn {
    let first = rows.iter().map(|r| (r.x, r.y)).find(|p| finite(*p));
    let last = rows.iter().rev().map(|r| (r.x, r.y)).find(|p| finite(*p));
    if let Some(p) = first.filter(|p| inside(*p, r)) {
        let ann = chart.draw_series(std::iter::once(Circle::new(p, 8, colour::GREEN.filled())))?;
        if labels {
            ann.label("start").legend(|(x, y)| Circle::new((x + 13, y), 7, colour::GREEN.filled()));
        }
    }
    if let Some(p) = last.filter(|p| inside(*p, r)) {
        let ann = chart.draw_series(std::iter::once(
            EmptyElement::at(p) + Rectangle::new([(-7, -7), (7, 7)], colour::RED.filled()),
        ))?;
        if labels {
            ann.label(if diverged { "end (diverged)" } else { "end" })
                .legend(|(x, y)| Rectangle::new([(x + 6, y - 7), (x + 20, y + 7)], colour::RED.filled()));
        }
    }
    Ok(())
}

/// Fig. 5: the path in the plane, with a zoom on the obstacles when they are small in the view.
pub(crate) fn fig5<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, input: &ReportInput) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let s = input.scenario;
    let rows = input.rows;
    let every = heading_interval(s.simulation.duration);
    let all_obs = obstacles(s);
    let path = stride(&rows.iter().map(|r| (r.x, r.y)).collect::<Vec<_>>(), PATH_POINTS);
    let reference = stride(&rows.iter().map(|r| (r.x_ref, r.y_ref)).collect::<Vec<_>>(), PATH_POINTS);
    let foot = if s.robot.footprint_radius.is_finite() { s.robot.footprint_radius.max(0.0) } else { 0.0 };
    let world = world_bounds(&all_obs);
    let ((bx, by), whole) = frame(&[&path, &reference], world, foot * 1.8);
    let dims = plot_dims(&body)?;
    let (x, y) = equal_aspect(bx, by, dims);
    let r = (x, y);
    let obs = in_view(&all_obs, r);
    figure_title(
        &top,
        &format!("Fig. 5 \u{2013} path in the plane ({})", input.title),
        &parts(&[
            "P0 against the reference; obstacle regions measured from the surface; equal scale on both axes",
            &shown_note(obs.len(), all_obs.len()),
            &rows_note(rows, input.summary),
        ]),
    )?;
    let px_per_m = dims.0 as f64 / (x.1 - x.0);
    let mut chart = panel(&body, &Axes { title: "", x_label: "x (m)", y_label: "y (m)", x, y, legend: &[] })?;
    // the legend's corner, then the zoom in another empty corner
    let mut crowd: Vec<(f64, f64)> = path.iter().chain(&reference).copied().collect();
    for ob in &obs {
        let o = if obs.len() > DETAIL_LIMIT {
            outline_with(&ob.shape, ob.d_d.max(0.0), 16)
        } else {
            outline(&ob.shape, ob.d_d.max(0.0))
        };
        crowd.extend(stride(&o, 64));
    }
    let pos = quiet_corner(crowd.iter().copied(), x, y);
    let plan = match world {
        (Some(wx), Some(wy)) if whole => plan_zoom(&body, &chart, (wx, wy), &crowd, corner_index(&pos), foot)?,
        _ => None,
    };
    // names go where they are largest: in the zoom if there is one
    draw_obstacles(&mut chart, &obs, r, true, plan.is_none(), &path, px_per_m)?;
    draw_scans(&mut chart, input.scans, r)?;
    dashed(&mut chart, &reference, colour::GREY.stroke_width(2), Some("reference z_r(t)"), r)?;
    line(&mut chart, &path, colour::BLUE.stroke_width(2), Some("path of P0"), r)?;
    let fp = Footprints {
        rows,
        radius: foot,
        every,
        tag_gap: 46.0 / px_per_m,
        min_gap: 0.0,
        label: Some(match &s.robot.footprint {
            Some(p) if p.len() > 2 => {
                let (w, h) = polygon_size(p);
                format!("footprint ({} m x {} m) and heading every {} s", num(w), num(h), num(every))
            }
            _ => format!("footprint (r = {} m) and heading every {} s", num(foot), num(every)),
        }),
        polygon: s.robot.footprint.as_deref(),
    };
    draw_footprints(&mut chart, &fp, r)?;
    draw_ends(&mut chart, rows, diverged(input.summary), true, r)?;
    if rows.is_empty() {
        chart.plotting_area().draw(&Text::new(
            "no trajectory rows".to_string(),
            (0.5 * (x.0 + x.1), y.1 - 0.08 * (y.1 - y.0)),
            text(22, &colour::GREY, HPos::Center, VPos::Center),
        ))?;
    }
    legend(&mut chart, pos)?;
    if let Some(plan) = plan {
        draw_zoom(&body, &chart, &plan, &obs, input, every)?;
    }
    Ok(())
}

fn corner_index(p: &SeriesLabelPosition) -> usize {
    match p {
        SeriesLabelPosition::UpperRight => 0,
        SeriesLabelPosition::UpperLeft => 1,
        SeriesLabelPosition::LowerRight => 2,
        _ => 3,
    }
}

/// Where Fig. 5's inset goes and what it shows.
struct ZoomPlan {
    /// Top left corner and size in the body's pixels.
    at: (u32, u32),
    size: (u32, u32),
    /// Its data ranges (equal aspect).
    r: Ranges,
    /// Its scale relative to the main plot.
    gain: f64,
    /// Its pixels per metre.
    px_per_m: f64,
}

fn inset_builder<'a, 'b, DB: DrawingBackend>(area: &'a DrawingArea<DB, Shift>) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(8).margin_top(32).x_label_area_size(26).y_label_area_size(44);
    b
}

/// Fig. 5's inset: the obstacles and the path near them at a larger scale, in an empty corner
/// of the main plot other than the legend's; none if there is no such corner or the zoom would
/// gain little.
fn plan_zoom<'a, DB: DrawingBackend + 'a>(
    body: &DrawingArea<DB, Shift>,
    main: &Chart<'a, DB>,
    world: Ranges,
    crowd: &[(f64, f64)],
    legend_corner: usize,
    foot: f64,
) -> Result<Option<ZoomPlan>, PlotError> {
    let plot = main.plotting_area();
    let (mx, my) = (plot.get_x_range(), plot.get_y_range());
    let (mx0, mx1) = (mx.start, mx.end);
    let (pw, ph) = plot.dim_in_pixel();
    let preference = [2, 0, 3, 1]; // lower right, upper right, lower left, upper left
    let mut chosen = None;
    for (fw, fh) in [(0.52, 0.58), (0.46, 0.52), (0.40, 0.46), (0.34, 0.40)] {
        let counts = corner_counts(crowd.iter().copied(), (mx0, mx1), (my.start, my.end), fw, fh);
        if let Some(&c) = preference.iter().find(|&&i| i != legend_corner && counts[i] == 0) {
            chosen = Some((fw, fh, c));
            break;
        }
    }
    let Some((fw, fh, corner)) = chosen else {
        return Ok(None);
    };
    // the zoomed box: the world with room for the footprint around it
    let ((wx0, wx1), (wy0, wy1)) = world;
    let m = 1.2 * foot + 0.08 * (wx1 - wx0).max(wy1 - wy0);
    let (zx, zy) = ((wx0 - m, wx1 + m), (wy0 - m, wy1 + m));
    let (iw, ih) = ((fw * pw as f64) as u32, (fh * ph as f64) as u32);
    let (bx, by) = body.get_base_pixel();
    let (px, py) = plot.get_base_pixel();
    let pad = 10;
    let left = corner == 1 || corner == 3;
    let upper = corner == 0 || corner == 1;
    let ix = if left { px - bx + pad } else { px - bx + pw as i32 - iw as i32 - pad };
    let iy = if upper { py - by + pad } else { py - by + ph as i32 - ih as i32 - pad };
    let at = (ix.max(0) as u32, iy.max(0) as u32);
    let area = body.clone().shrink(at, (iw, ih));
    let probe = inset_builder(&area).build_cartesian_2d(0.0..1.0, 0.0..1.0)?.plotting_area().dim_in_pixel();
    let r = equal_aspect(zx, zy, probe);
    let px_per_m = probe.0 as f64 / (r.0 .1 - r.0 .0);
    let gain = px_per_m / (pw as f64 / (mx1 - mx0));
    Ok((gain >= 1.6).then_some(ZoomPlan { at, size: (iw, ih), r, gain, px_per_m }))
}

/// Draw the inset planned by [`plan_zoom`], and its frame on the main plot.
fn draw_zoom<'a, DB: DrawingBackend + 'a>(
    body: &DrawingArea<DB, Shift>,
    main: &Chart<'a, DB>,
    plan: &ZoomPlan,
    obs: &[&Ob],
    input: &ReportInput,
    every: f64,
) -> Drawn {
    let area = body.clone().shrink(plan.at, plan.size);
    let r = plan.r;
    let (x, y) = r;
    area.fill(&WHITE)?;
    let (aw, ah) = area.dim_in_pixel();
    area.draw(&Rectangle::new([(0, 0), (aw as i32 - 1, ah as i32 - 1)], colour::GREY.stroke_width(1)))?;
    let mut c = inset_builder(&area).build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    c.configure_mesh()
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style((crate::plot::FONT, 14).into_font().color(&colour::INK))
        .bold_line_style(colour::GRID)
        .light_line_style(colour::GRID_LIGHT)
        .axis_style(colour::GREY)
        .draw()?;
    let fine = every / 2.0;
    let gain = if plan.gain < 100.0 { format!("{:.1}", plan.gain) } else { num(plan.gain) };
    area.draw(&Text::new(
        format!("zoom \u{d7}{} (m): footprint every {} s", gain, num(fine)),
        (aw as i32 / 2, 8),
        crate::plot::bold(16, &colour::INK, HPos::Center, VPos::Top),
    ))?;
    let rows = input.rows;
    let foot = input.scenario.robot.footprint_radius.max(0.0);
    let path = stride(&rows.iter().map(|r| (r.x, r.y)).collect::<Vec<_>>(), PATH_POINTS);
    let reference = stride(&rows.iter().map(|r| (r.x_ref, r.y_ref)).collect::<Vec<_>>(), PATH_POINTS);
    draw_obstacles(&mut c, obs, r, false, true, &path, plan.px_per_m)?;
    dashed(&mut c, &reference, colour::GREY.stroke_width(2), None, r)?;
    line(&mut c, &path, colour::BLUE.stroke_width(2), None, r)?;
    let fp = Footprints {
        rows,
        radius: foot,
        every: fine,
        tag_gap: 44.0 / plan.px_per_m,
        min_gap: 0.9 * foot,
        label: None,
        polygon: input.scenario.robot.footprint.as_deref(),
    };
    draw_footprints(&mut c, &fp, r)?;
    draw_ends(&mut c, rows, false, false, r)?;
    // the zoomed box on the main plot
    let plot = main.plotting_area();
    let (mx, my) = (plot.get_x_range(), plot.get_y_range());
    let frame = [(x.0, y.0), (x.1, y.0), (x.1, y.1), (x.0, y.1), (x.0, y.0)];
    for piece in crate::plot::clip_polyline(frame, (mx.start, mx.end), (my.start, my.end)) {
        plot.draw(&PathElement::new(piece, colour::GREY.stroke_width(1)))?;
    }
    Ok(())
}

/// Fig. 6: tracking errors against time.
pub(crate) fn fig6<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, input: &ReportInput) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let rows = input.rows;
    let sm = input.summary;
    figure_title(
        &top,
        &format!("Fig. 6 \u{2013} tracking errors ({})", input.title),
        &parts(&["robot minus reference; final = mean over the last 5 s (Table I)", &rows_note(rows, sm)]),
    )?;
    let t = time_range(rows.iter().map(|r| r.t), input.scenario.simulation.duration);
    let panels = body.split_evenly((2, 1));
    let stop = stop_label(sm);
    // position errors
    let ex = series(rows, |r| r.e_x);
    let ey = series(rows, |r| r.e_y);
    let y = y_range(&[&ex, &ey], &[0.0]);
    let r = (t, y);
    let (sx, sy) = (colour::BLUE.stroke_width(2), colour::VERMILLION.stroke_width(2));
    let legend = [
        entry(format!("e_x = x \u{2212} x_ref   (final {} m)", num(sm.final_e_x)), Swatch::Line(sx)),
        entry(format!("e_y = y \u{2212} y_ref   (final {} m)", num(sm.final_e_y)), Swatch::Line(sy)),
    ];
    let mut c = panel(
        &panels[0],
        &Axes { title: "position errors", x_label: "t (s)", y_label: "e_x, e_y (m)", x: t, y, legend: &legend },
    )?;
    hline(&mut c, 0.0, colour::GREY.stroke_width(1), None, r)?;
    let drawn = line(&mut c, &ex, sx, None, r)? | line(&mut c, &ey, sy, None, r)?;
    note_if_empty(&mut c, drawn, r)?;
    if let Some((ts, what)) = &stop {
        mark_stop(&mut c, *ts, what, r)?;
    }
    // heading error
    let pi = std::f64::consts::PI;
    let et = break_jumps(&series(rows, |r| r.e_theta), pi);
    let y = y_range(&[&et], &[0.0]);
    let near_pi = y.1 > 0.8 * pi || y.0 < -0.8 * pi;
    let y = if near_pi { (y.0.min(-pi - 0.25), y.1.max(pi + 0.25)) } else { y };
    let r = (t, y);
    let se = colour::GREEN.stroke_width(2);
    let sp = colour::PURPLE.stroke_width(1);
    let mut legend = vec![entry(
        format!("e_theta = wrap(theta \u{2212} theta_ref)   (final |e_theta| {} rad)", num(sm.final_abs_e_theta)),
        Swatch::Line(se),
    )];
    if near_pi {
        legend.push(entry("\u{b1}\u{3c0}: heading opposite to the reference (driving backwards)", Swatch::Dashed(sp)));
    }
    let mut c = panel(
        &panels[1],
        &Axes { title: "heading error", x_label: "t (s)", y_label: "e_theta (rad)", x: t, y, legend: &legend },
    )?;
    hline(&mut c, 0.0, colour::GREY.stroke_width(1), None, r)?;
    if near_pi {
        hline(&mut c, pi, sp, None, r)?;
        hline(&mut c, -pi, sp, None, r)?;
    }
    let drawn = line(&mut c, &et, se, None, r)?;
    note_if_empty(&mut c, drawn, r)?;
    if let Some((ts, what)) = &stop {
        mark_stop(&mut c, *ts, what, r)?;
    }
    Ok(())
}

/// Why Fig. 7 has no observer errors to show, if it has none: no observer (the summary has no
/// ESO metrics, or every logged estimate is zero), or no rows.
fn no_observer_errors(input: &ReportInput) -> Option<&'static str> {
    if input.summary.eso_rms_error_v.is_none() {
        Some("no observer: this control law has no ESO, so there is nothing to estimate")
    } else if input.rows.is_empty() {
        Some("no trajectory rows")
    } else if input
        .rows
        .iter()
        .all(|r| r.eso_v == 0.0 && r.eso_omega == 0.0 && r.eso_f_v == 0.0 && r.eso_f_omega == 0.0)
    {
        Some("no observer: every logged estimate is zero")
    } else {
        None
    }
}

/// Fig. 7: observer estimation errors and the distance to the nearest obstacle.
pub(crate) fn fig7<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, input: &ReportInput) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let rows = input.rows;
    let sm = input.summary;
    figure_title(
        &top,
        &format!("Fig. 7 \u{2013} observer errors and obstacle distance ({})", input.title),
        &parts(&[
            "estimate minus true value; L = distance from P0 to the nearest obstacle surface",
            &rows_note(rows, sm),
        ]),
    )?;
    let t = time_range(rows.iter().map(|r| r.t), input.scenario.simulation.duration);
    let stop = stop_label(sm);
    let velocity_title = "ESO velocity estimation error";
    let lumped_title = "ESO estimation error of the lumped unknown term x2";
    if let Some(why) = no_observer_errors(input) {
        // one short panel says so; the distance gets the room
        let (_, h) = body.dim_in_pixel();
        let (note, rest) = body.split_vertically(h / 4);
        message_panel(&note, "ESO estimation errors", why)?;
        return distance_panel(&rest, input, t, stop.as_ref());
    }
    let panels = body.split_evenly((3, 1));
    let (sa, sb) = (colour::BLUE.stroke_width(2), colour::VERMILLION.stroke_width(2));
    let rms = |o: Option<f64>| o.map_or(String::new(), |v| format!("   (rms {})", num(v)));
    {
        let ev = series(rows, |r| r.eso_v - r.v);
        let ew = series(rows, |r| r.eso_omega - r.omega);
        let y = y_range(&[&ev, &ew], &[0.0]);
        let r = (t, y);
        let legend = [
            entry(format!("eso_v \u{2212} v (m/s){}", rms(sm.eso_rms_error_v)), Swatch::Line(sa)),
            entry(format!("eso_omega \u{2212} omega (rad/s){}", rms(sm.eso_rms_error_omega)), Swatch::Line(sb)),
        ];
        let mut c = panel(
            &panels[0],
            &Axes { title: velocity_title, x_label: "t (s)", y_label: "error (m/s, rad/s)", x: t, y, legend: &legend },
        )?;
        hline(&mut c, 0.0, colour::GREY.stroke_width(1), None, r)?;
        let drawn = line(&mut c, &ev, sa, None, r)? | line(&mut c, &ew, sb, None, r)?;
        note_if_empty(&mut c, drawn, r)?;
        if let Some((ts, what)) = &stop {
            mark_stop(&mut c, *ts, what, r)?;
        }

        let fv = series(rows, |r| r.eso_f_v - r.f_v);
        let fw = series(rows, |r| r.eso_f_omega - r.f_omega);
        let y = y_range(&[&fv, &fw], &[0.0]);
        let r = (t, y);
        let legend = [
            entry(format!("eso_f_v \u{2212} f_v (m/s\u{b2}){}", rms(sm.eso_rms_error_f_v)), Swatch::Line(sa)),
            entry(
                format!("eso_f_omega \u{2212} f_omega (rad/s\u{b2}){}", rms(sm.eso_rms_error_f_omega)),
                Swatch::Line(sb),
            ),
        ];
        let mut c = panel(
            &panels[1],
            &Axes {
                title: lumped_title,
                x_label: "t (s)",
                y_label: "error (m/s\u{b2}, rad/s\u{b2})",
                x: t,
                y,
                legend: &legend,
            },
        )?;
        hline(&mut c, 0.0, colour::GREY.stroke_width(1), None, r)?;
        let drawn = line(&mut c, &fv, sa, None, r)? | line(&mut c, &fw, sb, None, r)?;
        note_if_empty(&mut c, drawn, r)?;
        if let Some((ts, what)) = &stop {
            mark_stop(&mut c, *ts, what, r)?;
        }
    }
    distance_panel(&panels[2], input, t, stop.as_ref())
}

/// Fig. 7's last panel: `L` against time with `d_s`, `d_d` and the footprint marked.
fn distance_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &ReportInput,
    t: (f64, f64),
    stop: Option<&(f64, String)>,
) -> Drawn {
    let title = "distance L to the nearest obstacle surface";
    let obs = obstacles(input.scenario);
    let dist = series(input.rows, |r| r.distance);
    if obs.is_empty() || !dist.iter().any(|p| p.1.is_finite()) {
        let why = if obs.is_empty() {
            "no obstacles in this scenario"
        } else if input.rows.is_empty() {
            "no trajectory rows"
        } else {
            "no finite distance logged"
        };
        return message_panel(area, title, why);
    }
    // thresholds: every distinct (d_s, d_d) pair
    let mut pairs: Vec<(f64, f64, Vec<&str>)> = Vec::new();
    for ob in &obs {
        match pairs.iter_mut().find(|p| p.0 == ob.d_s && p.1 == ob.d_d) {
            Some(p) => p.2.push(&ob.name),
            None => pairs.push((ob.d_s, ob.d_d, vec![&ob.name])),
        }
    }
    let foot = input.scenario.robot.footprint_radius;
    let d_max = pairs.iter().map(|p| p.1).filter(|d| d.is_finite()).fold(foot.max(0.0), f64::max).max(1e-3);
    let e = extent(dist.iter().map(|p| p.1));
    // show the interesting band: up to a few detection radii (the far part is clipped, said in the title)
    let cap = 4.0 * d_max;
    let lo = e.map_or(0.0, |e| e.0.min(0.0));
    let clipped = e.is_some_and(|e| e.1 > cap);
    let hi = e.map_or(cap, |e| e.1.max(1.25 * d_max));
    let y = if clipped { (lo, cap) } else { (lo, hi + 0.04 * (hi - lo)) };
    let title = if clipped { format!("{title} (axis cut at {} m)", num(y.1)) } else { title.to_string() };
    let r = (t, y);
    let several = pairs.len() > 1;
    let s_dd = colour::ORANGE.stroke_width(2);
    let s_ds = colour::VERMILLION.stroke_width(2);
    let s_fp = colour::RED.stroke_width(1);
    let s_l = colour::BLUE.stroke_width(2);
    let mut legend: Vec<Entry> = vec![entry("L", Swatch::Line(s_l))];
    for (d_s, d_d, names) in &pairs {
        let whose = match names.len() {
            _ if !several => String::new(),
            0..=3 => format!(" [{}]", names.join(", ")),
            n => format!(" [{}, \u{2026} ({n} obstacles)]", names[..2].join(", ")),
        };
        legend.push(entry(format!("d_d = {} m (detection){whose}", num(*d_d)), Swatch::Dashed(s_dd)));
        legend.push(entry(format!("d_s = {} m (avoidance){whose}", num(*d_s)), Swatch::Dashed(s_ds)));
    }
    if foot > 0.0 {
        legend.push(entry(format!("footprint {} m (collision below)", num(foot)), Swatch::Dashed(s_fp)));
    }
    let min_row = input
        .rows
        .iter()
        .filter(|r| r.distance.is_finite() && r.t.is_finite())
        .min_by(|a, b| a.distance.total_cmp(&b.distance));
    if let (Some(row), Some(m)) = (min_row, input.summary.min_clearance) {
        legend.push(entry(
            format!("min L = {} m at {} s (clearance {} m)", num(row.distance), num(row.t), num(m)),
            Swatch::Dot(colour::BLUE),
        ));
    }
    let mut c = panel(area, &Axes { title: &title, x_label: "t (s)", y_label: "L (m)", x: t, y, legend: &legend })?;
    for (d_s, d_d, _) in &pairs {
        hline(&mut c, *d_d, s_dd, None, r)?;
        hline(&mut c, *d_s, s_ds, None, r)?;
    }
    if foot > 0.0 {
        hline(&mut c, foot, s_fp, None, r)?;
    }
    line(&mut c, &dist, s_l, None, r)?;
    if let (Some(row), Some(_)) = (min_row, input.summary.min_clearance) {
        let p = (row.t, row.distance);
        if inside(p, r) {
            c.draw_series(std::iter::once(Circle::new(p, 6, colour::BLUE.filled())))?;
        }
    }
    if let Some((ts, what)) = stop {
        mark_stop(&mut c, *ts, what, r)?;
    }
    Ok(())
}

/// The wheel torques against time.
pub(crate) fn torques<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, input: &ReportInput) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let sm = input.summary;
    let rows = input.rows;
    figure_title(
        &top,
        &format!("Wheel torques ({})", input.title),
        &parts(&[
            &format!(
                "applied torques; over every tick: max |tau| = {} N m, jitter = {} N m/s",
                num(sm.max_abs_tau),
                num(sm.jitter)
            ),
            &rows_note(rows, sm),
        ]),
    )?;
    let t = time_range(rows.iter().map(|r| r.t), input.scenario.simulation.duration);
    let tr = series(rows, |r| r.tau_r);
    let tl = series(rows, |r| r.tau_l);
    let limit = input.scenario.robot.torque_limit.filter(|l| l.is_finite());
    let mut extra = vec![0.0];
    if let Some(l) = limit {
        extra.extend([l, -l]);
    }
    let y = y_range(&[&tr, &tl], &extra);
    let r = (t, y);
    let (sr, sl) = (colour::BLUE.stroke_width(2), colour::VERMILLION.stroke_width(2));
    let s_lim = colour::RED.stroke_width(1);
    let mut legend =
        vec![entry("tau_r (right wheel)", Swatch::Line(sr)), entry("tau_l (left wheel)", Swatch::Line(sl))];
    if let Some(l) = limit {
        legend.push(entry(format!("torque limit \u{b1}{} N m", num(l)), Swatch::Dashed(s_lim)));
    }
    let mut c = panel(&body, &Axes { title: "", x_label: "t (s)", y_label: "torque (N m)", x: t, y, legend: &legend })?;
    hline(&mut c, 0.0, colour::GREY.stroke_width(1), None, r)?;
    if let Some(l) = limit {
        hline(&mut c, l, s_lim, None, r)?;
        hline(&mut c, -l, s_lim, None, r)?;
    }
    let drawn = line(&mut c, &tr, sr, None, r)? | line(&mut c, &tl, sl, None, r)?;
    note_if_empty(&mut c, drawn, r)?;
    if let Some((ts, what)) = stop_label(sm) {
        mark_stop(&mut c, ts, &what, r)?;
    }
    Ok(())
}

/// Colour of the `i`-th compared run.
fn run_colour(i: usize) -> RGBColor {
    colour::SERIES[i % colour::SERIES.len()]
}

/// `wmr compare`: the paths of several runs over their worlds.
pub(crate) fn compare_path<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    stem: &str,
    runs: &[CompareRun],
) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let worlds: Vec<Vec<Ob>> = runs.iter().map(|run| obstacles(run.scenario)).collect();
    let paths: Vec<Vec<(f64, f64)>> =
        runs.iter().map(|r| stride(&r.rows.iter().map(|r| (r.x, r.y)).collect::<Vec<_>>(), PATH_POINTS)).collect();
    let mut refs: Vec<Vec<(f64, f64)>> = Vec::new();
    for run in runs {
        let p = stride(&run.rows.iter().map(|r| (r.x_ref, r.y_ref)).collect::<Vec<_>>(), PATH_POINTS);
        if !refs.contains(&p) {
            refs.push(p);
        }
    }
    let foot = runs.iter().map(|r| r.scenario.robot.footprint_radius).filter(|f| f.is_finite()).fold(0.0, f64::max);
    let sets: Vec<&[(f64, f64)]> = paths.iter().chain(refs.iter()).map(|p| p.as_slice()).collect();
    let world = worlds.iter().fold((None, None), |acc, w| {
        let (x, y) = world_bounds(w);
        (join(acc.0, x), join(acc.1, y))
    });
    let ((bx, by), _) = frame(&sets, world, foot * 1.5);
    let dims = plot_dims(&body)?;
    let (x, y) = equal_aspect(bx, by, dims);
    let r = (x, y);
    // the distinct obstacles in view (runs of one scenario share their world)
    let seen: Vec<Vec<&Ob>> = worlds.iter().map(|w| in_view(w, r)).collect();
    let mut obs: Vec<&Ob> = Vec::new();
    for ob in seen.iter().flatten() {
        if !obs.iter().any(|o| o.shape == ob.shape && o.d_s == ob.d_s && o.d_d == ob.d_d) {
            obs.push(ob);
        }
    }
    // when the frame leaves some out, say how many of the largest world are shown
    let cut = seen.iter().zip(&worlds).any(|(s, w)| s.len() < w.len());
    let largest = worlds.iter().map(Vec::len).max().unwrap_or(0);
    let note = if cut { shown_note(obs.len().min(largest), largest) } else { String::new() };
    figure_title(
        &top,
        &format!("Paths ({stem})"),
        &parts(&["every run over its world; equal scale on both axes", &note]),
    )?;
    let mut c = panel(&body, &Axes { title: "", x_label: "x (m)", y_label: "y (m)", x, y, legend: &[] })?;
    let all_paths: Vec<(f64, f64)> = paths.iter().flatten().copied().collect();
    draw_obstacles(&mut c, &obs, r, true, true, &all_paths, dims.0 as f64 / (x.1 - x.0))?;
    for (i, p) in refs.iter().enumerate() {
        dashed(&mut c, p, colour::GREY.stroke_width(2), (i == 0).then_some("reference"), r)?;
    }
    for (i, (run, p)) in runs.iter().zip(&paths).enumerate() {
        let status = if diverged(run.summary) { " (diverged)" } else { "" };
        line(&mut c, p, run_colour(i).stroke_width(2), Some(&format!("{}{status}", run.label)), r)?;
        if let Some(end) = p.iter().rev().find(|p| finite(**p)).filter(|p| inside(**p, r)) {
            c.draw_series(std::iter::once(
                EmptyElement::at(*end) + Rectangle::new([(-6, -6), (6, 6)], run_colour(i).filled()),
            ))?;
        }
    }
    if let Some(s) = paths.iter().find_map(|p| p.iter().find(|p| finite(**p))).filter(|p| inside(**p, r)) {
        c.draw_series(std::iter::once(Circle::new(*s, 8, colour::GREEN.filled())))?
            .label("start")
            .legend(|(x, y)| Circle::new((x + 13, y), 7, colour::GREEN.filled()));
    }
    if !runs.is_empty() {
        c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("end (square, colour of the run)")
            .legend(|(x, y)| Rectangle::new([(x + 6, y - 7), (x + 20, y + 7)], colour::GREY.filled()));
    }
    let pos = quiet_corner(all(&sets), x, y);
    legend(&mut c, pos)
}

/// `wmr compare`: the position error norm of several runs.
pub(crate) fn compare_error<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    stem: &str,
    runs: &[CompareRun],
) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    figure_title(
        &top,
        &format!("Position error ({stem})"),
        "|e| = hypot(e_x, e_y): distance from P0 to the reference point",
    )?;
    let dur = runs.iter().map(|r| r.scenario.simulation.duration).filter(|d| d.is_finite()).fold(0.0, f64::max);
    let t = time_range(runs.iter().flat_map(|r| r.rows.iter().map(|r| r.t)), dur);
    let sets: Vec<Vec<(f64, f64)>> = runs.iter().map(|r| series(r.rows, |r| r.e_x.hypot(r.e_y))).collect();
    let refs: Vec<&[(f64, f64)]> = sets.iter().map(|s| s.as_slice()).collect();
    let y = y_range(&refs, &[0.0]);
    // a norm: the axis starts at zero
    let y = (0.0, y.1.max(1e-3));
    let r = (t, y);
    let legend: Vec<Entry> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let s = run.summary;
            entry(
                format!(
                    "{}   (max {} m, final |e| {} m)",
                    run.label,
                    num(s.max_e_xy),
                    num(s.final_e_x.hypot(s.final_e_y))
                ),
                Swatch::Line(run_colour(i).stroke_width(2)),
            )
        })
        .collect();
    let mut c = panel(&body, &Axes { title: "", x_label: "t (s)", y_label: "|e| (m)", x: t, y, legend: &legend })?;
    for (i, (run, s)) in runs.iter().zip(&sets).enumerate().rev() {
        line(&mut c, s, run_colour(i).stroke_width(2), None, r)?;
        if let Some((ts, what)) = stop_label(run.summary) {
            mark_stop(&mut c, ts, &format!("{}: {what}", run.label), r)?;
        }
    }
    Ok(())
}

/// `wmr compare`: the wheel torques of several runs, one panel per wheel.
pub(crate) fn compare_torques<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    stem: &str,
    runs: &[CompareRun],
) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    figure_title(
        &top,
        &format!("Wheel torques ({stem})"),
        "applied torques of every run; the first run is drawn on top",
    )?;
    let dur = runs.iter().map(|r| r.scenario.simulation.duration).filter(|d| d.is_finite()).fold(0.0, f64::max);
    let t = time_range(runs.iter().flat_map(|r| r.rows.iter().map(|r| r.t)), dur);
    let panels = body.split_evenly((2, 1));
    type Pick = fn(&Row) -> f64;
    let wheels: [(&str, &str, Pick); 2] =
        [("right wheel", "tau_r (N m)", |r| r.tau_r), ("left wheel", "tau_l (N m)", |r| r.tau_l)];
    let legend: Vec<Entry> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let s = run.summary;
            entry(
                format!("{}   (max |tau| {} N m, jitter {} N m/s)", run.label, num(s.max_abs_tau), num(s.jitter)),
                Swatch::Line(run_colour(i).stroke_width(2)),
            )
        })
        .collect();
    for (k, (area, (title, ylab, pick))) in panels.iter().zip(wheels).enumerate() {
        let sets: Vec<Vec<(f64, f64)>> = runs.iter().map(|r| series(r.rows, pick)).collect();
        let refs: Vec<&[(f64, f64)]> = sets.iter().map(|s| s.as_slice()).collect();
        let (y, cut) = overlay_range(&refs);
        let r = (t, y);
        let shown: &[Entry] = if k == 0 { &legend } else { &[] };
        let title = match cut {
            Some(c) => format!("{title} (axis cut at \u{b1}{} N m: higher peaks clipped)", num(c)),
            None => title.to_string(),
        };
        let mut c = panel(area, &Axes { title: &title, x_label: "t (s)", y_label: ylab, x: t, y, legend: shown })?;
        hline(&mut c, 0.0, colour::GREY.stroke_width(1), None, r)?;
        // the first run on top: draw in reverse order
        for (i, s) in sets.iter().enumerate().rev() {
            line(&mut c, s, run_colour(i).stroke_width(1), None, r)?;
        }
    }
    Ok(())
}

/// The smallest of 1, 2, 2.5, 5 times a power of ten at or above `x` (x itself if not positive).
pub(crate) fn nice_ceil(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 || !x.is_finite() {
        return x;
    }
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0].into_iter().map(|m| m * p).find(|&v| v >= x * (1.0 - 1e-12)).unwrap_or(10.0 * p)
}

/// The y range of overlaid runs, cut when one run's rare peaks would flatten the others to a
/// line: at three times the largest 95th percentile of |value| over the runs, if the peaks go
/// beyond one and a half times that. Returns the range and the cut, if any.
fn overlay_range(sets: &[&[(f64, f64)]]) -> ((f64, f64), Option<f64>) {
    let full = y_range(sets, &[0.0]);
    let q95 = |s: &[(f64, f64)]| {
        let mut a: Vec<f64> = s.iter().map(|p| p.1.abs()).filter(|v| v.is_finite()).collect();
        if a.is_empty() {
            return None;
        }
        a.sort_by(f64::total_cmp);
        Some(a[((a.len() - 1) as f64 * 0.95).round() as usize])
    };
    let Some(typical) = sets.iter().filter_map(|s| q95(s)).reduce(f64::max) else {
        return (full, None);
    };
    let cut = nice_ceil(3.0 * typical);
    let peak = full.0.abs().max(full.1.abs());
    if sets.len() < 2 || cut <= 0.0 || peak <= 1.5 * cut {
        return (full, None);
    }
    ((full.0.max(-cut), full.1.min(cut)), Some(cut))
}

/// Message for an error from a figure.
pub(crate) fn describe(e: PlotError) -> String {
    e.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(num(-0.40012), "-0.4001");
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(5.0), "5");
        assert_eq!(num(60.0), "60");
        assert_eq!(num(14.6512), "14.65");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(5.43e-4), "5.43e-4");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(tick(0.30000000000000004), "0.3");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(10.0), "10");
    }

    #[test]
    fn equal_aspect_keeps_the_box_and_the_scale() {
        let (x, y) = equal_aspect((0.0, 10.0), (0.0, 2.0), (1000, 500));
        assert!(x.0 <= 0.0 && x.1 >= 10.0 && y.0 <= 0.0 && y.1 >= 2.0);
        let sx = 1000.0 / (x.1 - x.0);
        let sy = 500.0 / (y.1 - y.0);
        assert!((sx - sy).abs() < 1e-9 * sx);
    }

    #[test]
    fn footprint_interval_is_round() {
        assert_eq!(heading_interval(60.0), 5.0);
        assert_eq!(heading_interval(10.0), 1.0);
        assert_eq!(heading_interval(f64::NAN), 1.0);
        assert_eq!(nice_ceil(3.166), 5.0);
        assert_eq!(nice_ceil(0.21), 0.25);
        assert_eq!(nice_ceil(100.0), 100.0);
    }

    #[test]
    fn overlays_cut_rare_peaks() {
        let calm: Vec<(f64, f64)> = (0..1000).map(|i| (i as f64, (i as f64 * 0.1).sin())).collect();
        let mut spiky = calm.clone();
        spiky[500].1 = 4000.0;
        let (y, cut) = overlay_range(&[&spiky, &calm]);
        assert_eq!(cut, Some(5.0));
        assert!(y.1 <= 5.0 && y.0 >= -5.0);
        // without a rare peak, nothing is cut
        let (y, cut) = overlay_range(&[&calm, &calm]);
        assert_eq!(cut, None);
        assert!(y.1 >= 1.0);
    }
}
