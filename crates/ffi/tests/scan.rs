//! The scan and goal functions of the C ABI, called through their C symbols: every bad scan
//! gets its documented code and leaves the controller exactly as it was (a twin that never saw
//! the bad scans steps to the same torques, bit for bit, afterwards); goals are refused with
//! their codes or change the plan.

use std::ptr;

use wmr::*;

const JACKAL: &str = include_str!("../../../sweeps/jackal.toml");

fn controller(toml: &str) -> *mut wmr_controller {
    let mut c = ptr::null_mut();
    // SAFETY: valid text and out-pointer.
    let s = unsafe { wmr_controller_new_from_toml(toml.as_ptr().cast(), toml.len(), ptr::null(), &mut c) };
    assert_eq!(s, wmr_status::WMR_OK);
    c
}

/// A 270 degree, 720-beam scan, at `time`.
fn scan(ranges: &[f32], time: f64) -> wmr_scan {
    let fov = 270f64.to_radians();
    wmr_scan {
        time,
        angle_min: -fov / 2.0,
        angle_max: fov / 2.0,
        angle_increment: fov / (ranges.len() - 1) as f64,
        range_min: 0.1,
        range_max: 30.0,
        mount: [0.12, 0.0, 0.0],
        ranges: ranges.as_ptr(),
        ranges_len: ranges.len(),
    }
}

/// A wall 0.35 m ahead of the sensor (0.26 m ahead of the footprint's front edge, within
/// `detection_distance`), the rest free.
fn wall() -> Vec<f32> {
    let fov = 270f64.to_radians();
    (0..720)
        .map(|i| {
            let a = -fov / 2.0 + fov * i as f64 / 719.0;
            if a.cos() > 0.3 {
                (0.35 / a.cos()) as f32
            } else {
                f32::INFINITY
            }
        })
        .collect()
}

const M0: [f64; 5] = [0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0];

fn step(c: *mut wmr_controller, t: f64, s: &wmr_scan) -> (wmr_status, [f64; 2]) {
    let mut tau = [f64::NAN; 2];
    // SAFETY: live handle, valid buffers; `s.ranges` outlives the call.
    let st = unsafe { wmr_controller_step_scan(c, t, M0.as_ptr(), 5, s, tau.as_mut_ptr(), 2) };
    (st, tau)
}

fn diagnostics(c: *mut wmr_controller) -> wmr_diagnostics {
    // SAFETY: live handle; zeroed is a valid wmr_diagnostics (status 0 = WMR_OK).
    let mut d: wmr_diagnostics = unsafe { std::mem::zeroed() };
    // SAFETY: live handle, writable out.
    assert_eq!(unsafe { wmr_controller_diagnostics(c, &mut d) }, wmr_status::WMR_OK);
    d
}

#[test]
fn a_refused_scan_changes_nothing() {
    let (a, b) = (controller(JACKAL), controller(JACKAL));
    let w = wall();
    for c in [a, b] {
        assert_eq!(step(c, 0.0, &scan(&w, 0.0)).0, wmr_status::WMR_OK);
    }
    let before = diagnostics(a);
    let mut neg = w.clone();
    neg[100] = -0.5;
    let too_many = vec![1.0f32; 4096];
    let good = scan(&w, 0.001);
    let cases: Vec<(wmr_scan, wmr_status)> = vec![
        (wmr_scan { ranges_len: 0, ..good }, wmr_status::WMR_ERR_SCAN_LENGTH_MISMATCH),
        (
            wmr_scan { ranges_len: 0, angle_max: good.angle_min - good.angle_increment, ..good },
            wmr_status::WMR_ERR_SCAN_EMPTY,
        ),
        (wmr_scan { ranges_len: 719, ..good }, wmr_status::WMR_ERR_SCAN_LENGTH_MISMATCH),
        (wmr_scan { angle_max: 1.0, ..good }, wmr_status::WMR_ERR_SCAN_LENGTH_MISMATCH),
        (scan(&too_many, 0.001), wmr_status::WMR_ERR_SCAN_TOO_MANY_BEAMS),
        (wmr_scan { time: f64::NAN, ..good }, wmr_status::WMR_ERR_SCAN_NON_FINITE_GEOMETRY),
        (wmr_scan { mount: [0.0, f64::INFINITY, 0.0], ..good }, wmr_status::WMR_ERR_SCAN_NON_FINITE_GEOMETRY),
        (wmr_scan { angle_increment: 0.0, ..good }, wmr_status::WMR_ERR_SCAN_BAD_ANGLES),
        (
            wmr_scan { angle_increment: 0.01, angle_min: 0.0, angle_max: 7.19, ..good },
            wmr_status::WMR_ERR_SCAN_BAD_ANGLES,
        ),
        (wmr_scan { range_min: -0.1, ..good }, wmr_status::WMR_ERR_SCAN_BAD_RANGE_LIMITS),
        (wmr_scan { range_min: 40.0, ..good }, wmr_status::WMR_ERR_SCAN_BAD_RANGE_LIMITS),
        (scan(&neg, 0.001), wmr_status::WMR_ERR_SCAN_NEGATIVE_RANGE),
        (scan(&w, 0.0011), wmr_status::WMR_ERR_SCAN_FROM_THE_FUTURE),
        (wmr_scan { ranges: ptr::null(), ..good }, wmr_status::WMR_ERR_NULL_ARGUMENT),
    ];
    for (i, (s, want)) in cases.iter().enumerate() {
        let (got, tau) = step(a, 0.001, s);
        assert_eq!(got, *want, "case {i}");
        assert!(tau[0].is_nan() && tau[1].is_nan(), "case {i}: torques written");
        assert_eq!(diagnostics(a), before, "case {i}: the controller changed");
    }
    // SAFETY: static NUL-terminated strings.
    let last = unsafe { std::ffi::CStr::from_ptr(wmr_last_error()) }.to_str().unwrap();
    assert!(last.contains("NULL"), "{last}");
    step(a, 0.001, &scan(&neg, 0.001));
    // SAFETY: as above.
    let last = unsafe { std::ffi::CStr::from_ptr(wmr_last_error()) }.to_str().unwrap();
    assert!(last.contains("beam 100 has a negative range"), "{last}");
    // NULL scan
    let mut tau = [0.0; 2];
    // SAFETY: NULL scan is checked.
    let st = unsafe { wmr_controller_step_scan(a, 0.001, M0.as_ptr(), 5, ptr::null(), tau.as_mut_ptr(), 2) };
    assert_eq!(st, wmr_status::WMR_ERR_NULL_ARGUMENT);
    // the twins step on from the same state, first without a scan (nothing of a refused scan
    // is pending), then with REP 117's infinities and NaN, which are accepted: same torques,
    // bit for bit
    let (mut ta, mut tb) = ([0.0; 2], [0.0; 2]);
    // SAFETY: live handles, valid buffers.
    unsafe {
        assert_eq!(wmr_controller_step(a, 0.001, M0.as_ptr(), 5, ta.as_mut_ptr(), 2), wmr_status::WMR_OK);
        assert_eq!(wmr_controller_step(b, 0.001, M0.as_ptr(), 5, tb.as_mut_ptr(), 2), wmr_status::WMR_OK);
    }
    assert_eq!(diagnostics(a), diagnostics(b));
    let mut odd = w.clone();
    (odd[0], odd[1], odd[2], odd[3]) = (f32::NAN, f32::NEG_INFINITY, 0.05, 50.0);
    let s = scan(&odd, 0.0015);
    let (sa, ta) = step(a, 0.002, &s);
    let (sb, tb) = step(b, 0.002, &s);
    assert_eq!((sa, sb), (wmr_status::WMR_OK, wmr_status::WMR_OK));
    assert_eq!(ta.map(f64::to_bits), tb.map(f64::to_bits));
    for k in 3..200 {
        let t = 0.001 * k as f64;
        let s = scan(&w, t - 0.0005);
        let (sa, ta) = step(a, t, &s);
        let (sb, tb) = step(b, t, &s);
        assert_eq!((sa, sb), (wmr_status::WMR_OK, wmr_status::WMR_OK));
        assert_eq!(ta.map(f64::to_bits), tb.map(f64::to_bits), "k = {k}");
    }
    assert_eq!(diagnostics(a), diagnostics(b));
    // SAFETY: handles from _new, freed once.
    unsafe {
        wmr_controller_free(a);
        wmr_controller_free(b);
    }
}

#[test]
fn a_rejected_step_drops_its_scan_and_the_wall_is_seen() {
    let w = wall();
    let free = vec![f32::INFINITY; 720];
    // the same run, one controller shown the wall, the other free space
    let (a, b) = (controller(JACKAL), controller(JACKAL));
    step(a, 0.0, &scan(&w, 0.0));
    step(b, 0.0, &scan(&free, 0.0));
    let (p_wall, p_free) = (diagnostics(a).potential, diagnostics(b).potential);
    assert!(p_wall > 0.0 && p_free == 0.0, "the wall ahead is not seen: {p_wall} {p_free}");
    // a rejected step (time not increasing) drops its scan: the next step without a new scan
    // steps as a twin that never got it
    let (c, d) = (controller(JACKAL), controller(JACKAL));
    step(c, 0.0, &scan(&free, 0.0));
    step(d, 0.0, &scan(&free, 0.0));
    let (st, _) = step(c, 0.0, &scan(&w, 0.0));
    assert_eq!(st, wmr_status::WMR_REJECTED_TIME_NOT_INCREASING);
    // SAFETY: d's last rejection is mirrored by a plain rejected step, so both observers
    // assume zero torque
    let mut tau = [0.0; 2];
    let st = unsafe { wmr_controller_step(d, 0.0, M0.as_ptr(), 5, tau.as_mut_ptr(), 2) };
    assert_eq!(st, wmr_status::WMR_REJECTED_TIME_NOT_INCREASING);
    let (mut tc, mut td) = ([0.0; 2], [0.0; 2]);
    // SAFETY: live handles, valid buffers.
    unsafe {
        assert_eq!(wmr_controller_step(c, 0.001, M0.as_ptr(), 5, tc.as_mut_ptr(), 2), wmr_status::WMR_OK);
        assert_eq!(wmr_controller_step(d, 0.001, M0.as_ptr(), 5, td.as_mut_ptr(), 2), wmr_status::WMR_OK);
    }
    assert_eq!(tc.map(f64::to_bits), td.map(f64::to_bits));
    // SAFETY: handles from _new, freed once.
    unsafe {
        for h in [a, b, c, d] {
            wmr_controller_free(h);
        }
    }
}

#[test]
fn goals_at_run_time() {
    let c = controller(JACKAL);
    // SAFETY: live handle (and NULL, which is checked).
    unsafe {
        assert_eq!(wmr_controller_set_goal(ptr::null_mut(), 1.0, 1.0, f64::NAN), wmr_status::WMR_ERR_NULL_ARGUMENT);
        assert_eq!(wmr_controller_set_goal(c, f64::NAN, 1.0, f64::NAN), wmr_status::WMR_ERR_NON_FINITE_GOAL);
        assert_eq!(wmr_controller_set_goal(c, 1.0, 1.0, f64::INFINITY), wmr_status::WMR_ERR_NON_FINITE_GOAL);
    }
    let free = vec![f32::INFINITY; 720];
    let twin = controller(JACKAL);
    for k in 0..50 {
        let t = 0.001 * k as f64;
        step(c, t, &scan(&free, t));
        step(twin, t, &scan(&free, t));
    }
    assert_eq!(diagnostics(c).ref_heading, diagnostics(twin).ref_heading);
    // the goal 8 m ahead becomes one 8 m to the right (east): the reference turns that way
    // SAFETY: live handle.
    assert_eq!(unsafe { wmr_controller_set_goal(c, 8.0, 0.0, 0.5) }, wmr_status::WMR_OK);
    step(c, 0.05, &scan(&free, 0.05));
    step(twin, 0.05, &scan(&free, 0.05));
    let (dc, dt) = (diagnostics(c), diagnostics(twin));
    assert!(dc.ref_heading.abs() < 1e-9, "{}", dc.ref_heading);
    assert!((dt.ref_heading - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{}", dt.ref_heading);
    // reset: back to the scenario's goal
    // SAFETY: live handles.
    unsafe {
        wmr_controller_reset(c);
        wmr_controller_reset(twin);
    }
    step(c, 0.0, &scan(&free, 0.0));
    step(twin, 0.0, &scan(&free, 0.0));
    assert_eq!(diagnostics(c), diagnostics(twin));
    // a controller following a clock's reference takes no goal
    let mut paper = ptr::null_mut();
    // SAFETY: valid name and out-pointer; live handle after.
    unsafe {
        assert_eq!(wmr_controller_new_from_name(c"paper".as_ptr(), ptr::null(), &mut paper), wmr_status::WMR_OK);
        assert_eq!(wmr_controller_set_goal(paper, 1.0, 1.0, f64::NAN), wmr_status::WMR_ERR_NOT_A_GOAL_CONTROLLER);
        let msg = std::ffi::CStr::from_ptr(wmr_last_error()).to_str().unwrap();
        assert!(msg.contains("kind = \"goal\""), "{msg}");
        for h in [c, twin, paper] {
            wmr_controller_free(h);
        }
    }
}

/// The last row a run logs.
struct Last(Option<wmr_sim::Row>);

impl wmr_sim::Sink for Last {
    fn row(&mut self, row: &wmr_sim::Row) -> std::io::Result<()> {
        self.0 = Some(*row);
        Ok(())
    }
}

/// The Jackal of sweeps/jackal.toml among a few posts between it and its goal.
fn jackal_among_posts() -> String {
    let posts = "obstacles = [\n  { kind = \"circle\", center = [0.3, 2.0], radius = 0.15 },\n  \
                 { kind = \"circle\", center = [-0.5, 3.5], radius = 0.2 },\n  \
                 { kind = \"rectangle\", center = [0.6, 5.0], size = [0.6, 0.3] },\n]\n";
    let text = JACKAL.replacen("obstacles = []", posts, 1);
    assert_ne!(text, JACKAL);
    text.replacen("duration = 100.0", "duration = 20.0", 1)
}

#[test]
fn a_lidar_loop_through_the_abi_ends_at_the_simulation_bit_for_bit() {
    let text = jackal_among_posts();
    let mut c = ptr::null_mut();
    // SAFETY: valid text, law name and out-pointer.
    let st = unsafe { wmr_controller_new_from_toml(text.as_ptr().cast(), text.len(), c"enhanced".as_ptr(), &mut c) };
    assert_eq!(st, wmr_status::WMR_OK);
    let mut p = ptr::null_mut();
    // SAFETY: valid text and out-pointer.
    assert_eq!(unsafe { wmr_plant_new_from_toml(text.as_ptr().cast(), text.len(), &mut p) }, wmr_status::WMR_OK);
    let (mut ts, mut n) = (0.0, 0u64);
    let (mut gx, mut gy, mut tol) = (0.0, 0.0, 0.0);
    // SAFETY: live handles, writable outputs (NULL ones are allowed).
    unsafe {
        assert_eq!(wmr_plant_clock(p, ptr::null_mut(), &mut ts, &mut n), wmr_status::WMR_OK);
        assert_eq!(wmr_controller_goal(c, &mut gx, &mut gy, ptr::null_mut(), &mut tol), wmr_status::WMR_OK);
    }
    let (mut m, mut state, mut tau) = ([0.0; 5], [0.0; 5], [0.0; 2]);
    // SAFETY: zeroed is a valid wmr_scan (NULL ranges); only read after a scan is written.
    let mut scan: wmr_scan = unsafe { std::mem::zeroed() };
    let (mut scans, mut t) = (0u64, 0.0);
    for k in 0..=n {
        t = k as f64 * ts;
        let mut taken = false;
        // SAFETY: live handles, buffers of the right lengths; `scan.ranges` points into the
        // plant, valid until its next step.
        unsafe {
            assert_eq!(wmr_plant_measure(p, m.as_mut_ptr(), 5), wmr_status::WMR_OK);
            assert_eq!(wmr_plant_scan(p, &mut scan, &mut taken), wmr_status::WMR_OK);
            let st = if taken {
                scans += 1;
                wmr_controller_step_scan(c, t, m.as_ptr(), 5, &scan, tau.as_mut_ptr(), 2)
            } else {
                wmr_controller_step(c, t, m.as_ptr(), 5, tau.as_mut_ptr(), 2)
            };
            assert_eq!(st, wmr_status::WMR_OK, "k = {k}");
            // asking again at the same tick: the same scan, not a new one
            let mut again = false;
            assert_eq!(wmr_plant_scan(p, &mut scan, &mut again), wmr_status::WMR_OK);
            assert_eq!(again, taken);
            assert_eq!(wmr_plant_state(p, state.as_mut_ptr(), 5), wmr_status::WMR_OK);
        }
        if (state[0] - gx).hypot(state[1] - gy) <= tol {
            break;
        }
        if k < n {
            // SAFETY: live handle, 2 torques.
            assert_eq!(unsafe { wmr_plant_step(p, tau.as_ptr(), 2) }, wmr_status::WMR_OK);
        }
    }
    let mut s = wmr_scenario::load::from_str(&text, "jackal among posts", &[]).unwrap().scenario;
    wmr_scenario::build::apply_law(&mut s, Some("enhanced")).unwrap();
    let mut last = Last(None);
    let summary = wmr_sim::Simulation::new(&s).run(&mut last).unwrap();
    assert_eq!(summary.status, wmr_sim::Status::ReachedGoal, "{summary:?}");
    assert!(!summary.collided);
    let row = last.0.unwrap();
    assert_eq!(t, row.t);
    let got = [m[0], m[1], m[2], m[3], m[4], tau[0], tau[1]];
    let want = [row.x, row.y, row.theta, row.v, row.omega, row.tau_r, row.tau_l];
    assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{got:?} != {want:?}");
    // 20 Hz from t = 0
    assert_eq!(scans, (t * 20.0 + 1e-9).floor() as u64 + 1);
    // a reset restarts the lidar: the first scan again
    let mut taken = false;
    // SAFETY: live handles; the scan's ranges are read while the plant is not stepped.
    unsafe {
        assert_eq!(wmr_plant_reset(p), wmr_status::WMR_OK);
        assert_eq!(wmr_plant_scan(p, &mut scan, &mut taken), wmr_status::WMR_OK);
        assert!(taken && scan.time == 0.0 && scan.ranges_len == 720);
        let ranges = std::slice::from_raw_parts(scan.ranges, scan.ranges_len);
        assert!(ranges.iter().any(|r| r.is_finite()), "the posts are not seen");
        wmr_controller_free(c);
        wmr_plant_free(p);
    }
}
