//! # wmr-scenario: scenarios
//!
//! A scenario describes one experiment: robot, world, controller, clock. This crate turns its
//! text into a validated model and the model into what a run is built from:
//!
//! - [`scenario`]: the text model, every table with the paper's values as defaults; the
//!   controller's tables are the core's and the planner's own parameter types
//!   (`wmr_core::params`), so each parameter is defined once;
//! - [`load`]: shipped names, files and `--set` overrides, read with errors that name the file,
//!   the line and the key ([`Diagnostic`]);
//! - [`validate`]: physical and geometric validity, every finding at once;
//! - [`laws`]: the named control-law presets (`wmr laws`); [`shipped`]: the shipped scenarios;
//! - [`build`]: the controller's parameters, the plant, the obstacles, the reference and the
//!   control session of a scenario;
//! - [`docs`]: the rows `docs/scenario.md` shows for the parameter tables.
//!
//! ```
//! let s = wmr_scenario::load::from_shipped("paper").unwrap();
//! let p = wmr_scenario::build::controller_params(&s);
//! assert_eq!(p.observer.beta01, 50.0);
//! ```

#![forbid(unsafe_code)]

pub mod build;
mod diagnostic;
pub mod docs;
pub mod laws;
pub mod load;
pub mod scenario;
pub mod shipped;
pub mod validate;

pub use diagnostic::{toml_float, Diagnostic, Severity};
pub use scenario::Scenario;
