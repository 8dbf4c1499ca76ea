//! Conversions between the protobuf messages and the service layer's types.
//!
//! Requests (proto → service, [`input`], [`plan`]) are fallible: a malformed message is a
//! [`ServiceError::InvalidArgument`] naming the field by its JSON path
//! (`grasps[2].tip_pose`, `settings.gravity_direction`, ...). Range checks stay in the core
//! (`validate`), so gRPC and REST report them identically. Responses (service → proto,
//! [`output`]) are infallible.

pub mod input;
pub mod output;
pub mod plan;

use crate::service::ServiceError;

/// `v` as exactly `N` numbers; empty is `None` (the field was not given).
pub(crate) fn fixed<const N: usize>(
    v: &[f64],
    field: impl FnOnce() -> String,
    what: &str,
) -> Result<Option<[f64; N]>, ServiceError> {
    if v.is_empty() {
        return Ok(None);
    }
    <[f64; N]>::try_from(v).map(Some).map_err(|_| {
        ServiceError::invalid(
            field(),
            format!("needs {N} numbers, got {} ({what})", v.len()),
        )
    })
}

/// As [`fixed`], for a field that must be given.
pub(crate) fn required<const N: usize>(
    v: &[f64],
    field: impl Fn() -> String,
    what: &str,
) -> Result<[f64; N], ServiceError> {
    fixed::<N>(v, &field, what)?
        .ok_or_else(|| ServiceError::invalid(field(), format!("needs {N} numbers, got 0 ({what})")))
}

/// `v` as points of 3 numbers each (x, y, z); empty is `None`.
pub(crate) fn points(
    v: &[f64],
    field: impl FnOnce() -> String,
) -> Result<Option<Vec<[f64; 3]>>, ServiceError> {
    if v.is_empty() {
        return Ok(None);
    }
    if v.len() % 3 != 0 {
        return Err(ServiceError::invalid(
            field(),
            format!(
                "needs 3 numbers (x, y, z) per point, got {} numbers",
                v.len()
            ),
        ));
    }
    Ok(Some(
        v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    ))
}

/// A proto enum from its wire value; an unknown value names the field.
pub(crate) fn enum_value<E: TryFrom<i32>>(v: i32, field: &str) -> Result<E, ServiceError> {
    E::try_from(v)
        .map_err(|_| ServiceError::invalid(field, format!("{v} is not a value of this enum")))
}

/// `a.b` for a field `b` of the message at path `a` (`a` may be empty).
pub(crate) fn join(path: &str, field: &str) -> String {
    if path.is_empty() {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

/// Flattens rows into one row-major list.
pub(crate) fn flat<const N: usize>(rows: &[[f64; N]]) -> Vec<f64> {
    rows.iter().flatten().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_lengths_name_the_field() {
        assert_eq!(fixed::<3>(&[], || "v".into(), "x, y, z").unwrap(), None);
        assert_eq!(
            fixed::<3>(&[1.0, 2.0, 3.0], || "v".into(), "x, y, z").unwrap(),
            Some([1.0, 2.0, 3.0])
        );
        let e =
            fixed::<16>(&[0.0; 15], || "grasps[2].tip_pose".into(), "4x4 row-major").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("grasps[2].tip_pose: needs 16 numbers, got 15"),
            "{e}"
        );
        assert!(required::<3>(&[], || "d".into(), "x, y, z").is_err());
        assert_eq!(points(&[0.0; 6], || "c".into()).unwrap().unwrap().len(), 2);
        let e = points(&[0.0; 5], || "grasps[0].contacts".into()).unwrap_err();
        assert_eq!(e.field(), Some("grasps[0].contacts"));
    }
}
