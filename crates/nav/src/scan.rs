//! A range scan as the controller is handed it: the geometry and conventions of ROS's
//! `sensor_msgs/LaserScan` and REP 117, whoever cast the beams (wmr's simulated lidar, a ROS 2
//! driver, another simulator, a C program).
//!
//! Beam `i` points at `angle_min + i * angle_increment` in the sensor's frame (never from a
//! table); the sensor sits at `mount = (x, y, yaw)` in the robot's frame about P0. A range is
//!
//! - finite, in `[range_min, range_max]`: a return at that distance;
//! - `+inf`: no return within `range_max` (the beam saw free space up to there);
//! - `-inf`: an object nearer than `range_min` (too near to measure);
//! - NaN: an erroneous or missing reading (a dropout): no information at all.
//!
//! A finite range outside `[range_min, range_max]` is read as `-inf` below and `+inf` above, as
//! drivers that clamp do; a negative finite range is an error ([`ScanError`]).

use core::fmt;

/// A borrowed scan: its geometry, its time and its ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scan<'a> {
    /// When the scan was taken, s, on the controller's clock.
    pub time: f64,
    /// The angle of the first beam in the sensor's frame, rad.
    pub angle_min: f64,
    /// The angle from one beam to the next, rad (positive: counter-clockwise).
    pub angle_increment: f64,
    /// The nearest range the sensor measures, m.
    pub range_min: f64,
    /// The farthest range the sensor measures, m.
    pub range_max: f64,
    /// The sensor's pose on the robot, `[x m, y m, yaw rad]` about P0.
    pub mount: [f64; 3],
    /// One range per beam, m (module docs).
    pub ranges: &'a [f32],
}

/// Why a scan is refused. A refused scan changes nothing: the controller keeps what it knew.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScanError {
    /// No beams.
    Empty,
    /// More beams than the controller was built for (`(got, capacity)`).
    TooManyBeams(usize, usize),
    /// A number of the geometry (time, angles, range limits, mount) is NaN or infinite.
    NonFiniteGeometry,
    /// `angle_increment` is zero, or the beams span more than one turn.
    BadAngles,
    /// `range_min` is negative or not below `range_max`.
    BadRangeLimits,
    /// Beam `i` has a negative finite range.
    NegativeRange(usize),
    /// The scan's time is later than the controller's step it is handed with (`(scan, now)`, s).
    FromTheFuture(f64, f64),
    /// The number of ranges is not the one the angles describe (`(ranges, beams)`: a
    /// `LaserScan`'s `angle_min`, `angle_max` and `angle_increment` give
    /// `round((angle_max - angle_min) / angle_increment) + 1` beams; [`Scan::check_angle_max`]).
    LengthMismatch(usize, i64),
}

impl ScanError {
    /// The error's name, as the bindings print it (`empty`, `too_many_beams`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            ScanError::Empty => "empty",
            ScanError::TooManyBeams(..) => "too_many_beams",
            ScanError::NonFiniteGeometry => "non_finite_geometry",
            ScanError::BadAngles => "bad_angles",
            ScanError::BadRangeLimits => "bad_range_limits",
            ScanError::NegativeRange(_) => "negative_range",
            ScanError::FromTheFuture(..) => "from_the_future",
            ScanError::LengthMismatch(..) => "length_mismatch",
        }
    }
}

impl fmt::Display for ScanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ScanError::Empty => write!(f, "the scan has no beams"),
            ScanError::TooManyBeams(n, cap) => write!(f, "the scan has {n} beams; this controller takes at most {cap}"),
            ScanError::NonFiniteGeometry => write!(f, "the scan's time, angles, range limits or mount are not finite"),
            ScanError::BadAngles => {
                write!(
                    f,
                    "angle_increment is zero or the beams span more than one turn (angle_min + i * angle_increment)"
                )
            }
            ScanError::BadRangeLimits => write!(f, "range_min must be >= 0 and below range_max"),
            ScanError::NegativeRange(i) => write!(f, "beam {i} has a negative range"),
            ScanError::FromTheFuture(t, now) => write!(f, "the scan's time {t} s is later than the step's {now} s"),
            ScanError::LengthMismatch(n, beams) => write!(
                f,
                "the scan has {n} ranges but its angles describe {beams} beams (angle_min, angle_max, angle_increment)"
            ),
        }
    }
}

/// What one beam says (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reading {
    /// A return at this range, m.
    Hit(f64),
    /// No return within `range_max`: free up to there.
    Free,
    /// Something nearer than `range_min`.
    TooNear,
    /// No information.
    Unknown,
}

impl Scan<'_> {
    /// Check the scan against REP 117 and against a controller that takes at most `capacity`
    /// beams, at the controller's time `now` (s).
    pub fn check(&self, capacity: usize, now: f64) -> Result<(), ScanError> {
        let n = self.ranges.len();
        if n == 0 {
            return Err(ScanError::Empty);
        }
        if n > capacity {
            return Err(ScanError::TooManyBeams(n, capacity));
        }
        let geometry = [self.time, self.angle_min, self.angle_increment, self.range_min, self.range_max];
        if !geometry.iter().chain(&self.mount).all(|v| v.is_finite()) {
            return Err(ScanError::NonFiniteGeometry);
        }
        let span = libm::fabs(self.angle_increment) * (n - 1) as f64;
        if self.angle_increment == 0.0 || span > core::f64::consts::TAU * (1.0 + 1e-9) {
            return Err(ScanError::BadAngles);
        }
        if !(self.range_min >= 0.0 && self.range_min < self.range_max) {
            return Err(ScanError::BadRangeLimits);
        }
        if let Some(i) = self.ranges.iter().position(|r| r.is_finite() && *r < 0.0) {
            return Err(ScanError::NegativeRange(i));
        }
        if self.time > now {
            return Err(ScanError::FromTheFuture(self.time, now));
        }
        Ok(())
    }

    /// Check that the ranges are as many as the beams from `angle_min` to a `LaserScan`'s
    /// `angle_max` every `angle_increment` describe: `round((angle_max - angle_min) /
    /// angle_increment) + 1` (the rounding absorbs the `f32` angles of ROS messages). Use it
    /// beside [`check`](Self::check) when the scan comes with an `angle_max`.
    pub fn check_angle_max(&self, angle_max: f64) -> Result<(), ScanError> {
        if !(angle_max.is_finite() && self.angle_min.is_finite() && self.angle_increment.is_finite()) {
            return Err(ScanError::NonFiniteGeometry);
        }
        if self.angle_increment == 0.0 {
            return Err(ScanError::BadAngles);
        }
        let steps = libm::round((angle_max - self.angle_min) / self.angle_increment);
        let beams = if steps.abs() < 1e15 { steps as i64 + 1 } else { i64::MAX };
        if beams != self.ranges.len() as i64 {
            return Err(ScanError::LengthMismatch(self.ranges.len(), beams));
        }
        Ok(())
    }

    /// What beam `i` says.
    #[inline]
    pub fn reading(&self, i: usize) -> Reading {
        let r = self.ranges[i] as f64;
        if r.is_nan() {
            Reading::Unknown
        } else if r < self.range_min {
            Reading::TooNear
        } else if r > self.range_max {
            Reading::Free
        } else {
            Reading::Hit(r)
        }
    }

    /// The angle of beam `i` in the sensor's frame, rad.
    #[inline]
    pub fn angle(&self, i: usize) -> f64 {
        self.angle_min + i as f64 * self.angle_increment
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: &[f32]) -> Scan<'_> {
        Scan {
            time: 1.0,
            angle_min: -1.0,
            angle_increment: 0.5,
            range_min: 0.1,
            range_max: 10.0,
            mount: [0.1, 0.0, 0.0],
            ranges,
        }
    }

    #[test]
    fn rep_117_readings() {
        let r = [2.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 0.05, 12.0];
        let s = scan(&r);
        assert_eq!(s.check(720, 1.0), Ok(()));
        let got: Vec<Reading> = (0..r.len()).map(|i| s.reading(i)).collect();
        assert_eq!(
            got,
            [Reading::Hit(2.0), Reading::Free, Reading::TooNear, Reading::Unknown, Reading::TooNear, Reading::Free]
        );
        assert_eq!(s.angle(4), 1.0);
    }

    #[test]
    fn bad_scans_are_named() {
        let r = [1.0f32; 4];
        assert_eq!(scan(&[]).check(8, 1.0), Err(ScanError::Empty));
        assert_eq!(scan(&r).check(3, 1.0), Err(ScanError::TooManyBeams(4, 3)));
        assert_eq!(Scan { angle_increment: 0.0, ..scan(&r) }.check(8, 1.0), Err(ScanError::BadAngles));
        assert_eq!(Scan { angle_increment: 3.0, ..scan(&r) }.check(8, 1.0), Err(ScanError::BadAngles));
        assert_eq!(Scan { range_min: 20.0, ..scan(&r) }.check(8, 1.0), Err(ScanError::BadRangeLimits));
        assert_eq!(Scan { time: f64::NAN, ..scan(&r) }.check(8, 1.0), Err(ScanError::NonFiniteGeometry));
        assert_eq!(scan(&[1.0, -0.5]).check(8, 1.0), Err(ScanError::NegativeRange(1)));
        assert_eq!(scan(&r).check(8, 0.5), Err(ScanError::FromTheFuture(1.0, 0.5)));
        assert_eq!(ScanError::NegativeRange(1).name(), "negative_range");
        // angle_max: -1 + 3 * 0.5 = 0.5 for 4 beams; an f32-rounded angle_max still counts 4
        assert_eq!(scan(&r).check_angle_max(0.5), Ok(()));
        assert_eq!(scan(&r).check_angle_max(0.5f32 as f64 + 1e-7), Ok(()));
        assert_eq!(scan(&r).check_angle_max(1.0), Err(ScanError::LengthMismatch(4, 5)));
        assert_eq!(scan(&r).check_angle_max(-2.0), Err(ScanError::LengthMismatch(4, -1)));
        assert_eq!(scan(&r).check_angle_max(f64::INFINITY), Err(ScanError::NonFiniteGeometry));
        assert_eq!(Scan { angle_increment: 0.0, ..scan(&r) }.check_angle_max(0.5), Err(ScanError::BadAngles));
    }
}
