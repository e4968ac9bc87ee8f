//! The tick loop makes no heap allocation with the lidar on either (issue 21): scans cast
//! through the world's ray index, noise and dropouts, the controller seeing only the scans
//! (`sensors.perception = "lidar"`) with its local map, the safety layer and the detour planner.
//! A counting global allocator, counting this thread only, as in `worlds_alloc.rs`.

use wmr_nav::scan::Scan;
use wmr_scenario::{laws, load, Scenario};
use wmr_sim::sink::{Row, Sink};
use wmr_sim::Simulation;

#[path = "common/counting.rs"]
mod counting;
use counting::allocs;

/// Counts the rows and scans it is given, keeping nothing.
#[derive(Default)]
struct Counter {
    rows: u64,
    scans: u64,
    returns: u64,
}

impl Sink for Counter {
    fn row(&mut self, _row: &Row) -> std::io::Result<()> {
        self.rows += 1;
        Ok(())
    }
    fn scan(&mut self, scan: &Scan<'_>, _pose: [f64; 3]) -> std::io::Result<()> {
        self.scans += 1;
        self.returns += scan.ranges.iter().filter(|r| r.is_finite()).count() as u64;
        Ok(())
    }
}

fn scenario(text: &str, name: &str, sets: &[&str], law: Option<&str>) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let mut s = load::from_str(text, name, &sets).unwrap_or_else(|e| panic!("{e}")).scenario;
    if let Some(law) = law {
        laws::apply_law(&mut s, law).unwrap();
    }
    s
}

#[test]
fn lidar_runs_do_not_allocate_per_tick() {
    let lidar = "\n[sensors]\nperception = \"lidar\"\n[sensors.lidar]\nnoise_std = 0.01\ndropout = 0.01\n[controller.local_map]\npersistence = 2.0\n";
    let complex = format!("{}{lidar}", wmr_scenario::shipped::find("complex").unwrap().text);
    let corridor = format!("{}{lidar}", wmr_scenario::shipped::find("corridor").unwrap().text);
    let narrow = include_str!("../../../scenarios/narrow.toml");
    let cases = [
        // the paper's law on scans, a moving obstacle seen by the lidar
        scenario(&complex, "complex-lidar", &["simulation.duration=20.0", "obstacles[2].velocity=[0.05, 0.0]"], None),
        // the enhanced law: safety layer and detour planner on the local map
        scenario(&corridor, "corridor-lidar", &["simulation.duration=20.0"], Some("enhanced")),
        // the narrow world: 1,145 cylinders, a box footprint, a goal 8 m away (not reached in
        // 5 s), 720 beams at 20 Hz
        scenario(narrow, "narrow", &["simulation.duration=5.0"], Some("enhanced")),
    ];
    for s in &cases {
        let mut sim = Simulation::new(s);
        let mut sink = Counter::default();
        let before = allocs();
        let summary = sim.run(&mut sink).unwrap();
        let during = allocs() - before;
        assert_eq!(summary.steps, s.ticks());
        assert_eq!(during, 0, "{}: {during} allocations in a run with the lidar", s.name);
        // the lidar did run and see, and the controller took every scan
        let want = (s.simulation.duration * 20.0).floor() as u64 + 1;
        assert_eq!(sink.scans, want, "{}", s.name);
        assert!(sink.returns > 0, "{}: no returns", s.name);
        assert_eq!(sim.refused_scans(), 0, "{}", s.name);
        assert_eq!(sim.session().local_map().unwrap().scans(), want, "{}", s.name);
    }
    // the counter does count this thread's allocations
    let before = allocs();
    let v: Vec<u8> = std::iter::repeat_n(1u8, 10).collect();
    assert!(allocs() > before && v.len() == 10);
}
