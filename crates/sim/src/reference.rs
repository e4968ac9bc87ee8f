//! References the simulator can follow (SPEC S4), built from the scenario.

use wmr_core::math::deg;
use wmr_core::reference::{Line, RefSample};

use crate::scenario::ReferenceCfg;

/// A reference trajectory with analytic derivatives.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// Straight line at constant speed (the paper's).
    Line(Line),
}

impl Reference {
    /// Build from the scenario's description.
    pub fn from_cfg(cfg: &ReferenceCfg) -> Self {
        match *cfg {
            ReferenceCfg::Line { start, heading_deg, speed } => {
                Reference::Line(Line { start, heading: deg(heading_deg), speed })
            }
        }
    }

    /// Position, velocity, acceleration and heading at time `t` (s).
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        match self {
            Reference::Line(l) => l.sample(t),
        }
    }
}
