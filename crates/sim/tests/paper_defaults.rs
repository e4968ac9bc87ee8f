//! The firmware (`firmware/`) runs the paper loop from wmr-core's defaults and `wmr_core::paper`
//! instead of a scenario file. This test builds the core's structs from the shipped
//! `scenarios/paper.toml`, as `wmr run paper` does, and checks that they are those values, bit
//! for bit, so that the firmware runs exactly the shipped scenario.

use wmr_core::{paper, ControllerParams, Plant};
use wmr_nav::reference::Reference;
use wmr_scenario::build::{controller_params, obstacles, plant};
use wmr_scenario::load;
use wmr_sim::disturbance::Disturbance;
use wmr_sim::Simulation;

/// Equal, and equal in their Debug text (which tells -0.0 from 0.0 and prints every f64 exactly).
fn same<T: PartialEq + std::fmt::Debug>(what: &str, got: T, want: T) {
    assert_eq!(got, want, "{what}");
    assert_eq!(format!("{got:?}"), format!("{want:?}"), "{what}");
}

#[test]
fn paper_toml_is_the_cores_defaults() {
    let loaded = load::from_str(include_str!("../../../scenarios/paper.toml"), "scenarios/paper.toml", &[]).unwrap();
    let s = loaded.scenario.resolve();
    same("controller", controller_params(&s), ControllerParams::default());
    same("plant", plant(&s), Plant::default());
    same("obstacles", obstacles(&s), paper::obstacles().to_vec());
    same("reference", wmr_scenario::build::reference(&s.reference), Reference::Line(paper::reference()));
    same("initial state", *Simulation::new(&s).state(), paper::initial_state());
    same("step", s.simulation.step, paper::STEP);
    same("duration", s.simulation.duration, paper::DURATION);
    same("steps", s.ticks(), paper::STEPS);
    // exact sensors: the controller sees the true state
    let sn = &s.sensors;
    assert_eq!([sn.noise_std_xy, sn.noise_std_heading, sn.noise_std_v, sn.noise_std_omega], [0.0; 4]);
    assert_eq!((sn.encoder_counts_per_rev, sn.delay_ticks, sn.detection_range), (None, 0, None));
    // the disturbance at every time the loop evaluates it (ticks and RK4 mid-stages)
    let d = Disturbance::from_cfg(&s.disturbance, s.simulation.seed);
    for k in 0..=paper::STEPS {
        let t = k as f64 * paper::STEP;
        for t in [t, t + 0.5 * paper::STEP] {
            let (got, want) = (d.eval(t), paper::disturbance(t));
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "disturbance at t = {t}");
        }
    }
}
