//! What a sweep's generators make of its worlds, without running an episode: how long they take,
//! and the distributions of the cellular worlds' narrowest gap, `t_opt`, fill, smoothing and
//! draws, and of the number of people.
//!
//! ```sh
//! cargo run --release -p wmr-sweep --example worlds -- sweeps/narrow.toml [EPISODES] [--show N]
//! ```
//!
//! `--show N` prints episode `N`'s cellular world as text (`#` a cylinder, `o` its widest way,
//! `*` its shortest way, `S` and `G` the start and the goal). Every world is built as the sweep
//! builds it (`Plan::episode`, scenario loading and validation included), on all cores.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use wmr_sweep::aggregate::percentile;
use wmr_sweep::episode::WorldInfo;
use wmr_sweep::Plan;

fn row(name: &str, unit: &str, mut v: Vec<f64>) {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return;
    }
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let p = |q| percentile(&v, q);
    println!(
        "| {name} ({unit}) | {} | {mean:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
        v.len(),
        v[0],
        p(0.05),
        p(0.25),
        p(0.5),
        p(0.75),
        p(0.95),
        v[v.len() - 1]
    );
}

fn show(info: &WorldInfo) {
    let Some(w) = &info.cellular else {
        println!("no cellular world");
        return;
    };
    let l = &w.layout;
    let cell = |p: [f64; 2]| {
        let c = ((p[0] - l.origin[0]) / wmr_sweep::spec::CELL).round() as usize;
        let r = ((p[1] - l.origin[1]) / wmr_sweep::spec::CELL).round() as usize;
        (c, r)
    };
    let mut grid: Vec<Vec<char>> =
        (0..l.rows).map(|r| (0..l.cols).map(|c| if w.is_occupied(c, r) { '#' } else { '.' }).collect()).collect();
    for p in &w.widest {
        let (c, r) = cell(*p);
        grid[r][c] = 'o';
    }
    for seg in w.shortest.windows(2) {
        for k in 0..=40 {
            let t = k as f64 / 40.0;
            let (c, r) = cell([seg[0][0] + t * (seg[1][0] - seg[0][0]), seg[0][1] + t * (seg[1][1] - seg[0][1])]);
            grid[r][c] = '*';
        }
    }
    let (c, r) = cell(l.start);
    grid[r][c] = 'S';
    let (c, r) = cell(l.goal());
    grid[r][c] = 'G';
    for line in grid.iter().rev() {
        println!("{}", line.iter().collect::<String>());
    }
    println!(
        "fill {:.3}, smoothing {}, {} draw(s), {:.1} % occupied, narrowest gap {:.3} m, shortest way {:.3} m, t_opt {:.3} s",
        w.fill,
        w.smoothing,
        w.tries,
        100.0 * w.occupied_share(),
        w.narrowest_gap,
        w.path_length,
        w.t_opt()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: worlds SWEEP.toml [EPISODES] [--show N]");
        std::process::exit(2);
    };
    let path = Path::new(file);
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{file}: {e}"));
    let law_fn = wmr_scenario::laws::apply_law;
    let dir = path.parent().unwrap_or(Path::new("."));
    let (plan, _) =
        Plan::from_text(&text, file, dir, &[], &law_fn, None).unwrap_or_else(|_| panic!("{file}: bad sweep"));
    let law = plan.laws[0].clone();
    if let Some(i) = args.iter().position(|a| a == "--show") {
        let n: u64 = args.get(i + 1).and_then(|a| a.parse().ok()).expect("--show N");
        match plan.episode(n, &law) {
            Ok((_, info)) => show(&info),
            Err(m) => println!("episode {n}: {m}"),
        }
        return;
    }
    let episodes: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(plan.spec.episodes);
    // the generator alone, then the whole episode (scenario loading and validation too)
    let cellular = plan.spec.random_obstacles.as_ref().and_then(|r| r.cellular()).cloned();
    if let Some(cfg) = &cellular {
        let t0 = Instant::now();
        let n: u32 = (0..episodes)
            .into_par_iter()
            .map(|e| {
                let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(e);
                wmr_sweep::cellular::generate(cfg, [0.0, 0.0], 0.33, &mut r).map_or(0, |w| w.tries)
            })
            .sum();
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "generator alone: {episodes} worlds ({n} draws) in {dt:.2} s on {} threads ({:.2} ms per world)",
            rayon::current_num_threads(),
            1e3 * dt * rayon::current_num_threads() as f64 / episodes as f64
        );
    }
    let t0 = Instant::now();
    let worlds: Vec<Result<WorldInfo, String>> =
        (0..episodes).into_par_iter().map(|e| plan.episode(e, &law).map(|(_, w)| w)).collect();
    let dt = t0.elapsed().as_secs_f64();
    let failed: Vec<(usize, &String)> =
        worlds.iter().enumerate().filter_map(|(i, w)| w.as_ref().err().map(|m| (i, m))).collect();
    println!(
        "{episodes} episodes built (scenario, world, validation) in {dt:.2} s on {} threads; {} could not be built",
        rayon::current_num_threads(),
        failed.len()
    );
    for (i, m) in failed.iter().take(5) {
        println!("  episode {i}: {m}");
    }
    let ok: Vec<&WorldInfo> = worlds.iter().filter_map(|w| w.as_ref().ok()).collect();
    println!("\n| quantity | n | mean | min | p5 | p25 | median | p75 | p95 | max |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cw: Vec<&wmr_sweep::cellular::World> = ok.iter().filter_map(|w| w.cellular.as_ref()).collect();
    row("narrowest gap", "m", cw.iter().map(|w| w.narrowest_gap).collect());
    row("shortest way", "m", cw.iter().map(|w| w.path_length).collect());
    row("t_opt", "s", cw.iter().map(|w| w.t_opt()).collect());
    row("fill", "", cw.iter().map(|w| w.fill).collect());
    row("occupied after smoothing", "share", cw.iter().map(|w| w.occupied_share()).collect());
    row("smoothing", "iterations", cw.iter().map(|w| w.smoothing as f64).collect());
    row("draws", "per kept world", cw.iter().map(|w| w.tries as f64).collect());
    row("obstacles", "", ok.iter().map(|w| w.drawn as f64).collect());
    row("people", "", ok.iter().filter_map(|w| w.people.map(|p| p as f64)).collect());
    if !cw.is_empty() {
        let (lo, hi) = cw.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), w| (a.min(w.fill), b.max(w.fill)));
        if hi > lo {
            println!("\nby fill (quarters of [{lo:.3}, {hi:.3}]):\n\n| fill | worlds | mean narrowest gap (m) | median gap (m) | mean t_opt (s) | mean draws |\n|---|---:|---:|---:|---:|---:|");
            for q in 0..4 {
                let (a, b) = (lo + (hi - lo) * q as f64 / 4.0, lo + (hi - lo) * (q + 1) as f64 / 4.0);
                let mut sel: Vec<&&wmr_sweep::cellular::World> =
                    cw.iter().filter(|w| w.fill >= a && (w.fill < b || (q == 3 && w.fill <= b))).collect();
                sel.sort_by(|x, y| x.narrowest_gap.total_cmp(&y.narrowest_gap));
                let n = sel.len().max(1) as f64;
                let gaps: Vec<f64> = sel.iter().map(|w| w.narrowest_gap).collect();
                println!(
                    "| [{a:.3}, {b:.3}{} | {} | {:.3} | {:.3} | {:.2} | {:.2} |",
                    if q == 3 { "]" } else { ")" },
                    sel.len(),
                    gaps.iter().sum::<f64>() / n,
                    percentile(&gaps, 0.5),
                    sel.iter().map(|w| w.t_opt()).sum::<f64>() / n,
                    sel.iter().map(|w| w.tries as f64).sum::<f64>() / n
                );
            }
        }
    }
}

use rand::SeedableRng;
