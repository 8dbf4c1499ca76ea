//! Exact Ferrari-Canny quality (the report's eq. 5 without sampling): the true
//! `Q = min_{||w|| = 1} 1 / h(w)` with `h(w) = sqrt(LQ(w)) = min{||f|| : f ∈ FC, G f = w}`,
//! i.e. the radius of the largest ball about the origin inside the wrench set
//! `K = G(FC ∩ {||f|| <= 1})` (Ferrari & Canny 1992, L2 form). Units 1/N; higher is better;
//! 0 when not in force closure.
//!
//! [`ferrari_canny_exact`] refines a polytope inside `K`, as the expanding polytope algorithm
//! does for penetration depth (van den Bergen 2001). `K`'s support function is
//! `σ(u) = max_{x ∈ K} u · x = ||Π_FC(Gᵀu)||` (Moreau's decomposition: the force of unit norm
//! in the cone that does most along `Gᵀu` is the cone's projection of it, normalised; see
//! [`FrictionCone::project`](crate::mechanics::friction_cone::FrictionCone::project)), and the
//! largest ball about the origin inside `K` has radius `Q = min_{||u|| = 1} σ(u)`. The
//! polytope's vertices are support points, so it lies inside `K` and its nearest facet
//! distance is a lower bound on `Q`; `σ` of any unit direction is an upper bound. Each step
//! queries `σ` in the normal of the nearest facet and adds the support point; the search stops
//! when the bounds agree within `rel_tol`. A facet the support point does not pass is on `K`'s
//! boundary, so the bounds meet there. `σ(u) = 0` in some direction means the origin is on
//! `K`'s boundary or outside it: not in force closure, `Q = 0`.
//!
//! [`ferrari_canny_exact_bnb`] is the former method, kept as an independent check (tests and
//! benchmarks): branch and bound over the unit sphere `S⁵` of wrench directions with `h`
//! computed by `contact_forces_exist`: `h` is convex and positively homogeneous (the gauge of
//! `K`), so over the cone of a spherical simplex with unit vertices `u_j`,
//! `max h <= max_j h(u_j) / min_j (u_j · ĉ)` (`ĉ` the normalised vertex sum); the 64 orthant
//! simplices are split at their longest edge until the best upper bound is within `rel_tol`
//! of the best value found.

use super::hull6::{inradius, Outcome, P6};
use crate::mechanics::forces::ForceProblem;
use crate::mechanics::friction_cone::FrictionCone;
use crate::mechanics::wrench::Wrench;
use serde::Serialize;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// Result of [`ferrari_canny_exact`] (and of [`ferrari_canny_exact_bnb`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ExactFerrariCanny {
    /// `Q` at the worst direction found, `1 / h(worst_wrench)` (1/N): an upper bound on
    /// the true value, within `rel_tol` of it when `certified`.
    pub value: f64,
    /// A certified lower bound on `Q` (1/N).
    pub lower_bound: f64,
    /// The unit wrench `[f; tau]` the grasp resists least (the worst-case direction).
    pub worst_wrench: [f64; 6],
    /// Whether the bounds met `rel_tol` within the evaluation budget.
    pub certified: bool,
    /// Support-function queries ([`ferrari_canny_exact`]) or force problems solved
    /// ([`ferrari_canny_exact_bnb`]).
    pub evaluations: usize,
}

#[derive(Debug)]
struct Cell {
    v: [u32; 6],
    ub: f64,
}

impl PartialEq for Cell {
    fn eq(&self, o: &Self) -> bool {
        self.ub.total_cmp(&o.ub) == Ordering::Equal
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    fn cmp(&self, o: &Self) -> Ordering {
        self.ub.total_cmp(&o.ub)
    }
}

struct Search<'a> {
    problem: &'a ForceProblem,
    dirs: Vec<Wrench>,
    h: Vec<f64>,
    mid: HashMap<(u32, u32), u32>,
    best: (f64, usize),
}

enum Eval {
    Finite(u32),
    Unbounded(Wrench),
}

impl Search<'_> {
    fn add(&mut self, u: Wrench) -> Eval {
        match self.problem.min_norm(&u) {
            None => Eval::Unbounded(u),
            Some(h) => {
                let id = self.dirs.len();
                self.dirs.push(u);
                self.h.push(h);
                if h > self.best.0 {
                    self.best = (h, id);
                }
                Eval::Finite(id as u32)
            }
        }
    }

    fn upper_bound(&self, v: &[u32; 6]) -> f64 {
        let mut c = Wrench::zeros();
        let mut hmax = 0.0f64;
        for &i in v {
            c += self.dirs[i as usize];
            hmax = hmax.max(self.h[i as usize]);
        }
        let c = c.normalize();
        let m = v
            .iter()
            .map(|&i| self.dirs[i as usize].dot(&c))
            .fold(f64::INFINITY, f64::min);
        hmax / m.max(1e-300)
    }
}

fn not_closed(u: Wrench, evaluations: usize) -> ExactFerrariCanny {
    ExactFerrariCanny {
        value: 0.0,
        lower_bound: 0.0,
        worst_wrench: [u[0], u[1], u[2], u[3], u[4], u[5]],
        certified: true,
        evaluations,
    }
}

/// Exact Ferrari-Canny by branch and bound (see the module docs), stopping when the bounds
/// agree within `rel_tol` or after `max_evaluations` force problems. Slower than
/// [`ferrari_canny_exact`] by orders of magnitude; the same value within the tolerances.
pub fn ferrari_canny_exact_bnb(
    problem: &ForceProblem,
    rel_tol: f64,
    max_evaluations: usize,
) -> ExactFerrariCanny {
    let mut s = Search {
        problem,
        dirs: Vec::new(),
        h: Vec::new(),
        mid: HashMap::new(),
        best: (f64::NEG_INFINITY, 0),
    };
    // Vertices ±e_i: index 2i for +e_i, 2i+1 for -e_i.
    for i in 0..6 {
        for sign in [1.0, -1.0] {
            let mut u = Wrench::zeros();
            u[i] = sign;
            if let Eval::Unbounded(u) = s.add(u) {
                return not_closed(u, s.dirs.len() + 1);
            }
        }
    }
    let mut heap = BinaryHeap::new();
    for mask in 0u32..64 {
        let v: [u32; 6] = std::array::from_fn(|i| 2 * i as u32 + ((mask >> i) & 1));
        let ub = s.upper_bound(&v);
        heap.push(Cell { v, ub });
    }
    let mut certified = false;
    let mut upper = f64::INFINITY;
    while let Some(cell) = heap.pop() {
        upper = cell.ub.max(s.best.0);
        if cell.ub <= s.best.0 * (1.0 + rel_tol) {
            certified = true;
            break;
        }
        if s.dirs.len() >= max_evaluations {
            break;
        }
        // Longest edge = smallest dot product.
        let (mut bi, mut bj, mut bd) = (0, 1, f64::INFINITY);
        for i in 0..6 {
            for j in i + 1..6 {
                let d = s.dirs[cell.v[i] as usize].dot(&s.dirs[cell.v[j] as usize]);
                if d < bd {
                    (bi, bj, bd) = (i, j, d);
                }
            }
        }
        let (a, b) = (cell.v[bi].min(cell.v[bj]), cell.v[bi].max(cell.v[bj]));
        let m = match s.mid.get(&(a, b)) {
            Some(&m) => m,
            None => {
                let u = (s.dirs[a as usize] + s.dirs[b as usize]).normalize();
                match s.add(u) {
                    Eval::Unbounded(u) => return not_closed(u, s.dirs.len() + 1),
                    Eval::Finite(m) => {
                        s.mid.insert((a, b), m);
                        m
                    }
                }
            }
        };
        for replace in [bi, bj] {
            let mut v = cell.v;
            v[replace] = m;
            let ub = s.upper_bound(&v);
            heap.push(Cell { v, ub });
        }
    }
    let w = s.dirs[s.best.1];
    ExactFerrariCanny {
        value: 1.0 / s.best.0,
        lower_bound: 1.0 / upper,
        worst_wrench: [w[0], w[1], w[2], w[3], w[4], w[5]],
        certified,
        evaluations: s.dirs.len(),
    }
}

/// The wrench set `K = G(FC ∩ {||f|| <= 1})` of one grasp, through its support function.
struct WrenchSet<'a> {
    /// Columns of `G` (unscaled: N and N·m per unit contact force).
    columns: Vec<P6>,
    cone: &'a FrictionCone,
    dof: usize,
    /// Scratch: `Gᵀu` and its projection.
    v: Vec<f64>,
    pi: Vec<f64>,
    /// The largest column norm (the scale of `K`).
    size: f64,
}

impl<'a> WrenchSet<'a> {
    fn new(problem: &'a ForceProblem) -> Self {
        let g = &problem.map().matrix;
        let columns: Vec<P6> = (0..g.ncols())
            .map(|j| std::array::from_fn(|r| g[(r, j)]))
            .collect();
        let size = columns
            .iter()
            .map(|c| c.iter().map(|x| x * x).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        Self {
            dof: problem.map().model.dof(),
            v: vec![0.0; columns.len()],
            pi: vec![0.0; columns.len()],
            columns,
            cone: problem.cone(),
            size,
        }
    }

    /// `σ(u)` and the support point `G Π_FC(Gᵀu) / ||Π_FC(Gᵀu)||` (the origin when `σ = 0`).
    fn support(&mut self, u: &P6) -> (f64, P6) {
        for (vj, c) in self.v.iter_mut().zip(&self.columns) {
            *vj = c.iter().zip(u).map(|(a, b)| a * b).sum();
        }
        for (v, pi) in self.v.chunks(self.dof).zip(self.pi.chunks_mut(self.dof)) {
            self.cone.project(v, pi);
        }
        let h = self.pi.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut x = [0.0; 6];
        if h > 0.0 {
            for (c, p) in self.columns.iter().zip(&self.pi) {
                let s = p / h;
                for r in 0..6 {
                    x[r] += s * c[r];
                }
            }
        }
        (h, x)
    }
}

/// Exact Ferrari-Canny by polytope refinement (see the module docs), stopping when the
/// bounds agree within `rel_tol` or after `max_evaluations` support queries.
///
/// ```
/// use graspd_core::mechanics::contact::{Contact, ContactModel};
/// use graspd_core::mechanics::forces::ForceProblem;
/// use graspd_core::mechanics::friction_cone::FrictionCone;
/// use graspd_core::mechanics::grasp_map::GraspMap;
/// use graspd_core::metrics::ferrari_canny_exact;
/// use nalgebra::{Point3, Vector3};
///
/// // Two soft fingers pinching a 2 cm wide object along x.
/// let contacts = [
///     Contact::new(Point3::new(-0.01, 0.0, 0.0), -Vector3::x()),
///     Contact::new(Point3::new(0.01, 0.0, 0.0), Vector3::x()),
/// ];
/// let map = GraspMap::new(&contacts, ContactModel::SoftFinger, Point3::origin());
/// let q = ferrari_canny_exact(&ForceProblem::new(map, FrictionCone::default()), 1e-3, 10_000);
/// assert!(q.certified && q.value > 0.0);
/// assert!(q.value <= q.lower_bound * (1.0 + 1e-3));
/// ```
pub fn ferrari_canny_exact(
    problem: &ForceProblem,
    rel_tol: f64,
    max_evaluations: usize,
) -> ExactFerrariCanny {
    let mut set = WrenchSet::new(problem);
    let zero = 1e-12 * set.size;
    let r = inradius(
        |u| {
            let (h, x) = set.support(u);
            (h, x, h)
        },
        zero,
        rel_tol,
        max_evaluations,
    );
    match r.outcome {
        Outcome::Open => not_closed(Wrench::from_column_slice(&r.direction), r.evaluations),
        Outcome::Certified => certified(
            radial(problem, (r.upper, r.direction)),
            r.lower,
            r.evaluations,
        ),
        Outcome::Budget => uncertified(
            radial(problem, (r.upper, r.direction)),
            r.lower,
            r.evaluations,
        ),
    }
}

/// The value at the best direction `u` found: `1 / h(u)`, the distance from the origin to
/// `K`'s boundary along `u` (one `contact_forces_exist`), which lies between the true `Q` and
/// `σ(u)`; `σ(u)` where the force problem does not answer.
fn radial(problem: &ForceProblem, upper: (f64, P6)) -> (f64, P6) {
    match problem.min_norm(&Wrench::from_column_slice(&upper.1)) {
        Some(h) if h > 0.0 && 1.0 / h < upper.0 => (1.0 / h, upper.1),
        _ => upper,
    }
}

fn certified(upper: (f64, P6), lower: f64, evaluations: usize) -> ExactFerrariCanny {
    ExactFerrariCanny {
        value: upper.0,
        lower_bound: lower,
        worst_wrench: upper.1,
        certified: true,
        evaluations,
    }
}

fn uncertified(upper: (f64, P6), lower: f64, evaluations: usize) -> ExactFerrariCanny {
    ExactFerrariCanny {
        certified: false,
        ..certified(upper, lower.max(0.0), evaluations)
    }
}
