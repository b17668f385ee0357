//! Euler-parameter kinematics (Nikravesh, *Computer-Aided Analysis of Mechanical Systems*, ch. 6;
//! the formulation the thesis uses in chapter 2).
//!
//! Euler parameters `p = (e0, e1, e2, e3)` with `pᵀp = 1`. With `e = (e1, e2, e3)` and `ẽ` its
//! skew matrix:
//! - rotation matrix (body → global) `A = (2e0² − 1) I + 2 (e eᵀ + e0 ẽ)`;
//! - `L = [−e, −ẽ + e0 I]` (3×4), body angular velocity `ω′ = 2 L ṗ`;
//! - and conversely `ṗ = ½ Lᵀ ω′`, i.e. `ė0 = −½ e·ω′`, `ė = ½ (e0 ω′ + e × ω′)`.

use nalgebra::{Matrix3, Vector3, Vector4};

/// Rotation matrix (body → global) of the Euler parameters `p`, normalised first so that a small
/// drift of `|p|` does not scale the bodies.
pub fn rotation(p: &Vector4<f64>) -> Matrix3<f64> {
    let n = p.norm();
    let (e0, e1, e2, e3) = (p[0] / n, p[1] / n, p[2] / n, p[3] / n);
    Matrix3::new(
        2.0 * (e0 * e0 + e1 * e1) - 1.0,
        2.0 * (e1 * e2 - e0 * e3),
        2.0 * (e1 * e3 + e0 * e2),
        2.0 * (e1 * e2 + e0 * e3),
        2.0 * (e0 * e0 + e2 * e2) - 1.0,
        2.0 * (e2 * e3 - e0 * e1),
        2.0 * (e1 * e3 - e0 * e2),
        2.0 * (e2 * e3 + e0 * e1),
        2.0 * (e0 * e0 + e3 * e3) - 1.0,
    )
}

/// `ṗ = ½ Lᵀ ω′` (Nikravesh eq. 6.104), plus a normalisation term `−k (pᵀp − 1) p` that pulls
/// `|p|` back to 1 with rate `2k` (the algebraic constraint `pᵀp = 1` stabilised the Baumgarte
/// way).
pub fn euler_rate(p: &Vector4<f64>, omega_body: &Vector3<f64>, k_norm: f64) -> Vector4<f64> {
    let e0 = p[0];
    let e = Vector3::new(p[1], p[2], p[3]);
    let w = omega_body;
    let de = 0.5 * (e0 * w + e.cross(w));
    let d0 = -0.5 * e.dot(w);
    let c = -k_norm * (p.norm_squared() - 1.0);
    Vector4::new(
        d0 + c * p[0],
        de[0] + c * p[1],
        de[1] + c * p[2],
        de[2] + c * p[3],
    )
}

/// Euler parameters of a rotation matrix (Shepperd's method, robust for all angles).
pub fn from_rotation(a: &Matrix3<f64>) -> Vector4<f64> {
    let tr = a.trace();
    let p = if tr > a[(0, 0)].max(a[(1, 1)]).max(a[(2, 2)]) {
        let e0 = 0.5 * (1.0 + tr).sqrt();
        Vector4::new(
            e0,
            (a[(2, 1)] - a[(1, 2)]) / (4.0 * e0),
            (a[(0, 2)] - a[(2, 0)]) / (4.0 * e0),
            (a[(1, 0)] - a[(0, 1)]) / (4.0 * e0),
        )
    } else if a[(0, 0)] >= a[(1, 1)] && a[(0, 0)] >= a[(2, 2)] {
        let e1 = 0.5 * (1.0 + 2.0 * a[(0, 0)] - tr).sqrt();
        Vector4::new(
            (a[(2, 1)] - a[(1, 2)]) / (4.0 * e1),
            e1,
            (a[(1, 0)] + a[(0, 1)]) / (4.0 * e1),
            (a[(2, 0)] + a[(0, 2)]) / (4.0 * e1),
        )
    } else if a[(1, 1)] >= a[(2, 2)] {
        let e2 = 0.5 * (1.0 + 2.0 * a[(1, 1)] - tr).sqrt();
        Vector4::new(
            (a[(0, 2)] - a[(2, 0)]) / (4.0 * e2),
            (a[(1, 0)] + a[(0, 1)]) / (4.0 * e2),
            e2,
            (a[(2, 1)] + a[(1, 2)]) / (4.0 * e2),
        )
    } else {
        let e3 = 0.5 * (1.0 + 2.0 * a[(2, 2)] - tr).sqrt();
        Vector4::new(
            (a[(1, 0)] - a[(0, 1)]) / (4.0 * e3),
            (a[(2, 0)] + a[(0, 2)]) / (4.0 * e3),
            (a[(2, 1)] + a[(1, 2)]) / (4.0 * e3),
            e3,
        )
    };
    if p[0] < 0.0 {
        -p
    } else {
        p
    }
}

/// Rotation matrix from Cardan angles: yaw ψ about z, then pitch θ about y, then roll φ about x
/// (`A = Rz(ψ) Ry(θ) Rx(φ)`). Builds the test rotations of this module.
#[cfg(test)]
fn from_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64) -> Matrix3<f64> {
    let (sy, cy) = yaw.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sr, cr) = roll.sin_cos();
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    rz * ry * rx
}

/// Small-angle rotation vector of a rotation matrix close to identity: `½ vee(R − Rᵀ)`.
/// Exact to first order; for a rotation by θ about a unit axis it returns `sin θ · axis`.
pub fn small_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (r[(2, 1)] - r[(1, 2)]),
        0.5 * (r[(0, 2)] - r[(2, 0)]),
        0.5 * (r[(1, 0)] - r[(0, 1)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rotation_roundtrip_and_orthogonality() {
        let a = from_yaw_pitch_roll(0.3, -0.2, 1.1);
        let p = from_rotation(&a);
        assert_relative_eq!(p.norm(), 1.0, epsilon = 1e-14);
        let b = rotation(&p);
        assert_relative_eq!(a, b, epsilon = 1e-14);
        assert_relative_eq!(b.transpose() * b, Matrix3::identity(), epsilon = 1e-14);
    }

    #[test]
    fn euler_rate_matches_finite_difference_of_rotation() {
        // dA/dt = A ω̃′: check by a central difference of A(p + ṗ dt).
        let p = from_rotation(&from_yaw_pitch_roll(0.4, 0.1, -0.3));
        let w = Vector3::new(0.7, -1.2, 0.5);
        let pd = euler_rate(&p, &w, 0.0);
        let h = 1e-6;
        let da = (rotation(&(p + pd * h)) - rotation(&(p - pd * h))) / (2.0 * h);
        let a = rotation(&p);
        let expected = a * w.cross_matrix();
        // Central difference error O(h²·|p⃛|) ≈ 1e-12, plus rounding ε/h ≈ 1e-10.
        assert_relative_eq!(da, expected, epsilon = 1e-8);
    }
}
