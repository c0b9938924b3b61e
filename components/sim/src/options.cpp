// One key list serves reading (ConfigNode, with ranges) and writing (YAML::Emitter): the two cannot drift.
#include "flexstereo/sim/options.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/yaml_number.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

namespace flexstereo::sim {
namespace {

struct Reader {
  ConfigNode c;
  void num(const char* k, double& v, double lo, double hi) { v = c.get_in_range(k, v, lo, hi); }
  void integer(const char* k, int& v, int lo, int hi) { v = c.get_int_in_range(k, v, lo, hi); }
  void flag(const char* k, bool& v) { v = c.get<bool>(k, v); }
  void text(const char* k, std::string& v) { v = c.get<std::string>(k, v); }
  void pair(const char* k, double (&v)[2], double lo, double hi) {
    const std::vector<double> d = c.get_vector(k, {v[0], v[1]}, 2);
    for (int i = 0; i < 2; ++i) {
      if (!(d[i] >= lo && d[i] <= hi)) throw c.error(k, "entries must lie in [" + yaml_number(lo) + ", " + yaml_number(hi) + "]");
      v[i] = d[i];
    }
  }
  void list(const char* k, std::vector<double>& v) {
    if (c.has(k)) v = c.get<std::vector<double>>(k, {});
    for (const double x : v) {
      if (!std::isfinite(x)) throw c.error(k, "entries must be finite");
    }
  }
  void u64(const char* k, uint64_t& v) {
    const long long s = c.get<long long>(k, static_cast<long long>(v));
    if (s < 0) throw c.error(k, "must be >= 0");
    v = static_cast<uint64_t>(s);
  }
  template <typename F>
  void section(const char* k, F f) {
    Reader r{c.child(k)};
    f(r);
  }
  void legs(const char* k, std::vector<Leg>& legs) {
    if (!c.has(k)) {
      c.child(k);  // mark used
      return;
    }
    legs.clear();
    for (const ConfigNode& n : c.children(k)) {
      Leg l;
      Reader r{n};
      r.num("duration_s", l.duration_s, 0.1, 1e5);
      r.num("turn_rate_deg_s", l.turn_rate_deg_s, -30.0, 30.0);
      legs.push_back(l);
    }
    if (legs.empty()) throw c.error(k, "needs at least one leg");
  }
};

struct Writer {
  YAML::Emitter& e;
  void num(const char* k, double& v, double, double) { e << YAML::Key << k << YAML::Value << yaml_number(v); }
  void integer(const char* k, int& v, int, int) { e << YAML::Key << k << YAML::Value << v; }
  void flag(const char* k, bool& v) { e << YAML::Key << k << YAML::Value << v; }
  void text(const char* k, std::string& v) { e << YAML::Key << k << YAML::Value << v; }
  void pair(const char* k, double (&v)[2], double, double) {
    e << YAML::Key << k << YAML::Value << YAML::Flow << YAML::BeginSeq << yaml_number(v[0]) << yaml_number(v[1])
      << YAML::EndSeq;
  }
  void list(const char* k, std::vector<double>& v) {
    e << YAML::Key << k << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const double x : v) e << yaml_number(x);
    e << YAML::EndSeq;
  }
  void u64(const char* k, uint64_t& v) { e << YAML::Key << k << YAML::Value << static_cast<unsigned long long>(v); }
  template <typename F>
  void section(const char* k, F f) {
    e << YAML::Key << k << YAML::Value << YAML::BeginMap;
    f(*this);
    e << YAML::EndMap;
  }
  void legs(const char* k, std::vector<Leg>& legs) {
    e << YAML::Key << k << YAML::Value << YAML::BeginSeq;
    for (const Leg& l : legs) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "duration_s" << YAML::Value << yaml_number(l.duration_s)
        << YAML::Key << "turn_rate_deg_s" << YAML::Value << yaml_number(l.turn_rate_deg_s) << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
};

template <typename V>
void visit(V& v, SimOptions& o) {
  v.u64("seed", o.seed);
  v.num("duration_s", o.duration_s, 0.05, 36000.0);
  v.num("physics_rate_hz", o.physics_rate_hz, 100.0, 20000.0);
  v.section("trajectory", [&](V& s) {
    auto& t = o.trajectory;
    s.num("speed_mps", t.speed_mps, 0.0, 100.0);
    s.num("altitude_m", t.altitude_m, 2.0, 2000.0);
    s.num("altitude_amplitude_m", t.altitude_amplitude_m, 0.0, 500.0);
    s.num("altitude_period_s", t.altitude_period_s, 1.0, 1e5);
    s.num("pitch_trim_deg", t.pitch_trim_deg, -30.0, 30.0);
    s.num("start_x_m", t.start_x_m, -1e5, 1e5);
    s.num("start_y_m", t.start_y_m, -1e5, 1e5);
    s.num("start_heading_deg", t.start_heading_deg, -360.0, 360.0);
    s.num("transition_s", t.transition_s, 0.01, 1000.0);
    s.legs("legs", t.legs);
  });
  v.section("wing", [&](V& s) {
    auto& w = o.wing;
    s.num("aircraft_mass_kg", w.aircraft_mass_kg, 0.01, 1000.0);
    s.num("wing_mass_kg", w.wing_mass_kg, 0.001, 100.0);
    s.num("root_y_m", w.root_y_m, 0.0, 10.0);
    s.num("mid_y_m", w.mid_y_m, 0.0, 20.0);
    s.num("tip_y_m", w.tip_y_m, 0.01, 30.0);
    s.num("chord_m", w.chord_m, 0.01, 5.0);
    s.num("roll_stiffness_nm_rad", w.roll_stiffness_nm_rad, 1e-3, 1e6);
    s.num("roll_damping_ratio", w.roll_damping_ratio, 0.0, 10.0);
    s.num("pitch_stiffness_nm_rad", w.pitch_stiffness_nm_rad, 1e-3, 1e6);
    s.num("pitch_damping_ratio", w.pitch_damping_ratio, 0.0, 10.0);
    s.num("force_offset_m", w.force_offset_m, -1.0, 1.0);
  });
  v.section("disturbance", [&](V& s) {
    auto& d = o.disturbance;
    s.num("periodic_amplitude_n", d.periodic_amplitude_n, 0.0, 100.0);
    s.num("periodic_frequency_hz", d.periodic_frequency_hz, 0.0, 100.0);
    s.num("gust_mean_n", d.gust_mean_n, 0.0, 100.0);
    s.num("gust_sigma_n", d.gust_sigma_n, 0.0, 100.0);
    s.num("gust_period_s", d.gust_period_s, 0.01, 1e5);
    s.num("gust_duration_s", d.gust_duration_s, 0.0, 1e5);
    s.num("gust_start_s", d.gust_start_s, 0.0, 1e5);
  });
  v.section("imu", [&](V& s) {
    auto& i = o.imu;
    s.num("rate_hz", i.rate_hz, 100.0, 10000.0);  // the filter needs >= 100 Hz
    s.num("gyro_noise_density", i.gyro_noise_density, 0.0, 1.0);
    s.num("accel_noise_density", i.accel_noise_density, 0.0, 10.0);
    s.flag("bias_random_walk", i.bias_random_walk);
    s.num("gyro_turn_on_bias", i.gyro_turn_on_bias, 0.0, 1.0);
    s.num("accel_turn_on_bias", i.accel_turn_on_bias, 0.0, 10.0);
    s.num("gyro_bias_random_walk", i.gyro_bias_random_walk, 0.0, 1.0);
    s.num("accel_bias_random_walk", i.accel_bias_random_walk, 0.0, 10.0);
    s.num("noise_scale", i.noise_scale, 0.0, 1000.0);
    s.num("gravity_mps2", i.gravity_mps2, 0.0, 100.0);
  });
  v.section("camera", [&](V& s) {
    auto& c = o.camera;
    s.flag("enabled", c.enabled);
    s.num("rate_hz", c.rate_hz, 0.1, 1000.0);
    s.integer("width", c.width, 16, 8192);
    s.integer("height", c.height, 16, 8192);
    s.num("focal_px", c.focal_px, 10.0, 1e5);
    s.num("baseline_m", c.baseline_m, 0.01, 100.0);
    s.num("toe_in_deg", c.toe_in_deg, -45.0, 45.0);
    s.num("tilt_down_deg", c.tilt_down_deg, -60.0, 89.0);
    s.flag("write_depth", c.write_depth);
    s.num("pixel_noise_sigma", c.pixel_noise_sigma, 0.0, 50.0);
    s.num("footprint_anisotropy", c.footprint_anisotropy, 0.0, 1.0);
    s.pair("gain", c.gain, 0.05, 20.0);
    s.pair("offset_grey", c.offset_grey, -255.0, 255.0);
    s.num("vignetting", c.vignetting, 0.0, 0.9);
    s.pair("exposure_s", c.exposure_s, 0.0, 1.0);
    s.num("motion_blur_samples_per_px", c.motion_blur_samples_per_px, 0.1, 10.0);
    s.integer("motion_blur_max_samples", c.motion_blur_max_samples, 1, 255);
    s.text("distortion_model", c.distortion_model);
    s.list("distortion_coefficients", c.distortion_coefficients);
  });
  v.section("scene", [&](V& s) {
    auto& c = o.scene;
    s.num("terrain_half_extent_m", c.terrain_half_extent_m, 50.0, 20000.0);
    s.num("terrain_cell_m", c.terrain_cell_m, 0.5, 200.0);
    s.num("horizon_extent_m", c.horizon_extent_m, 100.0, 1e6);
    s.num("relief_amplitude_m", c.relief_amplitude_m, 0.0, 1000.0);
    s.num("relief_wavelength_m", c.relief_wavelength_m, 10.0, 1e5);
    s.integer("num_villages", c.num_villages, 0, 1000);
    s.integer("buildings_per_village", c.buildings_per_village, 0, 1000);
    s.integer("num_towers", c.num_towers, 0, 10000);
    s.integer("num_poles", c.num_poles, 0, 100000);
    s.integer("num_forests", c.num_forests, 0, 1000);
    s.integer("trees_per_forest", c.trees_per_forest, 0, 100000);
    s.num("scatter_radius_m", c.scatter_radius_m, 0.0, 1e5);
    s.num("max_object_top_m", c.max_object_top_m, 0.0, 1e4);
    s.num("sun_azimuth_deg", c.sun_azimuth_deg, -360.0, 360.0);
    s.num("sun_elevation_deg", c.sun_elevation_deg, 1.0, 90.0);
    s.num("lake_radius_m", c.lake_radius_m, 0.0, 1e5);
    s.pair("lake_center_m", c.lake_center_m, -1e5, 1e5);
    s.num("lake_shore_m", c.lake_shore_m, 1.0, 1e4);
  });
}

}  // namespace

SimOptions SimOptions::from_config(const ConfigNode& c, const SimOptions& base) {
  SimOptions o = base;
  Reader r{c};
  visit(r, o);
  // Cross-checks that no single range can express.
  auto ratio_ok = [](double hi, double lo) {
    const double n = hi / lo;
    return std::abs(n - std::round(n)) < 1e-9 && n >= 1.0;
  };
  if (!ratio_ok(o.physics_rate_hz, o.imu.rate_hz)) throw c.child("imu").error("rate_hz", "must divide physics_rate_hz");
  if (!ratio_ok(o.physics_rate_hz, o.camera.rate_hz)) {
    throw c.child("camera").error("rate_hz", "must divide physics_rate_hz");
  }
  if (std::max(o.camera.exposure_s[0], o.camera.exposure_s[1]) >= 1.0 / o.camera.rate_hz) {
    throw c.child("camera").error("exposure_s", "must be shorter than the frame period 1/rate_hz");
  }
  try {
    validate_distortion(distortion_model_from_string(o.camera.distortion_model), o.camera.distortion_coefficients,
                        "lens");
  } catch (const ConfigError& e) {
    throw c.child("camera").error("distortion_coefficients", e.what());
  }
  if (!(o.wing.root_y_m < o.wing.mid_y_m && o.wing.mid_y_m < o.wing.tip_y_m)) {
    throw c.child("wing").error("mid_y_m", "needs root_y_m < mid_y_m < tip_y_m");
  }
  if (std::abs(o.camera.baseline_m - 2.0 * o.wing.tip_y_m) > 1e-9) {
    throw c.child("camera").error("baseline_m", "must equal 2 * wing.tip_y_m (the rigs sit at the tips)");
  }
  if (o.disturbance.gust_duration_s > o.disturbance.gust_period_s) {
    throw c.child("disturbance").error("gust_duration_s", "longer than gust_period_s");
  }
  return o;
}

SimOptions SimOptions::load(const std::string& path) {
  const ConfigNode c = ConfigNode::load_file(path);
  SimOptions o = from_config(c);
  c.check_all_used();
  return o;
}

SimOptions SimOptions::overlay(const std::string& path) const {
  const ConfigNode c = ConfigNode::load_file(path);
  SimOptions o = from_config(c, *this);
  c.check_all_used();
  return o;
}

std::string SimOptions::to_yaml() const {
  YAML::Emitter e;
  e << YAML::BeginMap;
  Writer w{e};
  SimOptions copy = *this;
  visit(w, copy);
  e << YAML::EndMap;
  return std::string("# flexstereo simulator configuration (docs/simulator.md)\n") + e.c_str() + "\n";
}

}  // namespace flexstereo::sim
