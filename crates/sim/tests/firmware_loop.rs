//! The firmware's loop (`firmware/src/paper_loop.rs`, the very file the Cortex-M4 build
//! compiles) run on the host: the state at every one of its 60 001 ticks must be the
//! simulator's, bit for bit. With `paper_defaults` this pins the firmware to `wmr run paper`
//! without QEMU; scripts/firmware.sh checks the same on the emulated M4.

#[path = "../../../firmware/src/paper_loop.rs"]
mod paper_loop;

use wmr_core::{paper, ControllerParams, Plant};
use wmr_scenario::load;
use wmr_sim::{Decimator, Simulation};

#[test]
fn firmware_loop_is_the_simulators_bit_for_bit() {
    let mut sim = Simulation::new(&load::from_shipped("paper").unwrap());
    let mut rows = Decimator::with_stride(1);
    sim.run(&mut rows).unwrap();
    let rows = rows.rows;
    assert_eq!(rows.len() as u64, paper::STEPS + 1);
    let mut ticks = 0;
    let last = paper_loop::run(
        &mut paper_loop::NoProbe,
        &ControllerParams::default(),
        &Plant::default(),
        &paper::reference(),
        &paper::obstacles(),
        |k, s| {
            let r = &rows[k as usize];
            let got = [s.x, s.y, s.theta, s.v, s.omega].map(f64::to_bits);
            let want = [r.x, r.y, r.theta, r.v, r.omega].map(f64::to_bits);
            assert_eq!(got, want, "tick {k}");
            ticks += 1;
        },
    );
    assert_eq!(ticks, paper::STEPS + 1);
    let r = rows.last().unwrap();
    assert_eq!([last.x, last.y, last.theta, last.v, last.omega], [r.x, r.y, r.theta, r.v, r.omega]);
}
