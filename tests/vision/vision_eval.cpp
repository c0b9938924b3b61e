#include "vision_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/sim/simulator.hpp"
#include "flexstereo/vision/undistort.hpp"

namespace flexstereo::vision::test {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
constexpr double kDeg = 180.0 / M_PI;

double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

}  // namespace

bool opencv_reference(const cv::Mat& left, const cv::Mat& right, const PinholeCamera& cam1,
                      const PinholeCamera& cam2, Quat& q_c1_c2, double& ms) {
  const auto t0 = Clock::now();
  static const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  sift->detectAndCompute(left, cv::noArray(), k1, d1);
  sift->detectAndCompute(right, cv::noArray(), k2, d2);
  std::vector<std::vector<cv::DMatch>> knn;
  if (k1.size() < 5 || k2.size() < 5) return false;
  cv::BFMatcher(cv::NORM_L2).knnMatch(d1, d2, knn, 2);
  std::vector<cv::Point2d> p1, p2;
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < 0.8f * m[1].distance) {
      p1.push_back(k1[m[0].queryIdx].pt);
      p2.push_back(k2[m[0].trainIdx].pt);
    }
  }
  if (p1.size() < 5) return false;
  auto dist = [](const PinholeCamera& c) { return c.has_distortion() ? cv::Mat(c.distortion, true) : cv::Mat(); };
  std::vector<cv::Point2d> n1, n2;
  cv::undistortPoints(p1, n1, camera_matrix(cam1), dist(cam1));
  cv::undistortPoints(p2, n2, camera_matrix(cam2), dist(cam2));
  const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat mask;
  const double f = 0.25 * (cam1.fx + cam1.fy + cam2.fx + cam2.fy);
  const cv::Mat E = cv::findEssentialMat(n1, n2, I, cv::RANSAC, 0.999, 1.0 / f, mask);
  if (E.rows != 3 || E.cols != 3) return false;
  cv::Mat R, t;
  if (cv::recoverPose(E, n1, n2, I, R, t, mask) <= 0) return false;
  Mat3 R_c2_c1;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_c2_c1(r, c) = R.at<double>(r, c);
  q_c1_c2 = Quat(R_c2_c1.transpose()).normalized();
  ms = ms_since(t0);
  return true;
}

void score(const VisionResult& r, const Pose& T_true, PairOutcome& o) {
  o.status = r.status;
  o.message = r.message.empty() ? r.direction_message : r.message;
  o.has_solution = r.has_solution;
  o.contributing = r.status == VisionStatus::kAccepted;
  o.rotation_only = o.contributing && r.rotation_only;
  o.ms = r.timings.total_ms;
  if (!r.has_solution) return;
  const Vec3 x_rot = log_so3(r.q_c1_c2.conjugate() * T_true.q);
  o.rot_err_deg = x_rot.norm() * kDeg;
  const Vec3 t_true = T_true.p.normalized();
  o.dir_err_deg = std::acos(std::clamp(t_true.dot(r.t_dir_c1_c2), -1.0, 1.0)) * kDeg;
  o.nees_rot = x_rot.dot(r.Sigma_cam.topLeftCorner<3, 3>().ldlt().solve(x_rot));
  o.rot_err_vec = x_rot;
  o.q_est = r.q_c1_c2;
  o.t_dir_est = r.t_dir_c1_c2;
  o.Sigma_rot = r.Sigma_cam.topLeftCorner<3, 3>();
  if (r.rotation_only) {
    o.nees = o.nees_rot;
    o.nees_dof = 3;
  } else {
    Vec5 x;
    x.head<3>() = x_rot;
    x.tail<2>() = tangent_basis(r.t_dir_c1_c2).transpose() * t_true / std::max(1e-9, r.t_dir_c1_c2.dot(t_true));
    o.nees = x.dot(r.Sigma_cam.ldlt().solve(x));
    o.nees_dof = 5;
  }
}

Summary summarize(const std::string& name, const std::vector<PairOutcome>& v) {
  Summary s;
  s.name = name;
  s.pairs = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::vector<double> rot, rot_c, nees, nees_rot, nees_ratio, nees_roll, ref, ms, ref_ms;
  double roll2 = 0, z2 = 0;
  int n_fused = 0, sol = 0, contrib = 0, ronly = 0, ref_ok = 0;
  for (const PairOutcome& o : v) {
    sol += o.has_solution;
    contrib += o.contributing;
    ronly += o.rotation_only;
    if (o.has_solution) rot.push_back(o.rot_err_deg);
    if (o.contributing) {
      rot_c.push_back(o.rot_err_deg);
      nees.push_back(o.nees);
      nees_rot.push_back(o.nees_rot);
      nees_ratio.push_back(o.nees / o.nees_dof);
      nees_roll.push_back(o.nees_roll);
    }
    if (std::isfinite(o.roll_err_fused_deg)) {
      roll2 += o.roll_err_fused_deg * o.roll_err_fused_deg;
      z2 += o.z_err_fused_mm * o.z_err_fused_mm;
      ++n_fused;
    }
    if (std::isfinite(o.ref_rot_err_deg)) {
      ref.push_back(o.ref_rot_err_deg);
      ++ref_ok;
    }
    ms.push_back(o.ms);
    ref_ms.push_back(o.ref_ms);
  }
  const double n = static_cast<double>(v.size());
  s.solution_fraction = sol / n;
  s.contributing_fraction = contrib / n;
  s.rotation_only_fraction = ronly / n;
  s.rot_med = quantile(rot, 0.5);
  s.rot_p90 = quantile(rot, 0.9);
  s.rot_med_contrib = quantile(rot_c, 0.5);
  s.rot_p90_contrib = quantile(rot_c, 0.9);
  s.nees_med = quantile(nees, 0.5);
  s.nees_rot_med = quantile(nees_rot, 0.5);
  s.nees_med_over_dof = quantile(nees_ratio, 0.5);
  s.nees_roll_med = quantile(nees_roll, 0.5);
  s.ref_rot_med = quantile(ref, 0.5);
  s.ref_rot_p90 = quantile(ref, 0.9);
  s.ref_solution_fraction = ref_ok / n;
  if (n_fused) {
    s.roll_rmse_fused_deg = std::sqrt(roll2 / n_fused);
    s.z_rmse_fused_mm = std::sqrt(z2 / n_fused);
  }
  Vec3 bias = Vec3::Zero();
  int nb = 0;
  for (const PairOutcome& o : v) {
    if (o.contributing) {
      bias += o.rot_err_vec;
      ++nb;
    }
  }
  if (nb) {
    bias /= nb;
    std::vector<double> scatter, nd;
    for (const PairOutcome& o : v) {
      if (!o.contributing) continue;
      const Vec3 e = o.rot_err_vec - bias;
      scatter.push_back(e.norm() * kDeg);
      nd.push_back(e.dot(o.Sigma_rot.ldlt().solve(e)));
    }
    s.rot_bias_deg = -bias * kDeg;  // estimate minus truth
    s.rot_scatter_med_deg = quantile(scatter, 0.5);
    s.nees_rot_debiased_med = quantile(nd, 0.5);
  }
  Vec3 ref_bias = Vec3::Zero();
  int nr = 0;
  for (const PairOutcome& o : v) {
    if (!o.ref_rot_err_vec.allFinite()) continue;
    ref_bias += o.ref_rot_err_vec;
    ++nr;
  }
  if (nr) s.ref_rot_bias_deg = -ref_bias / nr * kDeg;
  s.ms_med = quantile(ms, 0.5);
  s.ref_ms_med = quantile(ref_ms, 0.5);
  return s;
}

std::string format_table(const std::vector<Summary>& rows) {
  std::ostringstream os;
  char b[512];
  os << "| data | pairs | flexstereo rot err median / p90 (deg) | contributing (rot-only) | rot err of contributing "
        "median / p90 | NEES median (rot 3-dof; median NEES/dof; roll) | OpenCV rot err median / p90 (solved) | "
        "fused roll RMSE (deg) / z RMSE (mm) | ms per pair flexstereo / OpenCV |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const Summary& s : rows) {
    std::snprintf(b, sizeof b,
                  "| %s | %d | %.3f / %.3f | %.1f %% (%.1f %%) | %.3f / %.3f | %.2f (%.2f; %.2f; %.2f) | %.3f / %.3f (%.0f %%) | "
                  "%.3f / %.1f | %.1f / %.0f |\n",
                  s.name.c_str(), s.pairs, s.rot_med, s.rot_p90, 100 * s.contributing_fraction,
                  100 * s.rotation_only_fraction, s.rot_med_contrib, s.rot_p90_contrib, s.nees_med, s.nees_rot_med,
                  s.nees_med_over_dof, s.nees_roll_med, s.ref_rot_med, s.ref_rot_p90, 100 * s.ref_solution_fraction,
                  s.roll_rmse_fused_deg, s.z_rmse_fused_mm, s.ms_med, s.ref_ms_med);
    os << b;
  }
  os << "\nmean rotation error (estimate - truth, camera-2 axes) and what is left around it:\n"
        "| data | mean error x y z (deg) | scatter median (deg) | rotation NEES median around the mean (chi2_3: 2.37) | "
        "OpenCV mean error x y z (deg) |\n"
        "|---|---|---|---|---|\n";
  for (const Summary& s : rows) {
    std::snprintf(b, sizeof b, "| %s | %.3f %.3f %.3f | %.3f | %.2f | %.3f %.3f %.3f |\n", s.name.c_str(),
                  s.rot_bias_deg.x(), s.rot_bias_deg.y(), s.rot_bias_deg.z(), s.rot_scatter_med_deg,
                  s.nees_rot_debiased_med, s.ref_rot_bias_deg.x(), s.ref_rot_bias_deg.y(), s.ref_rot_bias_deg.z());
    os << b;
  }
  return os.str();
}

BaselinePrior sim_prior(uint64_t seed) {
  sim::SimOptions o;
  o.seed = seed;
  o.duration_s = 120.0;
  o.camera.enabled = false;
  sim::FlightSimulator s(o);
  sim::SimEvent ev;
  std::vector<Pose> samples;
  while (s.next(ev)) samples.push_back(ev.truth.T_i1_i2);
  return calib::identify_prior(samples, calib::CalibOptions{});
}

std::vector<PairOutcome> eval_sim(const VisionOptions& options, const BaselinePrior& prior, const SimEvalOptions& e) {
  sim::SimOptions o;
  o.seed = e.seed;
  const int last = e.first_pair + e.pairs * e.stride;
  o.duration_s = (last + 1) / o.camera.rate_hz;
  sim::FlightSimulator s(o);
  VisionRelativePose stage(options, s.rig(), prior);
  std::vector<PairOutcome> out;
  sim::SimEvent ev;
  int frame = -1;
  while (s.next(ev) && static_cast<int>(out.size()) < e.pairs) {
    if (!ev.has_frame) continue;
    ++frame;
    if (frame < e.first_pair || (frame - e.first_pair) % e.stride != 0) continue;
    const sim::StereoFrame f = s.render(ev.truth, false);
    const VisionResult r = stage.process(f.left, f.right, ev.t_ns);
    PairOutcome p;
    score(r, s.rig().T_c1_c2(ev.truth.T_i1_i2), p);
    const Vec6 d = pose_error(ev.truth.T_i1_i2, r.measurement.T_i1_i2);
    if (std::getenv("FS_VERBOSE")) {
      // Per-pair error vectors (estimate - truth): a constant part across pairs is a bias, not noise.
      const Vec3 e_deg = -p.rot_err_vec * kDeg;
      const Vec3 dir_err = r.t_dir_c1_c2 - s.rig().T_c1_c2(ev.truth.T_i1_i2).p.normalized();
      std::fprintf(stderr, "frame %d %s rot %.3f (%.3f %.3f %.3f) dir error (%.4f %.4f %.4f) roll %.3f inliers %d | %s\n",
                   frame, to_string(r.status), p.rot_err_deg, e_deg.x(), e_deg.y(), e_deg.z(), dir_err.x(),
                   dir_err.y(), dir_err.z(), d(0) * kDeg, r.num_inliers, p.message.c_str());
    }
    if (r.has_solution) {
      const Vec6 e = r.delta_v - pose_error(prior.T_mu, ev.truth.T_i1_i2);
      p.nees_roll = e(0) * e(0) / r.Sigma_v(0, 0);
    }
    p.roll_err_fused_deg = d(0) * kDeg;
    p.z_err_fused_mm = d(5) * 1e3;
    if (e.reference && out.size() % e.reference_stride == 0) {
      Quat q;
      if (opencv_reference(f.left, f.right, s.rig().cam1, s.rig().cam2, q, p.ref_ms)) {
        p.ref_rot_err_vec = log_so3(q.conjugate() * ev.truth.T_c1_c2.q);
        p.ref_rot_err_deg = p.ref_rot_err_vec.norm() * kDeg;
      }
    }
    out.push_back(p);
  }
  return out;
}

std::vector<PairOutcome> eval_real(const VisionOptions& options, const RealSequence& seq, const RealEvalOptions& e) {
  StereoRig rig;
  rig.cam1 = seq.cam1;
  rig.cam2 = seq.cam2;
  rig.T_i1_c1 = rig.T_i2_c2 = Pose();
  rig.T_i1_i2_nominal = seq.T_c1_c2;
  rig.imus = RigImus::kNone;
  BaselinePrior prior;
  const double b = seq.T_c1_c2.p.norm();
  prior.sigma << Vec3::Constant(e.prior_sigma_rot_rad), Vec3::Constant(e.prior_sigma_pos_rel * b);
  prior.T_mu = seq.T_c1_c2;
  VisionRelativePose stage(options, rig, prior);
  std::mt19937 rng(static_cast<uint32_t>(e.prior_seed));
  std::normal_distribution<double> n01;
  std::vector<PairOutcome> out;
  for (const RealPair& pair : seq.pairs) {
    Vec6 d;
    for (int k = 0; k < 6; ++k) d(k) = prior.sigma(k) * n01(rng);
    BaselinePrior p = prior;
    p.T_mu = pose_perturb(seq.T_c1_c2, d);
    stage.set_prior(p);
    const VisionResult r = stage.process(pair.left, pair.right);
    PairOutcome o;
    score(r, seq.T_c1_c2, o);
    Quat q_ref = Quat::Identity();
    const bool ref_ok = e.reference && out.size() % e.reference_stride == 0 && opencv_reference(pair.left, pair.right, seq.cam1, seq.cam2, q_ref, o.ref_ms);
    if (ref_ok) {
      o.ref_rot_err_vec = log_so3(q_ref.conjugate() * seq.T_c1_c2.q);
      o.ref_rot_err_deg = o.ref_rot_err_vec.norm() * kDeg;
    }
    if (std::getenv("FS_VERBOSE")) {
      const Vec3 er = log_so3(seq.T_c1_c2.q.conjugate() * q_ref) * kDeg;
      std::fprintf(stderr, "   ref (%.3f %.3f %.3f) dir (%.4f %.4f %.4f) calib dir (%.4f %.4f %.4f)\n", er.x(), er.y(), er.z(),
                   r.t_dir_c1_c2.x(), r.t_dir_c1_c2.y(), r.t_dir_c1_c2.z(), seq.T_c1_c2.p.normalized().x(),
                   seq.T_c1_c2.p.normalized().y(), seq.T_c1_c2.p.normalized().z());
      const Vec3 e = log_so3(seq.T_c1_c2.q.conjugate() * r.q_c1_c2) * kDeg;
      std::fprintf(stderr, "%s %s rot %.3f (%.3f %.3f %.3f) inl %d sigma %.2e | %s\n", pair.name.c_str(),
                   to_string(r.status), o.rot_err_deg, e.x(), e.y(), e.z(), r.num_inliers, r.residual_sigma_rad,
                   o.message.c_str());
    }
    out.push_back(o);
  }
  return out;
}

}  // namespace flexstereo::vision::test
