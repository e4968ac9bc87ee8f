//! Parameter tables: one declaration per parameter group gives the struct, its defaults, the
//! range of values each field accepts, and what `docs/scenario.md` says about it.
//!
//! A group is written once, with [`params!`](crate::params!):
//!
//! ```
//! wmr_core::params! {
//!     /// A filter.
//!     pub struct Filter {
//!         /// Time constant of the filter.
//!         time_constant: f64 = 0.1; "s", wmr_core::params::Valid::POSITIVE;
//!         /// Number of stages.
//!         stages: usize = 2; "", wmr_core::params::Valid::between(1.0, 8.0);
//!     }
//! }
//! use wmr_core::params::Params;
//! assert_eq!(Filter::default().time_constant, 0.1);
//! let mut bad = Vec::new();
//! Filter { stages: 9, ..Default::default() }.check(&mut |f, v| bad.push((f.key, v)));
//! assert_eq!(bad, [("stages", 9.0)]);
//! assert_eq!(Filter::FIELDS[0].unit, "s");
//! ```
//!
//! The struct is `Copy` with public fields, each documented with its unit, default and valid
//! range; with the crate's `serde` feature it derives `Serialize` and `Deserialize` with
//! `deny_unknown_fields` and `default`, a field that is absent (`None`) is left out when
//! written, so the scenario file's table *is* this struct. [`Params::FIELDS`] lists the fields
//! for documentation and messages, [`Params::check`] reports every finite value outside its
//! range. Checks that involve several fields or other tables (a gain against the control
//! period, say) are the scenario validator's.
//!
//! Adding a key to a law is adding one line (with its doc comment) to its table.

use core::fmt;

/// One end of a range of valid values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// No bound on this side.
    Unbounded,
    /// The end itself is excluded.
    Open(f64),
    /// The end itself is included.
    Closed(f64),
}

/// The values a numeric parameter accepts (non-finite values are rejected elsewhere, for every
/// number of a scenario at once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Valid {
    /// Lower end.
    pub lo: Bound,
    /// Upper end.
    pub hi: Bound,
}

impl Valid {
    /// Any number.
    pub const ANY: Valid = Valid { lo: Bound::Unbounded, hi: Bound::Unbounded };
    /// `> 0`.
    pub const POSITIVE: Valid = Valid { lo: Bound::Open(0.0), hi: Bound::Unbounded };
    /// `>= 0`.
    pub const NON_NEGATIVE: Valid = Valid { lo: Bound::Closed(0.0), hi: Bound::Unbounded };
    /// `(0, 1]`: a share that is not zero.
    pub const FRACTION: Valid = Valid { lo: Bound::Open(0.0), hi: Bound::Closed(1.0) };
    /// `[0, 1)`: a share that leaves something.
    pub const BELOW_ONE: Valid = Valid { lo: Bound::Closed(0.0), hi: Bound::Open(1.0) };
    /// `[0, 1]`: a probability.
    pub const PROBABILITY: Valid = Valid { lo: Bound::Closed(0.0), hi: Bound::Closed(1.0) };

    /// `>= lo`.
    pub const fn at_least(lo: f64) -> Valid {
        Valid { lo: Bound::Closed(lo), hi: Bound::Unbounded }
    }

    /// `[lo, hi]`.
    pub const fn between(lo: f64, hi: f64) -> Valid {
        Valid { lo: Bound::Closed(lo), hi: Bound::Closed(hi) }
    }

    /// True if `x` is in the range.
    pub fn contains(&self, x: f64) -> bool {
        let lo = match self.lo {
            Bound::Unbounded => true,
            Bound::Open(a) => x > a,
            Bound::Closed(a) => x >= a,
        };
        let hi = match self.hi {
            Bound::Unbounded => true,
            Bound::Open(b) => x < b,
            Bound::Closed(b) => x <= b,
        };
        lo && hi
    }
}

impl fmt::Display for Valid {
    /// `> 0`, `>= 0`, `(0, 1]`, `any`, ...
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.lo, self.hi) {
            (Bound::Unbounded, Bound::Unbounded) => write!(f, "any"),
            (Bound::Open(a), Bound::Unbounded) => write!(f, "> {a}"),
            (Bound::Closed(a), Bound::Unbounded) => write!(f, ">= {a}"),
            (Bound::Unbounded, Bound::Open(b)) => write!(f, "< {b}"),
            (Bound::Unbounded, Bound::Closed(b)) => write!(f, "<= {b}"),
            (lo, hi) => {
                match lo {
                    Bound::Open(a) => write!(f, "({a}, ")?,
                    Bound::Closed(a) => write!(f, "[{a}, ")?,
                    Bound::Unbounded => write!(f, "(-inf, ")?,
                }
                match hi {
                    Bound::Open(b) => write!(f, "{b})"),
                    Bound::Closed(b) => write!(f, "{b}]"),
                    Bound::Unbounded => write!(f, "inf)"),
                }
            }
        }
    }
}

/// One field of a parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// The key (the field's name).
    pub key: &'static str,
    /// Its unit (`""`: dimensionless, or not a number).
    pub unit: &'static str,
    /// The values it accepts.
    pub valid: Valid,
    /// What it means: the field's doc comment.
    pub doc: &'static str,
}

impl Field {
    /// The doc comment as one line (its lines joined).
    pub fn meaning(&self) -> impl fmt::Display + '_ {
        struct Joined<'a>(&'a str);
        impl fmt::Display for Joined<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                let mut first = true;
                for line in self.0.lines().map(str::trim).filter(|l| !l.is_empty()) {
                    if !first {
                        f.write_str(" ")?;
                    }
                    f.write_str(line)?;
                    first = false;
                }
                Ok(())
            }
        }
        Joined(self.doc)
    }
}

/// A parameter table made by [`params!`](crate::params!).
pub trait Params: Default {
    /// The fields, in declaration order.
    const FIELDS: &'static [Field];

    /// Call `bad(field, value)` for every finite numeric value outside its field's range.
    fn check(&self, bad: &mut dyn FnMut(&'static Field, f64));
}

/// What a parameter's value is, for checks and for leaving absent values out of a file.
pub trait Value {
    /// The value as a number, if it is one (and present).
    fn number(&self) -> Option<f64>;
    /// True if the value is absent (an optional parameter that is not set).
    fn absent(&self) -> bool {
        false
    }
}

impl Value for f64 {
    fn number(&self) -> Option<f64> {
        Some(*self)
    }
}

impl Value for Option<f64> {
    fn number(&self) -> Option<f64> {
        *self
    }
    fn absent(&self) -> bool {
        self.is_none()
    }
}

impl Value for usize {
    fn number(&self) -> Option<f64> {
        Some(*self as f64)
    }
}

impl Value for bool {
    fn number(&self) -> Option<f64> {
        None
    }
}

/// A point or pose (`[x, y]`, `[x, y, yaw]`): not range-checked as one number.
impl<const N: usize> Value for [f64; N] {
    fn number(&self) -> Option<f64> {
        None
    }
}

/// Declare a parameter table (module docs): per field its doc comment, then
/// `name: type = default; "unit", valid;`. The serde derives are behind the invoking crate's
/// `serde` feature; a crate whose tables always derive them (the scenario's own) starts the
/// body with `#![serde]`.
#[macro_export]
macro_rules! params {
    (
        #![serde]
        $($rest:tt)*
    ) => {
        $crate::params!(@table [all()] $($rest)*);
    };
    (
        @table [$cond:meta]
        $(#[$smeta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ty = $default:expr ; $unit:literal , $valid:expr ;
            )*
        }
    ) => {
        $(#[$smeta])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[cfg_attr($cond, derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields, default))]
        pub struct $name {
            $(
                $(#[doc = $doc])*
                #[doc = ""]
                #[doc = concat!("Unit: `", $unit, "`. Default: `", stringify!($default), "`. Valid: `", stringify!($valid), "`.")]
                #[cfg_attr($cond, serde(skip_serializing_if = "wmr_core::params::Value::absent"))]
                pub $field: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }

        impl $crate::params::Params for $name {
            const FIELDS: &'static [$crate::params::Field] = &[
                $($crate::params::Field {
                    key: stringify!($field),
                    unit: $unit,
                    valid: $valid,
                    doc: concat!($($doc, "\n",)* ""),
                },)*
            ];

            #[allow(unused_assignments, unused_mut, unused_variables)]
            fn check(&self, bad: &mut dyn FnMut(&'static $crate::params::Field, f64)) {
                let mut i = 0;
                $(
                    if let Some(x) = $crate::params::Value::number(&self.$field) {
                        let f = &<Self as $crate::params::Params>::FIELDS[i];
                        if x.is_finite() && !f.valid.contains(x) {
                            bad(f, x);
                        }
                    }
                    i += 1;
                )*
            }
        }
    };
    (
        $($rest:tt)*
    ) => {
        $crate::params!(@table [feature = "serde"] $($rest)*);
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_contain_and_describe() {
        assert!(Valid::POSITIVE.contains(1e-300) && !Valid::POSITIVE.contains(0.0));
        assert!(Valid::FRACTION.contains(1.0) && !Valid::FRACTION.contains(0.0));
        assert!(Valid::BELOW_ONE.contains(0.0) && !Valid::BELOW_ONE.contains(1.0));
        assert!(Valid::between(1.0, 101.0).contains(101.0) && !Valid::between(1.0, 101.0).contains(0.0));
        let s = |v: Valid| std::format!("{v}");
        assert_eq!(s(Valid::POSITIVE), "> 0");
        assert_eq!(s(Valid::NON_NEGATIVE), ">= 0");
        assert_eq!(s(Valid::FRACTION), "(0, 1]");
        assert_eq!(s(Valid::BELOW_ONE), "[0, 1)");
        assert_eq!(s(Valid::between(1.0, 101.0)), "[1, 101]");
        assert_eq!(s(Valid::at_least(16.0)), ">= 16");
        assert_eq!(s(Valid::ANY), "any");
    }
}
