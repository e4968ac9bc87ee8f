//! Tests of the figures and reports on real runs and on odd data.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use wmr_scenario::{load, Scenario};

use wmr_sim::{Decimator, Row, Status, Summary};

use super::*;

/// A run: resolved scenario, summary, decimated rows.
struct Run {
    scenario: Scenario,
    summary: Summary,
    rows: Vec<Row>,
}

fn simulate(s: Scenario) -> Run {
    let mut sim = wmr_sim::Simulation::new(&s);
    let mut keep = Decimator::for_rows(sim.steps() + 1, 20_000);
    let summary = sim.run(&mut keep).expect("a decimator never fails");
    Run { scenario: sim.scenario.clone(), summary, rows: keep.rows }
}

fn shipped(name: &'static str) -> &'static Run {
    static RUNS: OnceLock<std::sync::Mutex<Vec<(&'static str, &'static Run)>>> = OnceLock::new();
    let runs = RUNS.get_or_init(Default::default);
    let mut runs = runs.lock().unwrap();
    if let Some((_, r)) = runs.iter().find(|(n, _)| *n == name) {
        return r;
    }
    let run: &'static Run = Box::leak(Box::new(simulate(load::from_shipped(name).unwrap())));
    runs.push((name, run));
    run
}

fn input<'a>(title: &'a str, run: &'a Run, toml: &'a str) -> ReportInput<'a> {
    ReportInput {
        title,
        scenario: &run.scenario,
        summary: &run.summary,
        rows: &run.rows,
        scenario_toml: toml,
        scans: &[],
    }
}

/// A fresh, empty folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Remove a test's folder, unless `WMR_REPORT_KEEP` is set (to look at the figures).
fn clean_up(dir: &Path) {
    if std::env::var_os("WMR_REPORT_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

const STEMS: [&str; 4] = ["fig5_path", "fig6_errors", "fig7_eso_distance", "torques"];

/// Decode a PNG: (width, height, RGB bytes).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Check the four figures in `dir`.
fn check_figures(dir: &Path, files: &[PathBuf]) {
    for stem in STEMS {
        check_figure(dir, stem, files);
    }
}

/// Check one figure in `dir`: listed in `files`, a non-trivial PNG with ink in the title strip
/// (the embedded font rendered), an SVG with text. Returns the SVG's text.
fn check_figure(dir: &Path, stem: &str, files: &[PathBuf]) -> String {
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    assert!(files.contains(&png) && files.contains(&svg), "{stem} missing from {files:?}");
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 20_000, "{stem}.png is only {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h, rgb) = decode(&png);
    assert!((1000..=1400).contains(&w) && (700..=1300).contains(&h), "{stem}: {w}x{h}");
    // the title is text: dark pixels in the top 40 rows
    let dark = rgb[..(w * 40 * 3) as usize].chunks(3).filter(|p| p.iter().all(|&c| c < 100)).count();
    assert!(dark > 200, "{stem}: no title text drawn ({dark} dark pixels)");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("<text") && text.trim_end().ends_with("</svg>"), "{stem}.svg");
    assert!(!dir.join(format!("{stem}.png.tmp")).exists());
    text
}

fn check_html(html: &str) {
    check_page(html, 4);
}

/// A self-contained page with `figures` inlined PNGs.
fn check_page(html: &str, figures: usize) {
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("http://") && !html.contains("https://"), "the report references the network");
    assert!(!html.contains("<script src"), "no external script (the replay's is inline)");
    assert_eq!(html.matches("data:image/png;base64,").count(), figures);
}

#[test]
fn paper_report_has_every_file_and_metric() {
    let run = shipped("paper");
    let toml = run.scenario.to_toml();
    let dir = temp_dir("paper");
    let files = write_report(&dir, &input("paper", run, &toml)).unwrap();
    assert_eq!(files.len(), 9);
    check_figures(&dir, &files);
    let html_path = dir.join("report.html");
    assert_eq!(files.last(), Some(&html_path));
    let html = std::fs::read_to_string(&html_path).unwrap();
    check_html(&html);
    for name in [
        "rms_e_x",
        "rms_e_y",
        "rms_e_theta",
        "max_e_xy",
        "final_e_x",
        "final_e_y",
        "final_abs_e_theta",
        "min_clearance",
        "collided",
        "avoidance_violated",
        "time_in_detection",
        "jitter",
        "max_abs_tau",
        "effort",
        "eso_rms_error_v",
        "eso_rms_error_omega",
        "eso_rms_error_f_v",
        "eso_rms_error_f_omega",
        "steps",
        "wall_seconds",
    ] {
        assert!(html.contains(&format!("<code>{name}</code>")), "metric {name} missing");
    }
    assert!(html.contains("completed"));
    assert!(html.contains(&html::escape(&run.scenario.description)));
    // the scenario is shown escaped, whole
    assert!(html.contains(&html::escape(&toml)));
    // Table I's numbers are in it
    let fx = html::number(run.summary.final_e_x);
    assert!(fx.starts_with("-0.400") && html.contains(&format!(">{fx}<")), "final e_x of the paper run: {fx}");
    // Fig. 7 shows the thresholds
    let fig7 = std::fs::read_to_string(dir.join("fig7_eso_distance.svg")).unwrap();
    assert!(fig7.contains("d_s = 0.3 m") && fig7.contains("d_d = 0.6 m"));
    assert!(!fig7.contains("no observer"));
    clean_up(&dir);
}

#[test]
fn write_figures_writes_only_figures() {
    let run = shipped("paper");
    let dir = temp_dir("figures-only");
    let files = write_figures(&dir, &input("paper", run, "")).unwrap();
    assert_eq!(files.len(), 8);
    check_figures(&dir, &files);
    assert!(!dir.join("report.html").exists());
    clean_up(&dir);
}

#[test]
fn pd_run_says_no_observer() {
    let run = shipped("paper-pd");
    assert!(run.summary.eso_rms_error_v.is_none());
    let toml = run.scenario.to_toml();
    let dir = temp_dir("paper-pd");
    let files = write_report(&dir, &input("paper-pd", run, &toml)).unwrap();
    check_figures(&dir, &files);
    let fig7 = std::fs::read_to_string(dir.join("fig7_eso_distance.svg")).unwrap();
    assert!(fig7.contains("no observer"));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    check_html(&html);
    assert!(html.contains("none (no observer)"));
    clean_up(&dir);
}

#[test]
fn noisy_run_renders() {
    let run = shipped("table1");
    let toml = run.scenario.to_toml();
    let dir = temp_dir("table1");
    let files = write_report(&dir, &input("table1", run, &toml)).unwrap();
    check_figures(&dir, &files);
    // thinning keeps the SVGs small even with noise
    for stem in STEMS {
        let len = std::fs::metadata(dir.join(format!("{stem}.svg"))).unwrap().len();
        assert!(len < 2_000_000, "{stem}.svg is {len} bytes");
    }
    clean_up(&dir);
}

fn summary_like(s: &Summary) -> Summary {
    s.clone()
}

/// Odd inputs: nothing may panic, every file must be written.
#[test]
fn odd_data_never_panics() {
    let base = shipped("paper");
    let mut cases: Vec<(&str, Scenario, Summary, Vec<Row>)> = Vec::new();
    // no rows at all
    cases.push(("empty", base.scenario.clone(), summary_like(&base.summary), Vec::new()));
    // one row
    cases.push(("one-row", base.scenario.clone(), summary_like(&base.summary), base.rows[..1].to_vec()));
    // NaN everywhere and NaN metrics
    let nan = Row::from_values(&[f64::NAN; 26]);
    let mut s = summary_like(&base.summary);
    s.final_e_x = f64::NAN;
    s.jitter = f64::INFINITY;
    cases.push(("nan", base.scenario.clone(), s, vec![nan; 50]));
    // a diverged run: rows stop early, values blow up, then turn non-finite
    let mut rows: Vec<Row> = base.rows.iter().take(2000).copied().collect();
    for (i, r) in rows.iter_mut().enumerate().skip(1500) {
        let g = 10f64.powi(((i - 1500) / 20) as i32);
        r.x *= g;
        r.tau_r *= g;
        r.eso_f_v *= g;
        r.e_theta = if i % 2 == 0 { 3.1 } else { -3.1 };
    }
    rows.last_mut().unwrap().x = f64::INFINITY;
    let mut s = summary_like(&base.summary);
    s.status = Status::Diverged;
    s.stopped_at = rows.last().map(|r| r.t);
    s.reason = Some("the state became non-finite <x=inf>".into());
    s.final_e_x = f64::NAN;
    cases.push(("diverged", base.scenario.clone(), s, rows));
    // no obstacles: infinite distance and clearance
    let mut free = base.scenario.clone();
    free.obstacles.clear();
    let mut s = summary_like(&base.summary);
    s.min_clearance = None;
    let rows: Vec<Row> =
        base.rows.iter().map(|r| Row { distance: f64::INFINITY, clearance: f64::INFINITY, ..*r }).collect();
    cases.push(("no-obstacles", free, s, rows));
    // a point obstacle and a constant trajectory (zero spans everywhere)
    let text = "name = \"point\"\n[[obstacles]]\nkind = \"circle\"\ncenter = [2.0, 1.0]\nradius = 0.0\n";
    let point = load::from_str(text, "point", &[]).map_err(|e| format!("{:?}", e.diagnostics)).unwrap().scenario;
    let still = vec![Row { t: 0.0, x: 1.0, y: 1.0, x_ref: 1.0, y_ref: 1.0, distance: 2.0, ..Default::default() }; 10];
    cases.push(("still", point, summary_like(&base.summary), still));
    for (name, scenario, summary, rows) in &cases {
        let dir = temp_dir(&format!("odd-{name}"));
        let toml = "name = \"odd <&>\"\n";
        let inp = ReportInput { title: name, scenario, summary, rows, scenario_toml: toml, scans: &[] };
        let files = write_report(&dir, &inp).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(files.len(), 9, "{name}");
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 0, "{name}: {} empty", f.display());
        }
        let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
        check_html(&html);
        assert!(html.contains("name = &quot;odd &lt;&amp;&gt;&quot;"), "{name}: TOML not escaped");
        if *name == "diverged" {
            assert!(html.contains("diverged") && html.contains("&lt;x=inf&gt;"));
            assert!(html.contains("NaN (not finite)"));
        }
        if *name == "no-obstacles" {
            let fig7 = std::fs::read_to_string(dir.join("fig7_eso_distance.svg")).unwrap();
            assert!(fig7.contains("no obstacles"));
        }
        clean_up(&dir);
    }
}

#[test]
fn errors_name_the_file() {
    let run = shipped("paper");
    let dir = temp_dir("errors");
    let blocker = dir.join("not-a-dir");
    std::fs::write(&blocker, b"x").unwrap();
    let err = write_report(&blocker, &input("paper", run, "")).unwrap_err();
    assert!(err.to_string().contains("not-a-dir"), "{err}");
    let err = write_compare_report(&dir, "t", "", &[dir.join("missing.png")]).unwrap_err();
    assert!(matches!(err, ReportError::Read { .. }) && err.to_string().contains("missing.png"), "{err}");
    clean_up(&dir);
}

#[test]
fn compare_figures_and_page() {
    let eso = shipped("paper");
    let pd = shipped("paper-pd");
    let runs = [
        CompareRun { label: "pd", scenario: &pd.scenario, rows: &pd.rows, summary: &pd.summary },
        CompareRun { label: "eso", scenario: &eso.scenario, rows: &eso.rows, summary: &eso.summary },
    ];
    let dir = temp_dir("compare");
    let figs = write_compare_figures(&dir, "paper", &runs).unwrap();
    assert_eq!(figs.len(), 6);
    for stem in ["paper_path", "paper_error_norm", "paper_torques"] {
        let png = dir.join(format!("{stem}.png"));
        assert!(figs.contains(&png));
        assert!(std::fs::metadata(&png).unwrap().len() > 20_000);
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("pd") && svg.contains("eso"));
    }
    // no runs at all still draws
    let empty = write_compare_figures(&dir, "none/at all", &[]).unwrap();
    assert!(empty.iter().all(|p| p.parent() == Some(dir.as_path())));
    let md = "# wmr compare: table1\n\nTable I of the paper, `final` means.\n\n| law | final_e_x (m) | max \\|tau\\| |\n|---|---:|---|\n| pd | -0.4 | 12.5 |\n| eso | -0.4 | 0.3 |\n";
    let page = write_compare_report(&dir, "wmr compare: table1", md, &figs).unwrap();
    assert_eq!(page, dir.join("compare.html"));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://"));
    assert_eq!(html.matches("data:image/png;base64,").count(), 3);
    assert!(html.contains("<th>final_e_x (m)</th>") && html.contains("<td class=\"num\">12.5</td>"));
    assert!(html.contains("<th>max |tau|</th>"), "escaped bars stay in their cell");
    assert!(html.contains("<code>final</code>"));
    assert_eq!(html.matches("wmr compare: table1</h").count(), 1, "title shown once");
    clean_up(&dir);
}

#[test]
fn numbers_for_tables() {
    assert_eq!(html::number(-0.39995), "-0.4000");
    assert_eq!(html::number(1.23456), "1.235");
    assert_eq!(html::number(0.0), "0");
    assert_eq!(html::number(1.5e-7), "1.500e-7");
    assert_eq!(html::number(f64::NAN), "NaN");
    assert_eq!(html::escape("<a href='x'>&\"</a>"), "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;");
}

/// A small sweep: the paper's world for 5 s under the paper's and the enhanced law, a mass
/// that is sometimes negative (invalid episodes), a grid, a choice of booleans, random
/// obstacles near the start (collisions).
const SWEEP: &str = r#"
base = "paper"
episodes = 16
seed = 7
laws = ["paper", "enhanced"]

[set]
"simulation.duration" = 5.0
"avoidance.safe_distance" = 0.01
"avoidance.detection_distance" = 0.02

[[vary]]
key = "robot.mass"
dist = "uniform"
low = -3.0
high = 14.0

[[vary]]
key = "observer.beta01"
dist = "grid"
values = [40.0, 60.0]

[[vary]]
key = "simulation.fail_on_avoidance_violation"
dist = "choice"
values = [true, false]

[random_obstacles]
count = 4
region = [[1.2, 1.4], [2.2, 2.6]]
radius = [0.05, 0.15]
"#;

/// The header, records, laws and aggregates of [`SWEEP`], run once.
struct Swept {
    header: Vec<String>,
    records: Vec<wmr_sweep::Record>,
    laws: Vec<String>,
    aggregates: Vec<wmr_sweep::aggregate::LawAggregate>,
}

fn swept() -> &'static Swept {
    static SWEPT: OnceLock<Swept> = OnceLock::new();
    SWEPT.get_or_init(|| {
        let plan = wmr_sweep::Plan {
            spec: wmr_sweep::SweepSpec::parse(SWEEP).unwrap(),
            base_text: wmr_scenario::shipped::find("paper").unwrap().text.into(),
            base_origin: "paper".into(),
            laws: vec!["paper".into(), "enhanced".into()],
            law_fn: &|s, n| wmr_scenario::laws::apply_law(s, n),
            shard: None,
        };
        let records = plan.run(&Default::default(), None, &|| {}).unwrap();
        let header = plan.header();
        let aggregates = wmr_sweep::aggregate::aggregate(&header, &records, &plan.laws);
        Swept { header, records, laws: plan.laws.clone(), aggregates }
    })
}

const SWEEP_STEMS: [&str; 5] =
    ["sweep_final_error_hist", "sweep_clearance_hist", "sweep_scatter_0", "sweep_scatter_1", "sweep_scatter_2"];

#[test]
fn sweep_report_has_every_figure_and_the_aggregate() {
    let s = swept();
    let col = |name: &str| s.header.iter().position(|h| h == name).unwrap();
    let invalid = s.records.iter().filter(|r| r.fields[col("status")] == "invalid").count();
    let collisions: usize = s.aggregates.iter().map(|a| a.collisions).sum();
    assert!(collisions > 0, "the sweep has some collisions");
    assert!(invalid > 0 && invalid < s.records.len(), "the sweep has some invalid episodes: {invalid}");
    let dir = temp_dir("sweep");
    let files = write_sweep_report(&dir, "wmr sweep: test <&>", &s.header, &s.records, &s.laws, &s.aggregates).unwrap();
    assert_eq!(files.len(), 2 * SWEEP_STEMS.len() + 1);
    assert_eq!(files.last(), Some(&dir.join("report.html")));
    for stem in SWEEP_STEMS {
        let svg = check_figure(&dir, stem, &files);
        assert!(svg.contains("paper (") && svg.contains("enhanced ("), "{stem}: a legend entry per law");
        assert!(svg.contains(&format!("{invalid} invalid episodes excluded")), "{stem}: the invalid note");
    }
    let hist = std::fs::read_to_string(dir.join("sweep_clearance_hist.svg")).unwrap();
    assert!(hist.contains("0 m: collision below"), "the collision line of the clearance histogram");
    let scatter = std::fs::read_to_string(dir.join("sweep_scatter_0.svg")).unwrap();
    assert!(scatter.contains("robot.mass") && scatter.contains(&format!("collision ({collisions})")));
    // the grid and the booleans are categories
    let grid = std::fs::read_to_string(dir.join("sweep_scatter_1.svg")).unwrap();
    assert!(grid.contains("\n40.0\n") && grid.contains("\n60.0\n"), "grid values as category ticks");
    let choice = std::fs::read_to_string(dir.join("sweep_scatter_2.svg")).unwrap();
    assert!(choice.contains("\ntrue\n") && choice.contains("\nfalse\n"), "booleans as category ticks");

    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    check_page(&html, SWEEP_STEMS.len());
    assert!(html.contains("<h1>wmr sweep: test &lt;&amp;&gt;</h1>"));
    assert!(html.contains("<a href=\"episodes.csv\">episodes.csv</a>"));
    for a in &s.aggregates {
        let row = format!("<tr><td><code>{}</code></td><td class=\"num\">{}</td>", a.law, a.episodes);
        assert!(html.contains(&row), "aggregate row of {}", a.law);
        let rate = format!("{:.1} %", 100.0 * a.success_rate);
        let interval = format!("[{:.1} %, {:.1} %]", 100.0 * a.success_interval[0], 100.0 * a.success_interval[1]);
        assert!(html.contains(&rate) && html.contains(&interval), "{}: {rate} {interval}", a.law);
        for (name, d) in &a.metrics {
            assert!(html.contains(&format!("<code>{name}</code>")), "metric {name}");
            if d.n > 0 {
                assert!(html.contains(&format!(">{}<", html::number(d.p50))), "median of {name}");
            }
        }
    }
    for h in ["p5", "p50", "p95", "95 % interval", "collisions", "violations", "diverged", "stuck", "invalid"] {
        assert!(html.contains(&format!("<th>{h}")), "column {h}");
    }
    // the worst episodes of each law, failures first, without replay commands here
    let worst = wmr_sweep::aggregate::worst(&s.header, &s.records, &s.laws, WORST_PER_LAW);
    let section = &html[html.find("id=\"worst\"").expect("a worst-episodes section")..];
    assert!(!section.contains("<th>replay</th>"));
    for (law, rows) in s.laws.iter().zip(&worst) {
        assert!(!rows.is_empty() && rows.len() <= WORST_PER_LAW);
        assert!(section.contains(&format!("id=\"worst-{law}\"")), "{law}");
        let first = &rows[0];
        let row = format!("<tr><td class=\"num\">{}</td><td", first.episode);
        assert!(section.contains(&row), "{law}: its worst episode {}", first.episode);
    }
    assert!(html.contains("N\u{b2} m\u{b2} s"), "units shown");
    for k in ["robot.mass", "observer.beta01", "simulation.fail_on_avoidance_violation"] {
        assert!(html.contains(&format!("<code>{k}</code>")), "varied key {k} listed");
    }
    for stem in SWEEP_STEMS {
        assert!(html.contains(&format!("<figure id=\"{stem}\">")) && html.contains(&format!("{stem}.svg")));
    }
    clean_up(&dir);
}

/// A good law (1e-4 m) against the paper's (0.5 m): the final error goes on a log axis, and a
/// few far outliers of the clearance cut its linear axis.
#[test]
fn sweep_values_spanning_decades_go_on_a_log_axis() {
    let s = swept();
    let h = &s.header;
    let status = h.iter().position(|c| c == "status").unwrap();
    let outlier = s.records.iter().position(|r| r.fields[status] != "invalid").unwrap();
    let records: Vec<_> = s
        .records
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let e = if r.law_index == 0 { 0.5 + 0.01 * (i % 7) as f64 } else { 1e-4 * (1.0 + (i % 5) as f64) };
            let c = if i == outlier { -40.0 } else { 0.1 + 0.002 * (i % 11) as f64 };
            edited(r, h, &[("final_e_xy", &e.to_string()), ("min_clearance", &c.to_string())])
        })
        .collect();
    let dir = temp_dir("sweep-decades");
    let aggs = wmr_sweep::aggregate::aggregate(h, &records, &s.laws);
    let files = write_sweep_report(&dir, "decades", h, &records, &s.laws, &aggs).unwrap();
    let hist = check_figure(&dir, "sweep_final_error_hist", &files);
    assert!(hist.contains("log x axis: values span 3.") && hist.contains("\n0.001\n"), "log axis, ticks on decades");
    let scatter = check_figure(&dir, "sweep_scatter_0", &files);
    assert!(scatter.contains("log y axis"));
    let clearance = check_figure(&dir, "sweep_clearance_hist", &files);
    assert!(clearance.contains("x axis cut to") && clearance.contains("counted in the end bins"));
    clean_up(&dir);
}

/// A record of the test sweep with some fields replaced.
fn edited(r: &wmr_sweep::Record, header: &[String], set: &[(&str, &str)]) -> wmr_sweep::Record {
    let mut r = r.clone();
    for (name, v) in set {
        if let Some(i) = header.iter().position(|h| h == name) {
            r.fields[i] = v.to_string();
        }
    }
    r
}

/// Odd sweeps: nothing may panic, every file must be written.
#[test]
fn sweep_odd_data_never_panics() {
    let s = swept();
    let h = &s.header;
    let all_invalid: Vec<_> = s.records.iter().map(|r| edited(r, h, &[("status", "invalid")])).collect();
    let one_law: Vec<_> = s.records.iter().filter(|r| r.law_index == 0).cloned().collect();
    let nan: Vec<_> = s
        .records
        .iter()
        .map(|r| edited(r, h, &[("final_e_xy", "NaN"), ("min_clearance", ""), ("robot.mass", "inf")]))
        .collect();
    let mut strange = s.records.clone();
    strange[0].law_index = 7; // a law not in the list: added by name
    strange[0] = edited(&strange[0], h, &[("law", "other")]);
    strange[1].fields.truncate(3); // a short record
    strange[2] = edited(&strange[2], h, &[("final_e_xy", "0"), ("status", "diverged")]);
    let same: Vec<_> =
        s.records.iter().map(|r| edited(r, h, &[("final_e_xy", "0.25"), ("min_clearance", "-0.1")])).collect();
    let no_keys: Vec<String> = ["episode", "law", "status", "final_e_xy"].iter().map(|x| x.to_string()).collect();
    let laws = &s.laws;
    let one = &s.laws[..1];
    type Case<'a> = (&'a str, &'a [String], &'a [wmr_sweep::Record], &'a [String], usize);
    let cases: [Case; 7] = [
        ("none", h, &[], laws, 3),
        ("all-invalid", h, &all_invalid, laws, 3),
        ("one-law", h, &one_law, one, 3),
        ("nan", h, &nan, laws, 3),
        ("strange", h, &strange, laws, 3),
        ("same", h, &same, laws, 3),
        ("no-keys", &no_keys, &s.records, &[], 0),
    ];
    for (name, header, records, laws, keys) in cases {
        let dir = temp_dir(&format!("sweep-odd-{name}"));
        let aggs = wmr_sweep::aggregate::aggregate(header, records, laws);
        let files =
            write_sweep_report(&dir, name, header, records, laws, &aggs).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(files.len(), 2 * (2 + keys) + 1, "{name}: {files:?}");
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 0, "{name}: {} empty", f.display());
        }
        let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
        check_page(&html, 2 + keys);
        let hist = std::fs::read_to_string(dir.join("sweep_final_error_hist.svg")).unwrap();
        match name {
            "none" => assert!(hist.contains("no episodes")),
            "all-invalid" => assert!(hist.contains("no finite values") && hist.contains("invalid episodes excluded")),
            "nan" => assert!(hist.contains("no finite values")),
            "strange" => assert!(hist.contains("other (n = 1")),
            _ => {}
        }
        clean_up(&dir);
    }
}

#[test]
fn convergence_figure() {
    // a tuning run: costs from 50 down to 0.02, one collision penalty of 1e4
    let mut history: Vec<(f64, f64, f64)> = Vec::new();
    let mut best = f64::INFINITY;
    for n in 1..=60 {
        let cost = if n == 17 { 1e4 } else { 0.02 + 50.0 / (n as f64).powi(2) * (1.0 + 0.5 * (n as f64).sin()) };
        best = best.min(cost);
        history.push((n as f64, cost, best));
    }
    history.swap(3, 40); // in any order
    let dir = temp_dir("convergence");
    let files = write_convergence(&dir, &history).unwrap();
    assert_eq!(files, vec![dir.join("convergence.png"), dir.join("convergence.svg")]);
    let svg = check_figure(&dir, "convergence", &files);
    assert!(svg.contains("log y axis") && svg.contains("best so far") && svg.contains("60 evaluations"));
    type History = Vec<(f64, f64, f64)>;
    let odd: [(&str, History); 5] = [
        ("empty", vec![]),
        ("one", vec![(1.0, 3.0, 3.0)]),
        ("nan", vec![(1.0, f64::NAN, f64::NAN), (f64::NAN, 2.0, 2.0), (3.0, f64::INFINITY, 1.0)]),
        ("negative", vec![(1.0, -5.0, -5.0), (2.0, 3.0, -5.0), (3.0, -1e9, -1e9)]),
        ("flat", vec![(1.0, 0.0, 0.0), (2.0, 0.0, 0.0)]),
    ];
    for (name, h) in odd {
        let dir = dir.join(name);
        let files = write_convergence(&dir, &h).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (w, _, _) = decode(&files[0]);
        assert_eq!(w, 1200, "{name}");
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(svg.contains("Tuning convergence") && svg.trim_end().ends_with("</svg>"), "{name}");
        if name == "empty" {
            assert!(svg.contains("no evaluations"));
        }
    }
    clean_up(&dir);
}

/// The paper's run drawn over another world: `n` circles of radius `radius` on a square grid
/// of `spacing` m from `corner`, each with its own `d_s`, `d_d`.
fn over_grid(n: usize, corner: [f64; 2], spacing: f64, radius: f64, d: (f64, f64)) -> Run {
    let run = shipped("paper");
    let side = (n as f64).sqrt().ceil() as usize;
    let mut scenario = run.scenario.clone();
    scenario.obstacles = (0..n)
        .map(|k| wmr_scenario::scenario::ObstacleCfg::Circle {
            name: Some(format!("grid {k}")),
            center: [corner[0] + spacing * (k % side) as f64, corner[1] + spacing * (k / side) as f64],
            radius,
            velocity: None,
            turn_back_every: None,
            safe_distance: Some(d.0),
            detection_distance: Some(d.1),
        })
        .collect();
    Run { scenario, summary: run.summary.clone(), rows: run.rows.clone() }
}

#[test]
fn big_worlds_frame_the_path_and_stay_small() {
    // 10,000 circles over 400 m x 400 m: the figures follow the path, not the world
    let big = over_grid(10_000, [-200.0, -200.0], 4.0, 0.2, (0.3, 0.6));
    let toml = big.scenario.to_toml();
    let dir = temp_dir("big-world");
    let files = write_report(&dir, &input("big", &big, &toml)).unwrap();
    let svg = check_figure(&dir, "fig5_path", &files);
    let size = |f: &str| std::fs::metadata(dir.join(f)).unwrap().len();
    assert!(size("fig5_path.svg") < 2_000_000, "fig5_path.svg: {} bytes", size("fig5_path.svg"));
    // the paper's path and reference span about 9 m x 8.5 m; with the margins (0.45 m, then
    // 15 % of the box's side) the frame is about 13 m high and, at the plot's aspect, 18 m
    // wide: some 230 m², about 14 points of the 4 m grid, not 10,000
    let shown: usize = svg
        .split(" of 10000 obstacles in view")
        .next()
        .and_then(|t| t.rsplit(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .expect("the title says how many obstacles are in view");
    assert!((10..=25).contains(&shown), "{shown} obstacles in view");
    assert!(!svg.contains(">grid "), "no names with {shown} obstacles in view");
    for far in [">-100<", ">100<", ">-200<"] {
        assert!(!svg.contains(far), "the axes reach {far}");
    }
    // the page embeds only the obstacles near the path, and a cut of the scenario's text
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    check_page(&html, STEMS.len());
    assert!(html.len() < 1_500_000, "report.html: {} bytes", html.len());
    let data = &html[html.find("id=\"wmr-replay-data\">").unwrap()..];
    let embedded = data[..data.find("</script>").unwrap()].matches("\"kind\":\"circle\"").count();
    assert!(embedded >= shown && embedded < 200, "{embedded} obstacles in the replay");
    assert!(html.contains(&format!("shows the {embedded} of its 10000 obstacles near the path")));
    assert!(html.contains("more lines") && html.contains("the whole file is scenario.toml beside this report"));
    // the compare overlay too
    let run = CompareRun { label: "a", scenario: &big.scenario, rows: &big.rows, summary: &big.summary };
    let files = write_compare_figures(&dir, "big", &[run, CompareRun { label: "b", ..run }]).unwrap();
    let svg = check_figure(&dir, "big_path", &files);
    assert!(size("big_path.svg") < 2_000_000 && svg.contains(&format!("{shown} of 10000 obstacles in view")));
    clean_up(&dir);

    // 10,000 small circles all in view: drawn coarse, the file stays a few MB
    let dense = over_grid(10_000, [1.5, 0.5], 0.075, 0.01, (0.005, 0.01));
    let toml = dense.scenario.to_toml();
    let dir = temp_dir("dense-world");
    let files = write_figures(&dir, &input("dense", &dense, &toml)).unwrap();
    let size = |f: &str| std::fs::metadata(dir.join(f)).unwrap().len();
    let svg = check_figure(&dir, "fig5_path", &files);
    assert!(!svg.contains("obstacles in view"), "the world fits: all of it is shown");
    assert!(svg.matches("<polygon").count() >= 3 * 10_000, "three layers per obstacle");
    assert!(size("fig5_path.svg") < 4_000_000, "fig5_path.svg: {} bytes", size("fig5_path.svg"));
    clean_up(&dir);
}
