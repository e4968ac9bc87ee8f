//! # wmr-sweep: many runs
//!
//! Monte Carlo sweeps over any scenario key ([`spec`]), deterministic per-episode sampling
//! ([`episode`]), parallel runs with rayon that give byte-identical results whatever the thread
//! count ([`run`]), shards, resume and merge ([`output`]), per-law aggregates
//! ([`aggregate`]), density studies ([`study`]), narrow worlds from a cellular automaton
//! ([`cellular`]), people crossing the robot's way ([`people`]) and the navigation benchmark's
//! columns and score ([`navigation`]).

#![forbid(unsafe_code)]

pub mod aggregate;
pub mod bench;
pub mod cellular;
pub mod episode;
pub mod navigation;
pub mod output;
pub mod people;
pub mod run;
pub mod spec;
pub mod study;
pub mod tune;

pub use run::{Plan, Record};
pub use spec::SweepSpec;
