//! The control step taken apart (feature `pieces`): at every tick, before the real step, each
//! piece runs once more on a copy of the controller's state, between its own meter readings,
//! with wmr-core's public functions; the copies' results are discarded (through `black_box`),
//! so the loop's own state is untouched. The sums per piece are printed at the end
//! (`piece_<name>_sum`), with `piece_whole_step_sum` (the whole step on a copy) to compare
//! their total with.

use core::hint::black_box;

use wmr_core::controller::{EsoLawParams, KinematicLaw, LawParams};
use wmr_core::dynamic::eso_law;
use wmr_core::kinematic::kinematic_law;
use wmr_core::{paper, PotentialField};

use crate::meter::Meter;
use crate::paper_loop::TickInput;
use crate::Line;

/// The pieces, in the order the step runs them.
pub const NAMES: [&str; 7] = ["reference", "sincos", "observer", "potential", "kinematic", "dynamic", "whole_step"];

/// Single operations, measured once at start-up on typical values of the paper run.
pub fn ops(meter: &Meter) {
    let (x, y) = (black_box(0.3535), black_box(-1.234567));
    macro_rules! op {
        ($name:expr, $e:expr) => {{
            let a = meter.begin();
            black_box($e);
            let n = meter.end(a);
            Line::new().str("op_").str($name).push(b' ').dec(u64::from(n)).emit();
        }};
    }
    let (px, py) = (&x as *const f64, &y as *const f64);
    // SAFETY: reads of two live locals; volatile so the operation stays between the readings
    let ld = || unsafe { (core::ptr::read_volatile(px), core::ptr::read_volatile(py)) };
    op!("2_loads", ld());
    op!("dadd", {
        let (a, b) = ld();
        a + b
    });
    op!("dmul", {
        let (a, b) = ld();
        a * b
    });
    op!("ddiv", {
        let (a, b) = ld();
        a / b
    });
    op!("dcmplt", {
        let (a, b) = ld();
        a < b
    });
    op!("dcmpeq", {
        let (a, b) = ld();
        a == b
    });
    op!("u64_to_f64", black_box(123_456u64) as f64);
    op!("sqrt", libm::sqrt(x));
    op!("atan2", libm::atan2(x, y));
    op!("sincos_3.9", libm::sincos(black_box(3.9)));
    op!("sincos_0.785", libm::sincos(black_box(0.785)));
    op!("sin_20", libm::sin(black_box(20.0)));
    op!("tanh", libm::tanh(black_box(35.0)));
    op!("tanh_small", libm::tanh(black_box(0.5)));
    op!("empty", 0);
}

/// Per-piece sums and maxima of instructions over the ticks.
pub struct Pieces {
    sum: [u64; 7],
    max: [u32; 7],
}

impl Pieces {
    /// All zero.
    pub fn new() -> Self {
        Pieces { sum: [0; 7], max: [0; 7] }
    }

    fn add(&mut self, i: usize, n: u32) {
        if let (Some(s), Some(m)) = (self.sum.get_mut(i), self.max.get_mut(i)) {
            *s += u64::from(n);
            *m = (*m).max(n);
        }
    }

    /// Measure every piece once on copies of what the step at this tick will see.
    #[inline(never)]
    pub fn measure(&mut self, meter: &Meter, input: TickInput<'_>) {
        let TickInput { controller, measurement: m, world, t } = input;
        let dt = paper::STEP;
        let p = black_box(controller.params);

        let a = meter.begin();
        let r = black_box(paper::reference()).sample(t);
        self.add(0, meter.end(a));
        let r = black_box(r);

        let a = meter.begin();
        let sc = libm::sincos(m.theta);
        self.add(1, meter.end(a));
        let sc = black_box(sc);

        let mut eso = black_box(controller.state.eso);
        let a = meter.begin();
        eso.step([m.v, m.omega], controller.state.u_prev, dt);
        self.add(2, meter.end(a));
        let eso = black_box(eso);

        let zdot = [m.v * sc.1, m.v * sc.0];
        let a = meter.begin();
        let pot = world.potential([m.x, m.y], zdot, t);
        self.add(3, meter.end(a));
        let pot = black_box(pot);

        let mut kst = black_box(controller.state.kinematic);
        let kin = match &p.kinematic_law {
            KinematicLaw::Potential => {
                let a = meter.begin();
                let kin = kinematic_law(&p.kinematic, &mut kst, m, sc, &r, &pot);
                self.add(4, meter.end(a));
                kin
            }
            KinematicLaw::Kanayama(_) => Default::default(),
        };
        let kin = black_box(kin);

        let lp = match p.law {
            LawParams::Eso(lp) => lp,
            _ => EsoLawParams::default(),
        };
        let fal = black_box(lp.fal());
        let a = meter.begin();
        let e_nu = [kin.v_r - m.v, kin.omega_r - m.omega];
        let u = eso_law(&lp, &fal, e_nu, eso.state.x2, kin.ff);
        let wheels = p.nominal.generalized_to_wheels([p.nominal.mass * u[0], p.nominal.inertia * u[1]]);
        self.add(5, meter.end(a));
        black_box(wheels);

        let mut c = black_box(*controller);
        let a = meter.begin();
        let cmd = c.step_sincos(m, sc, &r, world, t, dt);
        self.add(6, meter.end(a));
        black_box(cmd);
    }

    /// Print `piece_<name>_sum` and `piece_<name>_max` for every piece.
    pub fn print(&self) {
        for ((name, &sum), &max) in NAMES.iter().zip(&self.sum).zip(&self.max) {
            let mut l = Line::new();
            l.str("piece_").str(name).str("_sum ").dec(sum).emit();
            Line::new().str("piece_").str(name).str("_max ").dec(u64::from(max)).emit();
        }
    }
}
