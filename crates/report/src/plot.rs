//! Plotting helpers shared by every figure: ranges that never collapse, clipping (plotters
//! draws whatever it is given, also outside the plotting area), thinning of long series,
//! panels with a horizontal y-axis label, legends placed where the data is not.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The font family every text uses; [`crate::register_fonts`] maps it to the embedded DejaVu Sans.
pub(crate) const FONT: &str = "sans-serif";

/// Opacity of a histogram's bars (and of their legend blocks).
pub(crate) const HIST_FILL: f64 = 0.28;

/// Largest magnitude an axis shows; beyond it numbers are not meaningful on a figure.
const LIMIT: f64 = 1e12;

/// A drawing failure, with the backend's message.
#[derive(Debug)]
pub(crate) struct PlotError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError(e.to_string())
    }
}

/// Result of drawing.
pub(crate) type Drawn = Result<(), PlotError>;

/// A chart with f64 axes.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Colours (Okabe and Ito's palette, distinguishable with colour-blindness), then greys.
pub(crate) mod colour {
    use plotters::style::RGBColor;
    /// Blue.
    pub const BLUE: RGBColor = RGBColor(0, 114, 178);
    /// Vermillion.
    pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
    /// Bluish green.
    pub const GREEN: RGBColor = RGBColor(0, 158, 115);
    /// Reddish purple.
    pub const PURPLE: RGBColor = RGBColor(204, 121, 167);
    /// Orange.
    pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
    /// Sky blue.
    pub const SKY: RGBColor = RGBColor(86, 180, 233);
    /// Almost black, for text and reference lines.
    pub const INK: RGBColor = RGBColor(30, 30, 30);
    /// Mid grey.
    pub const GREY: RGBColor = RGBColor(120, 120, 120);
    /// Grid lines.
    pub const GRID: RGBColor = RGBColor(222, 222, 222);
    /// Fine grid lines.
    pub const GRID_LIGHT: RGBColor = RGBColor(242, 242, 242);
    /// Red for failures (divergence, collision line).
    pub const RED: RGBColor = RGBColor(200, 30, 30);
    /// The series colours, in order.
    pub const SERIES: [RGBColor; 6] = [BLUE, VERMILLION, GREEN, PURPLE, ORANGE, SKY];
}

/// Text style of `size` px in `colour`, anchored at `pos`.
pub(crate) fn text(size: u32, c: &'static RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(c).pos(Pos::new(h, v))
}

/// Bold text style.
pub(crate) fn bold(size: u32, c: &'static RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle::from((FONT, size, FontStyle::Bold).into_font()).color(c).pos(Pos::new(h, v))
}

/// True if both coordinates are finite.
pub(crate) fn finite(p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// Smallest and largest finite value, if any.
pub(crate) fn extent(vals: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    vals.into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| Some(acc.map_or((v, v), |(lo, hi): (f64, f64)| (lo.min(v), hi.max(v)))))
}

/// Join two optional extents.
pub(crate) fn join(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// `r` widened by `frac` of its span on each side, bounded to +-1e12, never empty: a zero span
/// becomes a band around the value.
pub(crate) fn padded(r: Option<(f64, f64)>, frac: f64) -> (f64, f64) {
    let (lo, hi) = r.unwrap_or((0.0, 1.0));
    let (lo, hi) = (lo.clamp(-LIMIT, LIMIT), hi.clamp(-LIMIT, LIMIT));
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    // (also catches a NaN span)
    if span.is_nan() || span <= 1e-9 * scale.max(1e-3) {
        let c = 0.5 * (lo + hi);
        let h = 0.1 * scale.max(1.0);
        return (c - h, c + h);
    }
    (lo - frac * span, hi + frac * span)
}

/// The part of segment `a`-`b` inside the rectangle, as parameters `(t0, t1)` along it
/// (Liang-Barsky).
fn clip_params(a: (f64, f64), b: (f64, f64), x: (f64, f64), y: (f64, f64)) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [(-dx, a.0 - x.0), (dx, x.1 - a.0), (-dy, a.1 - y.0), (dy, y.1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// A polyline cut to the rectangle `x` by `y`: the pieces inside it. Non-finite points break
/// the line.
pub(crate) fn clip_polyline(
    pts: impl IntoIterator<Item = (f64, f64)>,
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut flush = |cur: &mut Vec<(f64, f64)>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    let mut prev: Option<(f64, f64)> = None;
    for p in pts {
        if !finite(p) {
            flush(&mut cur);
            prev = None;
            continue;
        }
        match prev {
            None => {
                if inside(p) {
                    cur.push(p);
                }
            }
            Some(a) => match clip_params(a, p, x, y) {
                None => flush(&mut cur),
                Some((t0, t1)) => {
                    let at = |t: f64| (a.0 + t * (p.0 - a.0), a.1 + t * (p.1 - a.1));
                    if cur.is_empty() || t0 > 0.0 {
                        flush(&mut cur);
                        cur.push(at(t0));
                    }
                    cur.push(if t1 >= 1.0 { p } else { at(t1) });
                    if t1 < 1.0 {
                        flush(&mut cur);
                    }
                }
            },
        }
        prev = Some(p);
    }
    flush(&mut cur);
    out
}

/// A closed polygon cut to the rectangle (Sutherland-Hodgman); non-finite points are dropped.
pub(crate) fn clip_polygon(pts: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64)> {
    let mut poly: Vec<(f64, f64)> = pts.iter().copied().filter(|p| finite(*p)).collect();
    // (inside test, intersection with the boundary)
    type Edge = (fn(f64, (f64, f64)) -> bool, usize, f64);
    let edges: [Edge; 4] =
        [(|b, p| p.0 >= b, 0, x.0), (|b, p| p.0 <= b, 0, x.1), (|b, p| p.1 >= b, 1, y.0), (|b, p| p.1 <= b, 1, y.1)];
    for (ins, axis, b) in edges {
        if poly.is_empty() {
            break;
        }
        let cross = |a: (f64, f64), c: (f64, f64)| {
            let (ua, uc) = if axis == 0 { (a.0, c.0) } else { (a.1, c.1) };
            let t = if uc == ua { 0.0 } else { (b - ua) / (uc - ua) };
            (a.0 + t * (c.0 - a.0), a.1 + t * (c.1 - a.1))
        };
        let mut next = Vec::with_capacity(poly.len() + 4);
        for i in 0..poly.len() {
            let cur = poly[i];
            let prev = poly[(i + poly.len() - 1) % poly.len()];
            match (ins(b, prev), ins(b, cur)) {
                (true, true) => next.push(cur),
                (true, false) => next.push(cross(prev, cur)),
                (false, true) => {
                    next.push(cross(prev, cur));
                    next.push(cur);
                }
                (false, false) => {}
            }
        }
        poly = next;
    }
    poly
}

/// Insert a break wherever consecutive `y` values jump by more than `threshold` (the +-pi
/// wrap of an angle), so that no vertical line is drawn across the panel.
pub(crate) fn break_jumps(pts: &[(f64, f64)], threshold: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        if i > 0 && (p.1 - pts[i - 1].1).abs() > threshold {
            out.push((f64::NAN, f64::NAN));
        }
        out.push(*p);
    }
    out
}

/// At most about `2 * buckets` points of a time series that draw the same picture: the
/// smallest and largest value of each bucket, in time order (spikes and noise bands survive).
pub(crate) fn thin(pts: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let buckets = buckets.max(1);
    if pts.len() <= 2 * buckets + 2 {
        return pts.to_vec();
    }
    let per = pts.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in pts.chunks(per) {
        if chunk.iter().any(|p| !finite(*p)) {
            out.extend_from_slice(chunk);
            continue;
        }
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if out.last() != pts.last() {
        out.extend(pts.last());
    }
    out
}

/// Every `k`-th point so that at most about `max` remain, the last one always kept.
pub(crate) fn stride(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let k = pts.len().div_ceil(max.max(1)).max(1);
    let mut out: Vec<(f64, f64)> = pts.iter().step_by(k).copied().collect();
    if k > 1 {
        out.extend(pts.last());
    }
    out
}

/// Height of a panel's title row, px.
const TITLE_ROW: u32 = 30;
/// Height of one row of a header legend, px.
const LEGEND_ROW: u32 = 24;
/// Height of the row holding the y-axis label, just above the plotting area, px.
const Y_LABEL_ROW: u32 = 26;
/// Width of the y tick labels.
const Y_LABELS: u32 = 86;
/// Height of the x tick labels and x-axis label.
const X_LABELS: u32 = 58;
/// Right margin of a panel.
const RIGHT: u32 = 28;
/// Left margin of a panel.
const LEFT: u32 = 6;

fn builder<'a, 'b, DB: DrawingBackend>(area: &'a DrawingArea<DB, Shift>, top: u32) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin_top(top)
        .margin_right(RIGHT)
        .margin_left(LEFT)
        .margin_bottom(4)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS);
    b
}

/// What a legend entry shows beside its label.
#[derive(Clone, Copy)]
pub(crate) enum Swatch {
    /// A solid line in this style.
    Line(ShapeStyle),
    /// A dashed line.
    Dashed(ShapeStyle),
    /// A filled dot.
    Dot(RGBColor),
    /// A ring (an open circle), e.g. the mark of a collision.
    Ring(RGBColor),
    /// An open triangle, e.g. a point drawn at the edge because it is off the axis.
    Triangle(RGBColor),
    /// A translucent block with a solid border, e.g. the bars of a histogram.
    Block(RGBColor),
}

/// One entry of a header legend.
pub(crate) struct Entry {
    /// Text.
    pub label: String,
    /// Symbol.
    pub swatch: Swatch,
}

/// A legend entry.
pub(crate) fn entry(label: impl Into<String>, swatch: Swatch) -> Entry {
    Entry { label: label.into(), swatch }
}

fn legend_style() -> TextStyle<'static> {
    text(17, &colour::INK, HPos::Left, VPos::Center)
}

/// Lay the entries out in rows no wider than `width`: `(x offset, row)` of each.
fn flow<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[Entry], width: u32) -> Vec<(i32, u32)> {
    let style = legend_style();
    let mut out = Vec::with_capacity(entries.len());
    let (mut x, mut row) = (0i32, 0u32);
    for e in entries {
        let w = area.estimate_text_size(&e.label, &style).map_or(8 * e.label.len() as u32, |s| s.0) as i32 + 36;
        if x > 0 && x + w > width as i32 {
            x = 0;
            row += 1;
        }
        out.push((x, row));
        x += w + 22;
    }
    out
}

/// The pixel size of the plotting area a [`panel`] without legend entries on `area` would have.
pub(crate) fn plot_dims<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> Result<(u32, u32), PlotError> {
    Ok(builder(area, TITLE_ROW + Y_LABEL_ROW).build_cartesian_2d(0.0..1.0, 0.0..1.0)?.plotting_area().dim_in_pixel())
}

/// What a panel shows: its title, axis labels (with units), ranges and legend.
pub(crate) struct Axes<'s> {
    /// Title above the panel.
    pub title: &'s str,
    /// x-axis label, below the axis.
    pub x_label: &'s str,
    /// y-axis label, written horizontally above the axis (ab_glyph cannot rotate text).
    pub y_label: &'s str,
    /// x range.
    pub x: (f64, f64),
    /// y range.
    pub y: (f64, f64),
    /// Legend entries, laid out in rows between the title and the plot (never over the data).
    pub legend: &'s [Entry],
}

/// A tick label: at most six decimals, trailing zeros dropped, exponent form when large.
pub(crate) fn tick(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 && a.is_finite() {
        return format!("{v:.2e}");
    }
    let mut s = format!("{v:.6}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// How an axis maps values to its coordinate.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Scale<'s> {
    /// The coordinate is the value.
    Linear,
    /// The coordinate is log10 of the value; the ticks show the values, with a light grid at
    /// 2 to 9 times each power of ten.
    Log10,
    /// The coordinate is the index of a category; the ticks show the names.
    Categories(&'s [String]),
}

impl Scale<'_> {
    /// The axis coordinate of a value (NaN where a log axis has none).
    pub(crate) fn to_axis(self, v: f64) -> f64 {
        match self {
            Scale::Log10 if v > 0.0 => v.log10(),
            Scale::Log10 => f64::NAN,
            _ => v,
        }
    }

    /// How many tick labels to ask plotters for on `range`; `linear` for a linear axis. A log
    /// axis asks for about one per decade (so that the ticks fall on powers of ten), a
    /// category axis for one per category.
    fn labels(self, range: (f64, f64), linear: usize) -> usize {
        match self {
            Scale::Linear => linear,
            Scale::Log10 => {
                let decades = (range.1.floor() - range.0.ceil() + 1.0).max(2.0);
                (decades as usize).min(linear.max(2))
            }
            Scale::Categories(names) => names.len().clamp(1, 24),
        }
    }

    /// The tick label at coordinate `v`.
    fn tick(self, v: f64) -> String {
        match self {
            Scale::Linear => tick(v),
            Scale::Log10 => log_tick(v),
            Scale::Categories(names) => {
                let i = v.round();
                if (v - i).abs() > 1e-6 || i < 0.0 || i as usize >= names.len() {
                    return String::new();
                }
                let name = &names[i as usize];
                if name.chars().count() > 16 {
                    format!("{}\u{2026}", name.chars().take(15).collect::<String>())
                } else {
                    name.clone()
                }
            }
        }
    }

    /// The light grid of a log axis: 2 to 9 times each power of ten inside `range`.
    fn minor(self, range: (f64, f64)) -> Vec<f64> {
        let span = range.1 - range.0;
        if !matches!(self, Scale::Log10) || span.is_nan() || span > 40.0 {
            return Vec::new();
        }
        let mut out = Vec::new();
        let mut k = range.0.floor();
        while k <= range.1 {
            out.extend((2..10).map(|m| k + f64::from(m).log10()).filter(|v| *v > range.0 && *v < range.1));
            k += 1.0;
        }
        out
    }
}

/// The tick label at `v` on a log10 axis: the value `10^v`, plainly near one, in exponent
/// form otherwise.
pub(crate) fn log_tick(v: f64) -> String {
    let x = 10f64.powf(v);
    let e = v.round();
    if (v - e).abs() < 1e-9 && e.abs() <= 300.0 {
        return if (-3.0..=4.0).contains(&e) { tick(10f64.powi(e as i32)) } else { format!("1e{}", e as i32) };
    }
    if (1e-3..1e5).contains(&x) {
        // two significant digits
        let d = (1 - x.log10().floor() as i32).max(0) as usize;
        tick(format!("{x:.d$}").parse().unwrap_or(x))
    } else {
        format!("{x:.1e}")
    }
}

/// A panel on `area`: title, legend, grid, ticks, labels; returns the chart to draw series on.
pub(crate) fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    ax: &Axes,
) -> Result<Chart<'a, DB>, PlotError> {
    panel_scaled(area, ax, (Scale::Linear, Scale::Linear))
}

/// Like [`panel`], with the axes' coordinates mapped by `(x scale, y scale)`: the ranges of
/// `ax` are in axis coordinates (log10 of the values on a log axis, category indices).
pub(crate) fn panel_scaled<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    ax: &Axes,
    (xs, ys): (Scale, Scale),
) -> Result<Chart<'a, DB>, PlotError> {
    let (w, _) = area.dim_in_pixel();
    let plot_w = w.saturating_sub(LEFT + RIGHT + Y_LABELS).max(1);
    let slots = flow(area, ax.legend, plot_w);
    let rows = slots.iter().map(|s| s.1 + 1).max().unwrap_or(0);
    let top = TITLE_ROW + rows * LEGEND_ROW + Y_LABEL_ROW;
    let mut chart = builder(area, top).build_cartesian_2d(ax.x.0..ax.x.1, ax.y.0..ax.y.1)?;
    let (fx, fy) = (|v: &f64| xs.tick(*v), |v: &f64| ys.tick(*v));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(ax.x_label)
        .x_labels(xs.labels(ax.x, 12))
        .y_labels(ys.labels(ax.y, 8))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 17).into_font().color(&colour::INK))
        .axis_desc_style((FONT, 19).into_font().color(&colour::INK))
        .bold_line_style(colour::GRID)
        .light_line_style(colour::GRID_LIGHT)
        .axis_style(colour::GREY);
    // light lines between the ticks of a log or category axis would fall between decades or
    // categories and mean nothing
    if !matches!(xs, Scale::Linear) {
        mesh.x_max_light_lines(0);
    }
    if !matches!(ys, Scale::Linear) {
        mesh.y_max_light_lines(0);
    }
    mesh.draw()?;
    let grid = colour::GRID_LIGHT.stroke_width(1);
    for v in xs.minor(ax.x) {
        chart.draw_series(std::iter::once(PathElement::new(vec![(v, ax.y.0), (v, ax.y.1)], grid)))?;
    }
    for v in ys.minor(ax.y) {
        chart.draw_series(std::iter::once(PathElement::new(vec![(ax.x.0, v), (ax.x.1, v)], grid)))?;
    }
    let (bx, by) = area.get_base_pixel();
    let (px, py) = chart.plotting_area().get_base_pixel();
    let (px, py) = (px - bx, py - by);
    header(area, px, py, ax.title, ax.y_label)?;
    for (e, (dx, row)) in ax.legend.iter().zip(slots) {
        let x = px + dx;
        let y = (TITLE_ROW + row * LEGEND_ROW + LEGEND_ROW / 2) as i32;
        match e.swatch {
            Swatch::Line(s) => {
                area.draw(&PathElement::new(vec![(x, y), (x + 28, y)], s.stroke_width(s.stroke_width.max(3))))?
            }
            Swatch::Dashed(s) => {
                let s = s.stroke_width(s.stroke_width.max(2));
                area.draw(&PathElement::new(vec![(x, y), (x + 10, y)], s))?;
                area.draw(&PathElement::new(vec![(x + 18, y), (x + 28, y)], s))?;
            }
            Swatch::Dot(c) => area.draw(&Circle::new((x + 14, y), 6, c.filled()))?,
            Swatch::Ring(c) => area.draw(&Circle::new((x + 14, y), 8, c.stroke_width(2)))?,
            Swatch::Triangle(c) => area.draw(&TriangleMarker::new((x + 14, y), 8, c.stroke_width(2)))?,
            Swatch::Block(c) => {
                area.draw(&Rectangle::new([(x + 2, y - 8), (x + 26, y + 8)], c.mix(HIST_FILL).filled()))?;
                area.draw(&Rectangle::new([(x + 2, y - 8), (x + 26, y + 8)], c.stroke_width(2)))?;
            }
        }
        area.draw(&Text::new(e.label.clone(), (x + 36, y), legend_style()))?;
    }
    Ok(chart)
}

/// The title and the y-axis label above a plotting area whose top left corner is `(px, py)`
/// (in `area`'s pixels).
fn header<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, px: i32, py: i32, title: &str, y_label: &str) -> Drawn {
    let (w, _) = area.dim_in_pixel();
    if !y_label.is_empty() {
        area.draw(&Text::new(
            y_label.to_string(),
            (px - Y_LABELS as i32 + 12, py - 8),
            text(18, &colour::INK, HPos::Left, VPos::Bottom),
        ))?;
    }
    if !title.is_empty() {
        let centre = (px + (w as i32 - RIGHT as i32)) / 2;
        area.draw(&Text::new(title.to_string(), (centre, 6), bold(20, &colour::INK, HPos::Center, VPos::Top)))?;
    }
    Ok(())
}

/// A panel that says `message` instead of plotting (no observer, no obstacles, no data).
pub(crate) fn message_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, message: &str) -> Drawn {
    let chart = builder(area, TITLE_ROW + Y_LABEL_ROW).x_label_area_size(12).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    let plot = chart.plotting_area();
    let (bx, by) = area.get_base_pixel();
    let (px, py) = plot.get_base_pixel();
    header(area, px - bx, py - by, title, "")?;
    plot.draw(&Rectangle::new([(0.0, 0.0), (1.0, 1.0)], ShapeStyle::from(colour::GREY).stroke_width(1)))?;
    plot.draw(&Text::new(message.to_string(), (0.5, 0.5), text(22, &colour::GREY, HPos::Center, VPos::Center)))?;
    Ok(())
}

/// The figure's title across the top of `area` (which it fills white first).
/// A line too wide for the figure is drawn smaller, down to `MIN_TITLE` px.
pub(crate) fn figure_title<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, subtitle: &str) -> Drawn {
    let (w, _) = area.dim_in_pixel();
    let room = w.saturating_sub(24).max(1);
    let fit = |s: &str, size: u32, style: fn(u32) -> TextStyle<'static>| {
        let wide = area.estimate_text_size(s, &style(size)).map_or(0, |e| e.0);
        if wide <= room {
            size
        } else {
            ((f64::from(size) * f64::from(room) / f64::from(wide)).floor() as u32).max(MIN_TITLE)
        }
    };
    let heading = |size| bold(size, &colour::INK, HPos::Center, VPos::Top);
    area.draw(&Text::new(title.to_string(), (w as i32 / 2, 10), heading(fit(title, 26, heading))))?;
    if !subtitle.is_empty() {
        let sub = |size| text(size, &colour::GREY, HPos::Center, VPos::Top);
        area.draw(&Text::new(subtitle.to_string(), (w as i32 / 2, 44), sub(fit(subtitle, 18, sub))))?;
    }
    Ok(())
}

/// Smallest size of a figure's title or subtitle, px.
const MIN_TITLE: u32 = 12;

/// How many of `pts` fall in each corner box of `fx` by `fy` of the plot (x range `x`, y range
/// `y`): upper right, upper left, lower right, lower left.
pub(crate) fn corner_counts(
    pts: impl IntoIterator<Item = (f64, f64)>,
    x: (f64, f64),
    y: (f64, f64),
    fx: f64,
    fy: f64,
) -> [usize; 4] {
    let left = x.0 + fx * (x.1 - x.0);
    let right = x.1 - fx * (x.1 - x.0);
    let low = y.0 + fy * (y.1 - y.0);
    let high = y.1 - fy * (y.1 - y.0);
    let mut n = [0usize; 4];
    for p in pts {
        if !finite(p) {
            continue;
        }
        let (l, r, lo, hi) = (p.0 <= left, p.0 >= right, p.1 <= low, p.1 >= high);
        n[0] += (r && hi) as usize;
        n[1] += (l && hi) as usize;
        n[2] += (r && lo) as usize;
        n[3] += (l && lo) as usize;
    }
    n
}

/// The corner of the plot (x range `x`, y range `y`) with the fewest of `pts` in it, for the legend.
pub(crate) fn quiet_corner(
    pts: impl IntoIterator<Item = (f64, f64)>,
    x: (f64, f64),
    y: (f64, f64),
) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let n = corner_counts(pts, x, y, 0.42, 0.40);
    let best = (0..4).min_by_key(|&i| n[i]).unwrap_or(0);
    match best {
        0 => UpperRight,
        1 => UpperLeft,
        2 => LowerRight,
        _ => LowerLeft,
    }
}

/// Draw the legend of `chart` at `pos`.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, pos: SeriesLabelPosition) -> Drawn {
    chart
        .configure_series_labels()
        .position(pos)
        .margin(12)
        .legend_area_size(32)
        .background_style(WHITE.mix(0.9))
        .border_style(colour::GREY)
        .label_font((FONT, 17).into_font().color(&colour::INK))
        .draw()?;
    Ok(())
}

/// Draw `pts` as a line clipped to the chart's ranges; the legend entry `label` (if any) is
/// attached to the first piece. Returns true if something was drawn.
pub(crate) fn line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: &[(f64, f64)],
    style: ShapeStyle,
    label: Option<&str>,
    (x, y): ((f64, f64), (f64, f64)),
) -> Result<bool, PlotError> {
    let mut pieces = clip_polyline(pts.iter().copied(), x, y);
    if style.stroke_width > 1 {
        let px: Vec<Vec<(i32, i32)>> =
            pieces.iter().map(|p| p.iter().map(|q| chart.backend_coord(q)).collect()).collect();
        pieces = pieces.into_iter().zip(px).flat_map(|(p, px)| split_sharp(p, &px)).collect();
    }
    let mut label = label;
    let mut drawn = false;
    for piece in pieces {
        let ann = if piece.len() == 1 {
            // a lone point (one row, or isolated by non-finite neighbours) as a dot
            let dot = style.filled();
            chart.draw_series(piece.into_iter().map(|p| Circle::new(p, 3, dot)))?
        } else {
            chart.draw_series(LineSeries::new(piece, style))?
        };
        drawn = true;
        if let Some(l) = label.take() {
            ann.label(l).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], style.stroke_width(3)));
        }
    }
    Ok(drawn)
}

/// Cut a polyline at its sharp turns (more than 150 degrees, in pixels `px`). plotters joins
/// the segments of a wide line with unlimited miters, and a turn back on itself (a spike of
/// a min/max-thinned series) would draw a miter far beyond the plot; pieces have no such joins.
fn split_sharp(pts: Vec<(f64, f64)>, px: &[(i32, i32)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    let mut dir: Option<(f64, f64)> = None;
    for (i, p) in pts.iter().enumerate() {
        if i > 0 {
            let d = (f64::from(px[i].0 - px[i - 1].0), f64::from(px[i].1 - px[i - 1].1));
            let n = d.0.hypot(d.1);
            if n > 0.0 {
                let d = (d.0 / n, d.1 / n);
                if dir.is_some_and(|o| o.0 * d.0 + o.1 * d.1 < -0.866) {
                    let last = cur.last().copied();
                    out.push(std::mem::take(&mut cur));
                    cur.extend(last);
                }
                dir = Some(d);
            }
        }
        cur.push(*p);
    }
    out.push(cur);
    out
}

/// Say "no finite values" in the middle of a chart on which no series could be drawn.
pub(crate) fn note_if_empty<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    drawn: bool,
    (x, y): ((f64, f64), (f64, f64)),
) -> Drawn {
    if !drawn {
        chart.plotting_area().draw(&Text::new(
            "no finite values".to_string(),
            (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1)),
            text(20, &colour::GREY, HPos::Center, VPos::Center),
        ))?;
    }
    Ok(())
}

/// Like [`line`], dashed.
pub(crate) fn dashed<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: &[(f64, f64)],
    style: ShapeStyle,
    label: Option<&str>,
    (x, y): ((f64, f64), (f64, f64)),
) -> Result<bool, PlotError> {
    let pieces = clip_polyline(pts.iter().copied(), x, y);
    let mut label = label;
    let mut drawn = false;
    for piece in pieces {
        let ann = chart.draw_series(DashedLineSeries::new(piece, 10, 6, style))?;
        drawn = true;
        if let Some(l) = label.take() {
            ann.label(l).legend(move |(x, y)| {
                let s = style.stroke_width(style.stroke_width.max(2));
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (10, 0)], s)
                    + PathElement::new(vec![(16, 0), (26, 0)], s)
            });
        }
    }
    Ok(drawn)
}

/// A horizontal line at `y` across the chart's x range, dashed, with a legend entry.
pub(crate) fn hline<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    y: f64,
    style: ShapeStyle,
    label: Option<&str>,
    ranges: ((f64, f64), (f64, f64)),
) -> Result<bool, PlotError> {
    dashed(chart, &[(ranges.0 .0, y), (ranges.0 .1, y)], style, label, ranges)
}

/// A vertical dashed red line at `t` with `what` written beside it (a run that stopped early).
pub(crate) fn mark_stop<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    t: f64,
    what: &str,
    ranges: ((f64, f64), (f64, f64)),
) -> Drawn {
    let (x, y) = ranges;
    if !(t >= x.0 && t <= x.1) {
        return Ok(());
    }
    dashed(chart, &[(t, y.0), (t, y.1)], colour::RED.stroke_width(2), None, ranges)?;
    let top = y.1 - 0.04 * (y.1 - y.0);
    let right_half = t > 0.5 * (x.0 + x.1);
    let h = if right_half { HPos::Right } else { HPos::Left };
    let dx = if right_half { -8 } else { 8 };
    chart.plotting_area().draw(
        &(EmptyElement::at((t, top)) + Text::new(what.to_string(), (dx, 0), text(17, &colour::RED, h, VPos::Top))),
    )?;
    Ok(())
}

/// A time axis from the first logged time to the scenario's end (or the last row, if later).
pub(crate) fn time_range(ts: impl IntoIterator<Item = f64>, duration: f64) -> (f64, f64) {
    let e = extent(ts);
    let lo = e.map_or(0.0, |e| e.0.clamp(-LIMIT, 0.0));
    let mut hi = e.map_or(1.0, |e| e.1);
    if duration.is_finite() && duration > hi {
        hi = duration;
    }
    if hi.is_nan() || hi <= lo {
        hi = lo + 1.0;
    }
    (lo, hi.min(LIMIT))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_never_collapses() {
        assert_eq!(padded(None, 0.05), (-0.05, 1.05));
        let (lo, hi) = padded(Some((2.0, 2.0)), 0.05);
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded(Some((0.0, 0.0)), 0.05);
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = padded(Some((-1e300, 1e300)), 0.0);
        assert!(lo >= -2e12 && hi <= 2e12 && lo < hi);
    }

    #[test]
    fn clipping_polylines() {
        let r = ((0.0, 1.0), (0.0, 1.0));
        // inside, out through the top, back in, with a NaN break
        let pts = [(0.1, 0.5), (0.5, 1.5), (0.9, 0.5), (f64::NAN, 0.0), (0.2, 0.2), (0.3, 0.3)];
        let pieces = clip_polyline(pts, r.0, r.1);
        let close = |a: &[(f64, f64)], b: &[(f64, f64)]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (p.0 - q.0).abs() < 1e-12 && (p.1 - q.1).abs() < 1e-12)
        };
        assert_eq!(pieces.len(), 3);
        assert!(close(&pieces[0], &[(0.1, 0.5), (0.3, 1.0)]), "{pieces:?}");
        assert!(close(&pieces[1], &[(0.7, 1.0), (0.9, 0.5)]), "{pieces:?}");
        assert!(close(&pieces[2], &[(0.2, 0.2), (0.3, 0.3)]), "{pieces:?}");
        // a segment crossing the whole box from outside to outside
        let pieces = clip_polyline([(-1.0, 0.5), (2.0, 0.5)], r.0, r.1);
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        assert!(clip_polyline([(2.0, 2.0), (3.0, 3.0)], r.0, r.1).is_empty());
    }

    #[test]
    fn clipping_polygons() {
        let sq = [(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)];
        let c = clip_polygon(&sq, (0.0, 1.0), (0.0, 1.0));
        assert_eq!(c.len(), 4);
        for p in c {
            assert!(p.0 == 0.0 || p.0 == 1.0);
            assert!(p.1 == 0.0 || p.1 == 1.0);
        }
        assert!(clip_polygon(&sq, (5.0, 6.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn thinning_keeps_extremes() {
        let pts: Vec<(f64, f64)> =
            (0..10_000).map(|i| (i as f64, if i == 4321 { 100.0 } else { (i % 7) as f64 })).collect();
        let t = thin(&pts, 500);
        assert!(t.len() <= 1002);
        assert!(t.contains(&(4321.0, 100.0)));
        assert_eq!(t.first(), pts.first());
        assert_eq!(t.last(), pts.last());
        assert!(t.windows(2).all(|w| w[0].0 < w[1].0));
        let s = stride(&pts, 1000);
        assert!(s.len() <= 1001 && s.last() == pts.last());
    }

    /// A spike drawn with a wide line stays inside the plotting area (plotters' miter joins
    /// would otherwise draw far beyond it).
    #[test]
    fn spikes_stay_inside_the_plot() {
        assert!(crate::register_fonts());
        let (w, h) = (400u32, 300u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let rect;
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let ax = Axes { title: "t", x_label: "x", y_label: "y", x: (0.0, 1.0), y: (-1.0, 1.0), legend: &[] };
            let mut c = panel(&root, &ax).unwrap();
            let spike = [(0.0, 0.0), (0.5, 1.0), (0.5005, -1.0), (0.501, 1.0), (1.0, 0.0)];
            line(&mut c, &spike, colour::BLUE.stroke_width(2), None, (ax.x, ax.y)).unwrap();
            let (x0, y0) = c.plotting_area().get_base_pixel();
            let (pw, ph) = c.plotting_area().dim_in_pixel();
            rect = (x0 - 2, y0 - 2, x0 + pw as i32 + 2, y0 + ph as i32 + 2);
            root.present().unwrap();
        }
        let blue = [colour::BLUE.0, colour::BLUE.1, colour::BLUE.2];
        let mut outside = 0;
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let i = ((y * w as i32 + x) * 3) as usize;
                let inside = x >= rect.0 && x <= rect.2 && y >= rect.1 && y <= rect.3;
                if !inside && buf[i..i + 3] == blue {
                    outside += 1;
                }
            }
        }
        assert_eq!(outside, 0, "line pixels outside the plot");
    }

    #[test]
    fn sharp_turns_are_cut() {
        let pts = vec![(0.0, 0.0), (1.0, 0.0), (2.0, 1.0), (2.1, -5.0), (3.0, -5.0)];
        let px = [(0, 0), (10, 0), (11, -60), (12, 60), (30, 60)];
        let pieces = split_sharp(pts, &px);
        // the turn at (2, 1) goes back down: cut there, the vertex kept in both pieces
        assert_eq!(pieces, vec![vec![(0.0, 0.0), (1.0, 0.0), (2.0, 1.0)], vec![(2.0, 1.0), (2.1, -5.0), (3.0, -5.0)]]);
    }

    #[test]
    fn jumps_are_broken() {
        let pts = [(0.0, 3.1), (1.0, -3.1), (2.0, -3.0)];
        let b = break_jumps(&pts, 3.0);
        assert_eq!(b.len(), 4);
        assert!(b[1].0.is_nan());
    }
}
