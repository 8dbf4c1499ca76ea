//! `contact_forces_exist` (the report's eq. 2): the contact forces of least norm that
//! produce a wrench,
//!
//! `f̂ = argmin_f ||f||²  s.t.  f ∈ FC,  G f = w`,
//!
//! with `f` the stacked contact forces (N; N·m for soft-finger torsion) in their contact
//! frames, `G` the grasp map and `w` the wrench (N, N·m).
//!
//! Two solvers give the same optimum (tested against each other):
//! - **planar** (fast path): when `G` has a null space of dimension <= 2 (two soft fingers:
//!   8 unknowns, rank 6) and the cone is the pyramid, every solution is `f = G⁺w + N z` with
//!   `N` an orthonormal null-space basis, so `||f||² = ||G⁺w||² + ||z||²` and the problem is
//!   the minimum-norm point of a polygon in `z` (see [`planar`]); the polygon's normals are
//!   fixed per grasp and only its offsets depend on `w`, so they are precomputed.
//! - **conic**: Clarabel on the full QP/SOCP, for any number of contacts and the exact cone.

mod conic;
pub mod planar;

pub use conic::closure_margin;

use crate::mechanics::friction_cone::{ConeKind, FrictionCone};
use crate::mechanics::grasp_map::GraspMap;
use crate::mechanics::wrench::Wrench;
use nalgebra::{DMatrix, DVector};
use planar::Polygon2;

/// Which solver answers [`ForceProblem::solve_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// The planar fast path where it applies, else Clarabel.
    Auto,
    /// Clarabel always.
    Conic,
}

/// The optimum of `contact_forces_exist`.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceSolution {
    /// Stacked contact forces in their contact frames (length `G.ncols()`).
    pub forces: DVector<f64>,
    /// `||f||` (the square root of the report's objective).
    pub norm: f64,
}

/// The precomputed fast path for one grasp map.
#[derive(Debug, Clone)]
struct PlanarPath {
    /// `G⁺` (n × 6).
    pinv: DMatrix<f64>,
    /// Orthonormal null-space basis (n × nullity, nullity <= 2).
    null: DMatrix<f64>,
    /// `I - G G⁺`, to test whether `w` is in the range of `G` when rank < 6.
    residual: Option<DMatrix<f64>>,
    /// `-A G⁺` rows (A = unit cone inequalities): polygon offsets are `M w`.
    offsets: Vec<[f64; 6]>,
    /// Rows of `G⁺` as arrays (n <= 8 rows).
    pinv_rows: Vec<[f64; 6]>,
    polygon: Polygon2,
}

/// `contact_forces_exist` for one grasp map and friction cone, prepared once and solved for
/// many wrenches.
///
/// Solved scale-free: the torque rows of `G` and of `w` are divided by the grasp's lever
/// `L` (the largest torque per unit force of a column of `G`, m), which leaves the feasible
/// forces and their norm unchanged (both sides of each torque equation are divided alike)
/// but makes `G`'s columns of unit size, so the solvers' tolerances mean the same on a
/// 0.1 mm part as on a 1 km one.
#[derive(Debug, Clone)]
pub struct ForceProblem {
    map: GraspMap,
    /// `map` with its torque rows divided by `lever`.
    scaled: GraspMap,
    /// `L` (m).
    lever: f64,
    cone: FrictionCone,
    planar: Option<PlanarPath>,
}

/// The largest torque per unit force of a column of `G` (m), 1 when no column has both.
fn lever_of(map: &GraspMap) -> f64 {
    let g = &map.matrix;
    let mut lever = 0.0f64;
    for j in 0..g.ncols() {
        let c = g.column(j);
        let force = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let torque = (c[3] * c[3] + c[4] * c[4] + c[5] * c[5]).sqrt();
        if force > 0.0 {
            lever = lever.max(torque / force);
        }
    }
    if lever.is_finite() && lever > 0.0 {
        lever
    } else {
        1.0
    }
}

impl ForceProblem {
    /// Prepares the problem (the SVD of `G` and the fast path when it applies).
    pub fn new(map: GraspMap, cone: FrictionCone) -> Self {
        let lever = lever_of(&map);
        let mut scaled = map.clone();
        for r in 3..6 {
            for j in 0..scaled.matrix.ncols() {
                scaled.matrix[(r, j)] /= lever;
            }
        }
        let planar = if cone.kind == ConeKind::Pyramid {
            PlanarPath::build(&scaled, &cone)
        } else {
            None
        };
        Self {
            map,
            scaled,
            lever,
            cone,
            planar,
        }
    }

    /// `w` with its torque divided by the lever, for the scaled problem.
    fn scaled_wrench(&self, w: &Wrench) -> Wrench {
        let mut s = *w;
        for r in 3..6 {
            s[r] /= self.lever;
        }
        s
    }

    /// The grasp map.
    pub fn map(&self) -> &GraspMap {
        &self.map
    }

    /// The friction cone.
    pub fn cone(&self) -> &FrictionCone {
        &self.cone
    }

    /// Whether the planar fast path is used.
    pub fn is_planar(&self) -> bool {
        self.planar.is_some()
    }

    /// `contact_forces_exist`: the least-norm contact forces producing `w`, or `None` when no
    /// forces in the cone produce it.
    pub fn solve(&self, w: &Wrench) -> Option<ForceSolution> {
        self.solve_with(w, Solver::Auto)
    }

    /// As [`ForceProblem::solve`] with an explicit solver.
    pub fn solve_with(&self, w: &Wrench, solver: Solver) -> Option<ForceSolution> {
        let w = &self.scaled_wrench(w);
        match (&self.planar, solver) {
            (Some(p), Solver::Auto) => p.solve(w).map(|(f, _)| {
                let norm = f.norm();
                ForceSolution { forces: f, norm }
            }),
            _ => {
                let wa: [f64; 6] = [w[0], w[1], w[2], w[3], w[4], w[5]];
                conic::min_norm_forces(&self.scaled, &self.cone, &wa).map(|x| {
                    let forces = DVector::from_vec(x);
                    let norm = forces.norm();
                    ForceSolution { forces, norm }
                })
            }
        }
    }

    /// Just `||f̂||` (N), `None` when infeasible: the hot path of the Monte Carlo metrics.
    pub fn min_norm(&self, w: &Wrench) -> Option<f64> {
        match &self.planar {
            Some(p) => p.min_norm(&self.scaled_wrench(w)),
            None => self.solve_with(w, Solver::Conic).map(|s| s.norm),
        }
    }
}

impl PlanarPath {
    fn build(map: &GraspMap, cone: &FrictionCone) -> Option<Self> {
        let g = &map.matrix;
        let n = g.ncols();
        if n > 8 {
            return None;
        }
        // One SVD of G padded with zero rows to at least n rows, so V is the full right basis:
        // G = U Σ Vᵀ gives the null space (rows of Vᵀ with σ ≈ 0) and G⁺ = V Σ⁺ U[0..6]ᵀ.
        let rows = n.max(6);
        let mut padded = DMatrix::zeros(rows, n);
        padded.view_mut((0, 0), (6, n)).copy_from(g);
        let svd = padded.svd(true, true);
        let (u, vt) = (svd.u.as_ref()?, svd.v_t.as_ref()?);
        let sv = &svd.singular_values;
        let tol = 1e-9 * sv.max().max(1e-300);
        let null_idx: Vec<usize> = (0..sv.len()).filter(|&k| sv[k] <= tol).collect();
        let rank = sv.len() - null_idx.len();
        let nullity = n - rank;
        if nullity > 2 || null_idx.len() != nullity {
            return None;
        }
        let mut null = DMatrix::zeros(n, nullity);
        for (c, &k) in null_idx.iter().enumerate() {
            null.set_column(c, &vt.row(k).transpose());
        }
        let mut pinv_rows = vec![[0.0f64; 6]; n];
        for j in (0..sv.len()).filter(|&k| sv[k] > tol) {
            let inv = 1.0 / sv[j];
            for (i, row) in pinv_rows.iter_mut().enumerate() {
                let vij = vt[(j, i)] * inv;
                for (k, r) in row.iter_mut().enumerate() {
                    *r += vij * u[(k, j)];
                }
            }
        }
        let pinv = DMatrix::from_fn(n, 6, |i, k| pinv_rows[i][k]);
        let residual = (rank < 6).then(|| DMatrix::identity(6, 6) - g * &pinv);
        // Rows of the block-diagonal unit cone inequalities A, mapped to the polygon:
        // normals A N and offsets -A G⁺.
        let dof = map.model.dof();
        let null_rows: Vec<[f64; 2]> = (0..n)
            .map(|r| std::array::from_fn(|z| if z < nullity { null[(r, z)] } else { 0.0 }))
            .collect();
        let (normals, offsets) = UNIT_HALFSPACES.with(|cache| {
            let mut cache = cache.borrow_mut();
            let local = unit_halfspaces(&mut cache, cone);
            let mut normals = Vec::with_capacity(map.contacts * local.len());
            let mut offsets = Vec::with_capacity(map.contacts * local.len());
            for i in 0..map.contacts {
                let cols = i * dof..(i + 1) * dof;
                let (nr, pr) = (&null_rows[cols.clone()], &pinv_rows[cols]);
                for a in local {
                    let mut an = [0.0f64; 2];
                    let mut m = [0.0f64; 6];
                    for ((ak, nk), pk) in a.iter().zip(nr).zip(pr) {
                        an[0] += ak * nk[0];
                        an[1] += ak * nk[1];
                        for (slot, p) in m.iter_mut().zip(pk) {
                            *slot -= ak * p;
                        }
                    }
                    normals.push(an);
                    offsets.push(m);
                }
            }
            (normals, offsets)
        });
        Some(Self {
            pinv_rows,
            pinv,
            null,
            residual,
            offsets,
            polygon: Polygon2::new(normals),
        })
    }

    /// `f_p = G⁺ w` (at most 8 components) and the range test; then the polygon offsets are
    /// written into `b`.
    fn particular(&self, w: &Wrench, b: &mut Vec<f64>) -> Option<([f64; 8], f64)> {
        if let Some(r) = &self.residual {
            let wd = DVector::from_iterator(6, w.iter().copied());
            if (r * &wd).norm() > 1e-9 * w.norm().max(1e-300) {
                return None;
            }
        }
        let mut fp = [0.0f64; 8];
        let mut fp2 = 0.0;
        for (i, row) in self.pinv_rows.iter().enumerate() {
            let v = dot6(row, w);
            fp[i] = v;
            fp2 += v * v;
        }
        b.clear();
        b.extend(self.offsets.iter().map(|m| dot6(m, w)));
        Some((fp, fp2))
    }

    fn solve(&self, w: &Wrench) -> Option<(DVector<f64>, [f64; 2])> {
        SCRATCH.with(|cell| {
            let mut b = cell.borrow_mut();
            let (fp, fp2) = self.particular(w, &mut b)?;
            let z = self.polygon.min_norm(&b, 1e-9 * fp2.sqrt() + 1e-15)?;
            let n = self.pinv.nrows();
            let mut f = DVector::from_column_slice(&fp[..n]);
            for (c, zc) in z.iter().enumerate().take(self.null.ncols()) {
                f += self.null.column(c) * *zc;
            }
            Some((f, z))
        })
    }

    fn min_norm(&self, w: &Wrench) -> Option<f64> {
        SCRATCH.with(|cell| {
            let mut b = cell.borrow_mut();
            let (_, fp2) = self.particular(w, &mut b)?;
            let z = self.polygon.min_norm(&b, 1e-9 * fp2.sqrt() + 1e-15)?;
            Some((fp2 + z[0] * z[0] + z[1] * z[1]).sqrt())
        })
    }
}

thread_local! {
    /// Per-thread buffer for the polygon offsets (no allocation on the hot path).
    static SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
    /// Per-thread: the last cone's unit inequality rows ([`unit_halfspaces`]); a grasp's
    /// Monte Carlo samples and a plan's candidates share one cone.
    static UNIT_HALFSPACES: std::cell::RefCell<Option<(FrictionCone, Vec<Vec<f64>>)>> =
        const { std::cell::RefCell::new(None) };
}

/// The cone's inequality rows ([`FrictionCone::pyramid_halfspaces`]) scaled to unit length,
/// from `cache` when it holds the same cone (compared field by field, so bit-identical).
fn unit_halfspaces<'a>(
    cache: &'a mut Option<(FrictionCone, Vec<Vec<f64>>)>,
    cone: &FrictionCone,
) -> &'a [Vec<f64>] {
    let stale = !matches!(cache, Some((c, _)) if same_cone(c, cone));
    if stale {
        let rows = cone
            .pyramid_halfspaces()
            .into_iter()
            .map(|c| {
                let inv = 1.0 / c.iter().map(|v| v * v).sum::<f64>().sqrt();
                c.iter().map(|v| v * inv).collect()
            })
            .collect();
        *cache = Some((*cone, rows));
    }
    cache.as_ref().map_or(&[], |(_, rows)| rows.as_slice())
}

/// Whether two cones are the same bit for bit (so a cached computation is exact).
fn same_cone(a: &FrictionCone, b: &FrictionCone) -> bool {
    a.mu.to_bits() == b.mu.to_bits()
        && a.gamma.to_bits() == b.gamma.to_bits()
        && a.num_facets == b.num_facets
        && a.kind == b.kind
        && a.model == b.model
}

#[inline]
fn dot6(m: &[f64; 6], w: &Wrench) -> f64 {
    m[0] * w[0] + m[1] * w[1] + m[2] * w[2] + m[3] * w[3] + m[4] * w[4] + m[5] * w[5]
}

/// `contact_forces_exist` in one call (the report's routine): builds the problem for these
/// contacts and solves it for `w`.
pub fn contact_forces_exist(
    contacts: &[crate::mechanics::contact::Contact],
    cone: &FrictionCone,
    reference: nalgebra::Point3<f64>,
    w: &Wrench,
) -> Option<ForceSolution> {
    ForceProblem::new(GraspMap::new(contacts, cone.model, reference), *cone).solve(w)
}
