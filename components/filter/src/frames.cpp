#include "flexstereo/filter/frames.hpp"

namespace flexstereo::filter {

Mat6 jacobian_c1_c2_wrt_i1_i2(const StereoRig& rig, const Pose& T_i1_i2) {
  const Mat3 R_A = rig.T_i1_c1.q.conjugate().toRotationMatrix();
  Mat6 J = Mat6::Zero();
  J.block<3, 3>(0, 0) = rig.T_i2_c2.q.conjugate().toRotationMatrix();
  J.block<3, 3>(3, 3) = R_A;
  J.block<3, 3>(3, 0) = -R_A * T_i1_i2.q.toRotationMatrix() * skew(rig.T_i2_c2.p);
  return J;
}

Mat6 covariance_c1_c2(const StereoRig& rig, const Pose& T_i1_i2, const Mat6& cov_i1_i2) {
  const Mat6 J = jacobian_c1_c2_wrt_i1_i2(rig, T_i1_i2);
  const Mat6 C = J * cov_i1_i2 * J.transpose();
  return 0.5 * (C + C.transpose());
}

}  // namespace flexstereo::filter
