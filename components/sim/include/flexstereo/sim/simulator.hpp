#pragma once
// Streaming simulator: a time-ordered sequence of events (IMU samples of both rigs, frame stamps with
// their ground truth); images of a frame are rendered on request so callers choose the threading.
//
//   FlightSimulator sim(SimOptions::load("bringup/params/sim.yaml"));
//   SimEvent ev;
//   while (sim.next(ev)) {
//     if (ev.has_imu) { use(ev.imu1); use(ev.imu2); }          // noisy readings, each in its own frame
//     if (ev.has_frame) { StereoFrame f = sim.render(ev.truth); use(f.left, f.right, f.depth); }
//   }
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/measurements.hpp"
#include "flexstereo/sim/flight.hpp"
#include "flexstereo/sim/options.hpp"
#include "flexstereo/sim/renderer.hpp"

namespace flexstereo::sim {

class Scene;

/// Ground truth at one stamp.
struct Truth {
  int64_t t_ns = 0;
  Pose T_w_i1, T_w_i2, T_i1_i2, T_c1_c2, T_w_c1, T_w_c2;
  // Rig motion at the stamp (motion blur): velocity of each rig origin in w [m/s], angular rate in the
  // rig's own frame [rad/s].
  Vec3 v_w_i1 = Vec3::Zero(), v_w_i2 = Vec3::Zero(), omega_i1 = Vec3::Zero(), omega_i2 = Vec3::Zero();
};

struct SimEvent {
  int64_t t_ns = 0;
  bool has_imu = false;  // an IMU stamp: imu1/imu2 (noisy) and their noiseless twins are set
  ImuSample imu1, imu2;
  ImuSample imu1_true, imu2_true;
  bool has_frame = false;  // a camera stamp: render(truth) gives the images
  Truth truth;             // always set
  FlightState state;       // full true state (joint angles, rig kinematics)
};

struct StereoFrame {
  int64_t t_ns = 0;
  cv::Mat left, right;  // CV_8UC1
  cv::Mat depth;        // CV_32FC1 z [m] of the left camera, NaN = sky (empty if camera.write_depth is off)
  Truth truth;
};

/// The rig the simulator flies: StereoRig::paper_default(baseline, toe-in) with the camera options'
/// intrinsics and the down-tilt added to T_i1_c1 / T_i2_c2 (rig frames stay body-aligned).
StereoRig make_rig(const CameraOptions& c);

/// ADIS16448-like noise on one IMU: white noise density*sqrt(rate) per sample, optional turn-on bias
/// and bias random walk; noise_scale multiplies all of it.
class ImuNoise {
 public:
  ImuNoise(const ImuOptions& o, uint64_t seed);
  ImuSample apply(const ImuSample& truth);
  /// The bias in the last sample apply() returned (reading = truth + bias + white noise).
  const Vec3& gyro_bias() const { return bias_g_; }
  const Vec3& accel_bias() const { return bias_a_; }

 private:
  ImuOptions o_;
  std::mt19937_64 rng_;
  Vec3 bias_g_ = Vec3::Zero(), bias_a_ = Vec3::Zero();
};

class FlightSimulator {
 public:
  explicit FlightSimulator(const SimOptions& o);
  ~FlightSimulator();
  const SimOptions& options() const { return o_; }
  const StereoRig& rig() const { return rig_; }
  int64_t end_ns() const { return end_ns_; }

  /// Advances to the next IMU or camera stamp (t = 0 first, inclusive of end_ns()); false when done.
  bool next(SimEvent& ev);
  /// Renders left, right (and the left depth) for a truth; thread-safe, callable in any order.
  /// Builds the scene on first use. With two_threads, left and right render concurrently. With an
  /// exposure (camera.exposure_s), each image is blurred along its rig's motion in the truth.
  StereoFrame render(const Truth& truth, bool two_threads = true) const;
  const Scene& scene() const;
  /// The IMU noise models of rig 0 / 1 (their current biases are the truth for a bias estimate).
  const ImuNoise& imu_noise(int rig) const { return rig == 0 ? noise1_ : noise2_; }

 private:
  SimOptions o_;
  StereoRig rig_;
  FlightModel flight_;
  ImuNoise noise1_, noise2_;
  int64_t end_ns_, imu_every_, cam_every_;
  bool started_ = false;
  mutable std::once_flag scene_once_;
  mutable std::shared_ptr<Scene> scene_;
  mutable std::shared_ptr<Renderer> renderer_;
};

/// The motion of a camera rigidly mounted at T_i_c on a rig moving with v_w_i (its origin, in w) and
/// omega_i (rig frame), over an exposure of exposure_s.
CameraMotion camera_motion(const Pose& T_w_i, const Pose& T_i_c, const Vec3& v_w_i, const Vec3& omega_i, double exposure_s);

/// Table "gt" of the paper: mean and sigma of the relative pose T_i1_i2 (roll, pitch, yaw in deg of
/// the local error about the mean rotation; p in mm).
struct BaselineStats {
  Vec3 mean_rpy_deg, sigma_rpy_deg, mean_p_mm, sigma_p_mm;
  int num_samples = 0;
};
BaselineStats baseline_stats(const std::vector<Pose>& T_i1_i2);
std::string format_table_gt(const BaselineStats& s);

}  // namespace flexstereo::sim
