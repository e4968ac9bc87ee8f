//! Velocity-driven robots (`robot.drive = "velocity"`, issue 24): the wheel loop's step response
//! and anti-windup against hand-derived values, the closed loop on the paper's world with the
//! observer's correction and without, determinism, and the tick order.

use wmr_scenario::load;
use wmr_scenario::Scenario;
use wmr_sim::{Row, SimPlant, Simulation, Sink};

/// The paper's scenario with `sets` applied.
fn scenario(name: &str, sets: &[&str]) -> Scenario {
    let text = wmr_scenario::shipped::find(name).unwrap().text;
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load::from_str(text, name, &sets).unwrap_or_else(|e| panic!("{e}")).scenario
}

/// The paper's robot, velocity-driven, with nothing but inertia: no friction, no disturbance, at
/// rest, the centre of mass on the axle (so that the channels do not couple).
fn bare(extra: &[&str]) -> Scenario {
    let mut sets = vec![
        "robot.drive=\"velocity\"",
        "robot.com_offset=0.0",
        "robot.initial.v=0.0",
        "robot.initial.omega=0.0",
        "friction.viscous_v=0.0",
        "friction.coulomb_v=0.0",
        "friction.viscous_omega=0.0",
        "friction.coulomb_omega=0.0",
        "disturbance.v=[]",
        "disturbance.omega=[]",
    ];
    sets.extend_from_slice(extra);
    scenario("paper", &sets)
}

/// The closed wheel loop's error `e(t) / e(0)` for a step from rest, by hand: per channel the
/// wheel's speed obeys `w' = a tau` (forward `a = 2 / (m r^2)`, turning `2 b^2 / (J r^2)`), so
/// with `tau = kp e + ki int e` the error `e = w_c - w` solves `e'' + a kp e' + a ki e = 0`,
/// `e(0) = 1`, `e'(0) = -a kp` (the integrator starts at zero).
fn pi_error(a: f64, kp: f64, ki: f64, t: f64) -> f64 {
    let (two_s, w2) = (a * kp, a * ki);
    let s = 0.5 * two_s;
    let disc = w2 - s * s;
    if disc.abs() < 1e-9 {
        // critically damped: (1 + (s - a kp) t) e^(-s t)
        (1.0 + (s - two_s) * t) * (-s * t).exp()
    } else {
        let wd = disc.sqrt();
        let b = (s - two_s) / wd;
        (-s * t).exp() * ((wd * t).cos() + b * (wd * t).sin())
    }
}

/// The same loop in discrete time, exactly as the plant sees it: the torque held over each step
/// of `Ts` changes the wheel's speed by `a Ts tau` (no friction, the channels uncoupled: RK4 is
/// exact on it), so `e[k+1] = e[k] - a Ts tau[k]`, `tau[k] = kp e[k] + I[k]`,
/// `I[k] = I[k-1] + ki Ts e[k]`: the error after `k` steps of a unit step.
fn pi_error_discrete(a: f64, kp: f64, ki: f64, ts: f64, k: usize) -> f64 {
    let (mut e, mut i) = (1.0, 0.0);
    for _ in 0..k {
        i += ki * ts * e;
        e -= a * ts * (kp * e + i);
    }
    e
}

#[test]
fn wheel_loop_step_response_is_the_hand_derived_one() {
    // paper robot: m = 10, r = 0.05: a = 80, a kp = 40, a ki = 400: critically damped at 20 rad/s,
    // e(t) = (1 - 20 t) e^(-20 t): at the command from 0.05 s on, 13.5 % above it at 0.1 s
    let s = bare(&[]);
    let mut plant = SimPlant::new(&s);
    let (a, kp, ki, ts) = (80.0, 0.5, 5.0, 1e-3);
    for k in 0..400 {
        let t = k as f64 * ts;
        let v = plant.state().v;
        // the discrete loop exactly (to rounding); the continuous law within the hold's O(a kp Ts)
        let exact = 0.5 * (1.0 - pi_error_discrete(a, kp, ki, ts, k));
        assert!((v - exact).abs() < 1e-12, "t = {t}: v = {v}, by hand {exact}");
        let continuous = 0.5 * (1.0 - pi_error(a, kp, ki, t));
        assert!((v - continuous).abs() < a * kp * ts * 0.5, "t = {t}: v = {v}, continuous {continuous}");
        plant.step_velocity([0.5, 0.0]);
    }
    assert!((pi_error(a, kp, ki, 0.05)).abs() < 1e-15 && (pi_error(a, kp, ki, 0.1) + (-2.0f64).exp()).abs() < 1e-12);
    // turning: a = 2 b^2 / (J r^2) = 51.63, underdamped (zeta = 0.80)
    let mut plant = SimPlant::new(&s);
    let a = 2.0 * 0.22 * 0.22 / (0.75 * 0.05 * 0.05);
    for k in 0..400 {
        let t = k as f64 * ts;
        let w = plant.state().omega;
        let exact = 1.0 - pi_error_discrete(a, kp, ki, ts, k);
        assert!((w - exact).abs() < 1e-12, "t = {t}: omega = {w}, by hand {exact}");
        let continuous = 1.0 - pi_error(a, kp, ki, t);
        assert!((w - continuous).abs() < a * kp * ts, "t = {t}: omega = {w}, continuous {continuous}");
        assert!(plant.state().v.abs() < 1e-12, "no coupling with the centre of mass on the axle");
        plant.step_velocity([0.0, 1.0]);
    }
}

#[test]
fn saturated_wheel_loop_does_not_wind_up() {
    // 0.5 N m per wheel: 2 lim / (m r) = 2 m/s^2 while saturated, which lasts until the wheel
    // error kp e_w falls below the limit, i.e. v_c - v < lim r / kp = 0.05 m/s: 0.475 s for 1 m/s.
    // The integrator is held at zero all that time; from there a PI from rest at 0.05 m/s of
    // error overshoots at most 13.5 % of it (the critically damped response above)
    let s = bare(&["robot.torque_limit=0.5"]);
    let mut plant = SimPlant::new(&s);
    let mut peak: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let v = plant.state().v;
        if t <= 0.47 {
            assert!((v - 2.0 * t).abs() < 1e-9, "t = {t}: v = {v}, saturated: 2 t");
            assert_eq!(plant.wheel_loop().integral, [0.0; 2], "t = {t}: integrated while saturated");
        }
        peak = peak.max(v);
        let tau = plant.step_velocity([1.0, 0.0]);
        assert!(tau[0].abs() <= 0.5 && tau[1].abs() <= 0.5);
    }
    assert!(peak < 1.0 + 0.135 * 0.05 + 1e-3, "overshoot {}", peak - 1.0);
    assert!((plant.state().v - 1.0).abs() < 1e-3, "{}", plant.state().v);
}

/// Rows of a run, kept.
#[derive(Default)]
struct Keep(Vec<Row>);

impl Sink for Keep {
    fn row(&mut self, row: &Row) -> std::io::Result<()> {
        self.0.push(*row);
        Ok(())
    }
}

/// A Jackal-sized robot (17 kg, r = 0.098 m, b = 0.1875 m, a 0.42 m x 0.33 m box, 8 N m per
/// wheel) taking velocity commands at 20 Hz, under the enhanced law.
const JACKAL: &[&str] = &[
    "robot.mass=17.0",
    "robot.inertia=0.4",
    "robot.com_offset=0.0",
    "robot.half_track=0.1875",
    "robot.wheel_radius=0.098",
    "robot.footprint=[[0.21, 0.165], [-0.21, 0.165], [-0.21, -0.165], [0.21, -0.165]]",
    "robot.torque_limit=8.0",
    "robot.drive=\"velocity\"",
    "robot.command_rate=20.0",
];

fn jackal(name: &str, extra: &[&str]) -> Scenario {
    let mut sets = JACKAL.to_vec();
    sets.extend_from_slice(extra);
    let mut s = scenario(name, &sets);
    wmr_scenario::laws::apply_law(&mut s, "enhanced").unwrap();
    s
}

#[test]
fn commands_are_held_between_instants_and_torques_come_from_the_wheel_loop() {
    let s = jackal("paper", &[]);
    assert_eq!(s.command_every(), 50);
    let mut sim = Simulation::new(&s);
    let mut rows = Keep::default();
    let summary = sim.run(&mut rows).unwrap();
    let rows = rows.0;
    assert_eq!(rows.len(), 60_001);
    for w in rows.windows(2) {
        let k = (w[1].t / 1e-3).round() as u64;
        if k % 50 != 0 {
            // held: the command and the observer's estimates change only at command instants
            assert_eq!(
                (w[1].v_r, w[1].omega_r, w[1].eso_f_v),
                (w[0].v_r, w[0].omega_r, w[0].eso_f_v),
                "t = {}",
                w[1].t
            );
        }
        // the reference is sampled every tick
        assert_ne!(w[1].x_ref, w[0].x_ref);
        assert!(w[1].tau_r.abs() <= 8.0 && w[1].tau_l.abs() <= 8.0);
    }
    // the wheel loop's torques move every tick
    assert_ne!(rows[1].tau_r, rows[2].tau_r);
    assert!(!summary.collided && !summary.avoidance_violated, "{summary:?}");
    assert!(summary.final_e_x.hypot(summary.final_e_y) < 0.01, "{summary:?}");
}

#[test]
fn velocity_runs_are_deterministic() {
    let s = jackal("complex", &["sensors.noise_std_v=0.01", "sensors.noise_std_omega=0.01"]);
    let run = || {
        let mut rows = Keep::default();
        let mut sim = Simulation::new(&s);
        let mut summary = sim.run(&mut rows).unwrap();
        summary.wall_seconds = 0.0;
        (rows.0, format!("{summary:?}"))
    };
    let (a, sa) = run();
    let (b, sb) = run();
    assert_eq!(sa, sb);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(format!("{x:?}"), format!("{y:?}"));
    }
}

#[test]
fn observer_correction_beats_the_plain_command_under_mass_error_and_disturbance() {
    // a robot 30 % heavier than the controller thinks (the wheel loop slower), three times the
    // paper's disturbance. Once the obstacles are passed (t >= 30 s) and at the end the observer's
    // correction tracks several times better than the plain command; over the whole run neither
    // is much better (docs/velocity.md, "Measured": the start and the detours, where the wheel
    // loop saturates and the estimate of d winds up, dominate that RMS; with this box footprint
    // the observer's was 9 % above the plain command's before the lag rules of the safety layer
    // and is 7 % below after them, which changed the detours), which is checked here too so that
    // a change that alters it is seen
    let extra = [
        "nominal.mass=17.0",
        "robot.mass=22.1",
        "robot.inertia=0.52",
        "nominal.inertia=0.4",
        "disturbance.v=[{ kind = \"constant\", value = 1.5 }, { kind = \"sine\", amplitude = 3.0, angular_frequency = 0.5 }]",
    ];
    let run = |correction: &str| {
        let mut sets = extra.to_vec();
        let c = format!("controller.velocity.correction=\"{correction}\"");
        sets.push(&c);
        let s = jackal("paper", &sets);
        let mut rows = Keep::default();
        let summary = Simulation::new(&s).run(&mut rows).unwrap();
        assert!(!summary.collided && !summary.avoidance_violated, "{correction}: {summary:?}");
        let late: Vec<&Row> = rows.0.iter().filter(|r| r.t >= 30.0).collect();
        let late_rms = (late.iter().map(|r| r.e_x * r.e_x + r.e_y * r.e_y).sum::<f64>() / late.len() as f64).sqrt();
        (summary.rms_e_x.hypot(summary.rms_e_y), late_rms, summary.final_e_x.hypot(summary.final_e_y))
    };
    let (obs, plain) = (run("observer"), run("plain"));
    assert!(obs.2 < plain.2 / 3.0 && obs.2 < 1e-3, "final: observer {obs:?} against plain {plain:?}");
    assert!(obs.1 < plain.1 / 2.0, "RMS from 30 s: observer {obs:?} against plain {plain:?}");
    let ratio = obs.0 / plain.0;
    assert!((0.8..1.25).contains(&ratio), "RMS of the run: observer {obs:?} against plain {plain:?}");
}
