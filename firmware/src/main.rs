//! # wmr-firmware: the paper's loop on a Cortex-M4F
//!
//! Runs the shipped `paper` scenario's closed loop (SPEC S2: 60 001 ticks of 1 ms, RK4 under a
//! zero-order hold) with wmr-core's controller, on QEMU's `mps2-an386` board, and prints
//! through semihosting, one `key value` line each:
//!
//! - the final state (the state at `t = 60 s`, `trajectory.csv`'s last row) as the bit
//!   patterns of its f64s in hexadecimal (printing f64 in decimal would link ~20 KiB of
//!   formatting code, and the bits are what is compared);
//! - the instructions of every tick's control step (reference, sin/cos of the heading,
//!   observer, kinematic and dynamic laws, potential, wheel torques) and plant (generalized
//!   input, disturbance, RK4), counted by [`meter`];
//! - the peak stack use (cortex-m-rt paints the stack before `main`; the lowest word that
//!   is no longer the paint marks the peak).
//!
//! Then it exits QEMU with success. A panic or a HardFault exits QEMU with failure. With the
//! feature `panic-never` the panic handler is a call to an undefined symbol, so the build links
//! only if the optimised program has no panicking branch at all (scripts/firmware.sh checks it).
//! No `core::fmt` anywhere: numbers are printed by hand.
//!
//! The controller's parameters, the reference and the world go through `black_box`, so the compiler cannot
//! specialise the step on the paper's values: every law and shape stays dispatched at run
//! time as on a robot that reads its configuration, and every branch of the step is in the
//! binary (and in the panic-never check).
#![no_std]
#![no_main]

mod meter;
mod paper_loop;
#[cfg(feature = "pieces")]
mod pieces;

use core::hint::black_box;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, nr, syscall1};
use wmr_core::{paper, ControllerParams, Plant, PlantState};

use meter::Meter;
use paper_loop::Probe;

/// One line of output, built without `core::fmt`, NUL-terminated for SYS_WRITE0.
struct Line {
    buf: [u8; 128],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Line { buf: [0; 128], len: 0 }
    }

    fn push(&mut self, b: u8) -> &mut Self {
        // the last byte stays 0 (the terminator); a longer line is cut
        if self.len + 1 < self.buf.len() {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
        self
    }

    fn str(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            self.push(b);
        }
        self
    }

    fn dec(&mut self, mut v: u64) -> &mut Self {
        let mut digits = [0u8; 20];
        let mut n = 0;
        for d in digits.iter_mut() {
            *d = b'0' + (v % 10) as u8;
            v /= 10;
            n += 1;
            if v == 0 {
                break;
            }
        }
        for &d in digits.iter().take(n).rev() {
            self.push(d);
        }
        self
    }

    fn hex(&mut self, v: u64) -> &mut Self {
        self.str("0x");
        for i in (0..16).rev() {
            let nibble = ((v >> (4 * i)) & 0xf) as u8;
            self.push(if nibble < 10 { b'0' + nibble } else { b'a' + nibble - 10 });
        }
        self
    }

    /// Write the line and a newline to the host's standard output.
    fn emit(&mut self) {
        self.push(b'\n');
        if let Some(end) = self.buf.get_mut(self.len) {
            *end = 0;
        }
        // SAFETY: SYS_WRITE0 reads the NUL-terminated string at the pointer; `buf` ends in 0.
        unsafe { syscall1(nr::WRITE0, self.buf.as_ptr() as usize) };
        self.len = 0;
    }
}

fn key_dec(key: &str, v: u64) {
    Line::new().str(key).push(b' ').dec(v).emit();
}

fn key_hex(key: &str, v: u64) {
    Line::new().str(key).push(b' ').hex(v).emit();
}

/// Per-tick instruction counts of the control step and of the plant.
struct Counts {
    meter: Meter,
    token: u32,
    control_sum: u64,
    control_max: u32,
    control_ticks: u64,
    plant_sum: u64,
    plant_max: u32,
    plant_ticks: u64,
    #[cfg(feature = "pieces")]
    pieces: pieces::Pieces,
}

impl Probe for Counts {
    #[inline(always)]
    fn tick_start(&mut self, _input: paper_loop::TickInput<'_>) {
        #[cfg(feature = "pieces")]
        self.pieces.measure(&self.meter, _input);
        self.token = self.meter.begin();
    }

    #[inline(always)]
    fn control_done(&mut self) {
        let n = self.meter.end(self.token);
        #[cfg(feature = "panic-canary")]
        black_box(black_box(0.5f64).clamp(black_box(-1.0), black_box(1.0)));
        self.control_sum += u64::from(n);
        self.control_max = self.control_max.max(n);
        self.control_ticks += 1;
        self.token = self.meter.begin();
    }

    #[inline(always)]
    fn plant_done(&mut self) {
        let n = self.meter.end(self.token);
        self.plant_sum += u64::from(n);
        self.plant_max = self.plant_max.max(n);
        self.plant_ticks += 1;
    }
}

extern "C" {
    /// Bottom of the stack region (= end of .bss and .uninit), from cortex-m-rt's link.x.
    static _stack_end: u32;
    /// Top of the stack (the initial stack pointer).
    static _stack_start: u32;
}

/// Bytes of stack used at the deepest point so far: from the top down to the lowest word
/// that no longer holds cortex-m-rt's paint.
fn stack_peak() -> u64 {
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = bottom;
    // SAFETY: every word in [bottom, top) is RAM owned by the stack; reading it is harmless.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == cortex_m_rt::STACK_PAINT_VALUE {
        p += 4;
    }
    (top - p) as u64
}

#[entry]
fn main() -> ! {
    let meter = Meter::new();
    let check = meter.check();
    #[cfg(feature = "pieces")]
    pieces::ops(&meter);
    let mut counts = Counts {
        meter,
        token: 0,
        control_sum: 0,
        control_max: 0,
        control_ticks: 0,
        plant_sum: 0,
        plant_max: 0,
        plant_ticks: 0,
        #[cfg(feature = "pieces")]
        pieces: pieces::Pieces::new(),
    };
    // the paper's parameters are wmr-core's defaults (wmr-sim's test `paper_defaults` checks
    // them against scenarios/paper.toml), hidden from the optimiser
    let params: ControllerParams = black_box(ControllerParams::default());
    let plant: Plant = black_box(Plant::default());
    let reference = black_box(paper::reference());
    let world = black_box(paper::obstacles());
    let mut ticks = 0u64;
    let s: PlantState = paper_loop::run(&mut counts, &params, &plant, &reference, &world, |_, _| ticks += 1);
    let peak = stack_peak();

    Line::new().str("wmr-firmware paper (mps2-an386, Cortex-M4F)").emit();
    key_dec("ticks", ticks);
    key_hex("x_bits", s.x.to_bits());
    key_hex("y_bits", s.y.to_bits());
    key_hex("theta_bits", s.theta.to_bits());
    key_hex("v_bits", s.v.to_bits());
    key_hex("omega_bits", s.omega.to_bits());
    key_dec("control_ticks", counts.control_ticks);
    key_dec("control_instructions_sum", counts.control_sum);
    key_dec("control_instructions_max", u64::from(counts.control_max));
    key_dec("plant_ticks", counts.plant_ticks);
    key_dec("plant_instructions_sum", counts.plant_sum);
    key_dec("plant_instructions_max", u64::from(counts.plant_max));
    key_dec("stack_peak_bytes", peak);
    key_dec("meter_instructions_per_count", u64::from(counts.meter.per_count));
    key_dec("meter_check_1000_nops", u64::from(check));
    #[cfg(feature = "pieces")]
    counts.pieces.print();
    Line::new().str("done").emit();
    debug::exit(debug::EXIT_SUCCESS);
    // semihosting exit does not return under QEMU; on a board without a debugger, stop here
    #[allow(clippy::empty_loop)]
    loop {}
}

fn fail(what: &str) -> ! {
    Line::new().str(what).emit();
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    Line::new().str("HardFault at pc ").hex(u64::from(frame.pc())).emit();
    fail("failed: HardFault")
}

#[cfg(not(feature = "panic-never"))]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let mut line = Line::new();
    line.str("panicked");
    if let Some(loc) = info.location() {
        line.str(" at ").str(loc.file()).push(b':').dec(u64::from(loc.line()));
    }
    line.emit();
    fail("failed: panic")
}

#[cfg(feature = "panic-never")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    extern "Rust" {
        // No such symbol exists: if any panicking branch survives optimisation, the link fails
        // and names it.
        #[link_name = "\n\nERROR(wmr-firmware panic-never): the program links a panicking branch; build without --features panic-never and read the panic locations (e.g. in the disassembly) to find it\n\n"]
        fn undefined_panic_path() -> !;
    }
    // SAFETY: never executed; the call only exists if a panic is reachable, and then the link fails.
    unsafe { undefined_panic_path() }
}
