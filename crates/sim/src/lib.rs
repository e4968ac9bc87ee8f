//! # wmr-sim: the simulator
//!
//! Owns the clock and the integrator (SPEC S2), and everything outside the controller: the
//! plant's true parameters, the disturbance, sensors, the reference, the true world, the
//! metrics (S9) and the sinks that logged rows stream into (S11).
//!
//! ```
//! use wmr_sim::{load, NullSink, Simulation};
//! let scenario = load::from_shipped("paper").unwrap();
//! let mut sim = Simulation::new(&scenario);
//! let summary = sim.run(&mut NullSink).unwrap();
//! assert!((summary.final_e_x + 0.4).abs() < 0.005);
//! ```
#![forbid(unsafe_code)]

pub mod disturbance;
pub mod laws;
pub mod load;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod reference;
pub mod scenario;
pub mod sensors;
pub mod session;
pub mod shipped;
pub mod sim;
pub mod sink;
pub mod validate;
pub mod validate_laws;
pub mod validate_world;
pub mod world;

pub use metrics::{Status, Summary};
pub use plant::SimPlant;
pub use scenario::Scenario;
pub use session::Session;
pub use sim::Simulation;
pub use sink::{CsvSink, Decimator, NullSink, Row, Sink, COLUMNS};
