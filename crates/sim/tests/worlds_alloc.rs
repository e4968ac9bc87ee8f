//! The tick loop makes no heap allocation on the worlds beyond the paper either: mixed
//! shapes, a moving obstacle, a detection range, a measurement delay, encoders and random
//! disturbances. A counting global allocator, as in `alloc.rs`, but counting per thread, so
//! that the test harness's own threads do not count.

use wmr_scenario::load;

use wmr_sim::{NullSink, Simulation};

#[path = "common/counting.rs"]
mod counting;
use counting::allocs;

#[test]
fn world_options_do_not_allocate_per_tick() {
    let random = "[[disturbance.omega]]\nkind = \"random\"\nstd = 0.1\nmin_angular_frequency = 1.0\nmax_angular_frequency = 3.0\n";
    let cases: Vec<(&str, Vec<&str>, &str)> = vec![
        ("complex", vec![], ""),
        ("corridor", vec![], ""),
        (
            "complex",
            vec!["sensors.detection_range=0.8", "sensors.delay_ticks=5", "obstacles[2].velocity=[0.01, 0.0]"],
            "",
        ),
        ("corridor", vec!["sensors.encoder_counts_per_rev=4096", "simulation.step=0.005"], random),
    ];
    for (name, sets, extra) in cases {
        let text = format!("{}\n{extra}", wmr_scenario::shipped::find(name).unwrap().text);
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = load::from_str(&text, name, &sets).unwrap_or_else(|e| panic!("{e}")).scenario;
        let mut sim = Simulation::new(&s);
        let before = allocs();
        let summary = sim.run(&mut NullSink).unwrap();
        let during = allocs() - before;
        assert_eq!(summary.steps, s.ticks());
        assert_eq!(during, 0, "{name} {sets:?}: {during} allocations in a run without logging");
    }
    // the counter does count this thread's allocations
    let before = allocs();
    let v: Vec<u8> = std::iter::repeat_n(1u8, 10).collect();
    assert!(allocs() > before && v.len() == 10);
}
