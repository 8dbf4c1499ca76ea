//! Numbers in messages: short, whatever their magnitude.

use std::fmt;

/// `v` for a message: as written when `1e-4 <= |v| < 1e6` (or 0), else in scientific form
/// (`1e-300`, `1.5e300`), both the shortest text that reads back as `v`; `NaN`, `inf`,
/// `-inf` for the others. Rust's `{}` writes 1e-300 as a 300-digit decimal.
///
/// ```
/// use graspd_core::number::Short;
/// assert_eq!(Short(0.001).to_string(), "0.001");
/// assert_eq!(Short(1e-300).to_string(), "1e-300");
/// assert_eq!(Short(-1.5e300).to_string(), "-1.5e300");
/// assert_eq!(Short(f64::INFINITY).to_string(), "inf");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if !v.is_finite() || a == 0.0 || (1e-4..1e6).contains(&a) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}
