//! Instruction counts from SysTick under QEMU's `-icount shift=0`.
//!
//! With `-icount shift=0` QEMU advances its virtual clock by exactly 1 ns per guest
//! instruction, and SysTick (clocked by the core clock, 25 MHz on mps2-an386) decrements once
//! every 40 ns, i.e. every 40 instructions. QEMU 7.2 does not model the DWT cycle counter
//! (`CYCCNT` reads as zero), so SysTick is the clock.
//!
//! A count of 40 instructions is too coarse for one control step, so each measurement is
//! aligned on the counter's edges: [`Meter::begin`] spins until the counter changes (the region
//! starts right after an edge), and [`Meter::end`] spins until the next change, counting its
//! 4-instruction iterations. The instructions between the two edges are `40 x` the counts
//! elapsed; subtracting the spin and the constant overhead of the two calls (measured on an
//! empty region) leaves the region's own count, to within the 4 instructions of one spin
//! iteration. [`Meter::new`] measures the instructions per count on a loop of known length,
//! and [`Meter::check`] measures a block of exactly 1 000 `nop`s.

use core::arch::asm;

const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
/// SysTick is a 24-bit down-counter.
const MASK: u32 = 0x00FF_FFFF;

/// The instruction meter.
pub struct Meter {
    /// Guest instructions per SysTick count (40 on mps2-an386 under `-icount shift=0`).
    pub per_count: u32,
    /// Instructions of `end(begin())` with nothing between them.
    overhead: u32,
}

/// The counter value right after its next change, and the 4-instruction spins it took.
#[inline(always)]
fn edge() -> (u32, u32) {
    let new: u32;
    let spins: u32;
    // SAFETY: reads SysTick's current-value register, which has no side effect on reading.
    unsafe {
        asm!(
            "ldr {old}, [{cvr}]",
            "movs {n}, #0",
            "2:",
            "adds {n}, {n}, #1",
            "ldr {new}, [{cvr}]",
            "cmp {new}, {old}",
            "beq 2b",
            cvr = in(reg) SYST_CVR,
            old = out(reg) _,
            new = out(reg) new,
            n = out(reg) spins,
            options(nostack, readonly),
        );
    }
    (new, spins)
}

/// `n` iterations of a 2-instruction loop (`subs`, `bne`).
#[inline(always)]
fn spin(n: u32) {
    // SAFETY: register arithmetic only.
    unsafe {
        asm!("2:", "subs {n}, {n}, #1", "bne 2b", n = inout(reg) n => _, options(nomem, nostack));
    }
}

impl Meter {
    /// Start SysTick on the core clock (no interrupt, full 24-bit period) and calibrate.
    pub fn new() -> Self {
        // SAFETY: the SysTick registers are always present on a Cortex-M4; nothing else uses them.
        unsafe {
            core::ptr::write_volatile(SYST_CSR, 0);
            core::ptr::write_volatile(SYST_RVR, MASK);
            core::ptr::write_volatile(SYST_CVR, 0);
            core::ptr::write_volatile(SYST_CSR, 0b101); // ENABLE, CLKSOURCE = processor clock
        }
        // instructions per count: a loop of 2 x 200 000 instructions
        let (a, _) = edge();
        spin(200_000);
        let (b, _) = edge();
        let counts = a.wrapping_sub(b) & MASK;
        let per_count = (400_000 + counts / 2).checked_div(counts).unwrap_or(1);
        // the overhead of an empty region, averaged over 40 phases of the counter (a region
        // starts 2 instructions later in each): each single reading is within one spin
        // iteration of the truth, the average is what is subtracted
        let mut m = Meter { per_count, overhead: 0 };
        let mut sum = 0;
        for i in 1..=40 {
            spin(i);
            let a = m.begin();
            sum += m.end(a);
        }
        m.overhead = (sum + 20) / 40;
        m
    }

    /// Begin a region: wait for an edge of the counter; returns the token for [`end`](Self::end).
    #[inline(always)]
    pub fn begin(&self) -> u32 {
        edge().0
    }

    /// End the region begun with `token`: its instructions.
    #[inline(always)]
    pub fn end(&self, token: u32) -> u32 {
        let (now, spins) = edge();
        let counts = token.wrapping_sub(now) & MASK;
        (counts.wrapping_mul(self.per_count)).wrapping_sub(spins.wrapping_mul(4)).wrapping_sub(self.overhead)
    }

    /// The measured instructions of a block of exactly 1 000 `nop`s (should be 1 000).
    pub fn check(&self) -> u32 {
        let a = self.begin();
        // SAFETY: `nop`s.
        unsafe { asm!(".rept 1000", "nop", ".endr", options(nomem, nostack, preserves_flags)) };
        self.end(a)
    }
}
