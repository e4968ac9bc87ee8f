//! Scalar helpers shared by the observer and the laws: `fal`, angle wrapping, small vector ops.

use crate::Vec2;

/// Han's nonlinear gain function (paper eq. 1, with the sign erratum of SPEC S7 fixed):
///
/// `fal(e, alpha, delta) = sign(e) |e|^alpha` for `|e| > delta`,
/// `e / delta^(1 - alpha)` for `|e| <= delta`.
///
/// It is continuous at `|e| = delta` (both branches give `sign(e) delta^alpha`) and odd in `e`.
/// `alpha = 1` makes it the identity (a linear gain).
#[inline]
pub fn fal(e: f64, alpha: f64, delta: f64) -> f64 {
    Fal::new(alpha, delta).eval(e)
}

/// `fal` with its constants precomputed, for use inside a tick loop. Build it with
/// [`Fal::new`]; the fields are what it was built from (changing them later does not change
/// the precomputed slope and branch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fal {
    /// Exponent alpha (dimensionless), `0 < alpha <= 1`.
    pub alpha: f64,
    /// Half-width delta of the linear band, in the unit of `e`.
    pub delta: f64,
    /// `delta^(alpha - 1)`: the slope of the linear band.
    slope: f64,
    /// Which branch of [`pow_exact`] `alpha` takes, found once.
    power: Power,
}

/// The branches of [`pow_exact`] for a fixed exponent.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Power {
    Sqrt,
    Identity,
    One,
    InverseSqrt,
    General,
}

impl Power {
    fn of(p: f64) -> Self {
        if p == 0.5 {
            Power::Sqrt
        } else if p == 1.0 {
            Power::Identity
        } else if p == 0.0 {
            Power::One
        } else if p == -0.5 {
            Power::InverseSqrt
        } else {
            Power::General
        }
    }

    /// `x^p`, exactly as `pow_exact(x, p)` for the `p` this was made from.
    #[inline]
    fn eval(self, x: f64, p: f64) -> f64 {
        match self {
            Power::Sqrt => libm::sqrt(x),
            Power::Identity => x,
            Power::One => 1.0,
            Power::InverseSqrt => 1.0 / libm::sqrt(x),
            Power::General => libm::pow(x, p),
        }
    }
}

impl Fal {
    /// Precompute the slope of the linear band and the branch of the power.
    pub fn new(alpha: f64, delta: f64) -> Self {
        Self { alpha, delta, slope: pow_exact(delta, alpha - 1.0), power: Power::of(alpha) }
    }

    /// Evaluate `fal(e)`.
    #[inline]
    pub fn eval(&self, e: f64) -> f64 {
        let a = libm::fabs(e);
        if a > self.delta {
            libm::copysign(self.power.eval(a, self.alpha), e)
        } else {
            e * self.slope
        }
    }
}

/// `x^p` for `x > 0`, using `sqrt` (correctly rounded) for the common exponents ±0.5 and the
/// identity for 0 and 1, and `pow` otherwise.
#[inline]
pub fn pow_exact(x: f64, p: f64) -> f64 {
    Power::of(p).eval(x, p)
}

/// `x + 0.0`, without the addition: `x` itself, except `-0.0`, which becomes `+0.0` (what
/// IEEE 754 addition does; NaN stays NaN). On a chip without an f64 unit it saves a library call.
#[inline]
pub fn plus_zero(x: f64) -> f64 {
    if x.to_bits() == (-0.0f64).to_bits() {
        0.0
    } else {
        x
    }
}

/// Wrap an angle to `(-pi, pi]` as `atan2(sin a, cos a)` (SPEC S6).
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let (s, c) = libm::sincos(a);
    libm::atan2(s, c)
}

/// Euclidean norm of a two-vector.
#[inline]
pub fn norm(v: Vec2) -> f64 {
    libm::sqrt(v[0] * v[0] + v[1] * v[1])
}

/// Dot product of two two-vectors.
#[inline]
pub fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Degrees to radians.
#[inline]
pub fn deg(a: f64) -> f64 {
    a * (core::f64::consts::PI / 180.0)
}

/// Clamp `x` to `[-limit, limit]`.
#[inline]
pub fn clamp_abs(x: f64, limit: f64) -> f64 {
    if x > limit {
        limit
    } else if x < -limit {
        -limit
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SPEC S7 vectors from an independent implementation (`tests/vectors/fal.csv`).
    #[test]
    fn fal_matches_independent_vectors() {
        let text = include_str!("../../../tests/vectors/fal.csv");
        let mut n = 0;
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            let got = fal(v[0], v[1], v[2]);
            assert!((got - v[3]).abs() < 1e-15, "fal({},{},{}) = {got}, want {}", v[0], v[1], v[2], v[3]);
            n += 1;
        }
        assert_eq!(n, 30);
    }

    #[test]
    fn fal_matches_hand_values() {
        // Linear band: e / delta^(1-alpha); 0.005 / 0.1 = 0.05.
        assert!((fal(0.005, 0.5, 0.01) - 0.05).abs() < 1e-16);
        // sign(e) |e|^alpha outside the band: fal(-4, 0.5, .) = -2 (the paper's eq. 1 drops the sign).
        assert_eq!(fal(-4.0, 0.5, 0.01), -2.0);
        // 16^0.25 = 2.
        assert_eq!(fal(16.0, 0.25, 0.1), 2.0);
        // alpha = 1 is the identity.
        assert_eq!(fal(-0.3, 1.0, 0.2), -0.3);
    }

    #[test]
    fn fal_is_continuous_at_delta() {
        for &(a, d) in &[(0.5, 0.01), (0.25, 0.1), (0.75, 0.05), (0.5, 0.05)] {
            let inside = fal(d, a, d);
            let outside = fal(d * (1.0 + 1e-12), a, d);
            assert!((inside - outside).abs() < 1e-10, "jump at delta for alpha={a}, delta={d}");
            assert!((inside - pow_exact(d, a)).abs() < 1e-15);
        }
    }

    #[test]
    fn plus_zero_is_adding_zero() {
        for x in [0.0, -0.0, 1.5, -2.0e-310, f64::MAX, f64::NEG_INFINITY, f64::INFINITY, -1e-300] {
            assert_eq!(plus_zero(x).to_bits(), (x + 0.0).to_bits(), "{x:e}");
        }
        assert!(plus_zero(f64::NAN).is_nan());
    }

    #[test]
    fn wrap_angle_range() {
        use core::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-14);
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
    }

    proptest::proptest! {
        #[test]
        fn fal_is_odd_and_monotone(e in -10.0f64..10.0, a in 0.1f64..1.0, d in 0.001f64..1.0) {
            proptest::prop_assert!((fal(e, a, d) + fal(-e, a, d)).abs() < 1e-12);
            proptest::prop_assert!(fal(e + 1e-3, a, d) >= fal(e, a, d));
        }

        /// The precomputed branch of `Fal` gives `pow_exact`'s value, bit for bit.
        #[test]
        fn fal_power_is_pow_exact(e in -10.0f64..10.0, k in 0usize..6, d in 0.001f64..1.0) {
            let alpha = [0.5, 1.0, 0.0, -0.5, 0.25, 0.75][k];
            let want = if e.abs() > d { pow_exact(e.abs(), alpha).copysign(e) } else { e * pow_exact(d, alpha - 1.0) };
            proptest::prop_assert_eq!(Fal::new(alpha, d).eval(e).to_bits(), want.to_bits());
        }

        #[test]
        fn wrap_stays_in_range(a in -100.0f64..100.0) {
            let w = wrap_angle(a);
            proptest::prop_assert!(w > -core::f64::consts::PI - 1e-15 && w <= core::f64::consts::PI + 1e-15);
            proptest::prop_assert!(libm::sin(w - a).abs() < 1e-9 && libm::cos(w - a) > 0.0);
        }
    }
}
