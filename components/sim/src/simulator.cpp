#include "flexstereo/sim/simulator.hpp"

#include <cmath>
#include <cstdio>
#include <mutex>
#include <thread>

#include "flexstereo/sim/renderer.hpp"
#include "flexstereo/sim/scene.hpp"

namespace flexstereo::sim {

StereoRig make_rig(const CameraOptions& c) {
  const double deg = M_PI / 180.0;
  StereoRig rig = StereoRig::paper_default(c.baseline_m, c.toe_in_deg * deg);
  for (PinholeCamera* cam : {&rig.cam1, &rig.cam2}) {
    cam->width = c.width;
    cam->height = c.height;
    cam->fx = cam->fy = c.focal_px;
    cam->cx = 0.5 * (c.width - 1);
    cam->cy = 0.5 * (c.height - 1);
    cam->distortion_model = distortion_model_from_string(c.distortion_model);
    cam->distortion = c.distortion_coefficients;
  }
  // Tilt first (about the rig's lateral axis: positive = look down), then toe-in about the vertical,
  // so image rows stay level.
  const Quat tilt = exp_so3(Vec3(0, c.tilt_down_deg * deg, 0));
  rig.T_i1_c1.q = exp_so3(Vec3(0, 0, -c.toe_in_deg * deg)) * tilt * q_rig_optical();
  rig.T_i2_c2.q = exp_so3(Vec3(0, 0, c.toe_in_deg * deg)) * tilt * q_rig_optical();
  return rig;
}

ImuNoise::ImuNoise(const ImuOptions& o, uint64_t seed) : o_(o), rng_(seed) {
  // Drawn from their own stream, so turning them on leaves the white noise of a seed unchanged.
  std::mt19937_64 turn_on(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 3; ++k) bias_g_[k] = o.noise_scale * o.gyro_turn_on_bias * n(turn_on);
  for (int k = 0; k < 3; ++k) bias_a_[k] = o.noise_scale * o.accel_turn_on_bias * n(turn_on);
}

ImuSample ImuNoise::apply(const ImuSample& truth) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double s = o_.noise_scale, sq = std::sqrt(o_.rate_hz);
  ImuSample m = truth;
  Vec3 wg, wa;
  for (int k = 0; k < 3; ++k) wg[k] = n(rng_);
  for (int k = 0; k < 3; ++k) wa[k] = n(rng_);
  if (o_.bias_random_walk) {
    Vec3 rg, ra;
    for (int k = 0; k < 3; ++k) rg[k] = n(rng_);
    for (int k = 0; k < 3; ++k) ra[k] = n(rng_);
    bias_g_ += s * o_.gyro_bias_random_walk / sq * rg;
    bias_a_ += s * o_.accel_bias_random_walk / sq * ra;
  }
  m.omega += bias_g_ + s * o_.gyro_noise_density * sq * wg;
  m.specific_force += bias_a_ + s * o_.accel_noise_density * sq * wa;
  return m;
}

FlightSimulator::FlightSimulator(const SimOptions& o)
    : o_(o),
      rig_(make_rig(o.camera)),
      flight_(o),
      noise1_(o.imu, o.seed * 1000003ULL + 1),
      noise2_(o.imu, o.seed * 1000003ULL + 2) {
  const int64_t dt = flight_.dt_ns();
  imu_every_ = std::llround(o.physics_rate_hz / o.imu.rate_hz);
  cam_every_ = o.camera.enabled ? std::llround(o.physics_rate_hz / o.camera.rate_hz) : 0;
  end_ns_ = static_cast<int64_t>(std::floor(o.duration_s * 1e9 / dt + 1e-9)) * dt;
}

FlightSimulator::~FlightSimulator() = default;

bool FlightSimulator::next(SimEvent& ev) {
  auto due = [&](int64_t k) { return k % imu_every_ == 0 || (cam_every_ > 0 && k % cam_every_ == 0); };
  if (started_) {
    do {
      flight_.step();
    } while (!due(flight_.step_index()));
  }
  started_ = true;
  const int64_t k = flight_.step_index();
  if (k * flight_.dt_ns() > end_ns_) return false;
  ev = SimEvent();
  ev.state = flight_.state();
  ev.t_ns = ev.state.t_ns;
  Truth& tr = ev.truth;
  tr.t_ns = ev.t_ns;
  tr.T_w_i1 = ev.state.rig1.T_w_i;
  tr.T_w_i2 = ev.state.rig2.T_w_i;
  tr.T_i1_i2 = tr.T_w_i1.inverse() * tr.T_w_i2;
  tr.T_c1_c2 = rig_.T_c1_c2(tr.T_i1_i2);
  tr.T_w_c1 = tr.T_w_i1 * rig_.T_i1_c1;
  tr.T_w_c2 = tr.T_w_i2 * rig_.T_i2_c2;
  tr.v_w_i1 = ev.state.rig1.v_w;
  tr.v_w_i2 = ev.state.rig2.v_w;
  tr.omega_i1 = ev.state.rig1.omega_i;
  tr.omega_i2 = ev.state.rig2.omega_i;
  ev.has_imu = k % imu_every_ == 0;
  ev.has_frame = cam_every_ > 0 && k % cam_every_ == 0;
  if (ev.has_imu) {
    auto make = [&](const RigState& r, RigId id) {
      ImuSample s;
      s.t_ns = ev.t_ns;
      s.rig = id;
      s.omega = r.omega_i;
      s.specific_force = r.specific_force_i;
      return s;
    };
    ev.imu1_true = make(ev.state.rig1, RigId::kRig1);
    ev.imu2_true = make(ev.state.rig2, RigId::kRig2);
    ev.imu1 = noise1_.apply(ev.imu1_true);
    ev.imu2 = noise2_.apply(ev.imu2_true);
  }
  return true;
}

const Scene& FlightSimulator::scene() const {
  std::call_once(scene_once_, [this] {
    scene_ = std::make_shared<Scene>(Scene::build(o_.scene, o_.seed));
    renderer_ = std::make_shared<Renderer>(*scene_, o_.camera);
  });
  return *scene_;
}

CameraMotion camera_motion(const Pose& T_w_i, const Pose& T_i_c, const Vec3& v_w_i, const Vec3& omega_i, double exposure_s) {
  CameraMotion m;
  m.exposure_s = exposure_s;
  // In the rig frame first: the rig's velocity plus omega x the camera's lever arm, then into the camera.
  const Mat3 R_c_i = T_i_c.q.conjugate().toRotationMatrix();
  m.omega_c = R_c_i * omega_i;
  m.v_c = R_c_i * (T_w_i.q.conjugate() * v_w_i + omega_i.cross(T_i_c.p));
  return m;
}

StereoFrame FlightSimulator::render(const Truth& truth, bool two_threads) const {
  scene();
  StereoFrame f;
  f.t_ns = truth.t_ns;
  f.truth = truth;
  // Noise seeds from the seed and the stamp: any rendering order gives the same images.
  const uint64_t base = o_.seed * 0x9E3779B97F4A7C15ULL ^ static_cast<uint64_t>(truth.t_ns);
  cv::Mat* depth = o_.camera.write_depth ? &f.depth : nullptr;
  const CameraMotion m1 = camera_motion(truth.T_w_i1, rig_.T_i1_c1, truth.v_w_i1, truth.omega_i1, o_.camera.exposure_s[0]);
  const CameraMotion m2 = camera_motion(truth.T_w_i2, rig_.T_i2_c2, truth.v_w_i2, truth.omega_i2, o_.camera.exposure_s[1]);
  if (two_threads) {
    std::thread right([&] { renderer_->render(rig_.cam2, truth.T_w_c2, base * 2 + 1, f.right, nullptr, nullptr, 1, &m2); });
    renderer_->render(rig_.cam1, truth.T_w_c1, base * 2, f.left, depth, nullptr, 0, &m1);
    right.join();
  } else {
    renderer_->render(rig_.cam1, truth.T_w_c1, base * 2, f.left, depth, nullptr, 0, &m1);
    renderer_->render(rig_.cam2, truth.T_w_c2, base * 2 + 1, f.right, nullptr, nullptr, 1, &m2);
  }
  return f;
}

BaselineStats baseline_stats(const std::vector<Pose>& T) {
  BaselineStats s;
  s.num_samples = static_cast<int>(T.size());
  if (T.empty()) return s;
  std::vector<Quat> qs;
  Vec3 pm = Vec3::Zero();
  for (const Pose& x : T) {
    qs.push_back(x.q);
    pm += x.p;
  }
  pm /= double(T.size());
  const Quat qm = mean_quaternion(qs);
  Vec3 vr = Vec3::Zero(), vp = Vec3::Zero();
  for (const Pose& x : T) {
    const Vec3 d = log_so3(qm.conjugate() * x.q);
    vr += d.cwiseAbs2();
    vp += (x.p - pm).cwiseAbs2();
  }
  const double n = double(T.size());
  s.mean_rpy_deg = rpy_from_quat(qm) * 180.0 / M_PI;
  s.sigma_rpy_deg = (vr / n).cwiseSqrt() * 180.0 / M_PI;
  s.mean_p_mm = pm * 1e3;
  s.sigma_p_mm = (vp / n).cwiseSqrt() * 1e3;
  return s;
}

std::string format_table_gt(const BaselineStats& s) {
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "Table gt: true baseline T_i1_i2 (%d samples)\n"
                "                 x           y           z       unit\n"
                "  mu_theta   %10.4g  %10.4g  %10.4g   deg (roll, pitch, yaw)\n"
                "  sigma_th   %10.4g  %10.4g  %10.4g   deg\n"
                "  mu_p       %10.4g  %10.5g  %10.4g   mm\n"
                "  sigma_p    %10.4g  %10.4g  %10.4g   mm\n",
                s.num_samples, s.mean_rpy_deg.x(), s.mean_rpy_deg.y(), s.mean_rpy_deg.z(), s.sigma_rpy_deg.x(),
                s.sigma_rpy_deg.y(), s.sigma_rpy_deg.z(), s.mean_p_mm.x(), s.mean_p_mm.y(), s.mean_p_mm.z(),
                s.sigma_p_mm.x(), s.sigma_p_mm.y(), s.sigma_p_mm.z());
  return buf;
}

}  // namespace flexstereo::sim
