//! Wrenches and the adjoint of rigid motions (Murray, Li & Sastry, "A Mathematical
//! Introduction to Robotic Manipulation", ch. 2 and 5).
//!
//! A wrench is the 6-vector `[f; tau]`: force in newtons, then torque in newton-metres,
//! both expressed in the object frame, the torque taken about the frame's origin.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// A wrench `[f; tau]` (N, N·m).
pub type Wrench = Vector6<f64>;

/// The skew-symmetric matrix `p^` with `p^ v = p × v`.
pub fn hat(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x, 0.0)
}

/// The adjoint `Ad_g = [[R, p^ R], [0, R]]` of the rigid motion `g = (R, p)` (MLS eq. 2.58),
/// which maps twists `[v; w]` from the frame of `g` to the base frame.
pub fn adjoint(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Matrix6<f64> {
    let mut ad = Matrix6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(rotation);
    ad.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(hat(translation) * rotation));
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(rotation);
    ad
}

/// The wrench of a force `force` (N) applied at `point` (m), torque about the origin:
/// `[f; p × f]`.
pub fn force_at(force: &Vector3<f64>, point: &Vector3<f64>) -> Wrench {
    let t = point.cross(force);
    Wrench::new(force.x, force.y, force.z, t.x, t.y, t.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn adjoint_transpose_of_inverse_maps_contact_wrench() {
        // Ad^T_{g^-1} = [[R, 0], [p^ R, R]]: a force f_c at the contact becomes
        // [R f_c; p × R f_c] in the base frame.
        let r = *Rotation3::from_euler_angles(0.3, -0.2, 0.9).matrix();
        let p = Vector3::new(0.1, -0.05, 0.2);
        let inv = adjoint(&r.transpose(), &(-(r.transpose() * p)));
        let m = inv.transpose();
        let fc = Vector6::new(1.0, 2.0, 3.0, 0.0, 0.0, 0.0);
        let fo = m * fc;
        let f = r * Vector3::new(1.0, 2.0, 3.0);
        let expect = force_at(&f, &p);
        assert!((fo - expect).norm() < 1e-12);
    }
}
