#include "flexstereo/common/geometry.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

namespace flexstereo {

Quat exp_so3(const Vec3& theta) {
  const double angle = theta.norm();
  if (angle < 1e-8) {
    // Second-order series keeps the quaternion unit-norm to machine precision for tiny angles.
    Quat q(1.0 - angle * angle / 8.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z());
    return q.normalized();
  }
  const Vec3 axis = theta / angle;
  return Quat(Eigen::AngleAxisd(angle, axis));
}

Vec3 log_so3(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() *= -1.0;  // shortest rotation
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-10) return 2.0 * v / q.w();
  const double angle = 2.0 * std::atan2(s, q.w());
  return angle * v / s;
}

Mat3 right_jacobian_so3(const Vec3& theta) {
  const double a = theta.norm();
  const Mat3 K = skew(theta);
  if (a < 1e-6) return Mat3::Identity() - 0.5 * K + K * K / 6.0;
  return Mat3::Identity() - (1.0 - std::cos(a)) / (a * a) * K + (a - std::sin(a)) / (a * a * a) * K * K;
}

Vec3 rpy_from_quat(const Quat& q) {
  const Mat3 R = q.normalized().toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

Quat quat_from_rpy(const Vec3& rpy) {
  return Quat(Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
              Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()));
}

Eigen::Isometry3d Pose::isometry() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = p;
  return T;
}

Pose Pose::from_isometry(const Eigen::Isometry3d& T) { return {Quat(T.rotation()), T.translation()}; }

Eigen::Matrix<double, 6, 1> pose_error(const Pose& T_ref, const Pose& T) {
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = log_so3(T_ref.q.conjugate() * T.q);
  d.tail<3>() = T.p - T_ref.p;
  return d;
}

Pose pose_perturb(const Pose& T_ref, const Eigen::Matrix<double, 6, 1>& delta_T) {
  return {T_ref.q * exp_so3(delta_T.head<3>()), T_ref.p + delta_T.tail<3>()};
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  return {a.q.slerp(s, b.q), (1.0 - s) * a.p + s * b.p};
}

Quat mean_quaternion(const std::vector<Quat>& qs) {
  if (qs.empty()) return Quat::Identity();
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  for (const Quat& q : qs) {
    const Eigen::Vector4d v = q.normalized().coeffs();
    M += v * v.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(M);
  Eigen::Vector4d v = es.eigenvectors().col(3);  // largest eigenvalue
  Quat mean(v(3), v(0), v(1), v(2));
  if (mean.coeffs().dot(qs.front().coeffs()) < 0.0) mean.coeffs() *= -1.0;
  return mean.normalized();
}

}  // namespace flexstereo
