//! The `extern "C"` exports the page calls (no wasm-bindgen: numbers in, numbers out, text
//! through two byte buffers in the module's memory).
//!
//! Text goes in through the input buffer: the page calls [`wmr_input`]`(len)`, writes `len`
//! UTF-8 bytes at the returned address, then calls the function that reads it (a scenario
//! name, a TOML text, a law or knob name). Text comes out through the output buffer: a
//! function that answers with text (JSON, TOML, an error message) leaves it there, and the
//! page reads [`wmr_output_len`] bytes at [`wmr_output_ptr`]. Rows come out as `f64`s at
//! [`wmr_rows_ptr`] ([`wmr_rows_count`] rows of [`ROW_LEN`] values, the columns of
//! `wmr_sim::COLUMNS`), the last row at [`wmr_last_ptr`]. An address is valid until the next
//! call into the module; the page makes fresh typed-array views after every call, since the
//! memory can grow.
//!
//! Return codes of the commands: 0 done, 1 refused (the reason is in the output buffer),
//! 2 no scenario loaded yet.
//!
//! Nothing here dereferences a raw pointer: the buffers are Rust `Vec`s and `String`s owned by
//! the module, and the functions only hand out their addresses. The one construct the
//! workspace's `unsafe_code` lint flags is `#[no_mangle]` (an exported symbol could clash with
//! another of the same name); every export is prefixed `wmr_`.

use std::cell::RefCell;

use crate::session::{info_json, Session, ROW_LEN};

/// Everything the module keeps between calls.
struct State {
    session: Option<Session>,
    input: Vec<u8>,
    output: String,
    last: [f64; ROW_LEN],
}

thread_local! {
    static STATE: RefCell<State> =
        const { RefCell::new(State { session: None, input: Vec::new(), output: String::new(), last: [0.0; ROW_LEN] }) };
    /// The message of the last panic (a bug), for the page to show; kept apart from
    /// [`STATE`], which may be borrowed when a panic happens.
    static PANIC: RefCell<String> = const { RefCell::new(String::new()) };
}

fn with<R>(f: impl FnOnce(&mut State) -> R) -> R {
    STATE.with(|s| f(&mut s.borrow_mut()))
}

/// The input buffer as text (invalid UTF-8 is replaced, never trusted).
fn input(s: &State) -> String {
    String::from_utf8_lossy(&s.input).into_owned()
}

/// Leave `text` in the output buffer.
fn answer(s: &mut State, text: String) {
    s.output = text;
}

/// Run `f` on the session: 0 when it succeeds, 1 with the message in the output buffer when
/// it refuses, 2 when no scenario is loaded.
fn command(f: impl FnOnce(&mut Session, &str) -> Result<(), String>) -> i32 {
    with(|s| {
        let arg = input(s);
        let Some(session) = s.session.as_mut() else {
            answer(s, "no scenario loaded".into());
            return 2;
        };
        match f(session, &arg) {
            Ok(()) => {
                s.last = [0.0; ROW_LEN];
                s.output.clear();
                0
            }
            Err(e) => {
                answer(s, e);
                1
            }
        }
    })
}

/// Load a session built by `f` from the input text.
fn load(f: impl FnOnce(&str) -> Result<Session, String>) -> i32 {
    with(|s| match f(&input(s)) {
        Ok(session) => {
            s.session = Some(session);
            s.last = [0.0; ROW_LEN];
            s.output.clear();
            0
        }
        Err(e) => {
            answer(s, e);
            1
        }
    })
}

/// Answer with the text `f` makes of the session (2 when none is loaded).
fn text(f: impl FnOnce(&Session) -> String) -> i32 {
    with(|s| match s.session.as_ref().map(f) {
        Some(t) => {
            answer(s, t);
            0
        }
        None => {
            answer(s, "no scenario loaded".into());
            2
        }
    })
}

/// Start: install the panic hook that keeps the message for [`wmr_panic_message`]. Returns
/// the number of values per row.
#[no_mangle]
pub extern "C" fn wmr_init() -> u32 {
    std::panic::set_hook(Box::new(|info| {
        let msg = info.to_string();
        PANIC.with(|p| {
            if let Ok(mut p) = p.try_borrow_mut() {
                *p = msg;
            }
        });
    }));
    ROW_LEN as u32
}

/// Make the input buffer `len` bytes long and return its address, for the page to write text.
#[no_mangle]
pub extern "C" fn wmr_input(len: u32) -> *mut u8 {
    with(|s| {
        s.input.clear();
        s.input.resize(len as usize, 0);
        s.input.as_mut_ptr()
    })
}

/// Address of the output text.
#[no_mangle]
pub extern "C" fn wmr_output_ptr() -> *const u8 {
    with(|s| s.output.as_ptr())
}

/// Length in bytes of the output text.
#[no_mangle]
pub extern "C" fn wmr_output_len() -> u32 {
    with(|s| s.output.len() as u32)
}

/// Output: JSON with the shipped scenarios, the law presets, the row columns and the knobs.
#[no_mangle]
pub extern "C" fn wmr_info() -> i32 {
    with(|s| answer(s, info_json()));
    0
}

/// Load the shipped scenario named by the input text.
#[no_mangle]
pub extern "C" fn wmr_load_shipped() -> i32 {
    load(|name| Session::shipped(name.trim()))
}

/// Load the scenario TOML in the input text (validated like `wmr run` validates a file).
#[no_mangle]
pub extern "C" fn wmr_load_toml() -> i32 {
    load(|text| Session::from_toml(text, "scenario"))
}

/// Use the law preset named by the input text (`scenario`: the scenario's own controller).
#[no_mangle]
pub extern "C" fn wmr_apply_law() -> i32 {
    command(|p, name| p.apply_law(name.trim()))
}

/// Set the knob named by the input text (`k1`, `k2`, `k3`, `beta01`, `beta02`,
/// `disturbance`, `noise`, `mass_ratio`) to `value`.
#[no_mangle]
pub extern "C" fn wmr_set_param(value: f64) -> i32 {
    command(|p, name| p.set_param(name.trim(), value))
}

/// Set the simulated duration `T`, s.
#[no_mangle]
pub extern "C" fn wmr_set_duration(seconds: f64) -> i32 {
    command(|p, _| p.set_duration(seconds))
}

/// Move obstacle `i` (its centre, the mean of its vertices, or a wall's midpoint) to `(x, y)`.
#[no_mangle]
pub extern "C" fn wmr_move_obstacle(i: u32, x: f64, y: f64) -> i32 {
    command(|p, _| p.move_obstacle(i as usize, x, y))
}

/// Put the robot's start at `(x, y)`, heading `heading_deg` degrees.
#[no_mangle]
pub extern "C" fn wmr_move_start(x: f64, y: f64, heading_deg: f64) -> i32 {
    command(|p, _| p.move_start(x, y, heading_deg))
}

/// Move the reference's point `i` (a waypoint, or the start or centre that places it).
#[no_mangle]
pub extern "C" fn wmr_move_reference_point(i: u32, x: f64, y: f64) -> i32 {
    command(|p, _| p.move_reference_point(i as usize, x, y))
}

/// Restart the current set-up at `t = 0`.
#[no_mangle]
pub extern "C" fn wmr_reset() -> i32 {
    command(|p, _| {
        p.reset();
        Ok(())
    })
}

/// Run up to `n` ticks, keeping the rows of the ticks `k % every == 0` and of the last tick;
/// returns the number of ticks run (0 once finished or diverged, or with nothing loaded).
#[no_mangle]
pub extern "C" fn wmr_step(n: u32, every: u32) -> u32 {
    with(|s| {
        let Some(p) = s.session.as_mut() else { return 0 };
        let done = p.step(n as u64, every as u64);
        if done > 0 {
            s.last = p.last().values();
        }
        done as u32
    })
}

/// Address of the rows kept by the last [`wmr_step`].
#[no_mangle]
pub extern "C" fn wmr_rows_ptr() -> *const f64 {
    with(|s| s.session.as_ref().map_or(std::ptr::null(), |p| p.rows().as_ptr()))
}

/// Number of rows kept by the last [`wmr_step`].
#[no_mangle]
pub extern "C" fn wmr_rows_count() -> u32 {
    with(|s| s.session.as_ref().map_or(0, |p| (p.rows().len() / ROW_LEN) as u32))
}

/// Address of the last row run ([`ROW_LEN`] values; zeros before the first tick).
#[no_mangle]
pub extern "C" fn wmr_last_ptr() -> *const f64 {
    with(|s| s.last.as_ptr())
}

/// 0 running, 1 finished (the tick at `t = T` has run), 2 diverged, 3 nothing loaded.
#[no_mangle]
pub extern "C" fn wmr_status() -> u32 {
    with(|s| s.session.as_ref().map_or(3, |p| p.status() as u32))
}

/// Ticks run since `t = 0`.
#[no_mangle]
pub extern "C" fn wmr_ticks_done() -> f64 {
    with(|s| s.session.as_ref().map_or(0.0, |p| p.ticks_done() as f64))
}

/// Output: the set-up as JSON (scenario, drag handles, knobs, the reference path sampled at
/// `samples` times).
#[no_mangle]
pub extern "C" fn wmr_setup(samples: u32) -> i32 {
    text(|p| p.setup_json(samples as usize))
}

/// Output: the latest lidar scan's hit points, the controller's local map and its planned
/// path, as JSON ([`Session::perception_json`]).
#[no_mangle]
pub extern "C" fn wmr_perception() -> i32 {
    text(Session::perception_json)
}

/// Output: the metrics so far (SPEC S9 names), as JSON.
#[no_mangle]
pub extern "C" fn wmr_summary() -> i32 {
    text(Session::summary_json)
}

/// Output: the current set-up as scenario TOML, which `wmr run` reproduces.
#[no_mangle]
pub extern "C" fn wmr_export() -> i32 {
    text(Session::export)
}

/// Output: why the run diverged (empty unless it did).
#[no_mangle]
pub extern "C" fn wmr_reason() -> i32 {
    text(|p| p.reason().to_string())
}

/// Output: the message of the last panic (empty if none). After a panic the page discards the
/// instance and starts a new one.
#[no_mangle]
pub extern "C" fn wmr_panic_message() -> i32 {
    let msg = PANIC.with(|p| p.try_borrow().map(|m| m.clone()).unwrap_or_default());
    // the state may be borrowed by the call that panicked: answer only if it is free
    STATE.with(|s| match s.try_borrow_mut() {
        Ok(mut s) => {
            s.output = msg;
            0
        }
        Err(_) => 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Write `text` into the input buffer, as the page does.
    fn put(text: &str) {
        let p = wmr_input(text.len() as u32);
        with(|s| {
            assert_eq!(s.input.as_ptr(), p as *const u8);
            s.input.copy_from_slice(text.as_bytes());
        });
    }

    fn output() -> String {
        with(|s| s.output.clone())
    }

    #[test]
    fn the_page_s_calls_end_to_end() {
        assert_eq!(wmr_init() as usize, ROW_LEN);
        assert_eq!(wmr_status(), 3);
        assert_eq!(wmr_reset(), 2);
        put("nope");
        assert_eq!(wmr_load_shipped(), 1);
        assert!(output().contains("paper"), "{}", output());
        put("paper");
        assert_eq!(wmr_load_shipped(), 0);
        assert_eq!(wmr_set_duration(2.0), 0);
        put("k1");
        assert_eq!(wmr_set_param(0.5), 0);
        assert_eq!(wmr_move_obstacle(0, 2.0, 1.0), 0);
        assert_eq!(wmr_move_obstacle(3, 2.0, 1.0), 1);
        let mut rows = 0;
        while wmr_status() == 0 {
            wmr_step(333, 100);
            rows += wmr_rows_count();
        }
        assert_eq!(wmr_status(), 1);
        assert_eq!(rows, 21);
        assert_eq!(wmr_ticks_done(), 2001.0);
        let last = with(|s| s.last);
        assert_eq!(last[0], 2.0);
        assert_eq!(wmr_export(), 0);
        let exported = output();
        let s = wmr_scenario::load::from_str(&exported, "x", &[]).unwrap().scenario;
        let mut keep = wmr_sim::Decimator::with_stride(u64::MAX);
        wmr_sim::Simulation::new(&s).run(&mut keep).unwrap();
        assert_eq!(keep.rows.last().unwrap().values(), last);
        assert_eq!(wmr_setup(10), 0);
        assert!(output().starts_with("{\"scenario\":"));
        assert_eq!(wmr_summary(), 0);
        assert!(output().contains("min_clearance"));
        assert_eq!(wmr_info(), 0);
        assert!(output().contains("fierro-lewis"));
        assert_eq!(wmr_panic_message(), 0);
        assert_eq!(output(), "");
    }
}
