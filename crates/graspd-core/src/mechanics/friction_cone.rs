//! The friction cone of a contact and its discretisation (the report §I.A.2).
//!
//! For a soft finger the cone is `FC = {(f_x, f_y, f_z, tau): sqrt(f_x² + f_y²) <= mu f_z,
//! |tau| <= gamma f_z}` in the contact frame (z into the object). The report replaces the
//! circular part by a pyramid spanned by `num_facets` edge vectors
//! `e_j = [mu cos t_j, mu sin t_j, 1]`, `t_j = 2 pi j / num_facets` (the vertical vector it
//! adds is inside the pyramid, so redundant); the exact second-order cone is offered too.

use crate::mechanics::contact::ContactModel;
use serde::{Deserialize, Serialize};

/// How the friction cone is represented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ConeKind {
    /// The report's friction pyramid with `num_facets` edges (inscribed in the exact cone).
    #[default]
    Pyramid,
    /// The exact circular (second-order) cone.
    Exact,
}

impl std::str::FromStr for ConeKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "pyramid" => Ok(Self::Pyramid),
            "exact" => Ok(Self::Exact),
            _ => Err(format!("unknown cone {s:?}: expected pyramid or exact")),
        }
    }
}

/// Friction parameters shared by every contact of a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrictionCone {
    /// Coulomb friction coefficient (dimensionless); the cone's half-angle is `atan(mu)`.
    pub mu: f64,
    /// Torsional friction coefficient (m): `|tau_z| <= gamma f_z`.
    pub gamma: f64,
    /// Number of pyramid edges (>= 3) when `kind` is `Pyramid`.
    pub num_facets: usize,
    /// Pyramid or exact cone.
    pub kind: ConeKind,
    /// Contact model of every contact.
    pub model: ContactModel,
}

impl Default for FrictionCone {
    /// The report's constants: mu 0.5, gamma 0.1, 64 facets, pyramid, soft finger.
    fn default() -> Self {
        Self {
            mu: 0.5,
            gamma: 0.1,
            num_facets: 64,
            kind: ConeKind::Pyramid,
            model: ContactModel::SoftFinger,
        }
    }
}

/// Why a friction cone's parameters are unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConeError {
    /// `mu` negative or not finite.
    #[error("friction coefficient mu must be a finite number >= 0, got {}", crate::number::Short(*.0))]
    Mu(f64),
    /// `gamma` negative or not finite.
    #[error("torsional friction coefficient gamma must be a finite number >= 0, got {}", crate::number::Short(*.0))]
    Gamma(f64),
    /// Fewer than 3 facets, or absurdly many.
    #[error("num_facets must be between 3 and 4096, got {0}")]
    Facets(usize),
}

impl FrictionCone {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ConeError> {
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(ConeError::Mu(self.mu));
        }
        if !(self.gamma.is_finite() && self.gamma >= 0.0) {
            return Err(ConeError::Gamma(self.gamma));
        }
        if !(3..=4096).contains(&self.num_facets) {
            return Err(ConeError::Facets(self.num_facets));
        }
        Ok(())
    }

    /// Half-angle of the exact cone, `atan(mu)` (rad).
    pub fn half_angle(&self) -> f64 {
        self.mu.atan()
    }

    /// Pyramid edge vectors `e_j = [mu cos t_j, mu sin t_j, 1]` (contact frame).
    pub fn pyramid_edges(&self) -> Vec<[f64; 3]> {
        (0..self.num_facets)
            .map(|j| {
                let t = 2.0 * std::f64::consts::PI * j as f64 / self.num_facets as f64;
                [self.mu * t.cos(), self.mu * t.sin(), 1.0]
            })
            .collect()
    }

    /// Linear inequalities `c · f_c >= 0` describing the pyramid cone of one contact in its
    /// local coordinates (length `model.dof()` each): one per pyramid facet (the facet normal
    /// `e_j × e_{j+1}`, oriented inward), plus `gamma f_z ± tau >= 0` for a soft finger, or
    /// `f_z >= 0` for a frictionless contact.
    pub fn pyramid_halfspaces(&self) -> Vec<Vec<f64>> {
        let dof = self.model.dof();
        if self.model == ContactModel::Frictionless {
            return vec![vec![1.0]];
        }
        let e = self.pyramid_edges();
        let n = e.len();
        let mut rows = Vec::with_capacity(n + 2);
        for j in 0..n {
            let a = e[j];
            let b = e[(j + 1) % n];
            let mut c = [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ];
            if c[2] < 0.0 {
                c = [-c[0], -c[1], -c[2]];
            }
            let norm = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            let mut row = vec![0.0; dof];
            row[..3].copy_from_slice(&[c[0] / norm, c[1] / norm, c[2] / norm]);
            rows.push(row);
        }
        if self.model == ContactModel::SoftFinger {
            rows.push(vec![0.0, 0.0, self.gamma, -1.0]);
            rows.push(vec![0.0, 0.0, self.gamma, 1.0]);
        }
        rows
    }

    /// Generators of the discretised cone of one contact (local coordinates): the pyramid
    /// edges, and for a soft finger each edge with `tau = ±gamma` (so `2 num_facets` vectors);
    /// `[1]` for a frictionless contact. Every generator has unit normal force `f_z = 1`.
    pub fn generators(&self) -> Vec<Vec<f64>> {
        match self.model {
            ContactModel::Frictionless => vec![vec![1.0]],
            ContactModel::PointWithFriction => self
                .pyramid_edges()
                .into_iter()
                .map(|e| e.to_vec())
                .collect(),
            ContactModel::SoftFinger => {
                let mut g = Vec::with_capacity(2 * self.num_facets);
                for s in [1.0, -1.0] {
                    for e in self.pyramid_edges() {
                        g.push(vec![e[0], e[1], e[2], s * self.gamma]);
                    }
                }
                g
            }
        }
    }

    /// Whether the local force `f` lies in the exact cone, within `tol` (N).
    pub fn contains_exact(&self, f: &[f64], tol: f64) -> bool {
        match self.model {
            ContactModel::Frictionless => f[0] >= -tol,
            _ => {
                let tangential = (f[0] * f[0] + f[1] * f[1]).sqrt();
                let ok = tangential <= self.mu * f[2] + tol;
                ok && (self.model != ContactModel::SoftFinger
                    || f[3].abs() <= self.gamma * f[2] + tol)
            }
        }
    }
}

impl FrictionCone {
    /// The Euclidean projection `Π_FC(v)` of a local contact force `v` (length
    /// `model.dof()`) onto this contact's cone — the pyramid (`num_facets` edges) or the exact
    /// cone, as `kind` says — written to `out`.
    ///
    /// The cone is the set of `t (p, 1, s)` with `t >= 0`, `p` in the tangential section `S`
    /// (the regular `num_facets`-gon of circumradius `mu`, or the disk of radius `mu`) and
    /// `|s| <= gamma`. For a fixed normal force `t` the nearest point projects the tangential
    /// part onto `t S` and clamps the torsion to `±gamma t`, so
    /// `φ(t) = d²(v_xy, t S) + (v_z - t)² + d²(v_tau, [-gamma t, gamma t])` is convex, C¹ and
    /// piecewise quadratic in `t`; its minimiser is `t = 0` or the minimiser of one piece
    /// (the tangential term measured to the interior, an edge or a vertex of `t S`; the
    /// torsion clamped or not). Each candidate is evaluated exactly and the least kept. Used
    /// by the support function of the wrench set (`h(u) = ||Π_FC(Gᵀu)||`) in exact
    /// Ferrari-Canny.
    pub fn project(&self, v: &[f64], out: &mut [f64]) {
        if self.model == ContactModel::Frictionless {
            out[0] = v[0].max(0.0);
            return;
        }
        let (a, b) = ([v[0], v[1]], v[2]);
        let c = if self.model == ContactModel::SoftFinger {
            v[3]
        } else {
            0.0
        };
        let soft = self.model == ContactModel::SoftFinger;
        let an = (a[0] * a[0] + a[1] * a[1]).sqrt();
        // The tangential pieces, each `A t² - 2 B t + C` (its minimiser `B / A`), as
        // (A, B): interior (0, 0), the edge or circle, and the two vertices of a pyramid.
        let mut pieces: [(f64, f64); 4] = [(0.0, 0.0); 4];
        let n_pieces;
        let m = self.num_facets as f64;
        let sector = if self.kind == ConeKind::Pyramid {
            let step = 2.0 * std::f64::consts::PI / m;
            let theta = a[1].atan2(a[0]).rem_euclid(2.0 * std::f64::consts::PI);
            let j = (theta / step).floor().min(m - 1.0);
            let (t0, t1) = (j * step, (j + 1.0) * step);
            let mid = 0.5 * (t0 + t1);
            let rho = self.mu * (0.5 * step).cos();
            // Edge: (n·a - rho t)².
            pieces[1] = (rho * rho, rho * (a[0] * mid.cos() + a[1] * mid.sin()));
            for (k, tk) in [t0, t1].into_iter().enumerate() {
                let vk = [self.mu * tk.cos(), self.mu * tk.sin()];
                pieces[2 + k] = (self.mu * self.mu, a[0] * vk[0] + a[1] * vk[1]);
            }
            n_pieces = 4;
            Some((t0, t1))
        } else {
            pieces[1] = (self.mu * self.mu, self.mu * an);
            n_pieces = 2;
            None
        };
        // The exact cost of normal force `t`, and the tangential point it gives.
        let tangential = |t: f64| -> [f64; 2] {
            match sector {
                None => {
                    let r = self.mu * t;
                    if an <= r || an == 0.0 {
                        a
                    } else {
                        [a[0] * r / an, a[1] * r / an]
                    }
                }
                Some((t0, t1)) => {
                    let p0 = [self.mu * t * t0.cos(), self.mu * t * t0.sin()];
                    let p1 = [self.mu * t * t1.cos(), self.mu * t * t1.sin()];
                    let e = [p1[0] - p0[0], p1[1] - p0[1]];
                    // Inside the edge's line (on the origin's side): a itself.
                    let nrm = [e[1], -e[0]];
                    let side = nrm[0] * (a[0] - p0[0]) + nrm[1] * (a[1] - p0[1]);
                    let out_dir = nrm[0] * (-p0[0]) + nrm[1] * (-p0[1]);
                    if t == 0.0 {
                        return [0.0, 0.0];
                    }
                    if side * out_dir >= 0.0 {
                        return a;
                    }
                    let ee = e[0] * e[0] + e[1] * e[1];
                    let s = (((a[0] - p0[0]) * e[0] + (a[1] - p0[1]) * e[1]) / ee).clamp(0.0, 1.0);
                    [p0[0] + s * e[0], p0[1] + s * e[1]]
                }
            }
        };
        let cost = |t: f64| -> f64 {
            let p = tangential(t);
            let tau = c.clamp(-self.gamma * t, self.gamma * t);
            (a[0] - p[0]).powi(2) + (a[1] - p[1]).powi(2) + (b - t).powi(2) + (c - tau).powi(2)
        };
        let mut best = (0.0, cost(0.0));
        for &(ta, tb) in &pieces[..n_pieces] {
            for torsion in [false, true] {
                if torsion && !soft {
                    continue;
                }
                // (b - t)² + piece + torsion piece (|c| - gamma t)² when clamped.
                let (mut qa, mut qb) = (1.0 + ta, b + tb);
                if torsion {
                    qa += self.gamma * self.gamma;
                    qb += self.gamma * c.abs();
                }
                let t = (qb / qa).max(0.0);
                if t.is_finite() {
                    let f = cost(t);
                    if f < best.1 {
                        best = (t, f);
                    }
                }
            }
        }
        let t = best.0;
        let p = tangential(t);
        out[0] = p[0];
        out[1] = p[1];
        out[2] = t;
        if soft {
            out[3] = c.clamp(-self.gamma * t, self.gamma * t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_halfspaces_contain_edges_and_exclude_outside() {
        let cone = FrictionCone::default();
        let rows = cone.pyramid_halfspaces();
        assert_eq!(rows.len(), 66);
        for e in cone.pyramid_edges() {
            let f = [e[0], e[1], e[2], 0.0];
            for r in &rows {
                let v: f64 = r.iter().zip(f.iter()).map(|(a, b)| a * b).sum();
                assert!(v >= -1e-12);
            }
        }
        // Outside the exact cone -> violates some facet.
        let f = [0.6, 0.0, 1.0, 0.0];
        assert!(rows
            .iter()
            .any(|r| r.iter().zip(f.iter()).map(|(a, b)| a * b).sum::<f64>() < 0.0));
        // Too much torsion.
        let f = [0.0, 0.0, 1.0, 0.2];
        assert!(rows
            .iter()
            .any(|r| r.iter().zip(f.iter()).map(|(a, b)| a * b).sum::<f64>() < 0.0));
    }

    #[test]
    fn validation_rejects_bad_parameters() {
        let d = FrictionCone::default();
        assert!(FrictionCone { mu: -1.0, ..d }.validate().is_err());
        assert!(FrictionCone { num_facets: 2, ..d }.validate().is_err());
        assert!(FrictionCone {
            gamma: f64::NAN,
            ..d
        }
        .validate()
        .is_err());
        assert!(d.validate().is_ok());
    }

    /// The projection against its definition: the result is in the cone, and no point of
    /// the cone sampled on a fine grid of generators is nearer (brute force).
    #[test]
    fn projection_is_the_nearest_point_of_the_cone() {
        use crate::mechanics::contact::ContactModel as M;
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for (kind, model, facets) in [
            (ConeKind::Pyramid, M::SoftFinger, 8),
            (ConeKind::Pyramid, M::SoftFinger, 64),
            (ConeKind::Exact, M::SoftFinger, 8),
            (ConeKind::Pyramid, M::PointWithFriction, 5),
            (ConeKind::Exact, M::PointWithFriction, 5),
        ] {
            let cone = FrictionCone {
                mu: 0.6,
                gamma: 0.3,
                num_facets: facets,
                kind,
                model,
            };
            let dof = model.dof();
            for _ in 0..300 {
                let v: Vec<f64> = (0..dof).map(|_| 2.0 * rnd()).collect();
                let mut p = vec![0.0; dof];
                cone.project(&v, &mut p);
                let d2 = |q: &[f64]| v.iter().zip(q).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
                let dp = d2(&p);
                // In the cone.
                if kind == ConeKind::Exact {
                    assert!(cone.contains_exact(&p, 1e-12), "{p:?}");
                } else {
                    for r in cone.pyramid_halfspaces() {
                        let s: f64 = r.iter().zip(&p).map(|(x, y)| x * y).sum();
                        assert!(s >= -1e-12, "{p:?} violates {r:?}");
                    }
                }
                // Moreau: v - p is orthogonal to p.
                let dot: f64 = v.iter().zip(&p).map(|(x, y)| (x - y) * y).sum();
                assert!(dot.abs() < 1e-9, "{dot}");
                // No sampled cone point is nearer.
                for _ in 0..400 {
                    let t = 2.0 * (rnd() + 1.0);
                    let ang = std::f64::consts::PI * rnd();
                    let r = (rnd() + 1.0) / 2.0;
                    let mut q = vec![0.0; dof];
                    let (x, y) = if kind == ConeKind::Exact {
                        (cone.mu * r * ang.cos(), cone.mu * r * ang.sin())
                    } else {
                        // A point of the polygon: a convex mix of two adjacent vertices, shrunk.
                        let step = 2.0 * std::f64::consts::PI / facets as f64;
                        let j = ((ang.rem_euclid(2.0 * std::f64::consts::PI)) / step).floor();
                        let s = (rnd() + 1.0) / 2.0;
                        let (c0, c1) = (j * step, (j + 1.0) * step);
                        (
                            r * cone.mu * ((1.0 - s) * c0.cos() + s * c1.cos()),
                            r * cone.mu * ((1.0 - s) * c0.sin() + s * c1.sin()),
                        )
                    };
                    q[0] = t * x;
                    q[1] = t * y;
                    q[2] = t;
                    if dof == 4 {
                        q[3] = t * cone.gamma * rnd();
                    }
                    assert!(d2(&q) >= dp - 1e-12, "{q:?} nearer to {v:?} than {p:?}");
                }
            }
        }
    }
}
