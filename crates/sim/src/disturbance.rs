//! The external disturbance `tau_d(t)` (SPEC S1): a deterministic function of time per
//! channel, so that it can be evaluated at any RK4 stage time.

use crate::scenario::{DisturbanceCfg, DisturbanceTerm};

/// One term, ready to evaluate.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Term {
    Constant(f64),
    Sine { a: f64, w: f64, phase: f64 },
    Step { time: f64, value: f64 },
}

impl Term {
    #[inline]
    fn eval(&self, t: f64) -> f64 {
        match *self {
            Term::Constant(c) => c,
            Term::Sine { a, w, phase } => a * libm::sin(w * t + phase),
            Term::Step { time, value } => {
                if t >= time {
                    value
                } else {
                    0.0
                }
            }
        }
    }
}

/// The disturbance on both channels: `[N, N m]` at any time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    channels: [Vec<Term>; 2],
}

impl Disturbance {
    /// Build from the scenario's terms.
    pub fn from_cfg(cfg: &DisturbanceCfg) -> Self {
        let conv = |terms: &[DisturbanceTerm]| -> Vec<Term> {
            terms
                .iter()
                .map(|t| match *t {
                    DisturbanceTerm::Constant { value } => Term::Constant(value),
                    DisturbanceTerm::Sine { amplitude, angular_frequency, phase } => {
                        Term::Sine { a: amplitude, w: angular_frequency, phase }
                    }
                    DisturbanceTerm::Step { time, value } => Term::Step { time, value },
                })
                .collect()
        };
        Self { channels: [conv(&cfg.v), conv(&cfg.omega)] }
    }

    /// `tau_d(t)`: forward force (N) and turning torque (N m).
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 2] {
        let mut out = [0.0; 2];
        for (o, terms) in out.iter_mut().zip(&self.channels) {
            for term in terms {
                *o += term.eval(t);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_disturbance_hand_values() {
        let d = Disturbance::from_cfg(&DisturbanceCfg::default());
        let v = d.eval(2.0);
        assert!((v[0] - (0.5 + 1.0_f64.sin())).abs() < 1e-15);
        assert!((v[1] - 0.2 * 1.6_f64.sin()).abs() < 1e-15);
    }

    #[test]
    fn step_switches_at_its_time() {
        let d = Disturbance::from_cfg(&DisturbanceCfg {
            v: vec![DisturbanceTerm::Step { time: 1.0, value: 2.0 }],
            omega: vec![],
        });
        assert_eq!(d.eval(0.999)[0], 0.0);
        assert_eq!(d.eval(1.0)[0], 2.0);
    }
}
