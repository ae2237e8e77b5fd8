//! Small 3-D helpers shared by the algorithms: skew matrices, URDF roll-pitch-yaw, quaternion
//! conversion and the revolute-joint rotation. All are `#[inline]` fixed-size arithmetic.

use nalgebra::{Matrix3, Vector3};

/// `(sin x, cos x)`: the platform's libm with `std` (glibc's is markedly faster on x86-64), the
/// portable `libm` crate on bare metal. Both are correctly rounded to within an ulp or so.
#[inline(always)]
pub fn sincos(x: f64) -> (f64, f64) {
    #[cfg(feature = "std")]
    {
        x.sin_cos()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sincos(x)
    }
}

/// The cross-product matrix `[a]×`, so `skew(a) * b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// URDF roll-pitch-yaw to a rotation matrix, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn rpy_to_matrix(rpy: &[f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = libm::sincos(rpy[0]);
    let (sp, cp) = libm::sincos(rpy[1]);
    let (sy, cy) = libm::sincos(rpy[2]);
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation matrix of the quaternion `(x, y, z, w)`, with the unit-norm formula (as Eigen's
/// `toRotationMatrix`, hence as Pinocchio): callers pass normalised quaternions.
#[inline]
pub fn quaternion_to_matrix(x: f64, y: f64, z: f64, w: f64) -> Matrix3<f64> {
    let (tx, ty, tz) = (2.0 * x, 2.0 * y, 2.0 * z);
    let (twx, twy, twz) = (tx * w, ty * w, tz * w);
    let (txx, txy, txz) = (tx * x, ty * x, tz * x);
    let (tyy, tyz, tzz) = (ty * y, tz * y, tz * z);
    Matrix3::new(
        1.0 - (tyy + tzz),
        txy - twz,
        txz + twy,
        txy + twz,
        1.0 - (txx + tzz),
        tyz - twx,
        txz - twy,
        tyz + twx,
        1.0 - (txx + tyy),
    )
}

/// Quaternion `(x, y, z, w)` of a rotation matrix (Shepperd's method, the branch on the
/// largest diagonal term keeps it accurate near 180°).
pub fn matrix_to_quaternion(r: &Matrix3<f64>) -> [f64; 4] {
    let trace = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    if trace > 0.0 {
        let s = 0.5 / libm::sqrt(trace + 1.0);
        [
            (r[(2, 1)] - r[(1, 2)]) * s,
            (r[(0, 2)] - r[(2, 0)]) * s,
            (r[(1, 0)] - r[(0, 1)]) * s,
            0.25 / s,
        ]
    } else if r[(0, 0)] > r[(1, 1)] && r[(0, 0)] > r[(2, 2)] {
        let s = 2.0 * libm::sqrt(1.0 + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]);
        [
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(2, 1)] - r[(1, 2)]) / s,
        ]
    } else if r[(1, 1)] > r[(2, 2)] {
        let s = 2.0 * libm::sqrt(1.0 + r[(1, 1)] - r[(0, 0)] - r[(2, 2)]);
        [
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
        ]
    } else {
        let s = 2.0 * libm::sqrt(1.0 + r[(2, 2)] - r[(0, 0)] - r[(1, 1)]);
        [
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        ]
    }
}

/// Rotation by `angle` (rad) about the unit `axis` (Rodrigues), given `(sin, cos)` of the angle.
#[inline]
pub fn axis_rotation(axis: &Vector3<f64>, sin: f64, cos: f64) -> Matrix3<f64> {
    let c1 = 1.0 - cos;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let (xs, ys, zs) = (x * sin, y * sin, z * sin);
    let (xc, yc, zc) = (x * c1, y * c1, z * c1);
    let (xyc, yzc, zxc) = (x * yc, y * zc, z * xc);
    Matrix3::new(
        x * xc + cos,
        xyc - zs,
        zxc + ys,
        xyc + zs,
        y * yc + cos,
        yzc - xs,
        zxc - ys,
        yzc + xs,
        z * zc + cos,
    )
}
