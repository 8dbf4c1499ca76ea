//! Exact Ferrari-Canny quality (the report's eq. 5 without sampling): the true
//! `Q = min_{||w|| = 1} 1 / h(w)` with `h(w) = sqrt(LQ(w)) = min{||f|| : f ∈ FC, G f = w}`,
//! i.e. the radius of the largest ball about the origin inside the wrench set
//! `K = G(FC ∩ {||f|| <= 1})` (Ferrari & Canny 1992, L2 form). Units 1/N; higher is better;
//! 0 when not in force closure.
//!
//! Computed to a certified optimum by branch and bound over the unit sphere `S⁵` of wrench
//! directions: `h` is convex and positively homogeneous (the gauge of `K`), so over the cone
//! of a spherical simplex with unit vertices `u_j`, `max h <= max_j h(u_j) / min_j (u_j · ĉ)`
//! (`ĉ` the normalised vertex sum: every point of `conv{u_j}` is at least that far from the
//! origin, and a convex function peaks at a vertex of a simplex). The 64 orthant simplices
//! are split at their longest edge until the best upper bound is within `rel_tol` of the best
//! value found; both bounds are returned. If `h` is infinite in any direction the grasp is not
//! in force closure and `Q = 0`.

use crate::mechanics::forces::ForceProblem;
use crate::mechanics::wrench::Wrench;
use serde::Serialize;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// Result of [`ferrari_canny_exact`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ExactFerrariCanny {
    /// `Q` at the worst direction found (1/N): an upper bound on the true value, within
    /// `rel_tol` of it when `certified`.
    pub value: f64,
    /// A certified lower bound on `Q` (1/N).
    pub lower_bound: f64,
    /// The unit wrench `[f; tau]` the grasp resists least (the worst-case direction).
    pub worst_wrench: [f64; 6],
    /// Whether the bounds met `rel_tol` within the evaluation budget.
    pub certified: bool,
    /// Force problems solved.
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
/// agree within `rel_tol` or after `max_evaluations` force problems.
pub fn ferrari_canny_exact(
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
