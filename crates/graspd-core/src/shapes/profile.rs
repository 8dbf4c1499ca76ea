//! Validation of 2-D `(r, z)` profiles (metres) before they are revolved about the z axis.

use thiserror::Error;

/// Why a profile or a revolution parameter was rejected.
///
/// Point and edge indices refer to the profile as validated: for
/// [`solid_of_revolution`](super::solid_of_revolution) that is the profile after any missing
/// axis end points were added; edge `i` runs from point `i` to point `i + 1` (the last edge
/// closes the outline back to point 0).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShapeError {
    /// Fewer than `min` segments around the axis were requested.
    #[error("need at least {min} segments around the axis, got {got}")]
    TooFewSegments {
        /// Requested segment count.
        got: usize,
        /// Smallest accepted count.
        min: usize,
    },
    /// The profile has too few points to enclose an area.
    #[error("profile needs at least {min} points, got {got}")]
    TooFewPoints {
        /// Number of points (after adding axis end points, for open profiles).
        got: usize,
        /// Smallest accepted count.
        min: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("profile point {index} is not finite")]
    NonFinite {
        /// Index of the offending point in the input profile.
        index: usize,
    },
    /// A point has a negative radius.
    #[error("profile point {index} has negative radius {r}")]
    NegativeRadius {
        /// Index of the offending point in the input profile.
        index: usize,
        /// The radius found, metres.
        r: f64,
    },
    /// A point lies on the axis where the profile must stay off it (interior points of an
    /// open profile, any point of a closed profile); the surface would be pinched there.
    #[error("profile point {index} lies on the axis (r = 0) where the profile must stay off it")]
    OnAxis {
        /// Index of the offending point in the input profile.
        index: usize,
    },
    /// Edge `index` has zero length (two consecutive points coincide).
    #[error("profile edge {index} has zero length (consecutive points coincide)")]
    DuplicatePoint {
        /// Index of the zero-length edge.
        index: usize,
    },
    /// Two edges of the closed outline intersect or overlap.
    #[error("profile edges {first} and {second} intersect")]
    SelfIntersecting {
        /// Lower edge index.
        first: usize,
        /// Higher edge index.
        second: usize,
    },
    /// The outline encloses no area.
    #[error("profile encloses no area")]
    ZeroArea,
    /// The mesh would need more vertices than `u32` indices can address.
    #[error("mesh would need {vertices} vertices, more than u32 indices can address")]
    TooLarge {
        /// Vertex count that was needed.
        vertices: usize,
    },
}

/// Checks the closed outline `pts` (edges `i -> i+1`, last edge back to 0) for zero-length
/// edges, intersecting or overlapping edges and zero area. Returns the signed area
/// (positive when counter-clockwise with r to the right and z up).
pub(crate) fn check_outline(pts: &[(f64, f64)]) -> Result<f64, ShapeError> {
    let m = pts.len();
    if m < 3 {
        return Err(ShapeError::TooFewPoints { got: m, min: 3 });
    }
    let edge = |i: usize| (pts[i], pts[(i + 1) % m]);
    for i in 0..m {
        let (a, b) = edge(i);
        if a == b {
            return Err(ShapeError::DuplicatePoint { index: i });
        }
    }
    for i in 0..m {
        for j in i + 1..m {
            let (p1, p2) = edge(i);
            let (q1, q2) = edge(j);
            let bad = if j == i + 1 {
                folds_back(p1, p2, q2)
            } else if i == 0 && j == m - 1 {
                folds_back(p2, p1, q1)
            } else {
                segments_intersect(p1, p2, q1, q2)
            };
            if bad {
                return Err(ShapeError::SelfIntersecting {
                    first: i,
                    second: j,
                });
            }
        }
    }
    let area2: f64 = (0..m)
        .map(|i| {
            let (a, b) = edge(i);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    if area2 == 0.0 || !area2.is_finite() {
        return Err(ShapeError::ZeroArea);
    }
    Ok(0.5 * area2)
}

/// Cross product of `b - a` and `c - a`.
fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// Edges `a -> s` and `s -> b` meeting at `s` overlap (collinear, turning back).
fn folds_back(a: (f64, f64), s: (f64, f64), b: (f64, f64)) -> bool {
    orient(a, s, b) == 0.0 && (a.0 - s.0) * (b.0 - s.0) + (a.1 - s.1) * (b.1 - s.1) > 0.0
}

/// `p` lies within the bounding box of segment `a b` (used once collinearity is known).
fn within(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> bool {
    p.0 >= a.0.min(b.0) && p.0 <= a.0.max(b.0) && p.1 >= a.1.min(b.1) && p.1 <= a.1.max(b.1)
}

/// Closed segments `p1 p2` and `q1 q2` share at least one point.
fn segments_intersect(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    let opposite = |x: f64, y: f64| (x > 0.0 && y < 0.0) || (x < 0.0 && y > 0.0);
    if opposite(d1, d2) && opposite(d3, d4) {
        return true;
    }
    (d1 == 0.0 && within(q1, q2, p1))
        || (d2 == 0.0 && within(q1, q2, p2))
        || (d3 == 0.0 && within(p1, p2, q1))
        || (d4 == 0.0 && within(p1, p2, q2))
}
