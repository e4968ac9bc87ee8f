//! The control step of the paper loop taken apart, on the host: the firmware's per-piece
//! measurement (`firmware/src/pieces.rs`) for callgrind. The paper loop (the firmware's own
//! `paper_loop.rs`) runs once; at every tick each piece runs once more on a copy of the
//! controller's state, in a function of its own that is never inlined, so that
//!
//! ```text
//! cargo bench -p wmr-bench --bench step_pieces --no-run
//! valgrind --tool=callgrind --callgrind-out-file=cg.out target/release/deps/step_pieces-<hash>
//! callgrind_annotate --inclusive=yes cg.out | grep piece_
//! ```
//!
//! gives each piece's instructions over the 60 001 ticks (divide by 60 001 for the mean).
//! Run plainly (`cargo bench -p wmr-bench --bench step_pieces`) it prints each piece's mean time
//! per tick, from timing the pieces over the inputs of all ticks.

use std::hint::black_box;
use std::time::Instant;

#[path = "../../../firmware/src/paper_loop.rs"]
mod paper_loop;

use paper_loop::{Probe, TickInput};
use wmr_core::controller::{Command, KinematicLaw, LawParams};
use wmr_core::dynamic::eso_law;
use wmr_core::kinematic::{kinematic_law, KinematicOutput};
use wmr_core::math::Fal;
use wmr_core::reference::{Line, RefSample};
use wmr_core::{paper, Controller, ControllerParams, Eso, Measurement, Obstacle, Plant, PotentialEval, PotentialField};

#[inline(never)]
fn piece_reference(line: &Line, t: f64) -> RefSample {
    line.sample(t)
}

#[inline(never)]
fn piece_sincos(theta: f64) -> (f64, f64) {
    libm::sincos(theta)
}

#[inline(never)]
fn piece_observer(eso: &mut Eso, y: [f64; 2], u_prev: [f64; 2], dt: f64) {
    eso.step(y, u_prev, dt);
}

#[inline(never)]
fn piece_potential(world: &[Obstacle], z: [f64; 2], zdot: [f64; 2], t: f64) -> PotentialEval {
    world.potential(z, zdot, t)
}

#[inline(never)]
fn piece_kinematic(
    c: &mut Controller,
    m: &Measurement,
    sc: (f64, f64),
    r: &RefSample,
    pot: &PotentialEval,
) -> KinematicOutput {
    match &c.params.kinematic_law {
        KinematicLaw::Potential => kinematic_law(&c.params.kinematic, &mut c.state.kinematic, m, sc, r, pot),
        KinematicLaw::Kanayama(_) | KinematicLaw::Dwa(_) => KinematicOutput::default(),
    }
}

#[inline(never)]
fn piece_dynamic(p: &ControllerParams, fal: &Fal, m: &Measurement, kin: &KinematicOutput, x2: [f64; 2]) -> [f64; 2] {
    let LawParams::Eso(lp) = &p.law else { return [0.0; 2] };
    let u = eso_law(lp, fal, [kin.v_r - m.v, kin.omega_r - m.omega], x2, kin.ff);
    p.nominal.generalized_to_wheels([p.nominal.mass * u[0], p.nominal.inertia * u[1]])
}

#[inline(never)]
fn piece_whole_step(
    c: &mut Controller,
    m: &Measurement,
    sc: (f64, f64),
    r: &RefSample,
    world: &[Obstacle],
    t: f64,
) -> Command {
    c.step_sincos(m, sc, r, world, t, paper::STEP)
}

/// One tick's inputs to every piece, kept for the timing.
#[derive(Clone, Copy)]
struct Recorded {
    controller: Controller,
    m: Measurement,
    t: f64,
    r: RefSample,
    sc: (f64, f64),
    pot: PotentialEval,
    kin: KinematicOutput,
}

struct Pieces {
    line: Line,
    fal: Fal,
    ticks: Vec<Recorded>,
}

impl Probe for Pieces {
    fn tick_start(&mut self, input: TickInput<'_>) {
        let TickInput { controller, measurement: m, world, t } = input;
        let r = piece_reference(&self.line, t);
        let sc = piece_sincos(m.theta);
        let mut eso = controller.state.eso;
        piece_observer(&mut eso, [m.v, m.omega], controller.state.u_prev, paper::STEP);
        let pot = piece_potential(world, [m.x, m.y], [m.v * sc.1, m.v * sc.0], t);
        let mut c = *controller;
        let kin = piece_kinematic(&mut c, m, sc, &r, &pot);
        black_box(piece_dynamic(&controller.params, &self.fal, m, &kin, eso.state.x2));
        let mut c = *controller;
        black_box(piece_whole_step(&mut c, m, sc, &r, world, t));
        self.ticks.push(Recorded { controller: *controller, m: *m, t, r, sc, pot, kin });
    }
    fn control_done(&mut self) {}
    fn plant_done(&mut self) {}
}

/// Mean ns per tick of `f` over every recorded tick (the best of 5 passes).
fn time(ticks: &[Recorded], mut f: impl FnMut(&Recorded)) -> f64 {
    (0..5)
        .map(|_| {
            let t0 = Instant::now();
            ticks.iter().for_each(&mut f);
            t0.elapsed().as_secs_f64() * 1e9 / ticks.len() as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let params = ControllerParams::default();
    let LawParams::Eso(lp) = params.law else { unreachable!("the paper's law is the ESO law") };
    let world = paper::obstacles();
    let line = paper::reference();
    let fal = lp.fal();
    let mut pieces = Pieces { line, fal, ticks: Vec::new() };
    paper_loop::run(&mut pieces, &params, &Plant::default(), &line, &world, |_, _| {});
    let ticks = &pieces.ticks;
    let dt = paper::STEP;
    let rows: [(&str, f64); 7] = [
        (
            "reference",
            time(ticks, |k| {
                black_box(piece_reference(&line, k.t));
            }),
        ),
        (
            "sincos",
            time(ticks, |k| {
                black_box(piece_sincos(k.m.theta));
            }),
        ),
        (
            "observer",
            time(ticks, |k| {
                let mut eso = k.controller.state.eso;
                piece_observer(&mut eso, [k.m.v, k.m.omega], k.controller.state.u_prev, dt);
                black_box(eso);
            }),
        ),
        (
            "potential",
            time(ticks, |k| {
                black_box(piece_potential(&world, [k.m.x, k.m.y], [k.m.v * k.sc.1, k.m.v * k.sc.0], k.t));
            }),
        ),
        (
            "kinematic",
            time(ticks, |k| {
                let mut c = k.controller;
                black_box(piece_kinematic(&mut c, &k.m, k.sc, &k.r, &k.pot));
            }),
        ),
        (
            "dynamic",
            time(ticks, |k| {
                black_box(piece_dynamic(&params, &fal, &k.m, &k.kin, k.controller.state.eso.state.x2));
            }),
        ),
        (
            "whole_step",
            time(ticks, |k| {
                let mut c = k.controller;
                black_box(piece_whole_step(&mut c, &k.m, k.sc, &k.r, &world, k.t));
            }),
        ),
    ];
    println!("the paper loop's control step on this machine, mean per tick over {} ticks:", ticks.len());
    for (name, ns) in rows {
        println!("  {name:<11} {ns:7.1} ns");
    }
}
