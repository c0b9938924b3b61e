#include "flexstereo/filter/options.hpp"

#include <sstream>
#include <stdexcept>

namespace flexstereo::filter {

const char* to_string(Mode m) {
  switch (m) {
    case Mode::kFixed: return "fixed";
    case Mode::kVisualPrior: return "visual_prior";
    case Mode::kImuPrior: return "imu_prior";
    case Mode::kFull: return "full";
    case Mode::kImuOnly: return "imu_only";
  }
  return "unknown";
}

Mode mode_from_string(const std::string& s) {
  if (s == "fixed") return Mode::kFixed;
  if (s == "visual_prior") return Mode::kVisualPrior;
  if (s == "imu_prior") return Mode::kImuPrior;
  if (s == "full") return Mode::kFull;
  if (s == "imu_only") return Mode::kImuOnly;
  throw std::invalid_argument("filter mode '" + s + "' is not one of fixed, visual_prior, imu_prior, full, imu_only");
}

bool needs_two_imus(Mode m) { return m == Mode::kImuPrior || m == Mode::kFull || m == Mode::kImuOnly; }

const char* sources_of(Mode m) {
  switch (m) {
    case Mode::kFixed: return "prior";
    case Mode::kVisualPrior: return "prior + vision";
    case Mode::kImuPrior: return "prior + IMU 1 + IMU 2";
    case Mode::kFull: return "prior + vision + IMU 1 + IMU 2";
    case Mode::kImuOnly: return "IMU 1 + IMU 2";
  }
  return "unknown";
}

Mode mode_for_rig(const std::string& requested, RigImus imus) {
  const bool two = imus == RigImus::kTwo;
  if (requested == "auto") return two ? Mode::kFull : Mode::kVisualPrior;
  const Mode m = mode_from_string(requested);
  if (needs_two_imus(m) && !two) {
    throw ConfigError("filter mode " + requested + " needs two IMUs, one on each camera rig; this rig has " +
                      (imus == RigImus::kOne ? std::string("one, shared by both cameras") : std::string("none")) +
                      ", which says nothing of the flex between the cameras: use visual_prior (or fixed, or auto)");
  }
  return m;
}

RelativeEkfOptions RelativeEkfOptions::from_config(const ConfigNode& c, const RelativeEkfOptions& base) {
  RelativeEkfOptions o = base;
  const std::string mode = c.get<std::string>("mode", filter::to_string(o.mode));
  try {
    o.mode = mode_from_string(mode);
  } catch (const std::invalid_argument& e) {
    throw c.error("mode", e.what());
  }
  const ConfigNode imu = c.child("imu");
  o.imu_rate_hz = imu.get_in_range("rate_hz", o.imu_rate_hz, 1.0, 10000.0);
  o.gyro_noise_density = imu.get_in_range("gyro_noise_density", o.gyro_noise_density, 1e-9, 1.0);
  o.accel_noise_density = imu.get_in_range("accel_noise_density", o.accel_noise_density, 1e-9, 10.0);
  o.max_angular_rate = imu.get_in_range("max_angular_rate", o.max_angular_rate, 0.1, 1000.0);
  o.max_specific_force = imu.get_in_range("max_specific_force", o.max_specific_force, 1.0, 10000.0);
  o.gyro_bias_random_walk = imu.get_in_range("gyro_bias_random_walk", o.gyro_bias_random_walk, 0.0, 1.0);
  o.accel_bias_random_walk = imu.get_in_range("accel_bias_random_walk", o.accel_bias_random_walk, 0.0, 10.0);
  o.scale_imu_noise(imu.get_in_range("noise_scale", 1.0, 1e-3, 1e3));
  const ConfigNode bias = c.child("bias");
  const char* est_default = o.bias_estimation == BiasEstimation::kAuto ? "auto"
                            : o.bias_estimation == BiasEstimation::kOn ? "true" : "false";
  const std::string est = bias.get<std::string>("estimate", est_default);
  if (est == "auto") o.bias_estimation = BiasEstimation::kAuto;
  else if (est == "true" || est == "on") o.bias_estimation = BiasEstimation::kOn;
  else if (est == "false" || est == "off") o.bias_estimation = BiasEstimation::kOff;
  else throw bias.error("estimate", "'" + est + "' is not one of auto, true, false");
  o.init_sigma_gyro_bias = bias.get_in_range("init_sigma_gyro", o.init_sigma_gyro_bias, 0.0, 10.0);
  o.init_sigma_accel_bias = bias.get_in_range("init_sigma_accel", o.init_sigma_accel_bias, 0.0, 100.0);
  o.bias_hold_without_vision_s = bias.get_in_range("hold_without_vision_s", o.bias_hold_without_vision_s, 0.0, 3600.0);
  const ConfigNode pn = c.child("process_noise");
  o.omega_random_walk = pn.get_in_range("omega_random_walk", o.omega_random_walk, 1e-9, 1e4);
  o.accel_random_walk = pn.get_in_range("accel_random_walk", o.accel_random_walk, 1e-9, 1e5);
  const std::string model = pn.get<std::string>("omega_model", o.omega_common_mode ? "common_mode" : "independent");
  if (model == "common_mode") o.omega_common_mode = true;
  else if (model == "independent") o.omega_common_mode = false;
  else throw pn.error("omega_model", "'" + model + "' is not one of independent, common_mode");
  o.omega_common_random_walk = pn.get_in_range("omega_common_random_walk", o.omega_common_random_walk, 1e-9, 1e4);
  const Vec3& rw = o.omega_rel_random_walk;
  const std::vector<double> rel = pn.get_vector("omega_rel_random_walk", {rw.x(), rw.y(), rw.z()}, 3);
  for (int k = 0; k < 3; ++k) {
    if (!(rel[k] >= 0.0 && rel[k] <= 1e4)) {
      throw pn.error("omega_rel_random_walk", "each axis must be in [0, 1e4] rad/s/sqrt(s), got " + std::to_string(rel[k]));
    }
  }
  o.omega_rel_random_walk = Vec3(rel[0], rel[1], rel[2]);
  const ConfigNode init = c.child("init");
  o.init_sigma_omega = init.get_in_range("sigma_omega", o.init_sigma_omega, 1e-9, 100.0);
  o.init_sigma_velocity = init.get_in_range("sigma_velocity", o.init_sigma_velocity, 1e-9, 100.0);
  o.init_sigma_accel = init.get_in_range("sigma_accel", o.init_sigma_accel, 1e-9, 1000.0);
  const ConfigNode pr = c.child("prior");
  o.prior_rate_hz = pr.get_in_range("rate_hz", o.prior_rate_hz, 0.01, 10000.0);
  o.prior_every_sample = pr.get<bool>("every_sample", o.prior_every_sample);
  o.prior_robust_nis = pr.get_in_range("robust_nis", o.prior_robust_nis, 0.0, 1e9);
  o.prior_covariance_scale = pr.get_in_range("covariance_scale", o.prior_covariance_scale, 1e-6, 1e6);
  o.prior_adapt_time_s = pr.get_in_range("adapt_time_s", o.prior_adapt_time_s, 0.0, 1e6);
  o.prior_adapt_attack_time_s = pr.get_in_range("adapt_attack_time_s", o.prior_adapt_attack_time_s, 0.0, 1e6);
  o.prior_adapt_max_scale = pr.get_in_range("adapt_max_scale", o.prior_adapt_max_scale, 1.0, 1e6);
  o.prior_adapt_min_scale = pr.get_in_range("adapt_min_scale", o.prior_adapt_min_scale, 1e-3, 1.0);
  o.visual_hold_s = c.child("visual_prior").get_in_range("hold_s", o.visual_hold_s, 0.0, 60.0);
  const ConfigNode tm = c.child("timing");
  o.merge_timeout_s = tm.get_in_range("merge_timeout_s", o.merge_timeout_s, 0.0, 10.0);
  o.imu_silent_timeout_s = tm.get_in_range("imu_silent_timeout_s", o.imu_silent_timeout_s, 1e-4, 100.0);
  o.max_time_jump_s = tm.get_in_range("max_time_jump_s", o.max_time_jump_s, 1e-3, 1e6);
  o.resync_samples = tm.get_int_in_range("resync_samples", o.resync_samples, 1, 1000000);
  o.max_imu_gap_s = tm.get_in_range("max_imu_gap_s", o.max_imu_gap_s, 1e-3, 1e6);
  o.max_propagation_step_s = tm.get_in_range("max_propagation_step_s", o.max_propagation_step_s, 1e-5, 1.0);
  o.history_s = tm.get_in_range("history_s", o.history_s, 0.0, 60.0);
  o.max_pending_measurements = tm.get_int_in_range("max_pending_measurements", o.max_pending_measurements, 1, 100000);
  const ConfigNode h = c.child("health");
  o.vision_nis_gate = h.get_in_range("vision_nis_gate", o.vision_nis_gate, 0.0, 1e9);
  o.vision_rotation_nis_gate = h.get_in_range("vision_rotation_nis_gate", o.vision_rotation_nis_gate, 0.0, 1e9);
  o.vision_use_direction = h.get<bool>("vision_use_direction", o.vision_use_direction);
  o.max_consecutive_nis_rejects = h.get_int_in_range("max_consecutive_nis_rejects", o.max_consecutive_nis_rejects, 0, 1000000);
  o.degraded_consecutive_rejects = h.get_int_in_range("degraded_consecutive_rejects", o.degraded_consecutive_rejects, 1, 1000000);
  o.divergence_prior_nis = h.get_in_range("divergence_prior_nis", o.divergence_prior_nis, 1.0, 1e12);
  o.divergence_prior_hold_s = h.get_in_range("divergence_prior_hold_s", o.divergence_prior_hold_s, 0.0, 1e6);
  o.max_sigma_rot_rad = h.get_in_range("max_sigma_rot_rad", o.max_sigma_rot_rad, 1e-9, 10.0);
  o.max_sigma_pos_m = h.get_in_range("max_sigma_pos_m", o.max_sigma_pos_m, 1e-9, 100.0);
  o.degraded_sigma_rot_rad = h.get_in_range("degraded_sigma_rot_rad", o.degraded_sigma_rot_rad, 1e-9, 10.0);
  o.degraded_sigma_pos_m = h.get_in_range("degraded_sigma_pos_m", o.degraded_sigma_pos_m, 1e-9, 100.0);
  o.source_window_s = h.get_in_range("source_window_s", o.source_window_s, 0.0, 1e6);
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(c.source() + ": " + e.what());
  }
  return o;
}

RelativeEkfOptions RelativeEkfOptions::load(const std::string& path) {
  const ConfigNode c = ConfigNode::load_file(path);
  RelativeEkfOptions o = from_config(c);
  c.check_all_used();
  return o;
}

RelativeEkfOptions RelativeEkfOptions::overlay(const std::string& path) const {
  const ConfigNode c = ConfigNode::load_file(path);
  RelativeEkfOptions o = from_config(c, *this);
  c.check_all_used();
  return o;
}

void RelativeEkfOptions::scale_imu_noise(double k) {
  gyro_noise_density *= k;
  accel_noise_density *= k;
  gyro_bias_random_walk *= k;
  accel_bias_random_walk *= k;
}

void RelativeEkfOptions::validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("RelativeEkfOptions: " + m); };
  if (!(imu_rate_hz > 0 && gyro_noise_density > 0 && accel_noise_density > 0)) fail("imu rate/noise must be > 0");
  if (!(omega_random_walk > 0 && accel_random_walk > 0)) fail("process_noise random walks must be > 0");
  if (omega_common_mode && !(omega_common_random_walk > 0 && (omega_rel_random_walk.array() >= 0).all()))
    fail("process_noise.omega_common_random_walk must be > 0 and omega_rel_random_walk >= 0 on every axis");
  if (!(prior_rate_hz > 0 && prior_covariance_scale > 0)) fail("prior rate_hz/covariance_scale must be > 0");
  if (!(max_propagation_step_s > 0)) fail("timing.max_propagation_step_s must be > 0");
  if (max_imu_gap_s >= max_time_jump_s) fail("timing.max_imu_gap_s must be < timing.max_time_jump_s");
  if (history_s * imu_rate_hz * 2.5 > 1e6) fail("timing.history_s too long for the ring buffer");
  if (degraded_sigma_rot_rad > max_sigma_rot_rad || degraded_sigma_pos_m > max_sigma_pos_m)
    fail("health.degraded_sigma_* must not exceed health.max_sigma_*");
  if (max_consecutive_nis_rejects > 0 && degraded_consecutive_rejects > max_consecutive_nis_rejects)
    fail("health.degraded_consecutive_rejects must not exceed health.max_consecutive_nis_rejects");
}

std::string RelativeEkfOptions::to_string() const {
  std::ostringstream os;
  os << "filter: mode=" << filter::to_string(mode) << " imu{rate_hz=" << imu_rate_hz
     << " gyro_noise_density=" << gyro_noise_density << " accel_noise_density=" << accel_noise_density
     << " max_angular_rate=" << max_angular_rate << " max_specific_force=" << max_specific_force
     << " gyro_bias_random_walk=" << gyro_bias_random_walk << " accel_bias_random_walk=" << accel_bias_random_walk
     << "} bias{estimate="
     << (bias_estimation == BiasEstimation::kAuto ? "auto" : bias_estimation == BiasEstimation::kOn ? "true" : "false")
     << " (" << (biases_estimated() ? "on" : "off") << ") init_sigma_gyro=" << init_sigma_gyro_bias
     << " init_sigma_accel=" << init_sigma_accel_bias << " hold_without_vision_s=" << bias_hold_without_vision_s << "}"
     << " process_noise{omega_random_walk=" << omega_random_walk << " accel_random_walk=" << accel_random_walk
     << " omega_model=" << (omega_common_mode ? "common_mode" : "independent")
     << " omega_common_random_walk=" << omega_common_random_walk << " omega_rel_random_walk=["
     << omega_rel_random_walk.x() << ", " << omega_rel_random_walk.y() << ", " << omega_rel_random_walk.z() << "]"
     << "} init{sigma_omega=" << init_sigma_omega << " sigma_velocity=" << init_sigma_velocity
     << " sigma_accel=" << init_sigma_accel << "} prior{rate_hz=" << prior_rate_hz << " every_sample=" << prior_every_sample
     << " covariance_scale=" << prior_covariance_scale << " robust_nis=" << prior_robust_nis
     << " adapt_time_s=" << prior_adapt_time_s << " adapt_attack_time_s=" << prior_adapt_attack_time_s
     << " adapt_max_scale=" << prior_adapt_max_scale << " adapt_min_scale=" << prior_adapt_min_scale
     << "} timing{merge_timeout_s=" << merge_timeout_s << " imu_silent_timeout_s=" << imu_silent_timeout_s
     << " max_time_jump_s=" << max_time_jump_s << " resync_samples=" << resync_samples
     << " max_imu_gap_s=" << max_imu_gap_s << " max_propagation_step_s=" << max_propagation_step_s
     << " visual_prior.hold_s=" << visual_hold_s << " history_s=" << history_s << " max_pending_measurements=" << max_pending_measurements
     << "} health{vision_nis_gate=" << vision_nis_gate << " vision_rotation_nis_gate=" << vision_rotation_nis_gate
     << " vision_use_direction=" << vision_use_direction << " max_consecutive_nis_rejects="
     << max_consecutive_nis_rejects << " degraded_consecutive_rejects=" << degraded_consecutive_rejects << " divergence_prior_nis=" << divergence_prior_nis
     << " divergence_prior_hold_s=" << divergence_prior_hold_s
     << " max_sigma_rot_rad=" << max_sigma_rot_rad << " max_sigma_pos_m=" << max_sigma_pos_m
     << " degraded_sigma_rot_rad=" << degraded_sigma_rot_rad << " degraded_sigma_pos_m=" << degraded_sigma_pos_m
     << " source_window_s=" << source_window_s << "}";
  return os.str();
}

}  // namespace flexstereo::filter
