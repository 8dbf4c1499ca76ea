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
}
