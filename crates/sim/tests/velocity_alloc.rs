//! The tick loop of a velocity-driven robot makes no heap allocation either: the wheel loop
//! every tick, the controller with its velocity observer, safety layer and planner at the
//! command instants, for every law with a kinematic part. A counting global allocator, per
//! thread, as in `worlds_alloc.rs`.

use wmr_scenario::load;

use wmr_sim::{CsvSink, Simulation};

#[path = "common/counting.rs"]
mod counting;
use counting::allocs;

#[test]
fn velocity_drive_does_not_allocate_per_tick() {
    let jackal = [
        "robot.mass=17.0",
        "robot.inertia=0.4",
        "robot.com_offset=0.0",
        "robot.half_track=0.1875",
        "robot.wheel_radius=0.098",
        "robot.footprint=[[0.21, 0.165], [-0.21, 0.165], [-0.21, -0.165], [0.21, -0.165]]",
        "robot.torque_limit=8.0",
        "robot.drive=\"velocity\"",
    ];
    for (name, law, extra) in [
        ("paper", "enhanced", ""),
        ("complex", "enhanced", "controller.velocity.correction=\"plain\""),
        ("corridor", "kanayama", "robot.command_rate=50.0"),
        ("complex", "dwa", ""),
    ] {
        let mut sets: Vec<String> = jackal.iter().map(|s| s.to_string()).collect();
        if !extra.is_empty() {
            sets.push(extra.into());
        }
        let text = wmr_scenario::shipped::find(name).unwrap().text;
        let mut s = load::from_str(text, name, &sets).unwrap_or_else(|e| panic!("{e}")).scenario;
        wmr_scenario::laws::apply_law(&mut s, law).unwrap();
        let mut sim = Simulation::new(&s);
        let mut csv = CsvSink::new(std::io::sink()).unwrap();
        let before = allocs();
        let summary = sim.run(&mut csv).unwrap();
        let during = allocs() - before;
        assert_eq!(summary.steps, s.ticks());
        assert_eq!(during, 0, "{name} {law} {extra}: {during} allocations in a run logging every tick");
    }
    let before = allocs();
    let v: Vec<u8> = std::iter::repeat_n(1u8, 10).collect();
    assert!(allocs() > before && v.len() == 10);
}
