//! The navigation benchmark's columns of `episodes.csv` and its score.
//!
//! A sweep whose scenario has a goal reference (or a cellular world, which sets one) is a
//! navigation benchmark: each record says whether the goal was reached, in what time, the
//! reference time `t_opt`, the score, and what the world was. `docs/navigation-benchmark.md`
//! says what each means.
//!
//! The score is the BARN challenge's (Xiao et al., "Autonomous ground navigation in highly
//! constrained spaces: lessons learned from the BARN challenge at ICRA 2022"):
//! `score = success * t_opt / clip(t, 2 t_opt, 8 t_opt)`, with `t` the time to the goal.
//! A success scores between 1/8 and 1/2; every failure scores 0.

/// The columns of [`wmr_sim::Summary`] that only goal runs and worlds with moving obstacles have
/// (`time_to_goal`, s; `contacts_driving` and `contacts_at_rest`, contact events with obstacles
/// while the robot moved, |v| >= 0.05 m/s, or stood). They are never metric columns: a sweep
/// writes them in its navigation or people columns, so the files of sweeps without either stay
/// as they were.
pub const GOAL_METRICS: [&str; 3] = ["time_to_goal", "contacts_driving", "contacts_at_rest"];

/// The navigation columns of `episodes.csv`, after `failure`, in a sweep with a goal:
/// `reached` (bool: the run ended on the goal), `time_to_goal` (s, empty when not reached),
/// `t_opt` (s), `score`, `timeout` (bool: not reached by `simulation.duration`, no collision,
/// not diverged), `contacts_driving`, `contacts_at_rest` (counts, empty without moving
/// obstacles), `narrowest_gap` and `path_length` (m, the cellular world's; empty without one),
/// `fill` and `smoothing` (the cellular world's knobs as drawn), `people` (how many
/// `[random_people]` added; empty without that table).
pub const NAV_COLUMNS: [&str; 12] = [
    "reached",
    "time_to_goal",
    "t_opt",
    "score",
    "timeout",
    "contacts_driving",
    "contacts_at_rest",
    "narrowest_gap",
    "path_length",
    "fill",
    "smoothing",
    "people",
];

/// The columns after `failure` in a sweep with `[random_people]` but no goal.
pub const PEOPLE_COLUMNS: [&str; 3] = ["people", "contacts_driving", "contacts_at_rest"];

/// The speed of `t_opt` where the world gives no path, m/s: the straight line from the start
/// to the goal at 2 m/s (the same speed as a cellular world's shortest way).
pub const STRAIGHT_SPEED: f64 = crate::cellular::T_OPT_SPEED;

/// Which extra columns a sweep's `episodes.csv` has after `failure`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Columns {
    /// None: the columns of sweeps before goals existed.
    None,
    /// [`PEOPLE_COLUMNS`]: people on a timed reference.
    People,
    /// [`NAV_COLUMNS`]: a goal.
    Navigation,
}

impl Columns {
    /// The column names.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Columns::None => &[],
            Columns::People => &PEOPLE_COLUMNS,
            Columns::Navigation => &NAV_COLUMNS,
        }
    }
}

/// The benchmark's score of one episode: `t_opt / clip(t, 2 t_opt, 8 t_opt)` for a success
/// that took `t` seconds (s), 0 for a failure. NaN when `t_opt` is not a positive number.
pub fn score(success: bool, t: f64, t_opt: f64) -> f64 {
    if !(t_opt > 0.0 && t_opt.is_finite()) {
        return f64::NAN;
    }
    if !success {
        return 0.0;
    }
    // a NaN time clips to the floor: a success always scores at least 1/8
    let t = if t.is_nan() { 8.0 * t_opt } else { t.clamp(2.0 * t_opt, 8.0 * t_opt) };
    t_opt / t
}

/// `t_opt` without a world's path: the straight line from `start` to `goal` (m) at
/// [`STRAIGHT_SPEED`], s.
pub fn straight_t_opt(start: [f64; 2], goal: [f64; 2]) -> f64 {
    (goal[0] - start[0]).hypot(goal[1] - start[1]) / STRAIGHT_SPEED
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn score_hand_values() {
        // t_opt = 5 s: the clip is [10 s, 40 s]
        assert_eq!(score(true, 3.0, 5.0), 0.5, "faster than 2 t_opt: the ceiling");
        assert_eq!(score(true, 10.0, 5.0), 0.5);
        assert_eq!(score(true, 20.0, 5.0), 0.25);
        assert_eq!(score(true, 40.0, 5.0), 0.125);
        assert_eq!(score(true, 100.0, 5.0), 0.125, "slower than 8 t_opt: the floor");
        assert_eq!(score(false, 20.0, 5.0), 0.0);
        assert_eq!(score(false, f64::NAN, 5.0), 0.0);
        assert_eq!(score(true, f64::NAN, 5.0), 0.125);
        assert!(score(true, 20.0, 0.0).is_nan() && score(false, 20.0, f64::NAN).is_nan());
        // 16 s for t_opt = 4.5 s
        assert!((score(true, 16.0, 4.5) - 4.5 / 16.0).abs() < 1e-15);
        assert_eq!(straight_t_opt([0.0, 0.0], [3.0, 4.0]), 2.5);
    }
}
