//! Kanayama et al. (1990) kinematic tracking law, with the avoidance potential added the way
//! SPEC S6 adds it, so that it can be compared with the paper's law on worlds with obstacles.
//!
//! Source: Y. Kanayama, Y. Kimura, F. Miyazaki, T. Noguchi, "A stable tracking control method
//! for an autonomous mobile robot", Proc. IEEE ICRA 1990, pp. 384-389.
//!
//! The reference point is moved by the potential, `p = z_r - g_V grad V` (so that
//! `z - p = E` of S6), and the error is written in the robot frame:
//!
//! ```text
//! e1 = h . (p - z),   e2 = h x (p - z),   e3 = wrap(theta_ref - theta),   h = (cos theta, sin theta)
//! v_c     = v_ref cos e3 + Kx e1
//! omega_c = omega_ref + v_ref (Ky e2 + Ktheta sin e3)
//! ```
//!
//! with `v_ref = |z_r'|` and `omega_ref = (z_r' x z_r'') / |z_r'|^2`. Without obstacles this is
//! the original law. Its time derivative along the measured motion (for the acceleration
//! feed-forward of the inner loop and for the computed torque of Fierro and Lewis) is
//!
//! ```text
//! p'  = z_r' - g_V Hess V z'
//! e1' =  omega e2 + h . p' - v,   e2' = -omega e1 + h x p',   e3' = omega_ref - omega
//! v_c'     = v_ref' cos e3 - v_ref sin e3 e3' + Kx e1'
//! omega_c' = v_ref' (Ky e2 + Ktheta sin e3) + v_ref (Ky e2' + Ktheta cos e3 e3')
//! ```
//!
//! with `v_ref' = z_r' . z_r'' / v_ref` and `omega_ref'` taken as zero (it needs the third
//! derivative of the reference; exact for lines and circles). The acceleration feed-forward
//! of the inner loop ([`KinematicOutput::ff`]) is this derivative with `p' = z_r'`: the
//! potential's Hessian term is left to the feedback, as for the S6 law. The law steers only through
//! `v_ref`, so it cannot regulate to a static goal (`v_ref = 0`): a known limit of the law.

use crate::kinematic::{cross, KinematicOutput, Measurement};
use crate::math::{dot, wrap_angle};
use crate::params::Valid;
use crate::potential::PotentialEval;
use crate::reference::RefSample;

crate::params! {
    /// Gains of the Kanayama law. Defaults give the linearised lateral error dynamics
    /// `e2'' + v_ref Ktheta e2' + v_ref^2 Ky e2 = 0` a natural frequency of `v_ref sqrt(Ky)`
    /// (1 rad/s at 0.2 m/s) and critical damping (`Ktheta = 2 sqrt(Ky)`).
    /// The scenario's `[controller.kanayama]`; the potential's gain is `[controller.kinematic]`'s.
    pub struct KanayamaParams {
        /// The Kanayama gain Kx on the longitudinal error (default: 1).
        kx: f64 = 1.0; "1/s", Valid::POSITIVE;
        /// The Kanayama gain Ky on the lateral error (default: 25).
        ky: f64 = 25.0; "1/m^2", Valid::POSITIVE;
        /// The Kanayama gain Ktheta on the heading error (default: 10).
        ktheta: f64 = 10.0; "1/m", Valid::POSITIVE;
    }
}

/// One evaluation of the Kanayama law (module docs). `sincos` is `(sin theta, cos theta)`;
/// `g` the gain `g_V` on the potential (m^2), `pot` the potential at the measured position with
/// its Hessian applied to `z'`.
///
/// In the output, `e_th = -e3 = wrap(theta - theta_ref)`, `theta_a_dot = omega_ref`, and
/// `u_d`, `u_d_dot` are the velocity of the moved reference point `p'` and zero.
#[inline]
pub fn kanayama_law(
    k: &KanayamaParams,
    g: f64,
    m: &Measurement,
    sincos: (f64, f64),
    r: &RefSample,
    pot: &PotentialEval,
) -> KinematicOutput {
    let (sin, cos) = sincos;
    let h = [cos, sin];
    let d = [r.pos[0] - g * pot.grad[0] - m.x, r.pos[1] - g * pot.grad[1] - m.y];
    let pdot = [r.vel[0] - g * pot.hess_w[0], r.vel[1] - g * pot.hess_w[1]];
    let e1 = dot(h, d);
    let e2 = cross(h, d);
    let e3 = wrap_angle(r.heading - m.theta);
    let v2 = dot(r.vel, r.vel);
    let (v_ref, w_ref, v_ref_dot) = if v2 > 1e-12 {
        let v = libm::sqrt(v2);
        (v, cross(r.vel, r.acc) / v2, dot(r.vel, r.acc) / v)
    } else {
        (0.0, 0.0, 0.0)
    };
    let (s3, c3) = libm::sincos(e3);
    let lat = k.ky * e2 + k.ktheta * s3;
    let v_c = v_ref * c3 + k.kx * e1;
    let w_c = w_ref + v_ref * lat;
    let e3_dot = w_ref - m.omega;
    // the derivative along the motion, with p' (full) or z_r' (no Hessian: the feed-forward)
    let deriv = |pd: [f64; 2]| {
        let e1_dot = m.omega * e2 + dot(h, pd) - m.v;
        let e2_dot = -m.omega * e1 + cross(h, pd);
        [
            v_ref_dot * c3 - v_ref * s3 * e3_dot + k.kx * e1_dot,
            v_ref_dot * lat + v_ref * (k.ky * e2_dot + k.ktheta * c3 * e3_dot),
        ]
    };
    let full = deriv(pdot);
    KinematicOutput {
        v_r: v_c,
        omega_r: w_c,
        v_r_dot: full[0],
        omega_r_dot: full[1],
        ff: deriv(r.vel),
        e_th: -e3,
        theta_a_dot: w_ref,
        u_d: pdot,
        u_d_dot: [0.0; 2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the reference with its heading and speed, the law commands the reference's velocities.
    #[test]
    fn on_reference_commands_reference_velocities() {
        let r =
            RefSample { pos: [1.0, 2.0], vel: [0.0, 0.3], acc: [-0.09, 0.0], heading: core::f64::consts::FRAC_PI_2 };
        let m = Measurement { x: 1.0, y: 2.0, theta: core::f64::consts::FRAC_PI_2, v: 0.3, omega: 0.3 };
        let out =
            kanayama_law(&KanayamaParams::default(), 1.0, &m, libm::sincos(m.theta), &r, &PotentialEval::default());
        assert!((out.v_r - 0.3).abs() < 1e-15);
        // omega_ref = (z' x z'') / |z'|^2 = (0 * 0 - 0.3 * -0.09) / 0.09 = 0.3
        assert!((out.omega_r - 0.3).abs() < 1e-15);
        assert!(out.v_r_dot.abs() < 1e-15 && out.omega_r_dot.abs() < 1e-15);
    }

    /// Hand values: the robot 0.1 m to the right of a reference moving along +x.
    #[test]
    fn lateral_error_hand_values() {
        let r = RefSample { pos: [0.0, 0.0], vel: [0.2, 0.0], acc: [0.0; 2], heading: 0.0 };
        let m = Measurement { x: 0.0, y: -0.1, theta: 0.0, v: 0.2, omega: 0.0 };
        let k = KanayamaParams::default();
        let out = kanayama_law(&k, 1.0, &m, libm::sincos(0.0), &r, &PotentialEval::default());
        // e1 = 0, e2 = 0.1, e3 = 0: v = 0.2, omega = 0.2 * 25 * 0.1 = 0.5
        assert!((out.v_r - 0.2).abs() < 1e-15);
        assert!((out.omega_r - 0.5).abs() < 1e-14);
        // e2' = cross(h, p') = 0 at this instant; e1' = 0.2 - 0.2 = 0
        assert!(out.omega_r_dot.abs() < 1e-14 && out.v_r_dot.abs() < 1e-14);
    }

    proptest::proptest! {
        /// The analytic derivative matches a finite difference of the law along the motion
        /// (constant-velocity reference, no obstacle, the robot moving with its measured v, omega).
        #[test]
        fn derivative_matches_finite_difference(
            x in -1.0f64..1.0, y in -1.0f64..1.0, th in -3.0f64..3.0, v in -0.5f64..0.5, w in -1.0f64..1.0) {
            let k = KanayamaParams::default();
            let rf = |t: f64| RefSample { pos: [0.2 * t, 0.1 * t], vel: [0.2, 0.1], acc: [0.0; 2], heading: libm::atan2(0.1, 0.2) };
            let at = |t: f64| {
                // exact unicycle motion with constant v, omega
                let (x1, y1, th1) = if w.abs() > 1e-12 {
                    (x + v / w * (libm::sin(th + w * t) - libm::sin(th)), y - v / w * (libm::cos(th + w * t) - libm::cos(th)), th + w * t)
                } else {
                    (x + v * t * libm::cos(th), y + v * t * libm::sin(th), th)
                };
                let m = Measurement { x: x1, y: y1, theta: th1, v, omega: w };
                kanayama_law(&k, 1.0, &m, libm::sincos(th1), &rf(t), &PotentialEval::default())
            };
            let hh = 1e-6;
            let (a, b, c) = (at(-hh), at(0.0), at(hh));
            proptest::prop_assume!((wrap_angle(rf(0.0).heading - th)).abs() < 3.0);
            let fv = (c.v_r - a.v_r) / (2.0 * hh);
            let fw = (c.omega_r - a.omega_r) / (2.0 * hh);
            proptest::prop_assert!((fv - b.v_r_dot).abs() < 1e-5 * (1.0 + fv.abs()), "v: {fv} vs {}", b.v_r_dot);
            proptest::prop_assert!((fw - b.omega_r_dot).abs() < 1e-5 * (1.0 + fw.abs()), "w: {fw} vs {}", b.omega_r_dot);
        }
    }
}
