// T_c1_c2's covariance from T_i1_i2's: the Jacobian against central differences of the composition.
#include <gtest/gtest.h>

#include "flexstereo/filter/frames.hpp"

namespace flexstereo::filter {
namespace {

Vec6 local_error(const Pose& ref, const Pose& T) {  // [log(q_ref^-1 q), p - p_ref]
  Vec6 d;
  d << log_so3(ref.q.conjugate() * T.q), T.p - ref.p;
  return d;
}

Pose perturb(const Pose& T, const Vec6& d) { return Pose((T.q * exp_so3(d.head<3>())).normalized(), T.p + d.tail<3>()); }

TEST(Frames, CameraCovarianceJacobianMatchesFiniteDifferences) {
  const StereoRig rig = StereoRig::paper_default();
  for (const Vec3& rpy : {Vec3(0.0, 0.0, 0.0), Vec3(0.05, -0.01, 0.02), Vec3(-0.3, 0.02, 0.1)}) {
    const Pose T(exp_so3(rpy), rig.T_i1_i2_nominal.p + Vec3(0.001, 0.004, -0.05));
    const Mat6 J = jacobian_c1_c2_wrt_i1_i2(rig, T);
    const Pose C0 = rig.T_c1_c2(T);
    Mat6 J_fd;
    const double eps = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Vec6 d = Vec6::Zero();
      d(k) = eps;
      J_fd.col(k) = (local_error(C0, rig.T_c1_c2(perturb(T, d))) - local_error(C0, rig.T_c1_c2(perturb(T, -d)))) /
                    (2 * eps);
    }
    EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-7) << "J\n" << J << "\nFD\n" << J_fd;
    const Mat6 cov = Vec6(1e-4, 2e-6, 3e-6, 1e-6, 4e-6, 2.5e-3).asDiagonal();
    const Mat6 C = covariance_c1_c2(rig, T, cov);
    EXPECT_LT((C - J_fd * cov * J_fd.transpose()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((C - C.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  }
}

}  // namespace
}  // namespace flexstereo::filter
