//! The few floating-point functions whose last bit may depend on where they come from: with the
//! `std` feature the platform's (as the simulator has always used them, so that results stay
//! bit for bit those of earlier releases), without it `libm`'s. Everything else is exact
//! (`sqrt`, `floor`, `ceil`) or arithmetic.

/// `sqrt(x^2 + y^2)` without undue overflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.hypot(y)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::hypot(x, y)
    }
}

/// The angle of `(x, y)`, in `(-pi, pi]`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        y.atan2(x)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::atan2(y, x)
    }
}
