//! The L1 wrench-space metrics: Ferrari-Canny's L1 epsilon and the wrench-space volume
//! (Ferrari & Canny, "Planning optimal grasps", ICRA 1992; Miller & Allen, "GraspIt!", 2004;
//! Dex-Net's `ferrari_canny_L1`, Mahler et al. 2017).
//!
//! The grasp wrench space of the L1 form is the convex hull `W = conv{w_ij}` of the
//! primitive wrenches `w_ij = G_i g_j` — each contact's block of the grasp map times each
//! generator of its discretised cone (the pyramid's `num_facets` edges with unit normal
//! force, each with torsion `±gamma` for a soft finger: see
//! [`FrictionCone::generators`]). It is the set of wrenches the contacts exert with normal
//! forces summing to at most 1 N. The **L1 epsilon** is the radius of the largest ball about
//! the origin inside `W` — the least distance from the origin to a facet hyperplane of the
//! hull (N; 0 when the origin is not strictly inside, i.e. not in force closure); the
//! **volume** is the hull's 6-dimensional volume (N³·(N·m)³ before torque scaling).
//!
//! Torques mix with forces in one norm, so a scale is a choice: the torque rows are
//! multiplied by `torque_scaling` (1/m; 1 by default, which reads the wrench as N and N·m
//! as they are, as Dex-Net does when its configuration sets no `torque_scaling`; `1 / r`
//! with `r` the object's radius makes the metric independent of the object's size). The
//! epsilon needs only the hull's part nearest the origin: [`ferrari_canny_l1`] refines a
//! polytope of primitive wrenches by their support function `σ(u) = max_ij u · w_ij` (the
//! refinement of exact L2 Ferrari-Canny, which ends exactly here: every facet it stops at
//! is a facet of `W`). The volume needs the whole hull: [`wrench_volume`] builds it
//! (graspd's own six-dimensional beneath-beyond hull) and sums the simplices it makes with
//! an interior point. The same wrenches through scipy's Qhull give the same values
//! (BENCHMARKS.md). Whatever the cone `kind`, the L1 form uses the pyramid (its primitives
//! are the cone's edges).

use super::hull6::{inradius, Hull, Outcome, P6};
use crate::mechanics::friction_cone::FrictionCone;
use crate::mechanics::grasp_map::GraspMap;
use serde::Serialize;

/// Ferrari-Canny's L1 epsilon of a grasp ([`ferrari_canny_l1`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct L1Epsilon {
    /// The radius of the largest ball about the origin inside the hull of the primitive
    /// wrenches (N with torques times `torque_scaling`; higher is better; 0 when not in force
    /// closure).
    pub value: f64,
    /// Whether the origin is strictly inside the hull (force closure of the discretised
    /// cones).
    pub in_closure: bool,
    /// The unit normal of the hull facet nearest the origin: the wrench direction the grasp
    /// resists least (a direction with no primitive wrench along it when not in closure).
    pub worst_wrench: [f64; 6],
    /// Support queries made.
    pub evaluations: usize,
    /// The torque scaling used (1/m).
    pub torque_scaling: f64,
}

/// The 6-D volume of a grasp's L1 wrench space ([`wrench_volume`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct WrenchVolume {
    /// The hull's volume (N⁶ with torques times `torque_scaling`; higher is better).
    pub value: f64,
    /// Primitive wrenches.
    pub primitives: usize,
    /// Hull vertices.
    pub vertices: usize,
    /// Hull facets (5-simplices).
    pub facets: usize,
    /// The torque scaling used (1/m).
    pub torque_scaling: f64,
}

/// The primitive wrenches `G_i g_j` of a grasp (see the module docs), torque rows times
/// `torque_scaling`.
pub fn primitive_wrenches(map: &GraspMap, cone: &FrictionCone, torque_scaling: f64) -> Vec<P6> {
    let dof = map.model.dof();
    let cone = FrictionCone {
        model: map.model,
        ..*cone
    };
    let gens = cone.generators();
    let g = &map.matrix;
    let mut out = Vec::with_capacity(map.contacts * gens.len());
    for c in 0..map.contacts {
        // The contact's columns of G, torque rows scaled, as plain arrays.
        let cols: Vec<P6> = (0..dof)
            .map(|k| {
                let col = g.column(c * dof + k);
                std::array::from_fn(|r| col[r] * if r < 3 { 1.0 } else { torque_scaling })
            })
            .collect();
        for gen in &gens {
            let mut w = [0.0; 6];
            for (col, x) in cols.iter().zip(gen.iter()) {
                for (wr, gr) in w.iter_mut().zip(col) {
                    *wr += gr * x;
                }
            }
            out.push(w);
        }
    }
    out
}

fn size_of(points: &[P6]) -> f64 {
    points
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |s, x| s.max(x.abs()))
}

/// Ferrari-Canny's L1 epsilon (see the module docs).
///
/// ```
/// use graspd_core::mechanics::contact::{Contact, ContactModel};
/// use graspd_core::mechanics::friction_cone::FrictionCone;
/// use graspd_core::mechanics::grasp_map::GraspMap;
/// use graspd_core::metrics::{ferrari_canny_l1, wrench_volume};
/// use nalgebra::{Point3, Vector3};
///
/// let contacts = [
///     Contact::new(Point3::new(-0.01, 0.0, 0.0), -Vector3::x()),
///     Contact::new(Point3::new(0.01, 0.0, 0.0), Vector3::x()),
/// ];
/// let map = GraspMap::new(&contacts, ContactModel::SoftFinger, Point3::origin());
/// let e = ferrari_canny_l1(&map, &FrictionCone::default(), 1.0);
/// assert!(e.in_closure && e.value > 0.0);
/// assert!(wrench_volume(&map, &FrictionCone::default(), 1.0).value > 0.0);
/// ```
pub fn ferrari_canny_l1(map: &GraspMap, cone: &FrictionCone, torque_scaling: f64) -> L1Epsilon {
    let points = primitive_wrenches(map, cone, torque_scaling);
    let zero = 1e-12 * size_of(&points);
    let support = |u: &P6| {
        let mut best = (f64::NEG_INFINITY, [0.0; 6]);
        for p in &points {
            let h = p.iter().zip(u).map(|(a, b)| a * b).sum::<f64>();
            if h > best.0 {
                best = (h, *p);
            }
        }
        (best.0, best.1, best.0)
    };
    // The refinement ends exactly (a finite polytope); the budget only guards degeneracy.
    let r = inradius(support, zero, 1e-12, 100_000);
    let in_closure = r.outcome != Outcome::Open;
    L1Epsilon {
        value: if in_closure {
            r.lower.min(r.upper)
        } else {
            0.0
        },
        in_closure,
        worst_wrench: r.direction,
        evaluations: r.evaluations,
        torque_scaling,
    }
}

/// The L1 wrench space's 6-D volume (see the module docs): 0 when the primitive wrenches
/// span less than six dimensions.
pub fn wrench_volume(map: &GraspMap, cone: &FrictionCone, torque_scaling: f64) -> WrenchVolume {
    let points = primitive_wrenches(map, cone, torque_scaling);
    let mut out = WrenchVolume {
        value: 0.0,
        primitives: points.len(),
        vertices: 0,
        facets: 0,
        torque_scaling,
    };
    let Ok((mut hull, simplex)) = Hull::simplex(points) else {
        return out;
    };
    hull.add_all(&simplex);
    let mut vertices = std::collections::HashSet::new();
    for (_, f) in hull.facets() {
        out.facets += 1;
        vertices.extend(f.v);
    }
    out.vertices = vertices.len();
    out.value = hull.volume();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::contact::{Contact, ContactModel};
    use nalgebra::{Point3, Vector3};

    fn random_grasps() -> Vec<GraspMap> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(99);
        let mut rnd = move || rng.random_range(-1.0..1.0);
        (0..24)
            .map(|i| {
                let k = 2 + i % 2;
                let contacts: Vec<Contact> = (0..k)
                    .map(|c| {
                        let d = if k == 2 {
                            Vector3::new(if c == 0 { -1.0 } else { 1.0 }, 0.2 * rnd(), 0.2 * rnd())
                        } else {
                            Vector3::new(rnd(), rnd(), rnd())
                        }
                        .normalize();
                        let tilt = 0.3 * Vector3::new(rnd(), rnd(), rnd());
                        Contact::new(Point3::from(0.02 * d), d + tilt)
                    })
                    .collect();
                let model = [ContactModel::SoftFinger, ContactModel::PointWithFriction][i % 2];
                GraspMap::new(&contacts, model, Point3::new(0.001, 0.0, -0.002))
            })
            .collect()
    }

    /// The refinement's epsilon is the full hull's nearest facet, and the full hull holds
    /// every primitive wrench beneath every facet (an independent check of the hull).
    #[test]
    fn l1_epsilon_is_the_full_hulls_nearest_facet() {
        let cone = FrictionCone {
            num_facets: 8,
            ..FrictionCone::default()
        };
        let mut closed = 0;
        for (i, map) in random_grasps().iter().enumerate() {
            let points = primitive_wrenches(map, &cone, 1.0);
            let (mut hull, simplex) = Hull::simplex(points.clone()).unwrap();
            hull.add_all(&simplex);
            let size = size_of(&points);
            let mut nearest = f64::INFINITY;
            for (f, facet) in hull.facets() {
                nearest = nearest.min(facet.d);
                for p in &points {
                    assert!(
                        hull.beyond(f, p) <= 1e-9 * size,
                        "grasp {i}: a wrench beyond a facet"
                    );
                }
            }
            let e = ferrari_canny_l1(map, &cone, 1.0);
            if nearest > 1e-12 * size {
                closed += 1;
                assert!(e.in_closure, "grasp {i}");
                assert!(
                    (e.value - nearest).abs() <= 1e-9 * nearest,
                    "grasp {i}: {} vs {nearest}",
                    e.value
                );
            } else {
                assert!(
                    !e.in_closure && e.value == 0.0,
                    "grasp {i}: {e:?} with nearest {nearest}"
                );
            }
            // Torque scaling k multiplies the torque rows: the volume by k³.
            let v1 = wrench_volume(map, &cone, 1.0).value;
            let v2 = wrench_volume(map, &cone, 2.0).value;
            assert!((v2 - 8.0 * v1).abs() <= 1e-6 * v2, "grasp {i}: {v1} {v2}");
        }
        assert!(closed >= 6, "{closed}");
    }
}
