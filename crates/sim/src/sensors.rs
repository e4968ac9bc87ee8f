//! Sensors (SPEC S3): what the controller measures of the true state. Each noisy channel has
//! its own seeded random stream, so changing one channel's noise leaves the others' draws as
//! they were, and the same seed always gives the same measurements.
//!
//! Beyond the paper, all optional (their defaults leave the paper's exact measurements):
//!
//! - **Wheel encoders** (`encoder_counts_per_rev = N`): each wheel's angle
//!   `phi_r = (s + b theta) / r`, `phi_l = (s - b theta) / r` (true `b`, `r`; `s` the arc length
//!   of P0, integrated by the simulator alongside the plant) is read as the whole number of
//!   counts `floor(phi N / 2 pi)`. A wheel's rate is the count difference over one tick,
//!   `dcount 2 pi / (N Ts)`, so its rim speed has the resolution `2 pi r / (N Ts)`; `v` and
//!   `omega` follow with the controller's *nominal* `r0`, `b0` (odometry uses what the robot
//!   believes): `v = r0 (w_r + w_l) / 2`, `omega = r0 (w_r - w_l) / (2 b0)`. The count before
//!   the first tick is that of the angle extrapolated back one tick with the initial wheel
//!   rates, so the first velocity is the initial one, quantized. Gaussian noise on `v`, `omega`,
//!   if also set, is added on top. The pose channels are not affected.
//! - **Delay** (`delay_ticks = d`): the controller at tick `k` receives the measurement taken
//!   at tick `k - d` (noise and quantization included), and the tick-0 measurement while
//!   `k < d`. A preallocated ring of `d + 1` measurements, no allocation per tick.
//!
//! The detection range is a property of the obstacles the controller knows (`wmr_nav::obstacles`).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use wmr_core::{Measurement, PlantState};

use wmr_scenario::scenario::SensorsCfg;

/// A Gaussian noise source for one channel; `None` when its standard deviation is zero.
#[derive(Clone, Debug)]
struct Channel {
    noise: Option<(Normal<f64>, ChaCha8Rng)>,
}

impl Channel {
    fn new(std: f64, seed: u64, stream: u64) -> Self {
        let noise = (std > 0.0 && std.is_finite()).then(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream);
            (Normal::new(0.0, std).expect("std is finite and positive"), rng)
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

/// The wheel geometry the encoders need: the plant's true one (to turn the motion into wheel
/// angles) and the controller's nominal one (to turn wheel rates back into `v`, `omega`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelGeometry {
    /// True half track `b`, m.
    pub half_track: f64,
    /// True wheel radius `r`, m.
    pub wheel_radius: f64,
    /// Nominal half track `b0`, m.
    pub nominal_half_track: f64,
    /// Nominal wheel radius `r0`, m.
    pub nominal_wheel_radius: f64,
}

/// Quantized wheel encoders.
#[derive(Clone, Debug)]
struct Encoders {
    /// Counts per radian, `N / 2 pi`.
    per_rad: f64,
    /// Radians per count over one tick, rad/s: `2 pi / (N Ts)`.
    rate_per_count: f64,
    geom: WheelGeometry,
    /// Counts at the previous tick (right, left); `None` before the first.
    prev: Option<[f64; 2]>,
}

impl Encoders {
    fn counts(&self, arc: f64, theta: f64) -> [f64; 2] {
        let g = &self.geom;
        let bt = g.half_track * theta;
        [
            libm::floor((arc + bt) / g.wheel_radius * self.per_rad),
            libm::floor((arc - bt) / g.wheel_radius * self.per_rad),
        ]
    }

    /// `(v, omega)` from the count differences; `dt` is the tick, s.
    fn measure(&mut self, s: &PlantState, arc: f64, dt: f64) -> (f64, f64) {
        let now = self.counts(arc, s.theta);
        let prev = self.prev.unwrap_or_else(|| self.counts(arc - s.v * dt, s.theta - s.omega * dt));
        self.prev = Some(now);
        let wr = (now[0] - prev[0]) * self.rate_per_count;
        let wl = (now[1] - prev[1]) * self.rate_per_count;
        let g = &self.geom;
        (0.5 * g.nominal_wheel_radius * (wr + wl), 0.5 * g.nominal_wheel_radius * (wr - wl) / g.nominal_half_track)
    }
}

/// Pose and velocity sensors.
#[derive(Clone, Debug)]
pub struct Sensors {
    channels: [Channel; 5],
    encoders: Option<Encoders>,
    /// Ring of the last `delay + 1` measurements (empty without delay).
    ring: Vec<Measurement>,
    /// Ticks measured so far.
    k: u64,
    dt: f64,
}

impl Sensors {
    /// Build from the scenario, with the run's seed, the control period `dt` (s) and the
    /// wheel geometry (used only by encoders).
    pub fn new(cfg: &SensorsCfg, seed: u64, dt: f64, geom: WheelGeometry) -> Self {
        let stds = [cfg.noise_std_xy, cfg.noise_std_xy, cfg.noise_std_heading, cfg.noise_std_v, cfg.noise_std_omega];
        let encoders = cfg.encoder_counts_per_rev.filter(|&n| n > 0).map(|n| {
            let n = f64::from(n);
            Encoders {
                per_rad: n / std::f64::consts::TAU,
                rate_per_count: std::f64::consts::TAU / (n * dt),
                geom,
                prev: None,
            }
        });
        let delay = cfg.delay_ticks as usize;
        Self {
            channels: core::array::from_fn(|i| Channel::new(stds[i], seed, 1 + i as u64)),
            encoders,
            ring: if delay > 0 { vec![Measurement::default(); delay + 1] } else { Vec::new() },
            k: 0,
            dt,
        }
    }

    /// Measure the true state at one tick; `arc` is the arc length travelled by P0 (m, used
    /// by encoders only). Returns what the controller receives at this tick (delayed, if a
    /// delay is configured).
    #[inline]
    pub fn measure(&mut self, s: &PlantState, arc: f64) -> Measurement {
        let (v, omega) = match &mut self.encoders {
            Some(e) => e.measure(s, arc, self.dt),
            None => (s.v, s.omega),
        };
        let [cx, cy, ct, cv, cw] = &mut self.channels;
        let m = Measurement {
            x: cx.apply(s.x),
            y: cy.apply(s.y),
            theta: ct.apply(s.theta),
            v: cv.apply(v),
            omega: cw.apply(omega),
        };
        let k = self.k;
        self.k += 1;
        if self.ring.is_empty() {
            return m;
        }
        let len = self.ring.len() as u64;
        let d = len - 1;
        self.ring[(k % len) as usize] = m;
        if k < d {
            self.ring[0]
        } else {
            self.ring[((k - d) % len) as usize]
        }
    }

    /// True if the velocities come from wheel encoders (the simulator then integrates the
    /// arc length).
    pub fn has_encoders(&self) -> bool {
        self.encoders.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> WheelGeometry {
        WheelGeometry { half_track: 0.22, wheel_radius: 0.05, nominal_half_track: 0.22, nominal_wheel_radius: 0.05 }
    }

    #[test]
    fn noise_has_zero_mean_and_its_std() {
        let cfg = SensorsCfg {
            noise_std_xy: 0.01,
            noise_std_heading: 0.02,
            noise_std_v: 0.005,
            noise_std_omega: 0.03,
            ..Default::default()
        };
        let mut s = Sensors::new(&cfg, 42, 1e-3, geom());
        let truth = PlantState { x: 1.0, y: -2.0, theta: 0.5, v: 0.3, omega: -0.1 };
        let n = 100_000;
        let mut sum = [0.0; 5];
        let mut sq = [0.0; 5];
        for _ in 0..n {
            let m = s.measure(&truth, 0.0);
            let e = [m.x - truth.x, m.y - truth.y, m.theta - truth.theta, m.v - truth.v, m.omega - truth.omega];
            for i in 0..5 {
                sum[i] += e[i];
                sq[i] += e[i] * e[i];
            }
        }
        let stds = [0.01, 0.01, 0.02, 0.005, 0.03];
        let nf = n as f64;
        for i in 0..5 {
            let mean = sum[i] / nf;
            let std = (sq[i] / nf - mean * mean).sqrt();
            // sampling error: mean ~ std / sqrt(n) = 0.003 std, std ~ std / sqrt(2n) = 0.0022 std; 5 sigma
            assert!(mean.abs() < 5.0 * stds[i] / nf.sqrt(), "channel {i}: mean {mean}");
            assert!((std - stds[i]).abs() < 5.0 * stds[i] / (2.0 * nf).sqrt(), "channel {i}: std {std}");
        }
        // reproducible, and the x and y streams are different
        let mut a = Sensors::new(&cfg, 42, 1e-3, geom());
        let mut b = Sensors::new(&cfg, 42, 1e-3, geom());
        let (ma, mb) = (a.measure(&truth, 0.0), b.measure(&truth, 0.0));
        assert_eq!(ma, mb);
        assert_ne!(ma.x - truth.x, ma.y - truth.y);
    }

    #[test]
    fn encoders_quantize_rim_speed_to_their_resolution() {
        let (cpr, dt) = (1024u32, 1e-3);
        let cfg = SensorsCfg { encoder_counts_per_rev: Some(cpr), ..Default::default() };
        let mut s = Sensors::new(&cfg, 0, dt, geom());
        let g = geom();
        let res = std::f64::consts::TAU * g.wheel_radius / (f64::from(cpr) * dt);
        assert!((res - 0.306796).abs() < 1e-6); // 2 pi 0.05 / (1024 * 0.001) m/s
                                                // drive at v = 0.2, omega = 0.3 and integrate the arc and heading exactly
        let (v, w) = (0.2, 0.3);
        let n = 20_000;
        let (mut sum_v, mut sum_w) = (0.0, 0.0);
        for k in 0..n {
            let t = k as f64 * dt;
            let st = PlantState { x: 0.0, y: 0.0, theta: 0.1 + w * t, v, omega: w };
            let m = s.measure(&st, v * t);
            // each wheel's measured rim speed is a whole number of resolution steps
            let rims = [m.v + g.half_track * m.omega, m.v - g.half_track * m.omega];
            for rim in rims {
                let q = rim / res;
                assert!((q - q.round()).abs() < 1e-9, "tick {k}: rim speed {rim} is not a multiple of {res}");
            }
            // the right wheel turns at (v + b w) / r = 5.32 rad/s, i.e. 0.867 counts per tick: 0 or 1
            assert!(rims[0] == 0.0 || (rims[0] - res).abs() < 1e-12);
            sum_v += m.v;
            sum_w += m.omega;
        }
        // averaged over many ticks the counts give the true velocities (to one count over the run)
        let span = n as f64 * dt;
        assert!((sum_v / n as f64 - v).abs() < 2.0 * res * dt / span * 2.0, "{}", sum_v / n as f64);
        assert!((sum_w / n as f64 - w).abs() < 2.0 * res * dt / span / g.half_track, "{}", sum_w / n as f64);
    }

    #[test]
    fn encoder_odometry_uses_the_nominal_geometry() {
        let g = WheelGeometry { nominal_wheel_radius: 0.055, ..geom() };
        let cfg = SensorsCfg { encoder_counts_per_rev: Some(100_000), ..Default::default() };
        let mut s = Sensors::new(&cfg, 0, 1e-3, g);
        let mut last = Measurement::default();
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            last = s.measure(&PlantState { v: 0.5, ..Default::default() }, 0.5 * t);
        }
        // the robot believes its wheels are 10 % larger: it sees 10 % more speed
        assert!((last.v - 0.55).abs() < 0.01, "{}", last.v);
    }

    #[test]
    fn delay_is_honoured_exactly() {
        for d in [1u32, 3, 17] {
            let cfg = SensorsCfg { delay_ticks: d, ..Default::default() };
            let mut s = Sensors::new(&cfg, 0, 1e-3, geom());
            for k in 0..100u32 {
                let st = PlantState { x: f64::from(k), ..Default::default() };
                let m = s.measure(&st, 0.0);
                let want = k.saturating_sub(d);
                assert_eq!(m.x, f64::from(want), "delay {d}, tick {k}");
            }
        }
        // no delay: the current state
        let mut s = Sensors::new(&SensorsCfg::default(), 0, 1e-3, geom());
        assert_eq!(s.measure(&PlantState { x: 5.0, ..Default::default() }, 0.0).x, 5.0);
    }
}
