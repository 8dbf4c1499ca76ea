//! The general path of `contact_forces_exist` and of the force-closure test: conic programs
//! solved by Clarabel (Goulart & Chen, "Clarabel: an interior-point solver for conic programs
//! with quadratic objectives", 2024), with the friction pyramid as linear inequalities or the
//! exact cone as second-order cones.

use crate::mechanics::contact::ContactModel;
use crate::mechanics::friction_cone::{ConeKind, FrictionCone};
use crate::mechanics::grasp_map::GraspMap;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Rows of a constraint block: dense rows over the unknowns, with their right-hand sides.
struct Rows {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Rows {
    fn new() -> Self {
        Self {
            a: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
        }
    }
}

/// Dense (row-major rows, `n` columns) to Clarabel's compressed sparse columns.
fn csc(rows: &[Vec<f64>], n: usize) -> CscMatrix<f64> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for (i, r) in rows.iter().enumerate() {
            if r[j] != 0.0 {
                rowval.push(i);
                nzval.push(r[j]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows.len(), n, colptr, rowval, nzval)
}

/// Appends, for every contact, the cone constraints `s = b - A x ∈ K` on its force block
/// (columns `offset + i*dof ..`), with an optional margin column `margin_col` subtracted from
/// every linear inequality and from the cone's axis (for the force-closure margin LP).
fn push_cone_rows(
    rows: &mut Rows,
    map: &GraspMap,
    cone: &FrictionCone,
    n: usize,
    margin_col: Option<usize>,
) {
    let dof = map.model.dof();
    for i in 0..map.contacts {
        let base = i * dof;
        let mut lin: Vec<Vec<f64>> = Vec::new();
        match (cone.kind, map.model) {
            (_, ContactModel::Frictionless) | (ConeKind::Pyramid, _) => {
                lin = cone.pyramid_halfspaces();
            }
            (ConeKind::Exact, model) => {
                // (mu f_z - margin, f_x, f_y) ∈ SOC(3).
                let mut axis = vec![0.0; n];
                axis[base + 2] = -cone.mu;
                if let Some(m) = margin_col {
                    axis[m] = 1.0;
                }
                let mut fx = vec![0.0; n];
                fx[base] = -1.0;
                let mut fy = vec![0.0; n];
                fy[base + 1] = -1.0;
                rows.a.extend([axis, fx, fy]);
                rows.b.extend([0.0, 0.0, 0.0]);
                rows.cones.push(SupportedConeT::SecondOrderConeT(3));
                if model == ContactModel::SoftFinger {
                    lin.push(vec![0.0, 0.0, cone.gamma, -1.0]);
                    lin.push(vec![0.0, 0.0, cone.gamma, 1.0]);
                }
            }
        }
        if lin.is_empty() {
            continue;
        }
        let count = lin.len();
        for c in lin {
            let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mut row = vec![0.0; n];
            for (k, v) in c.iter().enumerate() {
                row[base + k] = -v / norm;
            }
            if let Some(m) = margin_col {
                row[m] = 1.0;
            }
            rows.a.push(row);
            rows.b.push(0.0);
        }
        rows.cones.push(SupportedConeT::NonnegativeConeT(count));
    }
}

fn settings() -> clarabel::solver::DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .unwrap_or_default()
}

/// `min ||f||² s.t. G f = w, f ∈ FC` by Clarabel; `None` when infeasible (or unsolved).
pub fn min_norm_forces(map: &GraspMap, cone: &FrictionCone, w: &[f64; 6]) -> Option<Vec<f64>> {
    let n = map.columns();
    let mut rows = Rows::new();
    for (r, wr) in w.iter().enumerate() {
        rows.a.push(map.matrix.row(r).iter().copied().collect());
        rows.b.push(*wr);
    }
    rows.cones.push(SupportedConeT::ZeroConeT(6));
    push_cone_rows(&mut rows, map, cone, n, None);
    let p = CscMatrix::identity(n);
    let q = vec![0.0; n];
    let a = csc(&rows.a, n);
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &rows.cones, settings()).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x.clone()),
        _ => None,
    }
}

/// The force-closure margin LP: `max s` s.t. `G f = 0`, `Σ_i f_z,i = 1`, every (normalised)
/// cone inequality of every contact `>= s` (for the exact cone: `(mu f_z - s, f_xy) ∈ SOC`),
/// `s <= 1`. The grasp is in force closure iff `G` has rank 6 and `s* > 0` (an internal force
/// strictly inside every cone exists). Returns `s*` (N per N of total normal force), or
/// `None` if the solver fails.
pub fn closure_margin(map: &GraspMap, cone: &FrictionCone) -> Option<f64> {
    let nf = map.columns();
    let n = nf + 1;
    let dof = map.model.dof();
    let mut rows = Rows::new();
    for r in 0..6 {
        let mut row: Vec<f64> = map.matrix.row(r).iter().copied().collect();
        row.push(0.0);
        rows.a.push(row);
        rows.b.push(0.0);
    }
    let mut sum = vec![0.0; n];
    let normal_index = if map.model == ContactModel::Frictionless {
        0
    } else {
        2
    };
    for i in 0..map.contacts {
        sum[i * dof + normal_index] = 1.0;
    }
    rows.a.push(sum);
    rows.b.push(1.0);
    rows.cones.push(SupportedConeT::ZeroConeT(7));
    push_cone_rows(&mut rows, map, cone, n, Some(nf));
    let mut cap = vec![0.0; n];
    cap[nf] = 1.0;
    rows.a.push(cap);
    rows.b.push(1.0);
    rows.cones.push(SupportedConeT::NonnegativeConeT(1));
    let p = CscMatrix::zeros((n, n));
    let mut q = vec![0.0; n];
    q[nf] = -1.0;
    let a = csc(&rows.a, n);
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &rows.cones, settings()).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x[nf]),
        // No internal force at all satisfies the constraints with any margin.
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Some(f64::NEG_INFINITY)
        }
        _ => None,
    }
}
