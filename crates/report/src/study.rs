//! The figure of a density study: one panel per rate (success, collision, avoidance
//! violation, divergence, stuck) against density, a line per law, the 95 % Wilson score
//! interval of every point as an error bar.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use wmr_sweep::study::{Point, RATES};

use crate::figures::{nice_ceil, num, TITLE};
use crate::plot::{colour, figure_title, line, message_panel, padded, panel, text, Axes, Drawn};

/// The laws of a study's points, in the order they first appear (colours follow it).
pub(crate) fn laws(points: &[Point]) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for p in points {
        if !out.contains(&p.law.as_str()) {
            out.push(&p.law);
        }
    }
    out
}

/// Colour of the `i`-th law.
fn law_colour(i: usize) -> RGBColor {
    colour::SERIES[i % colour::SERIES.len()]
}

/// A panel's title for a rate.
fn panel_title(rate: &str) -> &'static str {
    match rate {
        "success" => "success",
        "collided" => "collision (the footprint hit an obstacle)",
        "violated" => "avoidance violation (L \u{2264} d_s)",
        "diverged" => "divergence",
        _ => "stuck (no progress along the reference)",
    }
}

/// The y range of a rate's panel, in %: from 0 (success: from a round number below its
/// lowest interval) to a round number above the highest interval bound, at least 1 %.
fn rate_range(rate: &str, points: &[Point]) -> (f64, f64) {
    let (lo, hi) = points
        .iter()
        .filter_map(|p| p.rate(rate))
        .fold((100.0f64, 0.0f64), |(lo, hi), r| (lo.min(100.0 * r.interval[0]), hi.max(100.0 * r.interval[1])));
    if rate == "success" {
        let floor = ((lo - 5.0) / 10.0).floor() * 10.0;
        (floor.clamp(0.0, 90.0), 100.5)
    } else {
        (0.0, nice_ceil((1.1 * hi).max(1.0)).min(100.5))
    }
}

/// The study's figure: five panels and a legend.
pub(crate) fn rates<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, points: &[Point]) -> Drawn {
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(TITLE);
    let laws = laws(points);
    let mut densities: Vec<f64> = points.iter().map(|p| p.density).filter(|d| d.is_finite()).collect();
    densities.sort_by(f64::total_cmp);
    densities.dedup();
    let per = points.iter().map(|p| p.valid).max().unwrap_or(0);
    figure_title(
        &top,
        &format!("Rates against obstacle density ({title})"),
        &format!(
            "{} law(s) at {} densit{}; up to {per} valid episodes per point; error bars: 95 % Wilson score intervals",
            laws.len(),
            densities.len(),
            if densities.len() == 1 { "y" } else { "ies" }
        ),
    )?;
    let cells = body.split_evenly((3, 2));
    if points.is_empty() || densities.is_empty() {
        return message_panel(&body, "", "no points: the study ran no density");
    }
    let (d0, d1) = (densities[0], densities[densities.len() - 1]);
    let x = if d1 > d0 { padded(Some((d0, d1)), 0.08) } else { (d0 - 0.05 * d0.max(0.1), d1 + 0.05 * d1.max(0.1)) };
    let span = x.1 - x.0;
    for ((name, _), cell) in RATES.iter().zip(&cells) {
        let y = rate_range(name, points);
        let ax = Axes {
            title: panel_title(name),
            x_label: "density (obstacles/m\u{b2})",
            y_label: "rate (%)",
            x,
            y,
            legend: &[],
        };
        let mut c = panel(cell, &ax)?;
        let r = (x, y);
        for (li, law) in laws.iter().enumerate() {
            // laws side by side around each density, so that their bars do not hide each other
            let dx = (li as f64 - 0.5 * (laws.len() as f64 - 1.0)) * 0.012 * span;
            let col = law_colour(li);
            let mut pts: Vec<(f64, f64, [f64; 2])> = points
                .iter()
                .filter(|p| p.law == *law && p.valid > 0)
                .filter_map(|p| p.rate(name).map(|q| (p.density + dx, 100.0 * q.rate, q.interval.map(|v| 100.0 * v))))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let bar = col.stroke_width(2);
            for &(px, _, [lo, hi]) in &pts {
                let (lo, hi) = (lo.clamp(y.0, y.1), hi.clamp(y.0, y.1));
                c.draw_series(std::iter::once(PathElement::new(vec![(px, lo), (px, hi)], bar)))?;
                for v in [lo, hi] {
                    c.draw_series(std::iter::once(
                        EmptyElement::at((px, v)) + PathElement::new(vec![(-5, 0), (5, 0)], bar),
                    ))?;
                }
            }
            let curve: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            line(&mut c, &curve, col.stroke_width(2), None, r)?;
            let dots = curve.iter().filter(|p| p.1 >= y.0 && p.1 <= y.1).map(|p| Circle::new(*p, 5, col.filled()));
            c.draw_series(dots)?;
        }
    }
    // the sixth cell: which colour is which law
    let legend = &cells[5];
    let row = 34;
    legend.draw(&Text::new("laws", (40, 40), text(20, &colour::INK, HPos::Left, VPos::Center)))?;
    for (li, law) in laws.iter().enumerate() {
        let y = 40 + row * (li as i32 + 1);
        let col = law_colour(li);
        legend.draw(&PathElement::new(vec![(40, y), (80, y)], col.stroke_width(3)))?;
        legend.draw(&Circle::new((60, y), 5, col.filled()))?;
        legend.draw(&Text::new(law.to_string(), (96, y), text(18, &colour::INK, HPos::Left, VPos::Center)))?;
    }
    let y = 40 + row * (laws.len() as i32 + 1) + 12;
    let note = format!("densities: {}", densities.iter().map(|d| num(*d)).collect::<Vec<_>>().join(", "));
    legend.draw(&Text::new(note, (40, y), text(16, &colour::GREY, HPos::Left, VPos::Center)))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_the_intervals() {
        let spec = wmr_sweep::SweepSpec::parse(
            "base='paper'\nepisodes=1\n[random_obstacles]\ndensity=0.1\nregion=[[0.0, 0.0], [10.0, 10.0]]\nradius=[0.1, 0.2]\n",
        )
        .unwrap();
        let agg = |k: usize, c: usize| wmr_sweep::aggregate::LawAggregate {
            law: "a".into(),
            episodes: 100,
            invalid: 0,
            diverged: 0,
            collisions: c,
            avoidance_violations: 0,
            stuck: 0,
            successes: k,
            success_rate: k as f64 / 100.0,
            success_interval: wmr_sweep::aggregate::wilson(k, 100),
            metrics: Default::default(),
            navigation: None,
            contacts: None,
        };
        let p = wmr_sweep::study::points(&spec, "d", &[agg(97, 3)]);
        let (lo, hi) = rate_range("success", &p);
        // 97 of 100: the interval starts at 91.5 %, so the axis starts at 80 %
        assert_eq!((lo, hi), (80.0, 100.5));
        let (lo, hi) = rate_range("collided", &p);
        // 3 of 100: the interval ends at 8.5 %, 1.1 times that is 9.4 %: the axis ends at 10 %
        assert_eq!((lo, hi), (0.0, 10.0));
        // nothing at all still shows a range
        let (_, hi) = rate_range("diverged", &p);
        assert_eq!(hi, 5.0, "0 of 100: the interval ends at 3.7 %");
        assert_eq!(laws(&p), vec!["a"]);
    }
}
