//! The simulated 2-D lidar (`[sensors.lidar]`): what a planar laser scanner on the robot
//! would return from the true world, as a [`Scan`] with REP 117's conventions.
//!
//! - **Beams**: `beams` of them from `angle_min = -fov / 2` to `+fov / 2` inclusive, every
//!   `fov / (beams - 1)`, in the sensor's frame, which sits at `mount = [x, y, yaw]` on the
//!   robot (about P0, x forward).
//! - **When**: scan `k` is due at `k / rate` (s); it is taken at the first control tick with
//!   `t_k >= k / rate` (up to 1e-9 relative rounding), at most one per tick (a rate above one
//!   scan per tick skips to the next scan not yet due), and is stamped with that tick's time.
//!   Over a run of duration `T` from `t = 0` there are `floor(T rate) + 1` scans.
//! - **Geometry**: each beam is cast from the sensor's true pose (the robot's true pose at the
//!   tick composed with the mount) against every obstacle of the true world where it is at the
//!   scan's time (moving obstacles included), exactly ([`wmr_core::ray`], through the world's
//!   index: [`World::cast`]); all beams of a scan see the same instant (no motion during the
//!   sweep).
//! - **Noise and REP 117**: a beam that hits at exact range `r` reads `r + n`, `n` Gaussian of
//!   standard deviation `noise_std`; what it reads is then classified as a real sensor's driver
//!   does: below `range_min` it is `-inf` (too near, so a noisy return just above `range_min`
//!   may read `-inf`, and a sensor inside an obstacle reads `-inf` on every beam), above
//!   `range_max` `+inf`; a beam with nothing within `range_max` is `+inf` (no noise is drawn
//!   for it). With probability `dropout` a beam is NaN (a missing reading), whatever it hit.
//!   Ranges are `f32`, as in `sensor_msgs/LaserScan`; a finite one is always inside
//!   `[range_min, range_max]`, also after the rounding to `f32`.
//! - **Determinism**: the noise and the dropouts come from the lidar's own ChaCha8 stream
//!   ([`LIDAR_STREAM`]) seeded with `simulation.seed`, apart from the pose sensors' streams (1 to
//!   5) and the disturbance's (from 1000): turning the lidar on changes nothing else of a run,
//!   and the same seed gives the same scans, byte for byte, on any machine and thread count. Per
//!   beam, in beam order: one 64-bit draw for the dropout (when `dropout > 0`), then one
//!   Gaussian for the noise (when it hits, is not dropped and `noise_std > 0`).
//! - **Memory**: every buffer (directions, exact ranges, `f32` ranges, the index's scratch) is
//!   made in [`Lidar::new`]; a scan allocates nothing.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use wmr_nav::scan::Scan;
use wmr_scenario::scenario::LidarParams;

use crate::world::{Fan, FanCast, World};

/// The lidar's random stream (ChaCha8 stream id, seeded with `simulation.seed`): distinct from
/// the pose sensors' (1 to 5, `sensors.rs`) and the disturbance's (1000 and up, `disturbance.rs`).
pub const LIDAR_STREAM: u64 = 50;

/// A simulated lidar with its scan buffer and random stream.
#[derive(Clone, Debug)]
pub struct Lidar {
    params: LidarParams,
    fan: Fan,
    cast: FanCast,
    ranges: Vec<f32>,
    /// `[x m, y m, yaw rad]` on the robot.
    mount: [f64; 3],
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    /// Dropout when a 64-bit draw is below this (`None`: never; `Some(u64::MAX)` with
    /// `always`: every beam).
    dropout: Option<u64>,
    always_dropped: bool,
    /// The index of the next scan (due at `next / rate`).
    next: u64,
    /// The time of the last scan, s (NaN before the first).
    time: f64,
    scans: u64,
}

impl Lidar {
    /// The lidar of `params` (validated: `wmr check`) for `world` (made [`World::with_rays`]
    /// for speed), with the run's `seed`. Numbers the validation refuses never panic: fewer than
    /// two beams gives one beam straight ahead; a NaN noise or dropout is taken as 0.
    pub fn new(params: &LidarParams, seed: u64, world: &World) -> Self {
        let n = params.beams.max(1);
        // the beams' geometry as the bindings describe the scenario's lidar (one definition)
        let (angle_min, increment) = params.angles();
        let fan = Fan::new(angle_min, increment, n);
        let cast = FanCast::new(&fan, world);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(LIDAR_STREAM);
        let noise = (params.noise_std > 0.0).then(|| Normal::new(0.0, params.noise_std).ok()).flatten();
        let p = params.dropout;
        let dropout = (p > 0.0).then_some(if p >= 1.0 { u64::MAX } else { (p * 18_446_744_073_709_551_616.0) as u64 });
        Self {
            params: *params,
            ranges: vec![f32::INFINITY; fan.len()],
            fan,
            cast,
            mount: params.mount_rad(),
            rng,
            noise,
            dropout,
            always_dropped: p >= 1.0,
            next: 0,
            time: f64::NAN,
            scans: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LidarParams {
        &self.params
    }

    /// The beams' geometry in the sensor's frame.
    pub fn fan(&self) -> &Fan {
        &self.fan
    }

    /// The sensor's pose on the robot, `[x m, y m, yaw rad]` about P0.
    pub fn mount(&self) -> [f64; 3] {
        self.mount
    }

    /// The number of scans taken so far.
    pub fn scans(&self) -> u64 {
        self.scans
    }

    /// True if a scan is due at time `t` (s): `t >= next / rate`, up to rounding.
    #[inline]
    pub fn due(&self, t: f64) -> bool {
        let at = self.next as f64 / self.params.rate;
        t >= at - 1e-9 * at.abs().max(1.0)
    }

    /// The sensor's world pose `[x m, y m, yaw rad]` for the robot at `pose = [x, y, theta]`
    /// (m, m, rad).
    pub fn sensor_pose(&self, pose: [f64; 3]) -> [f64; 3] {
        let (s, c) = libm::sincos(pose[2]);
        let [mx, my, myaw] = self.mount;
        [pose[0] + c * mx - s * my, pose[1] + s * mx + c * my, pose[2] + myaw]
    }

    /// Take a scan of `world` at time `t` (s) from the robot's true pose `pose = [x m, y m,
    /// theta rad]`, whether due or not, and move the schedule past `t`. No allocation.
    pub fn scan(&mut self, world: &World, pose: [f64; 3], t: f64) {
        let [x, y, yaw] = self.sensor_pose(pose);
        let p = &self.params;
        world.cast([x, y], yaw, t, p.range_max, &self.fan, &mut self.cast);
        let (lo, hi) = (p.range_min, p.range_max);
        for (out, &exact) in self.ranges.iter_mut().zip(self.cast.ranges()) {
            let dropped = match self.dropout {
                Some(th) => self.always_dropped || self.rng.next_u64() < th,
                None => false,
            };
            *out = if dropped {
                f32::NAN
            } else if exact > hi {
                f32::INFINITY
            } else {
                let r = match &self.noise {
                    Some(n) => exact + n.sample(&mut self.rng),
                    None => exact,
                };
                reading(r, lo, hi)
            };
        }
        self.time = t;
        self.scans += 1;
        self.next = self.next.saturating_add(1);
        if self.due(t) {
            // more than one scan per tick: on to the first scan not yet due
            let k = (t * self.params.rate).floor();
            self.next = if (0.0..1.8e19).contains(&k) { k as u64 + 1 } else { u64::MAX };
            for _ in 0..4 {
                if self.due(t) {
                    self.next = self.next.saturating_add(1);
                }
            }
        }
    }

    /// Take a scan if one is due at `t` ([`due`](Self::due), [`scan`](Self::scan)); true if
    /// it did.
    #[inline]
    pub fn scan_if_due(&mut self, world: &World, pose: [f64; 3], t: f64) -> bool {
        let due = self.due(t);
        if due {
            self.scan(world, pose, t);
        }
        due
    }

    /// The last scan, as the controller is handed it (REP 117, ranges `f32`, m; the time of
    /// the tick it was taken at, s; NaN before the first scan).
    pub fn view(&self) -> Scan<'_> {
        Scan {
            time: self.time,
            angle_min: self.fan.angle_min(),
            angle_increment: self.fan.increment(),
            range_min: self.params.range_min,
            range_max: self.params.range_max,
            mount: self.mount,
            ranges: &self.ranges,
        }
    }

    /// The last scan's exact ranges, before noise and dropouts, m (`inf`: nothing within
    /// `range_max`).
    pub fn exact_ranges(&self) -> &[f64] {
        self.cast.ranges()
    }

    /// The last scan's beam directions in the world (unit vectors).
    pub fn directions(&self) -> &[[f64; 2]] {
        self.cast.directions()
    }

    /// What the index's casts have cost so far (`world::CastStats`).
    pub fn stats(&self) -> crate::world::CastStats {
        self.cast.stats()
    }
}

/// What a beam that measured `r` (m) reports under REP 117: `-inf` below `lo`, `+inf` above
/// `hi`, else `r` as `f32`, moved by one `f32` step if the rounding took it out of `[lo, hi]`.
#[inline]
fn reading(r: f64, lo: f64, hi: f64) -> f32 {
    if r.is_nan() {
        return f32::NAN;
    }
    if r < lo {
        return f32::NEG_INFINITY;
    }
    if r > hi {
        return f32::INFINITY;
    }
    let v = r as f32;
    if f64::from(v) > hi && v > 0.0 {
        f32::from_bits(v.to_bits() - 1)
    } else if f64::from(v) < lo && v >= 0.0 {
        f32::from_bits(v.to_bits() + 1)
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_follow_rep_117_and_stay_in_range() {
        assert_eq!(reading(0.05, 0.1, 30.0), f32::NEG_INFINITY);
        assert_eq!(reading(-0.01, 0.0, 30.0), f32::NEG_INFINITY);
        assert_eq!(reading(30.001, 0.1, 30.0), f32::INFINITY);
        assert_eq!(reading(2.5, 0.1, 30.0), 2.5);
        assert!(reading(f64::NAN, 0.1, 30.0).is_nan());
        // 0.1 as f32 is 0.100000001...: above 0.1, kept
        assert!(f64::from(reading(0.1, 0.1, 30.0)) >= 0.1);
        // a range just below an f32-unfriendly range_max stays within it after rounding
        let hi = 0.3;
        let v = reading(hi, 0.1, hi);
        assert!(f64::from(v) <= hi && (f64::from(v) - hi).abs() < 1e-7, "{v}");
        let lo = 0.7;
        let v = reading(lo, lo, 30.0);
        assert!(f64::from(v) >= lo && (f64::from(v) - lo).abs() < 1e-7, "{v}");
    }
}
