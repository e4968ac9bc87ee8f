//! Tests of the figures and reports on real runs and on odd data.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use wmr_sim::{load, Decimator, Row, Scenario, Status, Summary};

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
    ReportInput { title, scenario: &run.scenario, summary: &run.summary, rows: &run.rows, scenario_toml: toml }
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

/// Check the four figures in `dir`: non-trivial PNGs with ink in the title strip (the
/// embedded font rendered), SVGs with text.
fn check_figures(dir: &Path, files: &[PathBuf]) {
    for stem in STEMS {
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
        assert!(
            text.starts_with("<svg") && text.contains("<text") && text.trim_end().ends_with("</svg>"),
            "{stem}.svg"
        );
        assert!(!dir.join(format!("{stem}.png.tmp")).exists());
    }
}

fn check_html(html: &str) {
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("http://") && !html.contains("https://"), "the report references the network");
    assert!(!html.contains("<script"), "no script needed");
    assert_eq!(html.matches("data:image/png;base64,").count(), 4);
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
        let inp = ReportInput { title: name, scenario, summary, rows, scenario_toml: toml };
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
