#pragma once
// Rotation and pose conventions used everywhere in flexstereo (docs/conventions.md), written once:
//  - Quaternions are Hamilton, Eigen storage; q_a_b rotates frame-b vectors into frame a (C = R_a_b).
//  - Errors are local (right) perturbations: q = q_hat ⊗ Exp(delta_theta).
//  - Pose T_a_b = {q_a_b, p_a_b}: x_a = R_a_b x_b + p_a_b (p_a_b is b's origin in frame a).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace flexstereo {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// [v]x such that skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// SO(3) exponential of a rotation vector, as a unit quaternion (exact, safe near zero).
Quat exp_so3(const Vec3& theta);
/// SO(3) logarithm: rotation vector of a unit quaternion, |theta| <= pi.
Vec3 log_so3(const Quat& q);
/// Right Jacobian of SO(3) at theta (maps a rotation-vector increment to a local increment).
Mat3 right_jacobian_so3(const Vec3& theta);

/// Roll-pitch-yaw (x, y, z; R = Rz(yaw) Ry(pitch) Rx(roll)) in radians, how the paper's tables read.
Vec3 rpy_from_quat(const Quat& q);
Quat quat_from_rpy(const Vec3& rpy);

/// A rigid transform T_a_b.
struct Pose {
  Quat q = Quat::Identity();
  Vec3 p = Vec3::Zero();

  Pose() = default;
  Pose(const Quat& q_in, const Vec3& p_in) : q(q_in.normalized()), p(p_in) {}
  static Pose identity() { return {}; }

  Vec3 transform(const Vec3& x_b) const { return q * x_b + p; }
  Pose inverse() const { const Quat qi = q.conjugate(); return {qi, -(qi * p)}; }
  Pose operator*(const Pose& o) const { return {q * o.q, q * o.p + p}; }
  Eigen::Isometry3d isometry() const;
  static Pose from_isometry(const Eigen::Isometry3d& T);
};

/// Local error delta_T = [delta_theta, delta_p] of T relative to a reference T_ref:
/// q = q_ref ⊗ Exp(delta_theta), p = p_ref + delta_p (paper: "Establishing a Wing Model").
Eigen::Matrix<double, 6, 1> pose_error(const Pose& T_ref, const Pose& T);
/// Inverse of pose_error: applies delta_T to T_ref.
Pose pose_perturb(const Pose& T_ref, const Eigen::Matrix<double, 6, 1>& delta_T);

/// Quaternion interpolation at fraction s in [0, 1] with positions linear: used to read a stamped
/// transform series at an arbitrary time.
Pose interpolate(const Pose& a, const Pose& b, double s);

/// Mean of rotations done properly (Markley et al. 2007: eigenvector of the summed outer products),
/// with a hemisphere-consistent sign.
Quat mean_quaternion(const std::vector<Quat>& qs);

}  // namespace flexstereo
