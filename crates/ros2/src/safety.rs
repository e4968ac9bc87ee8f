//! The controller node's safety layer, free of DDS so it can be tested alone: it judges every
//! incoming state and the passing of time, and says when the efforts must be zero and why.
//!
//! - **Timeout**: no good state for longer than `timeout` (wall clock; default 3 periods)
//!   → zero efforts, repeated every period while it lasts.
//! - **Not finite**: a NaN or infinity in a field the controller reads → that state is
//!   rejected, zero efforts.
//! - **Time runs backwards**: a stamp earlier than the last good one → rejected, zero efforts.
//!
//! The node recovers at the next good state (a later stamp, finite fields). The controller's
//! clock is the stamps': `t = k Ts` with `k = round((stamp - stamp_0) / Ts)`, `stamp_0` the
//! first good state's; a state of the same tick as the last one is a duplicate (the node
//! answers it with the same command). After a timeout, or a gap of more than `timeout` in the
//! stamps, the controller restarts from the new measurement ([`Verdict::Step::restart`]): an
//! observer integrated across a long gap with one Euler step would not be trustworthy.

use std::time::{Duration, Instant};

/// Why the efforts are zero.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// No good state for `silent` (longer than the timeout).
    Timeout {
        /// How long since the last good state arrived.
        silent: Duration,
        /// The timeout.
        timeout: Duration,
    },
    /// A field of the state is NaN or infinite.
    NotFinite {
        /// Which field (`pose.pose.position.x`, ...).
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The stamp is earlier than the last good one.
    Backwards {
        /// The rejected stamp, ns.
        stamp: i64,
        /// The last good stamp, ns.
        last: i64,
    },
    /// A controller that sees through a lidar has no scan, or only one older than the scan
    /// timeout, at a good state ([`stale_scan`]).
    StaleScan {
        /// The state's stamp minus the last scan's, `None` before the first scan.
        age: Option<Duration>,
        /// The scan timeout.
        timeout: Duration,
    },
}

/// The scan check of a controller that sees through a lidar, at a good state stamped `state`
/// (ns): a fault when no scan was taken yet (`last_scan` `None`) or the last one is older than
/// `timeout` on the stamps' clock (`state - last_scan > timeout`). Its answer is a missing
/// state's: zero efforts (or a zero velocity), said in the diagnostics. The stamps' clock, not
/// the wall clock, so that a lockstep run or a simulation running faster than real time is
/// judged as the robot lives it; a lidar that stops while the states go on is caught at the
/// next state, and silence of both by the state timeout.
pub fn stale_scan(state: i64, last_scan: Option<i64>, timeout: Duration) -> Option<Fault> {
    match last_scan {
        None => Some(Fault::StaleScan { age: None, timeout }),
        Some(s) if state.saturating_sub(s) as i128 > timeout.as_nanos() as i128 => {
            Some(Fault::StaleScan { age: Some(Duration::from_nanos(state.saturating_sub(s) as u64)), timeout })
        }
        Some(_) => None,
    }
}

impl Fault {
    /// A short name for counters and diagnostics keys.
    pub fn kind(&self) -> &'static str {
        match self {
            Fault::Timeout { .. } => "timeout",
            Fault::NotFinite { .. } => "not_finite",
            Fault::Backwards { .. } => "time_backwards",
            Fault::StaleScan { .. } => "stale_scan",
        }
    }
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Fault::Timeout { silent, timeout } => write!(
                f,
                "no state for {:.3} ms (timeout {:.3} ms): zero efforts",
                silent.as_secs_f64() * 1e3,
                timeout.as_secs_f64() * 1e3
            ),
            Fault::NotFinite { field, value } => write!(f, "{field} is {value}: state rejected, zero efforts"),
            Fault::Backwards { stamp, last } => write!(
                f,
                "time ran backwards: stamp {:.9} s after {:.9} s: state rejected, zero efforts",
                *stamp as f64 * 1e-9,
                *last as f64 * 1e-9
            ),
            Fault::StaleScan { age: None, timeout } => {
                write!(f, "no scan yet (scan timeout {:.3} ms): zero efforts", timeout.as_secs_f64() * 1e3)
            }
            Fault::StaleScan { age: Some(age), timeout } => write!(
                f,
                "the last scan is {:.3} ms older than the state (scan timeout {:.3} ms): zero efforts",
                age.as_secs_f64() * 1e3,
                timeout.as_secs_f64() * 1e3
            ),
        }
    }
}

/// What to do with a state.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Step the controller at `t = k Ts` with `dt = ticks Ts`.
    Step {
        /// The tick index `k` of the state.
        k: i64,
        /// Ticks since the previous good state (1 in a regular loop; 1 for the first).
        ticks: i64,
        /// Start the controller afresh from this measurement (the first state, or after a
        /// timeout or a long gap).
        restart: bool,
        /// The fault this state ends, if the efforts were zero until now.
        recovered: Option<Fault>,
    },
    /// The same tick as the last good state: answer with the last command.
    Duplicate,
    /// Rejected: publish zero efforts and say why.
    Reject(Fault),
}

/// Counts of what the guard saw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Good states stepped.
    pub stepped: u64,
    /// Duplicates answered again.
    pub duplicates: u64,
    /// States with a non-finite field.
    pub not_finite: u64,
    /// States stamped earlier than the last good one.
    pub backwards: u64,
    /// Timeouts (each silence counted once).
    pub timeouts: u64,
    /// Recoveries from a fault.
    pub recoveries: u64,
}

/// The safety layer's state.
#[derive(Clone, Debug)]
pub struct Guard {
    period_ns: f64,
    timeout: Duration,
    /// The first good stamp (ns), the origin of the controller's clock.
    origin: Option<i64>,
    /// The last good stamp (ns), its tick, and when it arrived.
    last: Option<(i64, i64, Instant)>,
    fault: Option<Fault>,
    /// The counters.
    pub counts: Counts,
}

impl Guard {
    /// A guard for a control period `period` (s) and a timeout.
    pub fn new(period: f64, timeout: Duration) -> Self {
        Guard { period_ns: period * 1e9, timeout, origin: None, last: None, fault: None, counts: Counts::default() }
    }

    /// The fault in force, if the efforts are zero now.
    pub fn fault(&self) -> Option<&Fault> {
        self.fault.as_ref()
    }

    /// The timeout.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// When the timeout fires if no good state arrives (`None` before the first state).
    pub fn deadline(&self) -> Option<Instant> {
        self.last.map(|(_, _, at)| at + self.timeout)
    }

    /// The first good stamp, ns: the origin of the controller's clock (`t = 0`).
    pub fn origin(&self) -> Option<i64> {
        self.origin
    }

    /// The last good stamp, ns.
    pub fn last_stamp(&self) -> Option<i64> {
        self.last.map(|(s, _, _)| s)
    }

    /// When the last good state arrived.
    pub fn last_arrival(&self) -> Option<Instant> {
        self.last.map(|(_, _, at)| at)
    }

    /// Judge a state stamped `stamp` (ns) that arrived at `now`, whose fields the controller
    /// reads are `fields` (name, value).
    pub fn on_state(&mut self, stamp: i64, fields: &[(&'static str, f64)], now: Instant) -> Verdict {
        if let Some(&(field, value)) = fields.iter().find(|(_, v)| !v.is_finite()) {
            self.counts.not_finite += 1;
            return self.reject(Fault::NotFinite { field, value });
        }
        let origin = *self.origin.get_or_insert(stamp);
        let k = ((stamp - origin) as f64 / self.period_ns).round() as i64;
        let (ticks, long_gap) = match self.last {
            Some((last, _, _)) if stamp < last => {
                self.counts.backwards += 1;
                return self.reject(Fault::Backwards { stamp, last });
            }
            Some((_, k_last, _)) if k == k_last => {
                self.counts.duplicates += 1;
                self.last = Some((stamp, k, now));
                return if self.fault.is_none() { Verdict::Duplicate } else { self.recover(k, 0, false) };
            }
            Some((_, k_last, _)) => {
                let ticks = k - k_last;
                (ticks, ticks as f64 * self.period_ns > self.timeout.as_nanos() as f64)
            }
            None => (1, true),
        };
        self.last = Some((stamp, k, now));
        self.recover(k, ticks, long_gap)
    }

    fn recover(&mut self, k: i64, ticks: i64, long_gap: bool) -> Verdict {
        let recovered = self.fault.take();
        if recovered.is_some() {
            self.counts.recoveries += 1;
        }
        let restart = long_gap || matches!(recovered, Some(Fault::Timeout { .. }));
        self.counts.stepped += 1;
        Verdict::Step { k, ticks: ticks.max(1), restart, recovered }
    }

    fn reject(&mut self, f: Fault) -> Verdict {
        // a rejected state does not end a timeout: its silence goes on
        if !matches!(self.fault, Some(Fault::Timeout { .. })) {
            self.fault = Some(f.clone());
        }
        Verdict::Reject(f)
    }

    /// The passing of time: a fault when no good state arrived for longer than the timeout
    /// (`Some` at every call while the silence lasts; counted once).
    pub fn on_timer(&mut self, now: Instant) -> Option<Fault> {
        let (_, _, at) = self.last?;
        let silent = now.saturating_duration_since(at);
        if silent <= self.timeout {
            return None;
        }
        let f = Fault::Timeout { silent, timeout: self.timeout };
        if !matches!(self.fault, Some(Fault::Timeout { .. })) {
            self.counts.timeouts += 1;
        }
        self.fault = Some(f.clone());
        Some(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    fn ok(x: f64) -> [(&'static str, f64); 1] {
        [("x", x)]
    }

    #[test]
    fn ticks_come_from_the_stamps() {
        let t0 = Instant::now();
        let mut g = Guard::new(1e-3, Duration::from_millis(3));
        let base = 1_700_000_000 * 1_000 * MS; // a wall-clock stamp
        assert_eq!(g.on_state(base, &ok(0.0), t0), Verdict::Step { k: 0, ticks: 1, restart: true, recovered: None });
        // jitter of a fraction of a period rounds to the tick
        assert_eq!(
            g.on_state(base + MS + 300_000, &ok(0.0), t0),
            Verdict::Step { k: 1, ticks: 1, restart: false, recovered: None }
        );
        assert_eq!(g.on_state(base + MS + 400_000, &ok(0.0), t0), Verdict::Duplicate);
        // a skipped state: two ticks
        assert_eq!(
            g.on_state(base + 3 * MS, &ok(0.0), t0),
            Verdict::Step { k: 3, ticks: 2, restart: false, recovered: None }
        );
        // a gap longer than the timeout restarts the controller
        assert_eq!(
            g.on_state(base + 10 * MS, &ok(0.0), t0),
            Verdict::Step { k: 10, ticks: 7, restart: true, recovered: None }
        );
        assert_eq!(g.counts.stepped, 4);
        assert_eq!(g.counts.duplicates, 1);
    }

    #[test]
    fn nan_and_backwards_are_rejected_and_recovered_from() {
        let t0 = Instant::now();
        let mut g = Guard::new(1e-3, Duration::from_millis(3));
        g.on_state(0, &ok(0.0), t0);
        g.on_state(MS, &ok(0.0), t0);
        let v = g.on_state(2 * MS, &[("x", 1.0), ("twist.twist.linear.x", f64::NAN)], t0);
        let Verdict::Reject(f) = v else { panic!("{v:?}") };
        assert_eq!(f.kind(), "not_finite");
        assert!(f.to_string().contains("twist.twist.linear.x is NaN"), "{f}");
        assert_eq!(g.fault().map(Fault::to_string), Some(f.to_string()));
        let back = g.on_state(0, &ok(0.0), t0);
        assert_eq!(back, Verdict::Reject(Fault::Backwards { stamp: 0, last: MS }));
        assert!(back_msg(&back).contains("time ran backwards"));
        // good data returns: recovery, no restart after a short fault
        let v = g.on_state(3 * MS, &ok(0.0), t0);
        let Verdict::Step { k: 3, ticks: 2, restart: false, recovered: Some(Fault::Backwards { .. }) } = v else {
            panic!("{v:?}")
        };
        assert!(g.fault().is_none());
        assert_eq!((g.counts.not_finite, g.counts.backwards, g.counts.recoveries), (1, 1, 1));
    }

    fn back_msg(v: &Verdict) -> String {
        match v {
            Verdict::Reject(f) => f.to_string(),
            _ => String::new(),
        }
    }

    #[test]
    fn a_scan_older_than_the_scan_timeout_is_a_fault() {
        let ms = Duration::from_millis;
        let f = stale_scan(5 * MS, None, ms(150)).unwrap();
        assert_eq!(f.kind(), "stale_scan");
        assert_eq!(f.to_string(), "no scan yet (scan timeout 150.000 ms): zero efforts");
        assert_eq!(stale_scan(150 * MS, Some(0), ms(150)), None); // exactly the timeout: still good
        let f = stale_scan(151 * MS, Some(0), ms(150)).unwrap();
        assert!(f.to_string().starts_with("the last scan is 151.000 ms older than the state"), "{f}");
        // a scan stamped after the state is not stale
        assert_eq!(stale_scan(0, Some(10 * MS), ms(150)), None);
    }

    #[test]
    fn timeout_fires_after_the_timeout_and_restarts_on_recovery() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mut g = Guard::new(1e-3, ms(3));
        assert_eq!(g.on_timer(t0 + ms(100)), None); // nothing before the first state
        g.on_state(0, &ok(0.0), t0);
        assert_eq!(g.deadline(), Some(t0 + ms(3)));
        assert_eq!(g.on_timer(t0 + ms(3)), None);
        let f = g.on_timer(t0 + ms(3) + Duration::from_micros(1)).unwrap();
        assert_eq!(f.kind(), "timeout");
        assert!(f.to_string().starts_with("no state for 3.001 ms (timeout 3.000 ms)"), "{f}");
        g.on_timer(t0 + ms(5));
        assert_eq!(g.counts.timeouts, 1);
        // a NaN state during the silence does not end it
        assert!(matches!(g.on_state(5 * MS, &ok(f64::NAN), t0 + ms(5)), Verdict::Reject(_)));
        assert_eq!(g.fault().map(Fault::kind), Some("timeout"));
        let v = g.on_state(6 * MS, &ok(0.0), t0 + ms(6));
        let Verdict::Step { k: 6, restart: true, recovered: Some(Fault::Timeout { .. }), .. } = v else {
            panic!("{v:?}")
        };
        assert_eq!(g.on_timer(t0 + ms(7)), None);
    }
}
