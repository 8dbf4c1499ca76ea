//! Minimum-norm point of a polygon `{z ∈ R² : a_k · z >= b_k}`, by Seidel's incremental
//! method for LP-type problems: keep the optimum of the constraints seen so far; when a new
//! constraint cuts it off, the new optimum lies on that constraint's line, a 1-D problem
//! over the earlier constraints. Expected O(m) for a random constraint order.
//!
//! This is the fast path of `contact_forces_exist` for grasps whose grasp map has a null space
//! of dimension at most 2 (two soft fingers: 8 force components, rank 6).

/// Constraint normals (unit length, or zero when a constraint does not depend on `z`),
/// visited in a fixed pseudo-random order so the result is deterministic.
#[derive(Debug, Clone)]
pub struct Polygon2 {
    a: Vec<[f64; 2]>,
    order: Vec<usize>,
}

impl Polygon2 {
    /// Builds from the rows `a_k` (any length; they are *not* normalised here: scale the
    /// offsets consistently).
    pub fn new(a: Vec<[f64; 2]>) -> Self {
        let m = a.len();
        let mut order: Vec<usize> = (0..m).collect();
        // Deterministic Fisher-Yates with a fixed LCG.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        for i in (1..m).rev() {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let j = ((s >> 33) as usize) % (i + 1);
            order.swap(i, j);
        }
        Self { a, order }
    }

    /// Number of constraints.
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// Whether there are no constraints.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    /// The point of least Euclidean norm with `a_k · z >= b_k - eps` for all `k`, or `None`
    /// when the polygon is empty (beyond `eps`).
    pub fn min_norm(&self, b: &[f64], eps: f64) -> Option<[f64; 2]> {
        let mut z = [0.0f64, 0.0];
        for (pos, &k) in self.order.iter().enumerate() {
            let ak = self.a[k];
            if ak[0] * z[0] + ak[1] * z[1] >= b[k] - eps {
                continue;
            }
            let n2 = ak[0] * ak[0] + ak[1] * ak[1];
            if n2 <= 1e-24 {
                return None; // 0 >= b_k violated
            }
            // Closest point of the line a_k · z = b_k to the origin, and its direction.
            let s = b[k] / n2;
            let z0 = [ak[0] * s, ak[1] * s];
            let inv = 1.0 / n2.sqrt();
            let d = [-ak[1] * inv, ak[0] * inv];
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for &j in &self.order[..pos] {
                let aj = self.a[j];
                let c = aj[0] * d[0] + aj[1] * d[1];
                let r = b[j] - (aj[0] * z0[0] + aj[1] * z0[1]);
                if c.abs() <= 1e-14 {
                    if r > eps {
                        return None;
                    }
                } else if c > 0.0 {
                    lo = lo.max(r / c);
                } else {
                    hi = hi.min(r / c);
                }
            }
            if lo > hi {
                // Allow tolerance: the interval may be empty by rounding only.
                let gap = lo - hi;
                if gap > eps {
                    return None;
                }
                let t = 0.5 * (lo + hi);
                z = [z0[0] + t * d[0], z0[1] + t * d[1]];
                continue;
            }
            let t = 0.0f64.clamp(lo, hi);
            z = [z0[0] + t * d[0], z0[1] + t * d[1]];
        }
        Some(z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_away_from_origin() {
        // 1 <= x <= 2, 1 <= y <= 2: optimum (1, 1).
        let p = Polygon2::new(vec![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]);
        let z = p.min_norm(&[1.0, -2.0, 1.0, -2.0], 1e-12).unwrap();
        assert!((z[0] - 1.0).abs() < 1e-12 && (z[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn halfplane_projection_and_infeasible() {
        let p = Polygon2::new(vec![[1.0, 1.0]]);
        let z = p.min_norm(&[2.0], 1e-12).unwrap();
        assert!((z[0] - 1.0).abs() < 1e-12 && (z[1] - 1.0).abs() < 1e-12);
        let q = Polygon2::new(vec![[1.0, 0.0], [-1.0, 0.0]]);
        assert!(q.min_norm(&[1.0, 0.0], 1e-12).is_none());
    }

    #[test]
    fn matches_brute_force_on_random_polygons() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..300 {
            let m = rng.random_range(1..12);
            let a: Vec<[f64; 2]> = (0..m)
                .map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
                .collect();
            let b: Vec<f64> = (0..m).map(|_| rng.random_range(-1.0..1.0)).collect();
            let p = Polygon2::new(a.clone());
            let got = p.min_norm(&b, 1e-12);
            // Brute force: candidates are 0, projections on each line, pairwise vertices.
            let feasible = |z: [f64; 2]| {
                a.iter()
                    .zip(&b)
                    .all(|(ak, bk)| ak[0] * z[0] + ak[1] * z[1] >= bk - 1e-9)
            };
            let mut cands = vec![[0.0, 0.0]];
            for (k, ak) in a.iter().enumerate() {
                let n2 = ak[0] * ak[0] + ak[1] * ak[1];
                cands.push([ak[0] * b[k] / n2, ak[1] * b[k] / n2]);
                for (j, aj) in a.iter().enumerate().skip(k + 1) {
                    let det = ak[0] * aj[1] - ak[1] * aj[0];
                    if det.abs() > 1e-12 {
                        cands.push([
                            (b[k] * aj[1] - ak[1] * b[j]) / det,
                            (ak[0] * b[j] - b[k] * aj[0]) / det,
                        ]);
                    }
                }
            }
            let best = cands
                .into_iter()
                .filter(|&z| feasible(z))
                .map(|z| (z[0] * z[0] + z[1] * z[1]).sqrt())
                .fold(f64::INFINITY, f64::min);
            match got {
                Some(z) => {
                    assert!(feasible(z));
                    let n = (z[0] * z[0] + z[1] * z[1]).sqrt();
                    assert!((n - best).abs() < 1e-7, "{n} vs {best}");
                }
                None => assert!(best.is_infinite(), "missed feasible {best}"),
            }
        }
    }
}
