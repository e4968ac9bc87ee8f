//! Sensors (SPEC S3): what the controller measures of the true state. Each noisy channel has
//! its own seeded random stream, so changing one channel's noise leaves the others' draws as
//! they were, and the same seed always gives the same measurements.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use wmr_core::{Measurement, PlantState};

use crate::scenario::SensorsCfg;

/// A Gaussian noise source for one channel; `None` when its standard deviation is zero.
#[derive(Clone, Debug)]
struct Channel {
    noise: Option<(Normal<f64>, ChaCha8Rng)>,
}

impl Channel {
    fn new(std: f64, seed: u64, stream: u64) -> Self {
        let noise = (std > 0.0).then(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream);
            (Normal::new(0.0, std).expect("validated: std is finite and positive"), rng)
        });
        Self { noise }
    }

    #[inline]
    fn apply(&mut self, x: f64) -> f64 {
        match &mut self.noise {
            Some((n, rng)) => x + n.sample(rng),
            None => x,
        }
    }
}

/// Pose and velocity sensors.
#[derive(Clone, Debug)]
pub struct Sensors {
    channels: [Channel; 5],
}

impl Sensors {
    /// Build from the scenario, with the run's seed.
    pub fn new(cfg: &SensorsCfg, seed: u64) -> Self {
        let stds = [cfg.noise_std_xy, cfg.noise_std_xy, cfg.noise_std_heading, cfg.noise_std_v, cfg.noise_std_omega];
        Self { channels: core::array::from_fn(|i| Channel::new(stds[i], seed, 1 + i as u64)) }
    }

    /// Measure the true state at one tick.
    #[inline]
    pub fn measure(&mut self, s: &PlantState) -> Measurement {
        let [cx, cy, ct, cv, cw] = &mut self.channels;
        Measurement {
            x: cx.apply(s.x),
            y: cy.apply(s.y),
            theta: ct.apply(s.theta),
            v: cv.apply(s.v),
            omega: cw.apply(s.omega),
        }
    }
}
