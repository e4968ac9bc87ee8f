//! The replay section of `report.html`: the run played back on a canvas (the world with the
//! obstacles' avoidance and detection regions, the reference, the robot's footprint and
//! heading, its trail), with play/pause, a speed choice and a time scrubber linked to a
//! marker on four small plots (tracking errors, wheel torques, the ESO's estimate of the
//! lumped disturbance beside the true one, per channel); clicking a plot seeks there.
//!
//! The section is one HTML fragment: the logged rows (decimated to at most [`MAX_FRAMES`])
//! and the scenario as JSON in a `<script type="application/json">`, then the drawing code
//! ([`VIEW_JS`], which the browser playground shares) and the replay's own script, all
//! inline: no network, works from disk. Without rows it says so and has no script.

use std::fmt::Write as _;

use wmr_sim::Row;

use crate::ReportInput;

/// World and plot drawing for a 2-D canvas, shared with the browser playground
/// (`wmr-playground`): defines the global `WmrView`.
pub const VIEW_JS: &str = include_str!("replay/view.js");

const REPLAY_JS: &str = include_str!("replay/replay.js");

/// The lidar's scans and the footprint polygon on the replay: embedded only for runs that have
/// them, so that the reports of other runs stay as they were.
const EXTRAS_JS: &str = include_str!("replay/extras.js");

/// Most frames the replay embeds; a longer run is decimated evenly (the last row is kept).
pub const MAX_FRAMES: usize = 2400;

/// A row field the replay shows: its JSON key and how to read it.
type Field = (&'static str, fn(&Row) -> f64);

/// The row fields the replay shows.
const FIELDS: [Field; 16] = [
    ("t", |r| r.t),
    ("x", |r| r.x),
    ("y", |r| r.y),
    ("theta", |r| r.theta),
    ("x_ref", |r| r.x_ref),
    ("y_ref", |r| r.y_ref),
    ("e_x", |r| r.e_x),
    ("e_y", |r| r.e_y),
    ("e_theta", |r| r.e_theta),
    ("tau_r", |r| r.tau_r),
    ("tau_l", |r| r.tau_l),
    ("f_v", |r| r.f_v),
    ("eso_f_v", |r| r.eso_f_v),
    ("f_omega", |r| r.f_omega),
    ("eso_f_omega", |r| r.eso_f_omega),
    ("clearance", |r| r.clearance),
];

/// A JSON number with about seven significant digits (`null` if not finite): small enough
/// for thousands of frames, far finer than a pixel.
fn num(x: f64) -> String {
    if !x.is_finite() {
        return "null".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    let s = if (1e-3..1e6).contains(&a) {
        let decimals = (6 - a.log10().floor() as i32).clamp(0, 9) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.6e}")
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The indices of at most `max` rows out of `n`, evenly spaced, first and last included.
fn frames(n: usize, max: usize) -> Vec<usize> {
    if n <= max.max(2) {
        return (0..n).collect();
    }
    let stride = n.div_ceil(max - 1);
    let mut idx: Vec<usize> = (0..n).step_by(stride).collect();
    if idx.last() != Some(&(n - 1)) {
        idx.push(n - 1);
    }
    idx
}

/// The data of the replay as JSON: `{"scenario": .., "rows": {"t": [..], "x": [..], ..}}`.
///
/// `near`: in a world too big for the path's frame, the obstacles to embed (those near the path,
/// [`crate::figures::obstacles_near_path`]), so that the page stays small and the replay's view
/// follows the robot; `None` embeds them all.
fn data_json(input: &ReportInput, near: Option<&[usize]>) -> String {
    let idx = frames(input.rows.len(), MAX_FRAMES);
    let scenario = match near {
        None => serde_json::to_string(input.scenario),
        Some(keep) => {
            let mut s = input.scenario.clone();
            s.obstacles = keep.iter().map(|&i| input.scenario.obstacles[i].clone()).collect();
            serde_json::to_string(&s)
        }
    }
    .unwrap_or_else(|_| "null".into());
    let mut out = format!("{{\"scenario\":{scenario},\"rows\":{{");
    for (k, (name, get)) in FIELDS.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let _ = write!(out, "\"{name}\":[");
        for (j, &i) in idx.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            out.push_str(&num(get(&input.rows[i])));
        }
        out.push(']');
    }
    out.push('}');
    if !input.scans.is_empty() {
        // the kept scans: times, sensor positions, hit points (to 1 mm)
        let mm = |x: f64| if x.is_finite() { num((x * 1000.0).round() / 1000.0) } else { "null".into() };
        let (mut t, mut o, mut p) = (String::new(), String::new(), String::new());
        for (k, sc) in input.scans.iter().enumerate() {
            let sep = if k > 0 { "," } else { "" };
            let _ = write!(t, "{sep}{}", num(sc.t));
            let _ = write!(o, "{sep}[{},{}]", mm(sc.origin[0]), mm(sc.origin[1]));
            let _ = write!(p, "{sep}[");
            for (j, h) in sc.hits.iter().enumerate() {
                let _ = write!(p, "{}{},{}", if j > 0 { "," } else { "" }, mm(h[0]), mm(h[1]));
            }
            p.push(']');
        }
        let _ = write!(out, ",\"scans\":{{\"t\":[{t}],\"o\":[{o}],\"p\":[{p}]}}");
    }
    out.push('}');
    out
}

/// JSON or JS that may sit inside a `<script>` element (no `</` to end it early).
fn script_safe(text: &str) -> String {
    text.replace("</", "<\\/")
}

const STYLE: &str = r#"<style>
.wmr-replay { border: 1px solid var(--line, #dadce0); border-radius: 6px; padding: 10px; }
.wmr-replay .bar { display: flex; flex-wrap: wrap; gap: 8px 12px; align-items: center; margin-bottom: 8px; }
.wmr-replay button, .wmr-replay select { font: inherit; padding: 3px 10px; min-height: 30px; border: 1px solid #bdc1c6;
  border-radius: 4px; background: #fff; cursor: pointer; }
.wmr-replay input[type=range] { flex: 1 1 220px; }
.wmr-replay .time { font-variant-numeric: tabular-nums; min-width: 8.5em; }
.wmr-replay .grid { display: grid; grid-template-columns: minmax(0, 1.3fr) minmax(0, 1fr); gap: 10px; }
.wmr-replay canvas.world { width: 100%; height: 520px; border: 1px solid var(--line, #dadce0); border-radius: 4px; display: block; }
.wmr-replay .plots { display: grid; grid-template-rows: repeat(4, 1fr); gap: 6px; height: 520px; }
.wmr-replay canvas.plot { width: 100%; height: 100%; min-height: 0; border: 1px solid var(--line, #dadce0); border-radius: 4px; display: block; cursor: crosshair; }
@media (max-width: 820px) {
  .wmr-replay .grid { grid-template-columns: minmax(0, 1fr); }
  .wmr-replay canvas.world { height: 300px; }
  .wmr-replay .plots { height: auto; grid-template-rows: none; }
  .wmr-replay canvas.plot { height: 140px; }
}
</style>
"#;

/// The replay section (heading included) for `report.html`.
pub fn section(input: &ReportInput) -> String {
    let mut b = String::from("<h2 id=\"replay\">Replay</h2>\n");
    if input.rows.is_empty() {
        b.push_str("<p class=\"facts\">No logged rows: nothing to replay.</p>\n");
        return b;
    }
    b.push_str(STYLE);
    let near = crate::figures::obstacles_near_path(input);
    if let Some(keep) = &near {
        let _ = writeln!(
            b,
            "<p class=\"facts\">The world is much larger than the path: the replay shows the {} of its {} obstacles \
             near the path (all of them are in scenario.toml).</p>",
            keep.len(),
            input.scenario.obstacles.len()
        );
    }
    b.push_str(
        "<p class=\"facts\">The logged run played back: drag the scrubber or click a plot to seek; the red line marks \
         the time shown. Shaded around each obstacle: its detection region (blue, dashed edge) and avoidance region \
         (orange).</p>\n",
    );
    if !input.scans.is_empty() {
        let _ = writeln!(
            b,
            "<p class=\"facts\">The lidar: the last kept scan at or before the time shown, its beams faint and its \
             hits as orange dots ({} of the run's scans kept, evenly spread in time, up to {} hits drawn per scan).</p>",
            input.scans.len(),
            input.scans.iter().map(|s| s.hits.len()).max().unwrap_or(0)
        );
    }
    b.push_str(
        "\
         <div class=\"wmr-replay\" id=\"wmr-replay\">\n\
         <div class=\"bar\"><button type=\"button\" id=\"wmr-replay-play\">Play</button>\
         <label>speed <select id=\"wmr-replay-speed\"><option value=\"1\">1\u{d7}</option><option value=\"5\" selected>5\u{d7}</option>\
         <option value=\"20\">20\u{d7}</option><option value=\"100\">100\u{d7}</option></select></label>\
         <input type=\"range\" id=\"wmr-replay-time\" min=\"0\" max=\"1000\" value=\"1000\" step=\"1\" aria-label=\"time\">\
         <span class=\"time\" id=\"wmr-replay-label\"></span></div>\n\
         <div class=\"grid\"><canvas class=\"world\" id=\"wmr-replay-world\" aria-label=\"the world and the robot at the time shown\"></canvas>\n\
         <div class=\"plots\"><canvas class=\"plot\" id=\"wmr-replay-errors\"></canvas><canvas class=\"plot\" id=\"wmr-replay-torques\"></canvas>\
         <canvas class=\"plot\" id=\"wmr-replay-f-v\"></canvas><canvas class=\"plot\" id=\"wmr-replay-f-omega\"></canvas></div></div>\n\
         </div>\n",
    );
    let _ = writeln!(
        b,
        "<script type=\"application/json\" id=\"wmr-replay-data\">{}</script>",
        script_safe(&data_json(input, near.as_deref()))
    );
    let _ = writeln!(b, "<script>{}</script>", script_safe(VIEW_JS));
    if !input.scans.is_empty() || input.scenario.robot.footprint.as_ref().is_some_and(|p| p.len() > 2) {
        let _ = writeln!(b, "<script>{}</script>", script_safe(EXTRAS_JS));
    }
    let _ = writeln!(b, "<script>{}</script>", script_safe(REPLAY_JS));
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_valid_json() {
        for (x, s) in [
            (0.0, "0"),
            (1.0, "1"),
            (-0.4, "-0.4"),
            (9.285186758184238, "9.285187"),
            (60.0, "60"),
            (1.5e-9, "1.500000e-9"),
            (-1e-12, "-1.000000e-12"),
            (f64::NAN, "null"),
            (f64::INFINITY, "null"),
            (-0.00000001, "-1.000000e-8"),
        ] {
            assert_eq!(num(x), s, "{x}");
            let v: serde_json::Value = serde_json::from_str(&num(x)).unwrap();
            if x.is_finite() {
                let back = v.as_f64().unwrap();
                assert!((back - x).abs() <= 1e-6 * x.abs().max(1e-300), "{x} -> {back}");
            }
        }
    }

    #[test]
    fn frames_keep_first_and_last_within_the_cap() {
        assert_eq!(frames(0, 10), Vec::<usize>::new());
        assert_eq!(frames(5, 10), vec![0, 1, 2, 3, 4]);
        for n in [11, 100, 2401, 20_000, 60_001] {
            let f = frames(n, MAX_FRAMES.min(n - 1));
            assert!(f.len() <= MAX_FRAMES && f.len() >= 2, "{n}: {}", f.len());
            assert_eq!((f[0], *f.last().unwrap()), (0, n - 1));
            assert!(f.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn the_section_carries_the_data_and_no_network() {
        let s = wmr_scenario::load::from_shipped("paper").unwrap();
        let mut sim = wmr_sim::Simulation::new(&s);
        let mut keep = wmr_sim::Decimator::with_stride(100);
        let summary = sim.run(&mut keep).unwrap();
        let toml = sim.scenario.to_toml();
        let input = ReportInput {
            title: "paper",
            scenario: &sim.scenario,
            summary: &summary,
            rows: &keep.rows,
            scenario_toml: &toml,
            scans: &[],
        };
        let html = section(&input);
        assert!(!html.contains("http://") && !html.contains("https://"));
        assert!(!html.contains("<script src"));
        let start = html.find("id=\"wmr-replay-data\">").unwrap() + "id=\"wmr-replay-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let data: serde_json::Value = serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap();
        let t = data["rows"]["t"].as_array().unwrap();
        assert_eq!(t.len(), keep.rows.len());
        assert_eq!(t.last().unwrap().as_f64(), Some(60.0));
        assert_eq!(data["scenario"]["obstacles"][0]["kind"], "circle");
        // every script element is closed once: data, view, replay
        assert_eq!(html.matches("<script").count(), 3);
        assert_eq!(html.matches("</script>").count(), 3);
        let empty = ReportInput { rows: &[], ..input };
        assert!(!section(&empty).contains("<script"));
    }
}
