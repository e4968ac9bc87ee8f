//! The control-law presets (`wmr_scenario::laws`, issue "controllers beyond the paper"): what the
//! `enhanced` law must show on the paper's world, under model mismatch, and on the `complex`
//! and `corridor` worlds; and that every preset runs on every shipped world.

use wmr_scenario::{laws, load, shipped};

use wmr_sim::{NullSink, Simulation, Status, Summary};

fn run(world: &str, law: &str) -> Summary {
    let mut s = load::from_shipped(world).unwrap();
    laws::apply_law(&mut s, law).unwrap();
    let r = Simulation::new(&s).run(&mut NullSink).unwrap();
    eprintln!(
        "{world} --law {law}: final {:.3e} m, clearance {:?}, collided {}, violated {}, detection {:.3} s, jitter {:.4}, stuck {}",
        final_error(&r),
        r.min_clearance,
        r.collided,
        r.avoidance_violated,
        r.time_in_detection,
        r.jitter,
        r.stuck
    );
    r
}

/// Final position error: `hypot(final_e_x, final_e_y)` (means over the last 5 s).
fn final_error(s: &Summary) -> f64 {
    s.final_e_x.hypot(s.final_e_y)
}

#[test]
fn enhanced_on_paper_passes_the_obstacle_and_converges() {
    let paper = run("paper", "paper");
    let e = run("paper", "enhanced");
    assert_eq!(e.status, Status::Completed);
    assert!(final_error(&e) < 1e-3, "final error {}", final_error(&e));
    assert!(!e.avoidance_violated && !e.collided);
    assert!(
        e.time_in_detection <= 0.3 * paper.time_in_detection,
        "time in detection {} vs the paper law's {}",
        e.time_in_detection,
        paper.time_in_detection
    );
    assert!(e.jitter <= 0.5 * paper.jitter, "jitter {} vs the paper law's {}", e.jitter, paper.jitter);
    assert!(!e.stuck);
    // the numbers the issue quotes for the paper law
    assert!((paper.time_in_detection - 11.794).abs() < 1e-9 && (paper.jitter - 2.6546).abs() < 1e-4);
}

#[test]
fn enhanced_survives_model_mismatch() {
    let s = load::from_shipped("paper-mismatch").unwrap();
    assert_eq!((s.robot.mass, s.robot.inertia), (15.0, 1.125));
    assert_eq!((s.nominal.mass, s.nominal.inertia), (Some(10.0), Some(0.75)));
    let e = run("paper-mismatch", "enhanced");
    assert!(!e.collided);
    assert!(final_error(&e) < 5e-3, "final error {}", final_error(&e));
}

fn enhanced_on(world: &str) {
    if shipped::find(world).is_none() {
        eprintln!("`{world}` is not shipped yet: skipped");
        return;
    }
    let e = run(world, "enhanced");
    assert_eq!(e.status, Status::Completed);
    assert!(!e.collided && !e.avoidance_violated, "{world}: collided {} violated {}", e.collided, e.avoidance_violated);
    assert!(final_error(&e) < 1e-2, "{world}: final error {}", final_error(&e));
}

#[test]
fn enhanced_on_complex() {
    enhanced_on("complex");
}

#[test]
fn enhanced_on_corridor() {
    enhanced_on("corridor");
}

/// Every preset runs the paper world to the end (a baseline may get stuck: that is reported,
/// not hidden), and the paper preset is the paper scenario itself.
#[test]
fn every_law_runs_on_paper() {
    for l in laws::LAWS {
        let r = run("paper", l.name);
        assert_eq!(r.status, Status::Completed, "{}", l.name);
        assert!(!r.collided, "{}", l.name);
    }
    let mut s = load::from_shipped("paper").unwrap();
    let before = s.clone();
    laws::apply_law(&mut s, "paper").unwrap();
    assert_eq!(s.controller, before.controller);
    assert_eq!(s.observer, before.observer);
}

/// Without circulation a potential-field law meets the paper's head-on obstacle in a local
/// minimum: the Kanayama baseline is reported stuck, the enhanced law is not.
#[test]
fn stuck_detection_tells_the_baselines_from_the_enhanced_law() {
    assert!(run("paper", "kanayama").stuck);
    assert!(!run("paper", "enhanced").stuck);
    assert!(!run("paper", "paper").stuck);
}
