//! # wmr-sim: the simulator
//!
//! Owns the clock and the integrator (SPEC S2), and everything outside the controller: the
//! plant's true parameters, the disturbance, the sensors, the true world, the metrics (S9) and
//! the sinks that logged rows stream into (S11). The controller it calls at every tick is the
//! control session of `wmr-nav`, built from the scenario by `wmr-scenario`.
//!
//! ```
//! use wmr_scenario::load;
//! use wmr_sim::{NullSink, Simulation};
//! let scenario = load::from_shipped("paper").unwrap();
//! let mut sim = Simulation::new(&scenario);
//! let summary = sim.run(&mut NullSink).unwrap();
//! assert!((summary.final_e_x + 0.4).abs() < 0.005);
//! ```
#![forbid(unsafe_code)]

pub mod disturbance;
pub mod lidar;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod sensors;
pub mod sim;
pub mod sink;
pub mod wheel_loop;
pub mod world;

pub use metrics::{Status, Summary};
pub use plant::SimPlant;
pub use sim::Simulation;
pub use sink::{Belief, CsvSink, Decimator, KeptScan, NullSink, Row, ScanKeeper, Sink, COLUMNS};
