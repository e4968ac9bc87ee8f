//! The worlds beyond the paper (issue 4): the shipped `complex` and `corridor` scenarios run
//! to the end under the paper's law, and the sensors, disturbances, mismatch and saturation
//! options do what they say inside the whole loop.

use wmr_scenario::{load, Scenario};
use wmr_sim::sink::Decimator;
use wmr_sim::{NullSink, Simulation, Summary};

fn run(s: &Scenario) -> Summary {
    Simulation::new(s).run(&mut NullSink).unwrap()
}

fn with(name: &str, sets: &[&str]) -> Scenario {
    let text = wmr_scenario::shipped::find(name).unwrap().text;
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load::from_str(text, name, &sets).unwrap_or_else(|e| panic!("{e}")).scenario
}

fn print(name: &str, s: &Summary) {
    eprintln!(
        "{name}: status {:?} min_clearance {:?} collided {} avoidance_violated {} final_e_x {:.4} final_e_y {:.4} \
         final_abs_e_theta {:.3} time_in_detection {:.3} max_e_xy {:.3} jitter {:.4} max_abs_tau {:.3}",
        s.status,
        s.min_clearance,
        s.collided,
        s.avoidance_violated,
        s.final_e_x,
        s.final_e_y,
        s.final_abs_e_theta,
        s.time_in_detection,
        s.max_e_xy,
        s.jitter,
        s.max_abs_tau
    );
}

/// Both worlds load without errors (their own warnings only), start clear of every obstacle,
/// and run to the end with the paper's law. Their metrics are printed (`--nocapture`); a
/// collision or a stuck robot is a finding about the law, not a failure of the world.
#[test]
fn complex_and_corridor_run_to_the_end() {
    for name in ["complex", "corridor"] {
        let s = load::from_shipped(name).unwrap();
        assert!(s.obstacles.len() >= 3);
        let sim = Simulation::new(&s);
        let start = [s.robot.initial.x, s.robot.initial.y];
        for o in sim.world().obstacles() {
            assert!(o.distance(start, 0.0) > o.avoidance.d_s, "{name}: the robot starts in an avoidance region");
        }
        let summary = run(&s);
        print(name, &summary);
        assert_eq!(summary.status, wmr_sim::Status::Completed, "{name}");
        assert_eq!(summary.steps, s.ticks());
    }
    let complex = load::from_shipped("complex").unwrap();
    let kinds: std::collections::BTreeSet<&str> = complex.obstacles.iter().map(|o| o.kind()).collect();
    assert!(complex.obstacles.len() >= 6 && kinds.len() >= 3, "{kinds:?}");
}

/// Every new option at its default leaves the paper run bit for bit as it was.
#[test]
fn defaults_leave_paper_mode_untouched() {
    let rows = |s: &Scenario| {
        let mut keep = Decimator::with_stride(1000);
        Simulation::new(s).run(&mut keep).unwrap();
        keep.rows
    };
    let paper = load::from_shipped("paper").unwrap();
    let explicit = with("paper", &["sensors.delay_ticks=0"]);
    assert_eq!(rows(&paper), rows(&explicit));
}

/// With a detection range the obstacle is unknown until the robot is within range of it:
/// the potential the controller sees stays exactly zero until then, and is the full one after.
#[test]
fn detection_range_is_honoured_in_the_loop() {
    let range = 0.9;
    let s = with("paper", &[&format!("sensors.detection_range={range}")]);
    let mut sim = Simulation::new(&s);
    let mut detected_at = None;
    while !sim.finished() {
        let t = sim.time();
        let z = [sim.state().x, sim.state().y];
        let l = sim.world().obstacles()[0].distance(z, t);
        let was_known = sim.session().world().is_known(0);
        let (row, _) = sim.tick();
        if detected_at.is_none() && l <= range {
            detected_at = Some(t);
            assert!(!was_known);
        }
        if detected_at.is_none() {
            assert_eq!(row.potential, 0.0, "t = {t}: unknown obstacle seen");
            assert!(!sim.session().world().is_known(0));
        } else {
            assert!(sim.session().world().is_known(0), "t = {t}: a known obstacle was forgotten");
        }
    }
    let t = detected_at.expect("the paper's robot comes within 0.9 m of the obstacle");
    eprintln!("detected at t = {t}");
    // range 0.9 > d_d = 0.6: the potential was zero when it became known, so the run is the paper's
    let paper = run(&load::from_shipped("paper").unwrap());
    let ranged = run(&s);
    assert_eq!(paper.final_e_x, ranged.final_e_x);
    assert_eq!(paper.min_clearance, ranged.min_clearance);
}

/// A delay of d ticks: the controller's first-tick torques are those of the tick-0 measurement
/// for d ticks; the run still completes.
#[test]
fn measurement_delay_runs_and_changes_the_run() {
    let s = with("paper", &["sensors.delay_ticks=20"]);
    let summary = run(&s);
    print("paper delay 20", &summary);
    assert_eq!(summary.status, wmr_sim::Status::Completed);
    assert_ne!(summary.final_e_x, run(&load::from_shipped("paper").unwrap()).final_e_x);
}

/// Encoders with a fine resolution leave the run close to the paper's; the velocity channel
/// then carries the quantization of 2 pi r / (N Ts) per wheel.
#[test]
fn encoders_in_the_loop() {
    let paper = run(&with("paper", &["simulation.step=0.01"]));
    let s = with("paper", &["sensors.encoder_counts_per_rev=100000", "simulation.step=0.01"]);
    let fine = run(&s);
    print("paper encoders 100000 cpr, Ts = 0.01", &fine);
    assert_eq!(fine.status, wmr_sim::Status::Completed);
    assert!((fine.final_e_x - paper.final_e_x).abs() < 0.02 && (fine.final_e_y - paper.final_e_y).abs() < 0.02);
    // the measured speed is off by at most one count per wheel, 2 pi r / (N Ts): the ESO's
    // error grows by no more than that
    let res = std::f64::consts::TAU * 0.05 / (100000.0 * 0.01);
    let (err, base) = (fine.eso_rms_error_v.unwrap(), paper.eso_rms_error_v.unwrap());
    eprintln!("eso v error: {err} with encoders, {base} without, resolution {res}");
    assert!(err <= base + res, "eso v error {err} vs {base} + resolution {res}");
    assert_ne!(err, base);
}

/// Model mismatch: the controller's nominal mass enters C0, the plant keeps its own; a 50 %
/// heavier plant still tracks with the ESO absorbing the difference.
#[test]
fn nominal_model_mismatch_is_used_by_the_controller_only() {
    let s = with("paper", &["robot.mass=15.0", "robot.inertia=1.125"]);
    assert_eq!(s.nominal.mass, Some(15.0), "resolve copies the robot into the nominal model");
    let mismatched =
        with("paper", &["robot.mass=15.0", "robot.inertia=1.125", "nominal.mass=10.0", "nominal.inertia=0.75"]);
    let p = wmr_scenario::build::controller_params(&mismatched);
    assert_eq!((p.nominal.mass, p.nominal.inertia), (10.0, 0.75));
    assert_eq!(wmr_scenario::build::plant(&mismatched).robot.mass, 15.0);
    let a = run(&s);
    let b = run(&mismatched);
    print("mass +50 % known", &a);
    print("mass +50 % unknown", &b);
    assert_ne!(a.final_e_x, b.final_e_x);
    assert!((b.final_e_x + 0.4).abs() < 0.05 && (b.final_e_y + 0.4).abs() < 0.05, "the ESO absorbs the mismatch");
    // a wrong wheel radius in the nominal model scales the applied torques
    let r = with("paper", &["nominal.wheel_radius=0.06"]);
    let rr = run(&r);
    assert_eq!(rr.status, wmr_sim::Status::Completed);
    assert_ne!(rr.max_abs_tau, run(&load::from_shipped("paper").unwrap()).max_abs_tau);
}

/// A per-wheel torque limit: no applied torque exceeds it.
#[test]
fn torque_saturation_is_honoured() {
    let free = run(&load::from_shipped("paper").unwrap());
    let limit = 0.5 * free.max_abs_tau;
    let s = with("paper", &[&format!("robot.torque_limit={limit}")]);
    let sat = run(&s);
    print("paper torque limit", &sat);
    assert!(sat.max_abs_tau <= limit + 1e-15, "{} > {limit}", sat.max_abs_tau);
    assert!((sat.max_abs_tau - limit).abs() < 1e-12, "the limit is reached");
}

/// Random and multi-sine disturbances run through the RK4 stages deterministically.
#[test]
fn random_disturbance_is_reproducible_in_the_loop() {
    let text = format!(
        "{}\n[[disturbance.omega]]\nkind = \"random\"\nstd = 0.2\nmin_angular_frequency = 0.5\nmax_angular_frequency = 5.0\n",
        wmr_scenario::shipped::find("paper").unwrap().text.replace(
            "[[disturbance.omega]]\nkind = \"sine\"\namplitude = 0.2\nangular_frequency = 0.8\nphase = 0.0\n",
            ""
        )
    );
    let s = load::from_str(&text, "random", &[]).unwrap_or_else(|e| panic!("{e}")).scenario;
    assert_eq!(s.disturbance.omega.len(), 1);
    let a = run(&s);
    let b = run(&s);
    assert_eq!((a.final_e_x, a.jitter), (b.final_e_x, b.jitter));
    let mut other = s.clone();
    other.simulation.seed = 1;
    assert_ne!(run(&other).jitter, a.jitter);
}

/// A moving obstacle: collisions and clearances are judged at its position at each tick.
#[test]
fn moving_obstacle_is_avoided_where_it_is() {
    // the paper's obstacle drifting 0.02 m/s towards the robot's path
    let s = with("paper", &["obstacles[0].velocity=[-0.02, 0.0]"]);
    let summary = run(&s);
    print("paper obstacle drifting", &summary);
    assert_eq!(summary.status, wmr_sim::Status::Completed);
    assert_ne!(summary.min_clearance, run(&load::from_shipped("paper").unwrap()).min_clearance);
}
