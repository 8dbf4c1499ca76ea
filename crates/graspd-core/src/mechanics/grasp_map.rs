//! The grasp map `G = [Ad^T_{g_oc1^-1} B_c1 ... Ad^T_{g_ock^-1} B_ck]` (the report's eq. 1,
//! MLS eq. 5.14), mapping contact forces in the contact frames to the object wrench.
//!
//! The report typesets `Ad^T_{g_oc}`; read literally all ten of its grasps are infeasible,
//! so the textbook form with the inverse is used (as the baseline's README records).

use crate::mechanics::contact::{Contact, ContactModel};
use nalgebra::{DMatrix, Point3, Vector3};

/// A grasp map: 6 rows (wrench `[f; tau]`, N and N·m, torque about `reference`) by
/// `k * model.dof()` columns (the contact forces, contact by contact).
#[derive(Debug, Clone)]
pub struct GraspMap {
    /// The matrix `G` (6 × k·dof).
    pub matrix: DMatrix<f64>,
    /// Contact model of every contact.
    pub model: ContactModel,
    /// Number of contacts `k`.
    pub contacts: usize,
    /// The point torques are taken about (m, object frame).
    pub reference: Point3<f64>,
}

impl GraspMap {
    /// Builds `G` for `contacts` with `model`, torques about `reference`.
    ///
    /// Column blocks: for contact `i` with frame rotation `R_i` and position `p_i`
    /// (relative to `reference`), `Ad^T_{g^-1} = [[R, 0], [p^ R, R]]` times the wrench basis
    /// `B_c` of the model, i.e. force columns `[R e_j; p × R e_j]` and, for a soft finger, the
    /// torsion column `[0; R e_3]`.
    pub fn new(contacts: &[Contact], model: ContactModel, reference: Point3<f64>) -> Self {
        Self::with_up(contacts, model, reference, &Vector3::z())
    }

    /// As [`GraspMap::new`], with contact frames oriented about their normals relative to
    /// `up` instead of world +z (see [`Contact::frame_with_up`]).
    pub fn with_up(
        contacts: &[Contact],
        model: ContactModel,
        reference: Point3<f64>,
        up: &Vector3<f64>,
    ) -> Self {
        let up = up.normalize();
        let dof = model.dof();
        let mut g = DMatrix::zeros(6, contacts.len() * dof);
        for (i, c) in contacts.iter().enumerate() {
            let r = c.frame_with_up(&up);
            let p: Vector3<f64> = c.point - reference;
            let force_axes: &[usize] = match model {
                ContactModel::Frictionless => &[2],
                _ => &[0, 1, 2],
            };
            for (col, &axis) in force_axes.iter().enumerate() {
                let f = r.column(axis).into_owned();
                let t = p.cross(&f);
                let j = i * dof + col;
                g.fixed_view_mut::<3, 1>(0, j).copy_from(&f);
                g.fixed_view_mut::<3, 1>(3, j).copy_from(&t);
            }
            if model == ContactModel::SoftFinger {
                let z = r.column(2).into_owned();
                g.fixed_view_mut::<3, 1>(3, i * dof + 3).copy_from(&z);
            }
        }
        Self {
            matrix: g,
            model,
            contacts: contacts.len(),
            reference,
        }
    }

    /// Number of columns (total contact-force components).
    pub fn columns(&self) -> usize {
        self.matrix.ncols()
    }

    /// Rank analysis of `G` by SVD: the rank (singular values above `1e-9` of the largest)
    /// and, when the rank is below 6, a unit wrench direction that no contact force can
    /// produce (a left-singular vector of a zero singular value).
    pub fn rank(&self) -> RankInfo {
        let svd = self.matrix.clone().svd(true, false);
        let smax = svd.singular_values.max();
        let tol = 1e-9 * smax.max(1e-300);
        let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
        let mut unresisted = None;
        if rank < 6 {
            // Complete the left singular basis: the orthogonal complement of U's columns with
            // non-zero singular values.
            let u = svd.u.as_ref().expect("requested U");
            let mut basis: Vec<nalgebra::Vector6<f64>> = Vec::new();
            for (k, s) in svd.singular_values.iter().enumerate() {
                if *s > tol {
                    basis.push(nalgebra::Vector6::from_iterator(
                        u.column(k).iter().copied(),
                    ));
                }
            }
            for e in 0..6 {
                let mut v = nalgebra::Vector6::zeros();
                v[e] = 1.0;
                for b in &basis {
                    v -= b * b.dot(&v);
                }
                if v.norm() > 1e-6 {
                    unresisted = Some(v.normalize());
                    break;
                }
            }
        }
        RankInfo { rank, unresisted }
    }
}

/// Result of [`GraspMap::rank`].
#[derive(Debug, Clone, PartialEq)]
pub struct RankInfo {
    /// Numerical rank of `G` (at most 6).
    pub rank: usize,
    /// A unit wrench `[f; tau]` outside the range of `G`, when `rank < 6`.
    pub unresisted: Option<nalgebra::Vector6<f64>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn antipodal() -> Vec<Contact> {
        vec![
            Contact::new(Point3::new(-0.02, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)),
            Contact::new(Point3::new(0.02, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)),
        ]
    }

    #[test]
    fn soft_finger_pair_has_full_rank() {
        let g = GraspMap::new(&antipodal(), ContactModel::SoftFinger, Point3::origin());
        assert_eq!(g.matrix.shape(), (6, 8));
        assert_eq!(g.rank().rank, 6);
    }

    #[test]
    fn hard_point_pair_cannot_resist_torque_about_axis() {
        let g = GraspMap::new(
            &antipodal(),
            ContactModel::PointWithFriction,
            Point3::origin(),
        );
        let r = g.rank();
        assert_eq!(r.rank, 5);
        let u = r.unresisted.unwrap();
        // torque about x (the axis through both contacts)
        assert!((u[3].abs() - 1.0).abs() < 1e-9, "{u:?}");
    }

    #[test]
    fn normal_force_columns_push_into_object() {
        let g = GraspMap::new(&antipodal(), ContactModel::SoftFinger, Point3::origin());
        // f_z of contact 0 (outward normal -x) pushes along +x.
        assert!((g.matrix[(0, 2)] - 1.0).abs() < 1e-12);
        assert!((g.matrix[(0, 6)] + 1.0).abs() < 1e-12);
    }
}
