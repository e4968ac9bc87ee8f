//! Logged rows and where they go. The simulator streams one [`Row`] per logged tick into a
//! [`Sink`]; nothing holds the whole trajectory unless a sink chooses to.

use std::io::{self, Write};

use wmr_nav::local_map::LocalMap;
use wmr_nav::scan::Scan;

/// One logged tick (SPEC S11). Everything is at `t_k`; the state is the true one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Time, s.
    pub t: f64,
    /// True x of P0, m.
    pub x: f64,
    /// True y of P0, m.
    pub y: f64,
    /// True heading, rad (continuous, not wrapped).
    pub theta: f64,
    /// True forward speed, m/s.
    pub v: f64,
    /// True turning rate, rad/s.
    pub omega: f64,
    /// Reference x, m.
    pub x_ref: f64,
    /// Reference y, m.
    pub y_ref: f64,
    /// Reference heading, rad.
    pub theta_ref: f64,
    /// `x - x_ref`, m.
    pub e_x: f64,
    /// `y - y_ref`, m.
    pub e_y: f64,
    /// `wrap(theta - theta_ref)`, rad.
    pub e_theta: f64,
    /// Reference forward speed from the kinematic law, m/s.
    pub v_r: f64,
    /// Reference turning rate from the kinematic law, rad/s.
    pub omega_r: f64,
    /// Applied right-wheel torque, N m.
    pub tau_r: f64,
    /// Applied left-wheel torque, N m.
    pub tau_l: f64,
    /// ESO velocity estimate `x1_hat` (forward), m/s; 0 without observer.
    pub eso_v: f64,
    /// ESO turning-rate estimate, rad/s; 0 without observer.
    pub eso_omega: f64,
    /// ESO lumped-term estimate `x2_hat` (forward), m/s^2; 0 without observer.
    pub eso_f_v: f64,
    /// ESO lumped-term estimate (turning), rad/s^2; 0 without observer.
    pub eso_f_omega: f64,
    /// Smallest surface distance over obstacles minus the footprint radius, m (inf without obstacles).
    pub clearance: f64,
    /// True lumped term `x2 = nu' - u` (forward), m/s^2.
    pub f_v: f64,
    /// True lumped term (turning), rad/s^2.
    pub f_omega: f64,
    /// Smallest surface distance `L` over obstacles, m (inf without obstacles).
    pub distance: f64,
    /// Heading error of the kinematic law `e_th = wrap(theta - theta_a)`, rad (measured pose).
    pub e_heading: f64,
    /// Total avoidance potential seen by the controller, dimensionless.
    pub potential: f64,
}

/// Column names, in the order of [`Row::values`]. The first 21 are SPEC S11's.
pub const COLUMNS: [&str; 26] = [
    "t",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "x_ref",
    "y_ref",
    "theta_ref",
    "e_x",
    "e_y",
    "e_theta",
    "v_r",
    "omega_r",
    "tau_r",
    "tau_l",
    "eso_v",
    "eso_omega",
    "eso_f_v",
    "eso_f_omega",
    "clearance",
    "f_v",
    "f_omega",
    "distance",
    "e_heading",
    "potential",
];

impl Row {
    /// The values in the order of [`COLUMNS`].
    #[inline]
    pub fn values(&self) -> [f64; 26] {
        [
            self.t,
            self.x,
            self.y,
            self.theta,
            self.v,
            self.omega,
            self.x_ref,
            self.y_ref,
            self.theta_ref,
            self.e_x,
            self.e_y,
            self.e_theta,
            self.v_r,
            self.omega_r,
            self.tau_r,
            self.tau_l,
            self.eso_v,
            self.eso_omega,
            self.eso_f_v,
            self.eso_f_omega,
            self.clearance,
            self.f_v,
            self.f_omega,
            self.distance,
            self.e_heading,
            self.potential,
        ]
    }

    /// Inverse of [`values`](Self::values).
    pub fn from_values(v: &[f64; 26]) -> Self {
        Row {
            t: v[0],
            x: v[1],
            y: v[2],
            theta: v[3],
            v: v[4],
            omega: v[5],
            x_ref: v[6],
            y_ref: v[7],
            theta_ref: v[8],
            e_x: v[9],
            e_y: v[10],
            e_theta: v[11],
            v_r: v[12],
            omega_r: v[13],
            tau_r: v[14],
            tau_l: v[15],
            eso_v: v[16],
            eso_omega: v[17],
            eso_f_v: v[18],
            eso_f_omega: v[19],
            clearance: v[20],
            f_v: v[21],
            f_omega: v[22],
            distance: v[23],
            e_heading: v[24],
            potential: v[25],
        }
    }
}

/// What the controller believed at a tick with a scan (`sensors.perception = "lidar"`): its
/// local map as it stood after that tick's control step, and the path its planner followed
/// then. Read-only views into the control session: nothing in them changes a number of the run.
#[derive(Clone, Copy, Debug)]
pub struct Belief<'a> {
    /// The tick's time `t_k`, s.
    pub time: f64,
    /// The controller's local map ([`LocalMap::stored`]: its points in the world frame, m).
    pub map: &'a LocalMap,
    /// The planned path the reference follows, world frame, m: the goal planner's, or the
    /// detour planner's while it guides; empty without one.
    pub path: &'a [[f64; 2]],
}

/// Where logged rows go.
pub trait Sink {
    /// Take one row.
    fn row(&mut self, row: &Row) -> io::Result<()>;
    /// Take one lidar scan (as the controller was handed it), in the world frame through the
    /// robot's true pose `pose = [x m, y m, theta rad]` at the scan's time. Sinks that keep only
    /// rows ignore it.
    fn scan(&mut self, scan: &Scan<'_>, pose: [f64; 3]) -> io::Result<()> {
        let _ = (scan, pose);
        Ok(())
    }
    /// Take what the controller believed at a tick with a scan ([`Belief`]), right after that
    /// tick's [`scan`](Self::scan); only when the controller sees through a lidar
    /// (`sensors.perception = "lidar"`). Sinks that do not draw it ignore it.
    fn belief(&mut self, belief: &Belief<'_>) -> io::Result<()> {
        let _ = belief;
        Ok(())
    }
    /// Flush whatever is buffered (called at the end of a run, also after a divergence).
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Discards every row (for benchmarks and sweeps).
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl Sink for NullSink {
    #[inline]
    fn row(&mut self, _row: &Row) -> io::Result<()> {
        Ok(())
    }
}

/// Writes rows as CSV with a header, every number in its shortest round-trip form.
pub struct CsvSink<W: Write> {
    out: csv::Writer<W>,
    buf: ryu::Buffer,
}

impl<W: Write> CsvSink<W> {
    /// A sink writing to `w` (buffered internally); writes the header row at once.
    pub fn new(w: W) -> io::Result<Self> {
        let mut out = csv::WriterBuilder::new().buffer_capacity(1 << 16).from_writer(w);
        out.write_record(COLUMNS).map_err(io::Error::other)?;
        Ok(Self { out, buf: ryu::Buffer::new() })
    }

    /// Flush and return the inner writer.
    pub fn into_inner(self) -> io::Result<W> {
        self.out.into_inner().map_err(|e| io::Error::other(e.to_string()))
    }
}

/// Format an f64 the way the CSV does: shortest round-trip, `inf`/`-inf`/`NaN` for non-finite.
#[inline]
pub fn format_f64(buf: &mut ryu::Buffer, x: f64) -> &str {
    if x.is_finite() {
        buf.format_finite(x)
    } else if x.is_nan() {
        "NaN"
    } else if x > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

impl<W: Write> Sink for CsvSink<W> {
    #[inline]
    fn row(&mut self, row: &Row) -> io::Result<()> {
        for v in row.values() {
            self.out.write_field(format_f64(&mut self.buf, v)).map_err(io::Error::other)?;
        }
        self.out.write_record(None::<&[u8]>).map_err(io::Error::other)
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// Keeps at most about `capacity` rows, evenly spaced, for figures: memory stays bounded
/// however long the run.
#[derive(Clone, Debug)]
pub struct Decimator {
    /// Rows kept so far.
    pub rows: Vec<Row>,
    stride: u64,
    seen: u64,
    last: Option<Row>,
}

impl Decimator {
    /// Keep every `stride`-th row offered (the last row is always kept by [`finish`](Sink::finish)).
    pub fn with_stride(stride: u64) -> Self {
        Self { rows: Vec::new(), stride: stride.max(1), seen: 0, last: None }
    }

    /// A decimator keeping about `capacity` of `expected` rows.
    pub fn for_rows(expected: u64, capacity: u64) -> Self {
        Self::with_stride(expected.div_ceil(capacity.max(1)))
    }
}

impl Sink for Decimator {
    #[inline]
    fn row(&mut self, row: &Row) -> io::Result<()> {
        if self.seen % self.stride == 0 {
            self.rows.push(*row);
            self.last = None;
        } else {
            self.last = Some(*row);
        }
        self.seen += 1;
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        if let Some(r) = self.last.take() {
            self.rows.push(r);
        }
        Ok(())
    }
}

/// One lidar scan as the figures and the report's replay draw it: where the sensor was and
/// where its beams hit, in the world frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KeptScan {
    /// The scan's time, s.
    pub t: f64,
    /// The sensor's position in the world, m.
    pub origin: [f64; 2],
    /// The hit points of the kept beams with a finite range, in beam order, m.
    pub hits: Vec<[f64; 2]>,
}

/// Keeps about `capacity` scans, evenly spaced in time, each with at most about `beams` of
/// its beams (evenly spaced over the fan), as world-frame hit points: memory stays bounded
/// however long the run. Rows are ignored.
#[derive(Clone, Debug)]
pub struct ScanKeeper {
    /// Scans kept so far.
    pub scans: Vec<KeptScan>,
    stride: u64,
    beams: usize,
    seen: u64,
}

impl ScanKeeper {
    /// Keep every `stride`-th scan offered, each thinned to at most about `beams` beams.
    pub fn with_stride(stride: u64, beams: usize) -> Self {
        Self { scans: Vec::new(), stride: stride.max(1), beams: beams.max(1), seen: 0 }
    }

    /// A keeper of about `capacity` of `expected` scans.
    pub fn for_scans(expected: u64, capacity: u64, beams: usize) -> Self {
        Self::with_stride(expected.div_ceil(capacity.max(1)), beams)
    }
}

impl Sink for ScanKeeper {
    #[inline]
    fn row(&mut self, _row: &Row) -> io::Result<()> {
        Ok(())
    }

    fn scan(&mut self, scan: &Scan<'_>, pose: [f64; 3]) -> io::Result<()> {
        let take = self.seen % self.stride == 0;
        self.seen += 1;
        if !take {
            return Ok(());
        }
        // the sensor's world pose from the robot's and the mount
        let (s, c) = libm::sincos(pose[2]);
        let [mx, my, myaw] = scan.mount;
        let (ox, oy, yaw) = (pose[0] + c * mx - s * my, pose[1] + s * mx + c * my, pose[2] + myaw);
        let n = scan.ranges.len();
        let every = n.div_ceil(self.beams).max(1);
        let mut hits = Vec::with_capacity(n.div_ceil(every));
        for (i, r) in scan.ranges.iter().enumerate().step_by(every) {
            let r = f64::from(*r);
            if r.is_finite() {
                let (sa, ca) = libm::sincos(yaw + scan.angle_min + i as f64 * scan.angle_increment);
                hits.push([ox + r * ca, oy + r * sa]);
            }
        }
        self.scans.push(KeptScan { t: scan.time, origin: [ox, oy], hits });
        Ok(())
    }
}

/// Sends every row to two sinks.
pub struct Tee<'a, A: Sink + ?Sized, B: Sink + ?Sized>(pub &'a mut A, pub &'a mut B);

impl<A: Sink + ?Sized, B: Sink + ?Sized> Sink for Tee<'_, A, B> {
    #[inline]
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.0.row(row)?;
        self.1.row(row)
    }

    fn scan(&mut self, scan: &Scan<'_>, pose: [f64; 3]) -> io::Result<()> {
        self.0.scan(scan, pose)?;
        self.1.scan(scan, pose)
    }

    fn belief(&mut self, belief: &Belief<'_>) -> io::Result<()> {
        self.0.belief(belief)?;
        self.1.belief(belief)
    }

    fn finish(&mut self) -> io::Result<()> {
        self.0.finish()?;
        self.1.finish()
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    #[inline]
    fn row(&mut self, row: &Row) -> io::Result<()> {
        (**self).row(row)
    }

    fn scan(&mut self, scan: &Scan<'_>, pose: [f64; 3]) -> io::Result<()> {
        (**self).scan(scan, pose)
    }

    fn belief(&mut self, belief: &Belief<'_>) -> io::Result<()> {
        (**self).belief(belief)
    }

    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_header_and_shortest_floats() {
        let mut s = CsvSink::new(Vec::new()).unwrap();
        s.row(&Row { t: 0.001, x: 1.0, clearance: f64::INFINITY, ..Default::default() }).unwrap();
        s.finish().unwrap();
        let text = String::from_utf8(s.into_inner().unwrap()).unwrap();
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("t,x,y,theta,v,omega,x_ref,y_ref,theta_ref,e_x,e_y,e_theta,v_r,omega_r,tau_r,tau_l,eso_v,eso_omega,eso_f_v,eso_f_omega,clearance,"));
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(&row[..3], &["0.001", "1.0", "0.0"]);
        assert_eq!(row[20], "inf");
    }

    #[test]
    fn decimator_keeps_first_and_last() {
        let mut d = Decimator::with_stride(3);
        for k in 0..10 {
            d.row(&Row { t: k as f64, ..Default::default() }).unwrap();
        }
        d.finish().unwrap();
        let ts: Vec<f64> = d.rows.iter().map(|r| r.t).collect();
        assert_eq!(ts, vec![0.0, 3.0, 6.0, 9.0]);
        let mut d = Decimator::with_stride(4);
        for k in 0..10 {
            d.row(&Row { t: k as f64, ..Default::default() }).unwrap();
        }
        d.finish().unwrap();
        assert_eq!(d.rows.last().unwrap().t, 9.0);
    }
}
