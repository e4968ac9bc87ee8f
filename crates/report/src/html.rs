//! The self-contained HTML pages: `report.html` of a run or of a sweep, and `compare.html`. No
//! external reference: styles are inline, images are base64 data URIs, and the one script (the
//! run's replay, [`crate::replay`]) is inline too.

use std::fmt::Write as _;

use base64::Engine as _;
use wmr_sim::{Status, Summary};

use crate::ReportInput;

/// A figure as a page shows it.
pub(crate) struct Shown {
    /// Anchor of the figure in the page (its file stem).
    pub id: String,
    /// Caption under the image.
    pub caption: String,
    /// PNG bytes, inlined.
    pub png: Vec<u8>,
    /// File name of the SVG beside the page, linked (relative, so it works offline).
    pub svg: Option<String>,
}

/// Escape text for HTML content and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + s.len() / 16);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = r#"
:root { --ink: #1e1e1e; --muted: #5f6368; --line: #dadce0; --bg: #ffffff; --panel: #f6f7f9;
        --ok: #1a7f37; --bad: #c62828; --accent: #0072b2; }
* { box-sizing: border-box; }
body { margin: 0; background: var(--bg); color: var(--ink);
       font: 16px/1.5 system-ui, -apple-system, "Segoe UI", "DejaVu Sans", Roboto, Arial, sans-serif; }
main { max-width: 1240px; margin: 0 auto; padding: 28px 24px 48px; }
h1 { font-size: 28px; margin: 0 0 4px; }
h2 { font-size: 21px; margin: 36px 0 12px; padding-bottom: 4px; border-bottom: 1px solid var(--line); }
p.lead { color: var(--muted); margin: 0 0 16px; font-size: 17px; }
.status { display: inline-block; padding: 6px 14px; border-radius: 6px; font-weight: 600; }
.status.ok { background: #e6f4ea; color: var(--ok); border: 1px solid #b7dfc1; }
.status.bad { background: #fdecea; color: var(--bad); border: 1px solid #f5c2bd; }
.facts { color: var(--muted); margin: 10px 0 0; }
.facts b { color: var(--ink); font-weight: 600; }
table { border-collapse: collapse; width: 100%; font-size: 15px; }
th, td { text-align: left; padding: 6px 10px; border-bottom: 1px solid var(--line); vertical-align: top; }
th { background: var(--panel); font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td code, th code, p code { font: 14px ui-monospace, "DejaVu Sans Mono", Menlo, Consolas, monospace; }
tr.flag td { background: #fdecea; }
td.bad { color: var(--bad); font-weight: 600; }
tr.first td { border-top: 2px solid var(--line); }
div.meaning { color: var(--muted); font-size: 13.5px; }
p.facts a { color: var(--accent); }
td.unit { color: var(--muted); white-space: nowrap; }
figure { margin: 0 0 28px; }
figure img { display: block; width: 100%; height: auto; border: 1px solid var(--line); border-radius: 4px; }
figcaption { color: var(--muted); font-size: 15px; margin-top: 6px; }
figcaption a { color: var(--accent); }
pre { background: var(--panel); border: 1px solid var(--line); border-radius: 4px; padding: 14px;
      overflow-x: auto; font: 13.5px/1.45 ui-monospace, "DejaVu Sans Mono", Menlo, Consolas, monospace; }
footer { color: var(--muted); font-size: 13px; margin-top: 40px; }
"#;

fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n{body}\
         <footer>Written by wmr-report {} - a self-contained page: the images are inlined, nothing is loaded from the network.</footer>\n\
         </main>\n</body>\n</html>\n",
        escape(title),
        env!("CARGO_PKG_VERSION"),
    )
}

fn figures(out: &mut String, figs: &[Shown]) {
    let b64 = base64::engine::general_purpose::STANDARD;
    for f in figs {
        let svg = f.svg.as_ref().map(|s| format!(" <a href=\"{}\">SVG</a>", escape(s))).unwrap_or_default();
        let _ = write!(
            out,
            "<figure id=\"{id}\">\n<img alt=\"{alt}\" src=\"data:image/png;base64,{data}\">\n<figcaption>{cap}{svg}</figcaption>\n</figure>\n",
            id = escape(&f.id),
            alt = escape(&f.caption),
            data = b64.encode(&f.png),
            cap = escape(&f.caption),
        );
    }
}

/// One metric row: SPEC S9's name, unit and meaning.
struct Metric {
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
}

const fn m(name: &'static str, unit: &'static str, meaning: &'static str) -> Metric {
    Metric { name, unit, meaning }
}

/// The metrics of [`Summary`] in the report's order (any field not listed here is appended).
const METRICS: &[Metric] = &[
    m("status", "", "how the run ended"),
    m("reason", "", "why the run stopped early"),
    m("stopped_at", "s", "time at which the run stopped early"),
    m("rms_e_x", "m", "RMS of e_x = x - x_ref over all ticks"),
    m("rms_e_y", "m", "RMS of e_y = y - y_ref over all ticks"),
    m("rms_e_theta", "rad", "RMS of e_theta = wrap(theta - theta_ref)"),
    m("max_e_xy", "m", "largest hypot(e_x, e_y)"),
    m("iae_e_xy", "m s", "integral of hypot(e_x, e_y) over time"),
    m("final_e_x", "m", "mean e_x over the last 5 s (Table I)"),
    m("final_e_y", "m", "mean e_y over the last 5 s (Table I)"),
    m("final_abs_e_theta", "rad", "mean |e_theta| over the last 5 s (Table I)"),
    m("min_clearance", "m", "smallest L minus the footprint radius, over ticks and obstacles"),
    m("collided", "", "the footprint overlapped an obstacle (L < footprint radius)"),
    m("avoidance_violated", "", "the avoidance region was entered (L <= d_s)"),
    m("time_in_detection", "s", "time with some L < d_d"),
    m("stuck", "", "no progress along the reference for a while, away from it"),
    m("stuck_at", "s", "start of the first interval without progress"),
    m("jitter", "N m/s", "total variation of the wheel torques per second (Table I)"),
    m("max_abs_tau", "N m", "largest |tau_r| or |tau_l|"),
    m("effort", "N\u{b2} m\u{b2} s", "integral of tau_r\u{b2} + tau_l\u{b2}"),
    m("eso_rms_error_v", "m/s", "RMS of the ESO's velocity estimate minus v"),
    m("eso_rms_error_omega", "rad/s", "RMS of the ESO's turning-rate estimate minus omega"),
    m("eso_rms_error_f_v", "m/s\u{b2}", "RMS of the ESO's lumped-term estimate minus the true term (forward)"),
    m("eso_rms_error_f_omega", "rad/s\u{b2}", "RMS of the ESO's lumped-term estimate minus the true term (turning)"),
    m("steps", "", "integration steps taken"),
    m("wall_seconds", "s", "wall-clock time of the run"),
];

/// A number for a table: four significant digits, exponent form when very large or small.
pub(crate) fn number(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "\u{221e}".into() } else { "-\u{221e}".into() };
    }
    let a = x.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    let d = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    format!("{x:.d$}")
}

fn value_text(name: &str, v: &serde_json::Value) -> (String, bool) {
    use serde_json::Value;
    match v {
        Value::Null => {
            let why = if name.starts_with("eso_") {
                "none (no observer)"
            } else if name == "min_clearance" {
                "none (no obstacles)"
            } else if name == "stuck_at" {
                "none (never stuck)"
            } else if METRICS.iter().any(|m| m.name == name) && !matches!(name, "stopped_at" | "reason") {
                // a plain number that is not finite (serde writes NaN and infinities as null)
                "NaN (not finite)"
            } else {
                "none"
            };
            (why.into(), false)
        }
        Value::Bool(b) => {
            let bad = *b && matches!(name, "collided" | "avoidance_violated" | "stuck");
            ((if *b { "yes" } else { "no" }).into(), bad)
        }
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => (u.to_string(), false),
            (_, Some(i), _) => (i.to_string(), false),
            (_, _, Some(f)) => (number(f), false),
            _ => (n.to_string(), false),
        },
        Value::String(s) => (s.clone(), name == "status" && s != "completed"),
        other => (other.to_string(), false),
    }
}

fn metrics_table(summary: &Summary) -> String {
    let json = serde_json::to_value(summary).unwrap_or(serde_json::Value::Null);
    let map = json.as_object().cloned().unwrap_or_default();
    let mut out = String::from(
        "<table class=\"metrics\">\n<thead><tr><th>metric</th><th>value</th><th>unit</th><th>meaning</th></tr></thead>\n<tbody>\n",
    );
    let mut row = |name: &str, unit: &str, meaning: &str, v: &serde_json::Value| {
        let (text, flag) = value_text(name, v);
        let _ = writeln!(
            out,
            "<tr{}><td><code>{}</code></td><td class=\"num\">{}</td><td class=\"unit\">{}</td><td>{}</td></tr>",
            if flag { " class=\"flag\"" } else { "" },
            escape(name),
            escape(&text),
            escape(unit),
            escape(meaning),
        );
    };
    // a field this Summary does not have (or an absent optional one: the reason and stop time
    // of a completed run) is left out
    for m in METRICS {
        if let Some(v) = map.get(m.name) {
            row(m.name, m.unit, m.meaning, v);
        }
    }
    for (k, v) in &map {
        if !METRICS.iter().any(|m| m.name == k) {
            row(k, "", "", v);
        }
    }
    out.push_str("</tbody>\n</table>\n");
    out
}

fn status_html(s: &Summary) -> String {
    match s.status {
        Status::Completed => "<span class=\"status ok\">completed</span>".into(),
        Status::Diverged => {
            let at = s.stopped_at.map(|t| format!(" at t = {} s", number(t))).unwrap_or_default();
            let why = s.reason.as_deref().map(|r| format!(": {r}")).unwrap_or_default();
            format!("<span class=\"status bad\">diverged{}{}</span>", escape(&at), escape(&why))
        }
        Status::ReachedGoal => {
            let at = s.time_to_goal.map(|t| format!(" at t = {} s", number(t))).unwrap_or_default();
            format!("<span class=\"status ok\">reached the goal{}</span>", escape(&at))
        }
    }
}

fn flags(s: &Summary) -> String {
    let mut v = Vec::new();
    if s.collided {
        v.push("collision");
    }
    if s.avoidance_violated {
        v.push("avoidance region entered");
    }
    // a flag only some versions of the summary have
    if serde_json::to_value(s).ok().and_then(|j| j.get("stuck").and_then(|b| b.as_bool())) == Some(true) {
        v.push("stuck");
    }
    if v.is_empty() {
        String::new()
    } else {
        format!(" <span class=\"status bad\">{}</span>", escape(&v.join(", ")))
    }
}

/// `report.html` of one run.
pub(crate) fn report(input: &ReportInput, figs: &[Shown]) -> String {
    let s = input.scenario;
    let sm = input.summary;
    let mut b = String::new();
    let _ = writeln!(b, "<h1>wmr report: {}</h1>", escape(input.title));
    if !s.description.is_empty() {
        let _ = writeln!(b, "<p class=\"lead\">{}</p>", escape(&s.description));
    }
    let _ = writeln!(b, "<div>{}{}</div>", status_html(sm), flags(sm));
    let law =
        serde_json::to_value(s.controller.law).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
    let _ = writeln!(
        b,
        "<p class=\"facts\">scenario <b>{}</b> &middot; law <b>{}</b> &middot; T = <b>{} s</b>, Ts = <b>{} s</b> &middot; \
         {} obstacle(s) &middot; {} figure rows</p>",
        escape(&s.name),
        escape(&law),
        crate::figures::num(s.simulation.duration),
        crate::figures::num(s.simulation.step),
        s.obstacles.len(),
        input.rows.len(),
    );
    b.push_str("<h2 id=\"metrics\">Summary metrics</h2>\n");
    b.push_str(&metrics_table(sm));
    b.push_str(&crate::replay::section(input));
    b.push_str("<h2 id=\"figures\">Figures</h2>\n");
    figures(&mut b, figs);
    b.push_str("<h2 id=\"scenario\">Scenario (resolved)</h2>\n<p class=\"facts\">Every value the run used; saved as a file, it reruns identically.</p>\n");
    let _ = writeln!(b, "<pre>{}</pre>", escape(&shown_toml(input.scenario_toml)));
    page(&format!("wmr report: {}", input.title), &b)
}

/// Most bytes of the resolved scenario a run's page shows (a big world is cut, the whole file
/// is `scenario.toml` beside the page).
const MAX_SCENARIO_TEXT: usize = 100_000;

/// The scenario text as the page shows it: whole, or cut at a line after
/// [`MAX_SCENARIO_TEXT`] bytes with a note saying how much is left out.
fn shown_toml(text: &str) -> std::borrow::Cow<'_, str> {
    if text.len() <= MAX_SCENARIO_TEXT {
        return text.into();
    }
    let cut = text[..MAX_SCENARIO_TEXT].rfind('\n').map_or(0, |i| i + 1);
    let rest = &text[cut..];
    format!(
        "{}\n# \u{2026} {} more lines ({} bytes) left out here: the whole file is scenario.toml beside this report\n",
        &text[..cut],
        rest.lines().count(),
        rest.len()
    )
    .into()
}

/// Inline Markdown: `code` spans; everything else escaped.
fn inline(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{}</code>", escape(part));
        } else {
            out.push_str(&escape(part));
        }
    }
    out
}

/// The cells of a Markdown table row; `\|` is a literal bar inside a cell.
fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = if t.ends_with('|') && !t.ends_with("\\|") { &t[..t.len() - 1] } else { t };
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = t.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cur.push('|');
                chars.next();
            }
            '|' => out.push(std::mem::take(&mut cur).trim().to_string()),
            c => cur.push(c),
        }
    }
    out.push(cur.trim().to_string());
    out
}

fn is_separator(line: &str) -> bool {
    let c = cells(line);
    !c.is_empty() && c.iter().all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':' | ' ')))
}

/// A small Markdown subset to HTML: `#` headings, pipe tables, paragraphs, `code`.
/// A heading equal to `skip` (the page's own title) is left out.
pub(crate) fn markdown(md: &str, skip: &str) -> String {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = String::new();
    let mut para: Vec<&str> = Vec::new();
    let flush = |para: &mut Vec<&str>, out: &mut String| {
        if !para.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", inline(&para.join(" ")));
            para.clear();
        }
    };
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i].trim_end();
        if l.trim_start().starts_with('|') {
            flush(&mut para, &mut out);
            let mut block = Vec::new();
            while i < lines.len() && lines[i].trim_start().starts_with('|') {
                block.push(lines[i]);
                i += 1;
            }
            let header = block.len() > 1 && is_separator(block[1]);
            out.push_str("<table>\n");
            for (k, row) in block.iter().enumerate() {
                if header && k == 1 {
                    continue;
                }
                let tag = if header && k == 0 { "th" } else { "td" };
                out.push_str("<tr>");
                for c in cells(row) {
                    let num = tag == "td" && c.parse::<f64>().is_ok();
                    let _ = write!(out, "<{tag}{}>{}</{tag}>", if num { " class=\"num\"" } else { "" }, inline(&c));
                }
                out.push_str("</tr>\n");
            }
            out.push_str("</table>\n");
            continue;
        }
        let t = l.trim_start();
        if let Some(h) = t.strip_prefix('#') {
            flush(&mut para, &mut out);
            let level = 1 + h.chars().take_while(|&c| c == '#').count();
            let text = h.trim_start_matches('#').trim();
            if text == skip.trim() {
                i += 1;
                continue;
            }
            // the page already has the title as h1: headings start at h2
            let level = (level + 1).min(6);
            let _ = writeln!(out, "<h{level}>{}</h{level}>", inline(text));
        } else if t.is_empty() {
            flush(&mut para, &mut out);
        } else {
            para.push(t);
        }
        i += 1;
    }
    flush(&mut para, &mut out);
    out
}

/// `compare.html`.
pub(crate) fn compare(title: &str, table_markdown: &str, figs: &[Shown]) -> String {
    let mut b = String::new();
    let _ = writeln!(b, "<h1>{}</h1>", escape(title));
    b.push_str(&markdown(table_markdown, title));
    if !figs.is_empty() {
        b.push_str("<h2 id=\"figures\">Figures</h2>\n");
        figures(&mut b, figs);
    }
    page(title, &b)
}

/// Caption of the sweep's final error histogram.
pub(crate) const FINAL_ERROR_CAPTION: &str =
    "Final position error |e| = hypot(final_e_x, final_e_y) (the mean errors over the last 5 s) of \
     the valid episodes, a histogram per law, overlaid (the first law on top); dashed lines: the medians.";

/// Caption of the sweep's clearance histogram.
pub(crate) const CLEARANCE_CAPTION: &str =
    "Smallest clearance (distance to the nearest obstacle minus the footprint radius) of the valid \
     episodes, a histogram per law, overlaid; below 0 m the footprint overlapped an obstacle.";

/// Caption of the scatter plot of the `k`-th varied key.
pub(crate) fn scatter_caption(k: usize, key: &str) -> String {
    format!(
        "Varied key {k}, {key}: the final position error of every valid episode against the value \
         it sampled, coloured by law; collisions ringed in red, diverged episodes at the top edge."
    )
}

/// What a distributed metric is: SPEC S9's meaning, or the sweep's own columns.
fn meaning(name: &str) -> &'static str {
    match name {
        "final_e_xy" => "hypot(final_e_x, final_e_y): the final position error (Table I)",
        _ => METRICS.iter().find(|m| m.name == name).map_or("", |m| m.meaning),
    }
}

/// A unit as the page shows it (`N^2` as N²).
fn unit(u: &str) -> String {
    u.replace("^2", "\u{b2}")
}

/// A cell with a count, flagged when the count is a failure and not zero.
fn count_cell(n: usize, bad: bool) -> String {
    format!("<td class=\"num{}\">{n}</td>", if bad && n > 0 { " bad" } else { "" })
}

/// The aggregate table: one row per law.
fn aggregate_table(aggs: &[wmr_sweep::aggregate::LawAggregate]) -> String {
    let mut out = String::from(
        "<table class=\"aggregate\">\n<thead><tr><th>law</th><th>episodes</th><th>invalid</th>\
         <th>success rate</th><th>95 % interval (Wilson)</th><th>collisions</th><th>violations</th>\
         <th>diverged</th><th>stuck</th></tr></thead>\n<tbody>\n",
    );
    for a in aggs {
        let valid = a.episodes.saturating_sub(a.invalid);
        let rate = if valid == 0 { "none valid".to_string() } else { format!("{:.1} %", 100.0 * a.success_rate) };
        let _ = writeln!(
            out,
            "<tr><td><code>{}</code></td>{}{}<td class=\"num\">{}</td><td class=\"num\">[{:.1} %, {:.1} %]</td>{}{}{}{}</tr>",
            escape(&a.law),
            count_cell(a.episodes, false),
            count_cell(a.invalid, true),
            escape(&rate),
            100.0 * a.success_interval[0],
            100.0 * a.success_interval[1],
            count_cell(a.collisions, true),
            count_cell(a.avoidance_violations, true),
            count_cell(a.diverged, true),
            count_cell(a.stuck, true),
        );
    }
    out.push_str("</tbody>\n</table>\n");
    out
}

/// The percentiles table: per metric (in the aggregate's order), one row per law.
fn percentile_table(aggs: &[wmr_sweep::aggregate::LawAggregate]) -> String {
    let mut names: Vec<&str> = wmr_sweep::aggregate::DISTRIBUTED
        .iter()
        .map(|d| d.0)
        .filter(|n| aggs.iter().any(|a| a.metrics.contains_key(*n)))
        .collect();
    for a in aggs {
        for k in a.metrics.keys() {
            if !names.contains(&k.as_str()) {
                names.push(k);
            }
        }
    }
    let mut out = String::from(
        "<table class=\"percentiles\">\n<thead><tr><th>metric</th><th>unit</th><th>law</th><th>n</th>\
         <th>p5</th><th>p50</th><th>p95</th></tr></thead>\n<tbody>\n",
    );
    for name in names {
        let rows: Vec<(&str, &wmr_sweep::aggregate::Distribution)> =
            aggs.iter().filter_map(|a| a.metrics.get(name).map(|d| (a.law.as_str(), d))).collect();
        for (i, (law, d)) in rows.iter().enumerate() {
            out.push_str(if i == 0 { "<tr class=\"first\">" } else { "<tr>" });
            if i == 0 {
                let m = meaning(name);
                let m =
                    if m.is_empty() { String::new() } else { format!("<div class=\"meaning\">{}</div>", escape(m)) };
                let _ = write!(
                    out,
                    "<td rowspan=\"{n}\"><code>{}</code>{m}</td><td class=\"unit\" rowspan=\"{n}\">{}</td>",
                    escape(name),
                    escape(&unit(d.unit)),
                    n = rows.len(),
                );
            }
            let p = |x: f64| if d.n == 0 { "\u{2013}".to_string() } else { escape(&number(x)) };
            let _ = writeln!(
                out,
                "<td><code>{}</code></td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
                escape(law),
                d.n,
                p(d.p5),
                p(d.p50),
                p(d.p95),
            );
        }
    }
    out.push_str("</tbody>\n</table>\n");
    out
}

/// The worst episodes of each law, as the sweep's page lists them.
pub(crate) struct WorstList<'a> {
    /// Per law (in the page's law order), the worst episodes.
    pub worst: &'a [Vec<wmr_sweep::aggregate::Worst>],
    /// The command that replays an episode under a law.
    pub replay: Option<crate::ReplayCommand<'a>>,
}

/// A metric in a table cell: a number, or a dash when there is none.
fn metric_cell(x: f64) -> String {
    if x.is_nan() {
        "<td class=\"num\">\u{2013}</td>".into()
    } else {
        format!("<td class=\"num\">{}</td>", escape(&number(x)))
    }
}

/// The worst-episodes section of a sweep's page.
fn worst_section(laws: &[String], aggs: &[wmr_sweep::aggregate::LawAggregate], list: &WorstList) -> String {
    let mut b = String::from("<h2 id=\"worst\">Worst episodes</h2>\n");
    b.push_str(
        "<p class=\"facts\">Per law, the failed episodes first (diverged, collided, avoidance region entered, stuck, \
         final error too large: the <code>failure</code> column of episodes.csv), then the largest final error. ",
    );
    if list.replay.is_some() {
        b.push_str(
            "Each command reruns that episode exactly as the sweep ran it and writes what <code>wmr run</code> \
             writes: its trajectory, figures, report and the episode's <code>scenario.toml</code>.",
        );
    }
    b.push_str("</p>\n");
    for (li, rows) in list.worst.iter().enumerate() {
        let Some(law) = laws.get(li) else { continue };
        let failed = aggs.iter().find(|a| a.law == *law).map(|a| a.episodes - a.invalid - a.successes);
        let failed = match failed {
            Some(0) => " \u{b7} no failure".to_string(),
            Some(n) if n > rows.len() => format!(" \u{b7} {n} failed, the first {} shown", rows.len()),
            Some(n) => format!(" \u{b7} {n} failed"),
            None => String::new(),
        };
        let _ = writeln!(b, "<h3 id=\"worst-{}\"><code>{}</code>{}</h3>", escape(law), escape(law), escape(&failed));
        if rows.is_empty() {
            b.push_str("<p class=\"facts\">No valid episode.</p>\n");
            continue;
        }
        b.push_str(
            "<table class=\"worst\">\n<thead><tr><th>episode</th><th>failure</th><th>final |e| (m)</th>\
             <th>min clearance (m)</th><th>max |e| (m)</th><th>max |\u{3c4}| (N m)</th><th>obstacles</th>",
        );
        if list.replay.is_some() {
            b.push_str("<th>replay</th>");
        }
        b.push_str("</tr></thead>\n<tbody>\n");
        for w in rows {
            let failure = if w.failure.is_empty() { "success".to_string() } else { w.failure.clone() };
            let failure = if w.reason.is_empty() { failure } else { format!("{failure}: {}", w.reason) };
            let _ = write!(
                b,
                "<tr><td class=\"num\">{}</td><td{}>{}</td>{}{}{}{}<td class=\"num\">{}</td>",
                w.episode,
                if w.failure.is_empty() { "" } else { " class=\"bad\"" },
                escape(&failure),
                metric_cell(w.final_e_xy),
                metric_cell(w.min_clearance),
                metric_cell(w.max_e_xy),
                metric_cell(w.max_abs_tau),
                escape(&w.obstacles),
            );
            if let Some(replay) = list.replay {
                let _ = write!(b, "<td><code>{}</code></td>", escape(&replay(w.episode, law)));
            }
            b.push_str("</tr>\n");
        }
        b.push_str("</tbody>\n</table>\n");
    }
    b
}

/// `report.html` of a sweep.
pub(crate) fn sweep(
    title: &str,
    data: &crate::sweep::SweepData,
    aggs: &[wmr_sweep::aggregate::LawAggregate],
    worst: &WorstList,
    benchmark: &str,
    figs: &[Shown],
) -> String {
    let mut b = String::new();
    let _ = writeln!(b, "<h1>{}</h1>", escape(title));
    let mut episodes: Vec<u64> = data.episodes.iter().map(|e| e.episode).collect();
    episodes.sort_unstable();
    episodes.dedup();
    let invalid = data.invalid_total();
    let invalid = if invalid > 0 {
        format!(" &middot; <b>{invalid}</b> invalid (scenario could not be built: left out of the rates and figures)")
    } else {
        String::new()
    };
    let _ = writeln!(
        b,
        "<p class=\"facts\"><b>{}</b> records &middot; <b>{}</b> law(s) &middot; <b>{}</b> varied key(s){invalid}</p>",
        data.records,
        data.laws.len(),
        data.keys.len(),
    );
    b.push_str(
        "<p class=\"facts\">Per-episode results (the sampled values and every metric): \
         <a href=\"episodes.csv\">episodes.csv</a>.</p>\n",
    );
    b.push_str("<h2 id=\"aggregate\">Aggregate per law</h2>\n");
    if aggs.is_empty() {
        b.push_str("<p class=\"facts\">No aggregate: the sweep has no law or no episode.</p>\n");
    } else {
        b.push_str(
            "<p class=\"facts\">Success as the sweep file defines it (a completed run, and by default no collision \
             and no avoidance violation), over the valid episodes, with its 95 % Wilson score interval.</p>\n",
        );
        b.push_str(&aggregate_table(aggs));
        b.push_str(
            "<h2 id=\"percentiles\">Metrics over the valid episodes</h2>\n<p class=\"facts\">5th, 50th (median) \
             and 95th percentiles; n counts the episodes with a finite value.</p>\n",
        );
        b.push_str(&percentile_table(aggs));
    }
    // the navigation benchmark's section (empty for a sweep without a goal)
    b.push_str(benchmark);
    b.push_str(&worst_section(&data.laws, aggs, worst));
    b.push_str("<h2 id=\"keys\">Varied keys</h2>\n");
    if data.keys.is_empty() {
        b.push_str("<p class=\"facts\">None: every episode differs only by its seed.</p>\n");
    } else {
        b.push_str("<table class=\"keys\">\n<thead><tr><th>n</th><th>key</th><th>values</th><th>figure</th></tr></thead>\n<tbody>\n");
        for (k, key) in data.keys.iter().enumerate() {
            let _ = writeln!(
                b,
                "<tr><td class=\"num\">{k}</td><td><code>{}</code></td><td>{}</td><td><a href=\"#sweep_scatter_{k}\">sweep_scatter_{k}</a></td></tr>",
                escape(&key.name),
                escape(&key.describe()),
            );
        }
        b.push_str("</tbody>\n</table>\n");
    }
    b.push_str("<h2 id=\"figures\">Figures</h2>\n");
    figures(&mut b, figs);
    page(title, &b)
}

/// A rate's cell: the percentage with its interval, flagged when a failure rate is not zero.
fn rate_cell(name: &str, r: &wmr_sweep::study::Rate) -> String {
    let bad = name != "success" && r.count > 0;
    format!(
        "<td class=\"num{}\">{:.1} %<div class=\"meaning\">[{:.1}, {:.1}] &middot; {}</div></td>",
        if bad { " bad" } else { "" },
        100.0 * r.rate,
        100.0 * r.interval[0],
        100.0 * r.interval[1],
        r.count
    )
}

/// `report.html` of a density study.
pub(crate) fn study(title: &str, points: &[wmr_sweep::study::Point], figs: &[Shown]) -> String {
    let mut b = String::new();
    let _ = writeln!(b, "<h1>{}</h1>", escape(title));
    let laws = crate::study::laws(points);
    let mut folders: Vec<(f64, &str)> = Vec::new();
    for p in points {
        if !folders.iter().any(|f| f.1 == p.folder) {
            folders.push((p.density, &p.folder));
        }
    }
    let _ = writeln!(
        b,
        "<p class=\"facts\"><b>{}</b> densit{} &middot; <b>{}</b> law(s) &middot; the tables: \
         <a href=\"study.md\">study.md</a>, <a href=\"study.csv\">study.csv</a>, <a href=\"study.json\">study.json</a></p>",
        folders.len(),
        if folders.len() == 1 { "y" } else { "ies" },
        laws.len()
    );
    b.push_str("<p class=\"facts\">Each density is a whole sweep with its own report (aggregates, worst episodes and the commands that replay them): ");
    let links: Vec<String> = folders
        .iter()
        .map(|(d, f)| format!("<a href=\"{}/report.html\">{}</a>", escape(f), escape(&crate::figures::num(*d))))
        .collect();
    b.push_str(&links.join(", "));
    b.push_str(".</p>\n<h2 id=\"figures\">Figure</h2>\n");
    figures(&mut b, figs);
    b.push_str(
        "<h2 id=\"table\">Rates</h2>\n<p class=\"facts\">Over the valid episodes of each law at each density: the \
         rate, its 95 % Wilson score interval and the count.</p>\n<table class=\"study\">\n<thead><tr>\
         <th>density (1/m\u{b2})</th><th>obstacles</th><th>law</th><th>valid</th>",
    );
    for (name, _) in wmr_sweep::study::RATES {
        let _ = write!(b, "<th>{name}</th>");
    }
    b.push_str("<th>invalid</th></tr></thead>\n<tbody>\n");
    for (i, p) in points.iter().enumerate() {
        let first = i == 0 || points[i - 1].density != p.density;
        let _ = write!(
            b,
            "<tr{}><td class=\"num\">{}</td><td class=\"num\">{}</td><td><code>{}</code></td><td class=\"num\">{}</td>",
            if first && i > 0 { " class=\"first\"" } else { "" },
            escape(&crate::figures::num(p.density)),
            p.obstacles,
            escape(&p.law),
            p.valid
        );
        for (name, _) in wmr_sweep::study::RATES {
            if let Some(r) = p.rate(name) {
                b.push_str(&rate_cell(name, r));
            }
        }
        let _ = writeln!(b, "{}</tr>", count_cell(p.invalid, true));
    }
    b.push_str("</tbody>\n</table>\n");
    page(title, &b)
}
