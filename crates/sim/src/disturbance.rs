//! The external disturbance `tau_d(t)` (SPEC S1): a deterministic function of time per
//! channel, so that it can be evaluated at any RK4 stage time.
//!
//! A sum of sines is a list of several `sine` terms (each channel's terms are summed).
//! Band-limited random noise (`random`) is a sum of `N` sinusoids
//! `sqrt(2/N) std sin(w_i t + phi_i)`: the band `[w_lo, w_hi]` is cut into `N` equal slices and
//! `w_i` is drawn uniformly inside slice `i`, `phi_i` uniformly in `[0, 2 pi)`, from a ChaCha8
//! stream seeded by `simulation.seed` (stream `1000 + 100 channel + term index`, so the noise
//! on one channel does not change when another channel's terms change). Its mean over time is
//! zero, its variance `std^2`, its spectrum confined to the band; and being a function of `t`
//! it is the same whichever RK4 stage or tick evaluates it.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr_core::Forcing;

use wmr_scenario::scenario::{DisturbanceCfg, DisturbanceTerm};

/// One term, ready to evaluate.
#[derive(Clone, Debug, PartialEq)]
enum Term {
    /// A constant or a sine: evaluated by the core (the firmware evaluates the same terms).
    Wave(Forcing),
    Step {
        time: f64,
        value: f64,
    },
    /// `sum a sin(w_i t + phi_i)` over `(w_i, phi_i)`.
    Random {
        a: f64,
        components: Vec<(f64, f64)>,
    },
}

impl Term {
    #[inline]
    fn eval(&self, t: f64) -> f64 {
        match *self {
            Term::Wave(ref f) => f.eval(t),
            Term::Step { time, value } => {
                if t >= time {
                    value
                } else {
                    0.0
                }
            }
            Term::Random { a, ref components } => {
                components.iter().map(|&(w, phase)| libm::sin(w * t + phase)).sum::<f64>() * a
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
    /// Build from the scenario's terms; `seed` is `simulation.seed` (random terms only).
    pub fn from_cfg(cfg: &DisturbanceCfg, seed: u64) -> Self {
        let conv = |terms: &[DisturbanceTerm], channel: u64| -> Vec<Term> {
            terms
                .iter()
                .enumerate()
                .map(|(j, t)| match *t {
                    DisturbanceTerm::Constant { value } => Term::Wave(Forcing::Constant(value)),
                    DisturbanceTerm::Sine { amplitude, angular_frequency, phase } => {
                        Term::Wave(Forcing::Sine { amplitude, angular_frequency, phase })
                    }
                    DisturbanceTerm::Step { time, value } => Term::Step { time, value },
                    DisturbanceTerm::Random {
                        std,
                        min_angular_frequency: lo,
                        max_angular_frequency: hi,
                        components,
                    } => {
                        let n = components.clamp(1, 4096) as usize;
                        let mut rng = ChaCha8Rng::seed_from_u64(seed);
                        rng.set_stream(1000 + 100 * channel + j as u64);
                        let slice = (hi - lo) / n as f64;
                        let components = (0..n)
                            .map(|i| {
                                let w = lo + slice * (i as f64 + rng.random::<f64>());
                                (w, std::f64::consts::TAU * rng.random::<f64>())
                            })
                            .collect();
                        Term::Random { a: std * (2.0 / n as f64).sqrt(), components }
                    }
                })
                .collect()
        };
        Self { channels: [conv(&cfg.v, 0), conv(&cfg.omega, 1)] }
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
        let d = Disturbance::from_cfg(&DisturbanceCfg::default(), 0);
        let v = d.eval(2.0);
        assert!((v[0] - (0.5 + 1.0_f64.sin())).abs() < 1e-15);
        assert!((v[1] - 0.2 * 1.6_f64.sin()).abs() < 1e-15);
    }

    #[test]
    fn step_switches_at_its_time() {
        let d = Disturbance::from_cfg(
            &DisturbanceCfg { v: vec![DisturbanceTerm::Step { time: 1.0, value: 2.0 }], omega: vec![] },
            0,
        );
        assert_eq!(d.eval(0.999)[0], 0.0);
        assert_eq!(d.eval(1.0)[0], 2.0);
    }

    #[test]
    fn several_sines_add_up() {
        let cfg = DisturbanceCfg {
            v: vec![
                DisturbanceTerm::Sine { amplitude: 1.0, angular_frequency: 0.5, phase: 0.0 },
                DisturbanceTerm::Sine { amplitude: 0.3, angular_frequency: 3.0, phase: 1.0 },
            ],
            omega: vec![DisturbanceTerm::Constant { value: -0.1 }],
        };
        let d = Disturbance::from_cfg(&cfg, 0).eval(1.7);
        assert!((d[0] - (0.85f64.sin() + 0.3 * (5.1f64 + 1.0).sin())).abs() < 1e-15);
        assert_eq!(d[1], -0.1);
    }

    fn random(std: f64, lo: f64, hi: f64, n: u32) -> DisturbanceCfg {
        DisturbanceCfg {
            v: vec![DisturbanceTerm::Random {
                std,
                min_angular_frequency: lo,
                max_angular_frequency: hi,
                components: n,
            }],
            omega: vec![DisturbanceTerm::Random {
                std: 2.0 * std,
                min_angular_frequency: lo,
                max_angular_frequency: hi,
                components: n,
            }],
        }
    }

    #[test]
    fn random_noise_is_seeded_zero_mean_with_its_std() {
        let cfg = random(0.5, 2.0, 20.0, 64);
        let d = Disturbance::from_cfg(&cfg, 7);
        // deterministic in t and in the seed; another seed gives another realisation
        assert_eq!(d.eval(3.21), Disturbance::from_cfg(&cfg, 7).eval(3.21));
        assert_ne!(d.eval(3.21), Disturbance::from_cfg(&cfg, 8).eval(3.21));
        // time statistics over 2000 s sampled every 0.01 s
        let n = 200_000;
        let (mut s, mut s2, mut c01) = ([0.0; 2], [0.0; 2], 0.0);
        for k in 0..n {
            let x = d.eval(0.01 * k as f64);
            for i in 0..2 {
                s[i] += x[i];
                s2[i] += x[i] * x[i];
            }
            c01 += x[0] * x[1];
        }
        let nf = n as f64;
        for (i, want) in [0.5, 1.0].iter().enumerate() {
            let mean = s[i] / nf;
            let std = (s2[i] / nf - mean * mean).sqrt();
            // a sum of 64 sines with random phases: the time std is within a few percent of nominal
            assert!(mean.abs() < 0.02 * want, "channel {i}: mean {mean}");
            assert!((std - want).abs() < 0.03 * want, "channel {i}: std {std} want {want}");
        }
        // the channels are independent streams
        let corr = c01 / nf / (0.5 * 1.0);
        assert!(corr.abs() < 0.1, "correlation {corr}");
    }

    #[test]
    fn random_noise_stays_in_its_band() {
        // a sine outside the band has (almost) no correlation with the noise over a long window
        // (2000 s, sampled every 20 ms: far above the band's 10 rad/s)
        let d = Disturbance::from_cfg(&random(1.0, 5.0, 10.0, 32), 3);
        let corr = |w: f64| {
            let n = 100_000;
            let (mut a, mut b) = (0.0, 0.0);
            for k in 0..n {
                let t = 0.02 * k as f64;
                let x = d.eval(t)[0];
                a += x * (w * t).sin();
                b += x * (w * t).cos();
            }
            (a * a + b * b).sqrt() / n as f64
        };
        let outside = corr(1.0).max(corr(20.0));
        let inside = (0..20).map(|i| corr(5.0 + 0.25 * i as f64)).fold(0.0, f64::max);
        assert!(outside < 0.02, "outside the band: {outside}");
        assert!(inside > 5.0 * outside, "inside {inside} outside {outside}");
    }
}
