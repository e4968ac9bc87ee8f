//! The whole 60 s of `paper` and `paper-pd`, tick by tick, against an independent and literal
//! implementation of SPEC S1-S9 in Python (`tests/independent/spec_reference.py`: theta_a via
//! atan2, wrap via atan2(sin, cos), the Hessian-vector product by central differences).
//! Positions must agree to 1e-6 m at every tick.

use std::process::Command;

use wmr_scenario::load;

use wmr_sim::{CsvSink, Simulation};

fn check(name: &str) {
    let s = load::from_shipped(name).unwrap();
    let dir = std::env::temp_dir().join(format!("wmr-independent-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trajectory.csv");
    let mut sink = CsvSink::new(std::fs::File::create(&path).unwrap()).unwrap();
    Simulation::new(&s).run(&mut sink).unwrap();
    drop(sink.into_inner().unwrap());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/independent/spec_reference.py");
    let out = Command::new("python3")
        .args([script, name, path.to_str().unwrap(), "--tol", "1e-6"])
        .output()
        .expect("python3 is needed for the independent check (CI installs it)");
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{name}: the independent implementation disagrees: {text}");
    assert!(text.contains("60001 rows"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn paper_agrees_with_independent_implementation_every_tick() {
    check("paper");
}

#[test]
fn paper_pd_agrees_with_independent_implementation_every_tick() {
    check("paper-pd");
}
