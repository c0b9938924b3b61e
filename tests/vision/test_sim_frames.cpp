// The vision stage on frames rendered by flexstereo_sim (default flight): rotation error vs truth, and
// the gate on injected outliers. The prior is identified from the same flight's ground truth, as
// `flexstereo calib` would.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "flexstereo/sim/simulator.hpp"
#include "test_helpers.hpp"

namespace flexstereo::vision::test {
namespace {

struct SimFixture {
  std::unique_ptr<sim::FlightSimulator> sim;
  std::vector<sim::Truth> frames;
  BaselinePrior prior;

  SimFixture() {
    sim::SimOptions o = sim::SimOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/sim.yaml");
    o.duration_s = 24.0;  // three gust periods
    sim = std::make_unique<sim::FlightSimulator>(o);
    sim::SimEvent ev;
    std::vector<Quat> qs;
    Vec3 p_sum = Vec3::Zero();
    while (sim->next(ev)) {
      if (!ev.has_frame) continue;
      frames.push_back(ev.truth);
      qs.push_back(ev.truth.T_i1_i2.q);
      p_sum += ev.truth.T_i1_i2.p;
    }
    prior.T_mu = Pose(mean_quaternion(qs), p_sum / static_cast<double>(frames.size()));
    Vec6 var = Vec6::Zero();
    for (const sim::Truth& t : frames) var += pose_error(prior.T_mu, t.T_i1_i2).cwiseAbs2();
    prior.variance_inflation = 1.1;
    prior.sigma = (var / static_cast<double>(frames.size()) * prior.variance_inflation).cwiseSqrt();
    prior.num_samples = static_cast<int>(frames.size());
  }
};

std::string fmt(const Vec6& d) {
  char b[160];
  std::snprintf(b, sizeof b, "(%.3f %.3f %.3f | %.1f %.1f %.1f mm)", rad2deg(d(0)), rad2deg(d(1)), rad2deg(d(2)),
                1e3 * d(3), 1e3 * d(4), 1e3 * d(5));
  return b;
}

SimFixture& fixture() {
  static SimFixture f;
  return f;
}

TEST(VisionSimFrames, RotationErrorOnRenderedFrames) {
  SimFixture& f = fixture();
  VisionRelativePose stage(seeded_options(), f.sim->rig(), f.prior);
  std::vector<double> rot, roll_raw, roll_fused, roll_prior, nees, nees_roll;
  int accepted = 0, n = 0;
  for (size_t i = 10; i < f.frames.size(); i += f.frames.size() / 8) {
    const sim::StereoFrame fr = f.sim->render(f.frames[i]);
    const VisionResult r = stage.process(fr.left, fr.right, fr.t_ns);
    ++n;
    accepted += r.status == VisionStatus::kAccepted;
    const Pose& gt = f.frames[i].T_i1_i2;
    if (r.has_solution) {
      rot.push_back(rad2deg(rotation_error_rad(f.frames[i].T_c1_c2.q, r.q_c1_c2)));
      const Quat q_v = f.sim->rig().T_i1_i2(Pose(r.q_c1_c2, r.t_dir_c1_c2)).q;
      roll_raw.push_back(std::abs(rad2deg(log_so3(gt.q.conjugate() * q_v).x())));
    }
    if (r.has_solution) {
      const Vec6 d_true = pose_error(f.prior.T_mu, gt);
      const Vec6 e = r.delta_v - d_true;
      nees.push_back(e.transpose() * r.Sigma_v.ldlt().solve(e));
      nees_roll.push_back(e(0) * e(0) / r.Sigma_v(0, 0));
      std::printf("   delta_true %s | delta_v %s | sigma_v %s (deg) res %.2e parallax %.1f\n",
                  fmt(d_true).c_str(), fmt(r.delta_v).c_str(), fmt(r.Sigma_v.diagonal().cwiseSqrt()).c_str(),
                  r.residual_sigma_rad, r.parallax_rad / r.residual_sigma_rad);
    }
    roll_fused.push_back(std::abs(rad2deg(log_so3(gt.q.conjugate() * r.measurement.T_i1_i2.q).x())));
    roll_prior.push_back(std::abs(rad2deg(log_so3(gt.q.conjugate() * f.prior.T_mu.q).x())));
    std::printf("t=%.2f s: %s (%s) feats %d/%d matches %d inliers %d rot err %.4f deg | roll err prior %.3f "
                "fused %.4f deg | %.1f ms\n",
                fr.t_ns * 1e-9, to_string(r.status), r.message.c_str(), r.num_features1, r.num_features2,
                r.num_matches, r.num_inliers, rot.empty() ? -1.0 : rot.back(), roll_prior.back(), roll_fused.back(),
                r.timings.total_ms);
  }
  auto med = [](std::vector<double> v) {
    if (v.empty()) return 1e9;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf("sim frames: %d of %d accepted; median rotation error %.4f deg, roll error raw %.4f / fused %.4f / "
              "prior %.4f deg\n",
              accepted, n, med(rot), med(roll_raw), med(roll_fused), med(roll_prior));
  std::printf("median NEES of Sigma_v vs truth: 6-DOF %.2f (chi2_6 median 5.35), roll %.2f (chi2_1 median 0.45)\n",
              med(nees), med(nees_roll));
  // Roll is what vision contributes: its variance must not be overconfident. (The joint 6-DOF NEES is
  // heavy-tailed on near-planar ground: thin correlated directions; see docs/vision.md.)
  EXPECT_LT(med(nees_roll), 3.0 * 0.45);
  EXPECT_GE(accepted, n / 2);
  EXPECT_LT(med(rot), 0.5);  // dominated by the weakly observed yaw (ground ~75 m, 3 m baseline)
  EXPECT_LT(med(roll_fused), 0.5 * med(roll_prior));
}

TEST(VisionSimFrames, InjectedOutliersAreGated) {
  SimFixture& f = fixture();
  const sim::Truth& a = f.frames[40];
  const sim::Truth& b = f.frames[f.frames.size() - 20];  // several seconds later: another view
  const sim::StereoFrame fa = f.sim->render(a), fb = f.sim->render(b);
  VisionRelativePose stage(seeded_options(), f.sim->rig(), f.prior);
  // (1) Right image swapped with an unrelated frame.
  const VisionResult swapped = stage.process(fa.left, fb.right, fa.t_ns);
  std::printf("swapped right image: %s (%s)\n", to_string(swapped.status), swapped.message.c_str());
  EXPECT_NE(swapped.status, VisionStatus::kAccepted);
  EXPECT_FALSE(swapped.measurement.from_vision);
  EXPECT_LT(pose_error(f.prior.T_mu, swapped.measurement.T_i1_i2).norm(), 1e-15);
  // (2) A prior whose mean is off by 4 sigma in roll: vision (correct) lands beyond k sigma -> rejected.
  VisionOptions o = seeded_options();
  o.gate_k = 2.0;  // the paper's gate
  o.gate_max_dropped_rotation_axes = 0;  // all or nothing, as the paper
  o.prior_band = false;
  BaselinePrior shifted = f.prior;
  shifted.T_mu = pose_perturb(a.T_i1_i2, (Vec6() << 4.0 * f.prior.sigma(0), 0, 0, 0, 0, 0).finished());
  const VisionResult gated = VisionRelativePose(o, f.sim->rig(), shifted).process(fa.left, fa.right, fa.t_ns);
  std::printf("4-sigma roll deviation: %s (%s), gate ratio roll %.1f\n", to_string(gated.status),
              gated.message.c_str(), gated.measurement.gate_ratio(0));
  EXPECT_EQ(gated.status, VisionStatus::kRejectedGate);
  EXPECT_FALSE(gated.measurement.from_vision);
  EXPECT_LT(pose_error(shifted.T_mu, gated.measurement.T_i1_i2).norm(), 1e-15);
  // With one axis allowed to be left to the prior (the default): accepted, roll the prior's.
  o.gate_max_dropped_rotation_axes = 1;
  const VisionResult kept = VisionRelativePose(o, f.sim->rig(), shifted).process(fa.left, fa.right, fa.t_ns);
  EXPECT_EQ(kept.status, VisionStatus::kAccepted) << kept.message;
  EXPECT_EQ(kept.dropped_rotation_axes, 1);
  EXPECT_LT(std::abs(pose_error(shifted.T_mu, kept.measurement.T_i1_i2)(0)), 0.05 * f.prior.sigma(0));
}

}  // namespace
}  // namespace flexstereo::vision::test
