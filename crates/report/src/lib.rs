//! # wmr-report: figures and the report of a run
//!
//! Draws the paper's figures (Fig. 5 path, Fig. 6 tracking errors, Fig. 7 observer errors and
//! obstacle distance) and the wheel torques as PNG and SVG, and writes a self-contained
//! `report.html` (images inlined, no network) with the summary metrics and the resolved
//! scenario. `wmr compare` gets overlaid figures of several runs and a `compare.html`.
//!
//! Text is drawn with DejaVu Sans embedded in the binary ([`register_fonts`]); plotters is
//! built without its font-kit backend, so nothing depends on the machine's fonts or links
//! fontconfig. Every file is rendered in memory and written atomically
//! ([`wmr_sim::output::write_atomic`]). Odd data (NaN, no rows, a run that diverged early,
//! no obstacles, infinite distances) gives figures that say so, never a panic.
//!
//! File names are fixed: `fig5_path`, `fig6_errors`, `fig7_eso_distance`, `torques`, each as
//! `.png` and `.svg`, and `report.html`.
//!
//! A sweep ([`write_sweep_report`]) gets `sweep_final_error_hist`, `sweep_clearance_hist` and
//! `sweep_scatter_<n>` (one per varied key) and a `report.html` with the aggregate table; a
//! tuning run ([`write_convergence`]) gets `convergence`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use wmr_sim::output::write_atomic;

mod benchmark;
mod figures;
pub mod geometry;
mod html;
mod plot;
pub mod replay;
mod study;
mod sweep;

/// Everything the report of one run shows.
#[derive(Clone, Copy, Debug)]
pub struct ReportInput<'a> {
    /// Title, e.g. the scenario's name `"paper"`.
    pub title: &'a str,
    /// The resolved scenario (obstacles have names and radii; see [`wmr_scenario::Scenario::resolve`]).
    pub scenario: &'a wmr_scenario::Scenario,
    /// The run's summary (SPEC S9).
    pub summary: &'a wmr_sim::Summary,
    /// The decimated trajectory (first and last logged tick included); may be empty.
    pub rows: &'a [wmr_sim::Row],
    /// The resolved scenario as TOML text, shown verbatim in the report.
    pub scenario_toml: &'a str,
    /// Some of the lidar's scans, evenly spread in time (`wmr_sim::ScanKeeper`; empty without
    /// a lidar): Fig. 5 draws the hits of a few, the replay the one at the time shown.
    pub scans: &'a [wmr_sim::KeptScan],
}

/// One run of `wmr compare`.
#[derive(Clone, Copy, Debug)]
pub struct CompareRun<'a> {
    /// Legend label, e.g. the law's name.
    pub label: &'a str,
    /// The resolved scenario of the run.
    pub scenario: &'a wmr_scenario::Scenario,
    /// Its decimated trajectory.
    pub rows: &'a [wmr_sim::Row],
    /// Its summary.
    pub summary: &'a wmr_sim::Summary,
}

/// A report file that could not be produced; each variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Writing a file (or creating its folder) failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Reading a figure to inline it failed.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Drawing a figure failed.
    #[error("cannot draw {}: {message}", path.display())]
    Render {
        /// The figure's file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The embedded font could not be loaded (a build problem, never the data's fault).
    #[error("cannot draw {}: the embedded DejaVu Sans font could not be registered", path.display())]
    Font {
        /// The figure that needed it.
        path: PathBuf,
    },
}

/// Register the embedded DejaVu Sans (regular and bold) as plotters' `sans-serif`. Every
/// function of this crate calls it; it runs once. Returns false if the font was rejected.
pub fn register_fonts() -> bool {
    static DONE: OnceLock<bool> = OnceLock::new();
    *DONE.get_or_init(|| {
        use plotters::style::{register_font, FontStyle};
        let regular = register_font(plot::FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok();
        let bold = register_font(plot::FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok();
        regular && bold
    })
}

/// The figures of one run, in the order of the report.
#[derive(Clone, Copy)]
enum Figure<'a> {
    Path(&'a ReportInput<'a>),
    Errors(&'a ReportInput<'a>),
    EsoDistance(&'a ReportInput<'a>),
    Torques(&'a ReportInput<'a>),
    ComparePath(&'a str, &'a [CompareRun<'a>]),
    CompareError(&'a str, &'a [CompareRun<'a>]),
    CompareTorques(&'a str, &'a [CompareRun<'a>]),
    SweepHist(&'a sweep::SweepData, sweep::Hist),
    SweepScatter(&'a sweep::SweepData, usize),
    SweepBenchmark(&'a benchmark::Benchmark, usize),
    Convergence(&'a [(f64, f64, f64)]),
    StudyRates(&'a str, &'a [wmr_sweep::study::Point]),
}

impl Figure<'_> {
    /// Pixel size (PNG) and user units (SVG).
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Path(_) | Figure::ComparePath(..) => (1200, 960),
            Figure::Errors(_) | Figure::CompareTorques(..) => (1200, 900),
            Figure::EsoDistance(_) => (1200, 1200),
            Figure::Torques(_) | Figure::CompareError(..) => (1200, 760),
            Figure::SweepHist(..) | Figure::Convergence(_) => (1200, 760),
            Figure::SweepScatter(..) => (1200, 820),
            Figure::SweepBenchmark(..) => (1500, 760),
            Figure::StudyRates(..) => (1400, 1350),
        }
    }

    /// The file stem.
    fn stem(&self) -> String {
        match self {
            Figure::Path(_) => "fig5_path".into(),
            Figure::Errors(_) => "fig6_errors".into(),
            Figure::EsoDistance(_) => "fig7_eso_distance".into(),
            Figure::Torques(_) => "torques".into(),
            Figure::ComparePath(s, _) => format!("{s}_path"),
            Figure::CompareError(s, _) => format!("{s}_error_norm"),
            Figure::CompareTorques(s, _) => format!("{s}_torques"),
            Figure::SweepHist(_, sweep::Hist::FinalError) => "sweep_final_error_hist".into(),
            Figure::SweepHist(_, sweep::Hist::Clearance) => "sweep_clearance_hist".into(),
            Figure::SweepScatter(_, n) => format!("sweep_scatter_{n}"),
            Figure::SweepBenchmark(_, n) => format!("sweep_benchmark_{n}"),
            Figure::Convergence(_) => "convergence".into(),
            Figure::StudyRates(..) => "study_rates".into(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), plot::PlotError> {
        match *self {
            Figure::Path(i) => figures::fig5(root, i),
            Figure::Errors(i) => figures::fig6(root, i),
            Figure::EsoDistance(i) => figures::fig7(root, i),
            Figure::Torques(i) => figures::torques(root, i),
            Figure::ComparePath(s, r) => figures::compare_path(root, s, r),
            Figure::CompareError(s, r) => figures::compare_error(root, s, r),
            Figure::CompareTorques(s, r) => figures::compare_torques(root, s, r),
            Figure::SweepHist(d, h) => sweep::histogram(root, d, h),
            Figure::SweepScatter(d, k) => sweep::scatter(root, d, k),
            Figure::SweepBenchmark(b, l) => benchmark::figure(root, b, l),
            Figure::Convergence(h) => sweep::convergence(root, h),
            Figure::StudyRates(t, p) => study::rates(root, t, p),
        }
    }
}

/// A figure drawn and written: its PNG bytes (for inlining) and both paths.
struct Rendered {
    png: Vec<u8>,
    png_path: PathBuf,
    svg_path: PathBuf,
}

/// Run `f`, turning a panic inside plotters into an error (a last line of defence: the figure
/// code itself guards against odd data).
fn guarded(path: &Path, f: impl FnOnce() -> Result<(), plot::PlotError>) -> Result<(), ReportError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(ReportError::Render { path: path.to_path_buf(), message: figures::describe(e) }),
        Err(p) => {
            let what = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned());
            Err(ReportError::Render {
                path: path.to_path_buf(),
                message: format!("the plotting library panicked: {}", what.unwrap_or_default()),
            })
        }
    }
}

/// Encode an RGB buffer as PNG.
fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(rgb.len() / 8);
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    write_atomic(path, bytes).map_err(|source| ReportError::Write { path: path.to_path_buf(), source })
}

fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write { path: dir.to_path_buf(), source })
}

/// Draw `fig` as PNG and SVG into `dir`.
fn render(dir: &Path, fig: Figure) -> Result<Rendered, ReportError> {
    let stem = fig.stem();
    let png_path = dir.join(format!("{stem}.png"));
    let svg_path = dir.join(format!("{stem}.svg"));
    if !register_fonts() {
        return Err(ReportError::Font { path: png_path });
    }
    let size = fig.size();
    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    guarded(&png_path, || {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        fig.draw(&root)?;
        root.present()?;
        Ok(())
    })?;
    let png = encode_png(&rgb, size).map_err(|message| ReportError::Render { path: png_path.clone(), message })?;
    write(&png_path, &png)?;
    let mut svg = String::new();
    guarded(&svg_path, || {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        fig.draw(&root)?;
        root.present()?;
        Ok(())
    })?;
    write(&svg_path, svg.as_bytes())?;
    Ok(Rendered { png, png_path, svg_path })
}

fn report_figures<'a>(input: &'a ReportInput<'a>) -> [Figure<'a>; 4] {
    [Figure::Path(input), Figure::Errors(input), Figure::EsoDistance(input), Figure::Torques(input)]
}

/// Captions of the report's figures, in the order of [`report_figures`].
const CAPTIONS: [&str; 4] = [
    "Fig. 5. The path of P0 in the plane against the reference, the obstacles with their avoidance \
     (L < d_s) and detection (L < d_d) regions measured from the surface, and the robot's footprint \
     and heading (nose direction) every few seconds.",
    "Fig. 6. Tracking errors against time: position errors e_x, e_y (m) and the heading error \
     e_theta (rad) against the reference heading.",
    "Fig. 7. Extended state observer estimation errors (estimate minus true value) of the \
     velocities and of the lumped unknown term, and the distance L from P0 to the nearest \
     obstacle surface with d_s and d_d marked.",
    "Wheel torques tau_r and tau_l (N m) as applied.",
];

/// Draw the four figures of a run into `dir` (created if missing), each as PNG and SVG:
/// `fig5_path`, `fig6_errors`, `fig7_eso_distance`, `torques`. Returns the files written.
pub fn write_figures(dir: &Path, input: &ReportInput) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let mut files = Vec::new();
    for fig in report_figures(input) {
        let r = render(dir, fig)?;
        files.extend([r.png_path, r.svg_path]);
    }
    Ok(files)
}

/// Draw the figures and write `report.html` into `dir`: title, description, run status, a
/// table of every summary metric with its unit, the figures inlined as base64 PNG, and the
/// resolved scenario. Returns every file written (the figures, then the report).
pub fn write_report(dir: &Path, input: &ReportInput) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let (mut files, shown) = render_shown(dir, report_figures(input).into_iter().zip(CAPTIONS.map(String::from)))?;
    let path = dir.join("report.html");
    write(&path, html::report(input, &shown).as_bytes())?;
    files.push(path);
    Ok(files)
}

/// Draw each figure into `dir` for a page: the files written (PNG, SVG of each) and the
/// figures as the page shows them, with their captions.
fn render_shown<'a>(
    dir: &Path,
    figs: impl IntoIterator<Item = (Figure<'a>, String)>,
) -> Result<(Vec<PathBuf>, Vec<html::Shown>), ReportError> {
    let mut files = Vec::new();
    let mut shown = Vec::new();
    for (fig, caption) in figs {
        let r = render(dir, fig)?;
        shown.push(html::Shown { id: fig.stem(), caption, png: r.png, svg: file_name(&r.svg_path) });
        files.extend([r.png_path, r.svg_path]);
    }
    Ok((files, shown))
}

/// Draw the figures of a sweep and write its `report.html` into `dir` (created if missing).
///
/// `header` names the fields of every record (as `wmr_sweep::Plan::header` gives them: the
/// varied keys are the columns between `reason` and `obstacles`); `laws` are the laws in table
/// order (a record's `law_index` points into it); `aggregates` are
/// `wmr_sweep::aggregate::aggregate` of the same records. Figures, each as PNG and SVG:
/// `sweep_final_error_hist` and `sweep_clearance_hist` (histograms per law, overlaid), and
/// `sweep_scatter_<n>` for the `n`-th varied key (its value against the final error, coloured
/// by law, collisions ringed). Invalid episodes are left out of the figures and counted in
/// their notes. The page shows `title`, the aggregate table with the 5th, 50th and 95th
/// percentiles of every metric, the figures inlined, and links `episodes.csv` beside it.
/// Returns the files written (the figures, then the page). Odd data (no records, all invalid,
/// NaN) gives figures that say so, never a panic.
pub fn write_sweep_report(
    dir: &Path,
    title: &str,
    header: &[String],
    records: &[wmr_sweep::Record],
    laws: &[String],
    aggregates: &[wmr_sweep::aggregate::LawAggregate],
) -> Result<Vec<PathBuf>, ReportError> {
    write_sweep_report_with(dir, &SweepReport { title, header, records, laws, aggregates, replay: None })
}

/// How many of each law's worst episodes a sweep's report lists.
pub const WORST_PER_LAW: usize = 10;

/// Everything the report of a sweep shows (see [`write_sweep_report`] for the fields).
#[derive(Clone, Copy)]
pub struct SweepReport<'a> {
    /// The page's title.
    pub title: &'a str,
    /// The columns of the records (`wmr_sweep::Plan::header`).
    pub header: &'a [String],
    /// The records, any order.
    pub records: &'a [wmr_sweep::Record],
    /// The laws in table order.
    pub laws: &'a [String],
    /// `wmr_sweep::aggregate::aggregate` of the records.
    pub aggregates: &'a [wmr_sweep::aggregate::LawAggregate],
    /// The command that replays episode `n` under a law, shown beside each of the worst
    /// episodes; `None` lists them without one.
    pub replay: Option<ReplayCommand<'a>>,
}

/// The command that replays episode `n` of a sweep under a law (e.g.
/// `wmr sweep FILE --episode n --law L --out DIR`).
pub type ReplayCommand<'a> = &'a dyn Fn(u64, &str) -> String;

/// [`write_sweep_report`], and the page also lists the [`WORST_PER_LAW`] worst episodes of
/// each law (`wmr_sweep::aggregate::worst`: failures first) with their key numbers and, when
/// `sweep.replay` is given, the command that replays each.
pub fn write_sweep_report_with(dir: &Path, sweep: &SweepReport) -> Result<Vec<PathBuf>, ReportError> {
    let SweepReport { title, header, records, laws, aggregates, replay } = *sweep;
    create_dir(dir)?;
    let data = sweep::SweepData::new(header, records, laws);
    let mut figs = vec![
        (Figure::SweepHist(&data, sweep::Hist::FinalError), html::FINAL_ERROR_CAPTION.to_string()),
        (Figure::SweepHist(&data, sweep::Hist::Clearance), html::CLEARANCE_CAPTION.to_string()),
    ];
    for (k, key) in data.keys.iter().enumerate() {
        figs.push((Figure::SweepScatter(&data, k), html::scatter_caption(k, &key.name)));
    }
    // a sweep with a goal: the navigation benchmark's figures and section
    let bench = benchmark::Benchmark::new(header, records, &data.laws);
    if let Some(b) = &bench {
        for l in 0..b.laws.len() {
            figs.push((Figure::SweepBenchmark(b, l), benchmark::caption(b, l)));
        }
    }
    let (mut files, shown) = render_shown(dir, figs)?;
    let worst = wmr_sweep::aggregate::worst(header, records, &data.laws, WORST_PER_LAW);
    let section = bench.as_ref().map_or(String::new(), |b| {
        let worst = wmr_sweep::aggregate::worst_navigation(header, records, &b.laws, WORST_PER_LAW);
        benchmark::section(b, aggregates, &worst, replay)
    });
    let path = dir.join("report.html");
    let list = html::WorstList { worst: &worst, replay };
    write(&path, html::sweep(title, &data, aggregates, &list, &section, &shown).as_bytes())?;
    files.push(path);
    Ok(files)
}

/// Draw the figure of a density study and write its `report.html` into `dir` (created if
/// missing): `study_rates.png` and `.svg` (a panel per rate of `wmr_sweep::study::RATES`
/// against density, a line per law, the 95 % Wilson interval of every point as an error bar),
/// and a page with the figure, the table of every point, and a link to each density's own
/// sweep report (`<point.folder>/report.html`). Returns the files written.
pub fn write_study_report(
    dir: &Path,
    title: &str,
    points: &[wmr_sweep::study::Point],
) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let caption = "Per law, the rate of each outcome over the valid episodes against the obstacle density, with \
                   the 95 % Wilson score interval of every point as an error bar (the laws are drawn side by side \
                   around each density).";
    let (mut files, shown) = render_shown(dir, [(Figure::StudyRates(title, points), caption.to_string())])?;
    let path = dir.join("report.html");
    write(&path, html::study(title, points, &shown).as_bytes())?;
    files.push(path);
    Ok(files)
}

/// Draw `convergence.png` and `convergence.svg` of a tuning run into `dir` (created if
/// missing): the cost of every evaluation as a dot and the best cost so far as a staircase,
/// against the evaluation number, on a log axis when the costs span two decades or more.
/// `history` holds `(evaluation number, cost, best cost so far)`, in any order; points with
/// non-finite values are left out and counted. Returns the two files.
pub fn write_convergence(dir: &Path, history: &[(f64, f64, f64)]) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let r = render(dir, Figure::Convergence(history))?;
    Ok(vec![r.png_path, r.svg_path])
}

/// Draw the overlays of `wmr compare` for the runs of one scenario (or several) into `dir`:
/// `{stem}_path` (paths over the worlds), `{stem}_error_norm` (position error norm against
/// time) and `{stem}_torques` (one panel per wheel), each as PNG and SVG.
pub fn write_compare_figures(dir: &Path, stem: &str, runs: &[CompareRun]) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let stem = safe_stem(stem);
    let mut files = Vec::new();
    for fig in
        [Figure::ComparePath(&stem, runs), Figure::CompareError(&stem, runs), Figure::CompareTorques(&stem, runs)]
    {
        let r = render(dir, fig)?;
        files.extend([r.png_path, r.svg_path]);
    }
    Ok(files)
}

/// Write `compare.html` into `dir`: `title`, the comparison `table_markdown` (Markdown pipe
/// tables and headings are rendered as HTML) and every PNG among `figures`, inlined (SVGs
/// among them are linked by file name). Returns its path.
pub fn write_compare_report(
    dir: &Path,
    title: &str,
    table_markdown: &str,
    figures: &[PathBuf],
) -> Result<PathBuf, ReportError> {
    create_dir(dir)?;
    let mut shown = Vec::new();
    for f in figures.iter().filter(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))) {
        let png = std::fs::read(f).map_err(|source| ReportError::Read { path: f.clone(), source })?;
        let svg = f.with_extension("svg");
        let svg = figures.contains(&svg).then(|| file_name(&svg));
        let stem = f.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        shown.push(html::Shown { id: stem.clone(), caption: compare_caption(&stem), png, svg: svg.flatten() });
    }
    let path = dir.join("compare.html");
    write(&path, html::compare(title, table_markdown, &shown).as_bytes())?;
    Ok(path)
}

/// The caption of a `wmr compare` figure, from its file stem.
fn compare_caption(stem: &str) -> String {
    let what = [
        ("_path", "paths of the runs over their world"),
        ("_error_norm", "position error norm |e| = hypot(e_x, e_y) against time"),
        ("_torques", "wheel torques of the runs against time"),
    ];
    for (suffix, text) in what {
        if let Some(name) = stem.strip_suffix(suffix) {
            return format!("{name}: {text}.");
        }
    }
    stem.to_string()
}

fn file_name(p: &Path) -> Option<String> {
    p.file_name().map(|n| n.to_string_lossy().into_owned())
}

/// A stem usable as a file name: path separators and control characters replaced.
fn safe_stem(stem: &str) -> String {
    let s: String =
        stem.chars().map(|c| if c == '/' || c == '\\' || c.is_control() || c == ':' { '_' } else { c }).collect();
    if s.is_empty() || s == "." || s == ".." {
        "compare".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests;
