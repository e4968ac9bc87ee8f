//! `wmr show`'s contract: the resolved scenario printed as TOML, loaded again, is the same
//! scenario, and running it gives byte-identical output.

use wmr_scenario::load;
use wmr_scenario::shipped::SHIPPED;
use wmr_scenario::Scenario;
use wmr_sim::{CsvSink, Simulation};

fn csv(s: &Scenario) -> Vec<u8> {
    let mut sink = CsvSink::new(Vec::new()).expect("a Vec takes the header");
    Simulation::new(s).run(&mut sink).expect("writing to a Vec cannot fail");
    sink.into_inner().expect("flush to a Vec")
}

/// parse -> resolve -> to_toml -> parse -> resolve gives the same scenario, and printing it
/// again gives the same text.
fn round_trip(text: &str, origin: &str, sets: &[String]) -> (Scenario, Scenario) {
    let first = load::from_str(text, origin, sets).unwrap_or_else(|e| panic!("{e}")).scenario;
    let shown = first.to_toml();
    let second = load::from_str(&shown, "shown.toml", &[]).unwrap_or_else(|e| panic!("{e}\n{shown}")).scenario;
    assert_eq!(first, second, "{origin}: the shown scenario differs from the original\n{shown}");
    assert_eq!(shown, second.to_toml(), "{origin}: showing is not idempotent");
    (first, second)
}

#[test]
fn every_shipped_scenario_survives_show() {
    for s in SHIPPED {
        round_trip(s.text, s.name, &[]);
    }
}

#[test]
fn shown_scenarios_run_byte_identically() {
    for s in SHIPPED {
        let (a, b) = round_trip(s.text, s.name, &[]);
        let (ca, cb) = (csv(&a), csv(&b));
        assert!(ca.len() > 1000, "{}: a trajectory was written", s.name);
        assert!(ca == cb, "{}: the trajectory of the shown scenario differs", s.name);
    }
}

#[test]
fn show_keeps_overrides_and_defaults_explicit() {
    let sets = ["robot.mass=12.5".to_string(), "simulation.duration=2.0".into(), "controller.law=pd".into()];
    let (a, b) = round_trip("", "<empty>", &sets);
    assert_eq!(a.robot.mass, 12.5);
    // The nominal model and the obstacle radii are written out, so the printed file does not
    // depend on the defaults of the version that reads it.
    let shown = a.to_toml();
    for key in ["[nominal]", "mass = 12.5", "safe_distance", "detection_distance", "name = \"obstacle 1\""] {
        assert!(shown.contains(key), "{key} not in\n{shown}");
    }
    assert!(csv(&a) == csv(&b));
}

#[test]
fn show_of_an_empty_file_is_the_paper_scenario() {
    let mut empty = load::from_str("", "<empty>", &[]).unwrap().scenario;
    let paper = load::from_shipped("paper").unwrap();
    // Only the one-line description differs (the file's cites the figures).
    empty.description.clone_from(&paper.description);
    assert_eq!(empty, paper);
}
