//! Paper mode (SPEC S10): the first ticks against the independent implementation's vectors, and
//! the key numbers of Table I. These pin paper mode: rerun after every change to the core or loop.

use wmr_scenario::load;
use wmr_sim::sink::{Row, Sink, COLUMNS};
use wmr_sim::{CsvSink, Decimator, NullSink, Simulation, Summary};

fn run(name: &str) -> (Summary, Vec<Row>) {
    let s = load::from_shipped(name).unwrap();
    let mut sim = Simulation::new(&s);
    let mut keep = Decimator::with_stride(1);
    let summary = sim.run(&mut keep).unwrap();
    (summary, keep.rows)
}

fn check_first_ticks(name: &str, vectors: &str) {
    let (_, rows) = run(name);
    let mut lines = vectors.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..], &COLUMNS[..21], "the vectors carry SPEC S11's columns in our order");
    let mut n = 0;
    for (line, row) in lines.zip(&rows) {
        let want: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        let got = row.values();
        for (i, col) in header.iter().enumerate() {
            let tol = 1e-12 * (1.0 + want[i].abs());
            assert!((got[i] - want[i]).abs() <= tol, "{name} t={} {col}: got {} want {}", want[0], got[i], want[i]);
        }
        n += 1;
    }
    assert_eq!(n, 11);
}

#[test]
fn paper_first_ticks_match_independent_implementation() {
    check_first_ticks("paper", include_str!("../../../tests/vectors/paper-first-ticks.csv"));
}

#[test]
fn paper_pd_first_ticks_match_independent_implementation() {
    check_first_ticks("paper-pd", include_str!("../../../tests/vectors/paper-pd-first-ticks.csv"));
}

/// Table I, "This paper" row (SPEC S6: the lag is |z_r'|/k1 = 0.4 m per axis; e_theta = pi).
#[test]
fn paper_reproduces_table1_row() {
    let (s, _) = run("paper");
    eprintln!("{s:#?}");
    assert!((s.final_e_x + 0.400).abs() < 0.005, "final_e_x {}", s.final_e_x);
    assert!((s.final_e_y + 0.400).abs() < 0.005, "final_e_y {}", s.final_e_y);
    assert!((s.final_abs_e_theta - std::f64::consts::PI).abs() < 0.01, "{}", s.final_abs_e_theta);
    assert!(!s.avoidance_violated && !s.collided);
    assert_eq!(s.steps, 60_000);
}

/// Table I, "Jitter" column: PD jitters, the ESO law does not.
#[test]
fn pd_jitter_is_at_least_ten_times_eso() {
    let (eso, _) = run("paper");
    let (pd, _) = run("paper-pd");
    eprintln!("jitter eso {} pd {}", eso.jitter, pd.jitter);
    assert!(pd.jitter >= 10.0 * eso.jitter, "pd {} eso {}", pd.jitter, eso.jitter);
}

#[test]
fn reruns_are_byte_identical() {
    let once = || {
        let s = load::from_shipped("table1").unwrap();
        let mut sink = CsvSink::new(Vec::new()).unwrap();
        Simulation::new(&s).run(&mut sink).unwrap();
        sink.finish().unwrap();
        sink.into_inner().unwrap()
    };
    assert_eq!(once(), once());
    let _ = NullSink;
}
