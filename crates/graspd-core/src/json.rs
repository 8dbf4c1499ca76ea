//! JSON helpers: non-finite numbers are written as the strings `"inf"`, `"-inf"`, `"nan"`
//! (JSON has no infinity; an infeasible gravity resistance is a real, meaningful infinity).

use serde::Serializer;

/// Serialises an `f64`, writing non-finite values as strings.
pub fn f64_or_inf<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else if v.is_nan() {
        s.serialize_str("nan")
    } else if *v > 0.0 {
        s.serialize_str("inf")
    } else {
        s.serialize_str("-inf")
    }
}

/// As [`f64_or_inf`] for an `Option<f64>` (`None` is `null`).
pub fn opt_f64_or_inf<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => f64_or_inf(x, s),
        None => s.serialize_none(),
    }
}
