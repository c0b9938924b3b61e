#include "flexstereo/common/camera.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace flexstereo {

const char* to_string(DistortionModel m) {
  switch (m) {
    case DistortionModel::kNone: return "none";
    case DistortionModel::kRadTan: return "radtan";
    case DistortionModel::kEquidistant: return "equidistant";
  }
  return "none";
}

DistortionModel distortion_model_from_string(const std::string& s) {
  if (s.empty() || s == "none") return DistortionModel::kNone;
  if (s == "radtan" || s == "plumb_bob" || s == "radial-tangential") return DistortionModel::kRadTan;
  if (s == "equidistant" || s == "fisheye") return DistortionModel::kEquidistant;
  throw ConfigError("unsupported distortion model '" + s +
                    "' (supported: radtan/plumb_bob [k1 k2 p1 p2 (k3)], equidistant/fisheye [k1 k2 k3 k4], none)");
}

void validate_distortion(DistortionModel m, const std::vector<double>& d, const std::string& where) {
  const std::string name = to_string(m);
  const std::string pre = where.empty() ? "" : where + ": ";
  for (double v : d) {
    if (!std::isfinite(v)) throw ConfigError(pre + name + " distortion coefficient is not finite");
  }
  const size_t n = d.size();
  switch (m) {
    case DistortionModel::kNone:
      for (double v : d) {
        if (v != 0.0) throw ConfigError(pre + "distortion model 'none' with non-zero coefficients");
      }
      if (n > 5) throw ConfigError(pre + "distortion model 'none' with " + std::to_string(n) + " coefficients");
      return;
    case DistortionModel::kRadTan:
      if (n != 4 && n != 5)
        throw ConfigError(pre + "radtan (plumb_bob) distortion needs 4 or 5 coefficients [k1 k2 p1 p2 (k3)], got " +
                          std::to_string(n));
      return;
    case DistortionModel::kEquidistant:
      if (n != 4)
        throw ConfigError(pre + "equidistant (fisheye) distortion needs 4 coefficients [k1 k2 k3 k4], got " +
                          std::to_string(n));
      return;
  }
}

bool PinholeCamera::has_distortion() const {
  if (distortion_model == DistortionModel::kNone) return false;
  for (double v : distortion) {
    if (v != 0.0) return true;
  }
  return false;
}

Mat3 PinholeCamera::K() const {
  Mat3 k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

bool PinholeCamera::project(const Vec3& x_c, Eigen::Vector2d& uv) const {
  if (x_c.z() <= 1e-9) return false;
  uv = {fx * x_c.x() / x_c.z() + cx, fy * x_c.y() / x_c.z() + cy};
  return true;
}

Vec3 PinholeCamera::bearing(const Eigen::Vector2d& uv) const {
  return Vec3((uv.x() - cx) / fx, (uv.y() - cy) / fy, 1.0).normalized();
}

void PinholeCamera::validate(const std::string& where) const {
  auto bad = [&](const std::string& what) { throw ConfigError(where + ": intrinsics make no sense: " + what); };
  if (width < 16 || height < 16 || width > 16384 || height > 16384) bad("image size out of [16, 16384]");
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 1.0 && fy > 1.0)) bad("focal lengths must be > 1 px");
  if (!(std::isfinite(cx) && std::isfinite(cy)) || cx < 0 || cy < 0 || cx > width || cy > height) {
    bad("principal point outside the image");
  }
  if (fx / fy > 2.0 || fy / fx > 2.0) bad("fx/fy aspect beyond 2:1");
  validate_distortion(distortion_model, distortion, where);
}

PinholeCamera PinholeCamera::from_config(const ConfigNode& c) {
  PinholeCamera cam;
  const std::string model = c.get<std::string>("camera_model", "pinhole");
  if (model != "pinhole") throw c.error("camera_model", "only 'pinhole' is supported, not '" + model + "'");
  cam.distortion = c.get<std::vector<double>>("distortion_coefficients", {});
  const bool any_coefficient =
      std::any_of(cam.distortion.begin(), cam.distortion.end(), [](double d) { return d != 0.0; });
  // Files written before the key existed carry all-zero radtan coefficients and no model.
  const std::string model_name = c.get<std::string>("distortion_model", any_coefficient ? "radtan" : "none");
  try {
    cam.distortion_model = distortion_model_from_string(model_name);
    validate_distortion(cam.distortion_model, cam.distortion, "");
  } catch (const ConfigError& e) {
    throw c.error("distortion_model", e.what());
  }
  if (!any_coefficient && cam.distortion_model == DistortionModel::kNone) cam.distortion.clear();
  const auto res = c.get_vector("resolution", {double(cam.width), double(cam.height)}, 2);
  // Checked before the cast: a double outside int's range makes the cast undefined (found by fuzz_dataset).
  constexpr double kMaxSidePx = 65536.0;
  for (double r : res) {
    if (!(r >= 1.0 && r <= kMaxSidePx && r == std::floor(r)))
      throw c.error("resolution", "must be two whole pixel counts in [1, 65536]");
  }
  cam.width = static_cast<int>(res[0]);
  cam.height = static_cast<int>(res[1]);
  const auto in = c.get_vector("intrinsics", {cam.fx, cam.fy, cam.cx, cam.cy}, 4);
  cam.fx = in[0];
  cam.fy = in[1];
  cam.cx = in[2];
  cam.cy = in[3];
  cam.validate(c.source() + ": '" + c.path_of("intrinsics") + "'");
  return cam;
}

void PinholeCamera::to_yaml(YAML::Emitter& out) const {
  out << YAML::BeginMap;
  out << YAML::Key << "camera_model" << YAML::Value << "pinhole";
  out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << std::vector<int>{width, height};
  out << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow << std::vector<double>{fx, fy, cx, cy};
  out << YAML::Key << "distortion_model" << YAML::Value << to_string(distortion_model);
  out << YAML::Key << "distortion_coefficients" << YAML::Value << YAML::Flow << distortion;
  out << YAML::EndMap;
}

Quat q_rig_optical() {
  // Columns: optical x (right) = -y_rig, optical y (down) = -z_rig, optical z (forward) = +x_rig.
  Mat3 R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return Quat(R);
}

StereoRig StereoRig::paper_default(double baseline_m, double toe_in_rad) {
  StereoRig rig;
  // Rig 1 is the left wing tip, rig 2 the right one: rig 2 sits at -y. Toe-in turns each optical axis
  // towards the other rig: left camera yaws right (negative about z_up), right camera yaws left.
  rig.T_i1_c1 = Pose(exp_so3(Vec3(0, 0, -toe_in_rad)) * q_rig_optical(), Vec3::Zero());
  rig.T_i2_c2 = Pose(exp_so3(Vec3(0, 0, toe_in_rad)) * q_rig_optical(), Vec3::Zero());
  rig.T_i1_i2_nominal = Pose(Quat::Identity(), Vec3(0.0, -baseline_m, 0.0));
  rig.T_b_i1 = Pose(Quat::Identity(), Vec3(0.0, 0.5 * baseline_m, 0.0));
  return rig;
}

void pose_to_yaml(YAML::Emitter& out, const Pose& T) {
  out << YAML::BeginMap;
  out << YAML::Key << "p" << YAML::Value << YAML::Flow << std::vector<double>{T.p.x(), T.p.y(), T.p.z()};
  out << YAML::Key << "q" << YAML::Value << YAML::Flow << std::vector<double>{T.q.w(), T.q.x(), T.q.y(), T.q.z()};
  out << YAML::EndMap;
}

Pose pose_from_config(const ConfigNode& c) {
  const auto p = c.get_vector("p", {0, 0, 0}, 3);
  const auto q = c.get_vector("q", {1, 0, 0, 0}, 4);
  Quat quat(q[0], q[1], q[2], q[3]);
  const double n = quat.norm();
  if (!(std::isfinite(n) && std::abs(n - 1.0) < 1e-3)) throw c.error("q", "quaternion [w,x,y,z] is not unit length");
  return Pose(quat.normalized(), Vec3(p[0], p[1], p[2]));
}

StereoRig StereoRig::from_config(const ConfigNode& c) {
  StereoRig rig;
  rig.cam1 = PinholeCamera::from_config(c.child("cam0"));
  rig.cam2 = PinholeCamera::from_config(c.child("cam1"));
  rig.T_i1_c1 = pose_from_config(c.child("T_i1_c1"));
  rig.T_i2_c2 = pose_from_config(c.child("T_i2_c2"));
  rig.T_i1_i2_nominal = pose_from_config(c.child("T_i1_i2_nominal"));
  const auto shift = c.get_vector("timeshift_cam_imu_s", {0.0, 0.0}, 2);
  constexpr double kMaxTimeshiftS = 1.0;  // Kalibr's estimates are milliseconds; a second is a unit mistake
  for (double s : shift) {
    if (!(std::abs(s) <= kMaxTimeshiftS)) throw c.error("timeshift_cam_imu_s", "must be finite seconds within +-1 s");
  }
  rig.timeshift_c1_i1_s = shift[0];
  rig.timeshift_c2_i2_s = shift[1];
  if (c.has("T_b_i1")) rig.T_b_i1 = pose_from_config(c.child("T_b_i1"));
  const int imus = c.get<int>("imus", 2);
  if (imus < 0 || imus > 2) throw c.error("imus", "must be 2 (one per camera), 1 (shared by both cameras) or 0");
  rig.imus = static_cast<RigImus>(imus);
  rig.validate_imus(c.source());
  return rig;
}

void StereoRig::validate_imus(const std::string& where) const {
  constexpr double kSamePlaceM = 1e-3;   // two IMUs closer than this are one IMU
  constexpr double kIdentityTol = 1e-9;  // "the identity" as written by the importers
  const auto is_identity = [](const Pose& T) {
    return T.p.norm() < kIdentityTol && T.q.angularDistance(Quat::Identity()) < kIdentityTol;
  };
  switch (imus) {
    case RigImus::kTwo:
      if (T_i1_i2_nominal.p.norm() < kSamePlaceM) {
        throw ConfigError(where + ": T_i1_i2_nominal has no baseline, so both IMUs are at one place; a rig whose "
                                  "cameras share one IMU is `imus: 1`");
      }
      return;
    case RigImus::kOne:
      if (!is_identity(T_i1_i2_nominal)) {
        throw ConfigError(where + ": `imus: 1` means both cameras share one IMU (i1 = i2), so T_i1_i2_nominal "
                                  "must be the identity");
      }
      return;
    case RigImus::kNone:
      if (!is_identity(T_i1_c1) || !is_identity(T_i2_c2)) {
        throw ConfigError(where + ": `imus: 0` means the rig frames are the cameras (i1 = c1, i2 = c2), so "
                                  "T_i1_c1 and T_i2_c2 must be the identity");
      }
      return;
  }
}

StereoRig StereoRig::load(const std::string& path) {
  const ConfigNode c = ConfigNode::load_file(path);
  StereoRig rig = from_config(c);
  c.check_all_used();
  return rig;
}

void StereoRig::to_yaml(YAML::Emitter& out) const {
  out << YAML::BeginMap;
  out << YAML::Key << "cam0" << YAML::Value;
  cam1.to_yaml(out);
  out << YAML::Key << "cam1" << YAML::Value;
  cam2.to_yaml(out);
  out << YAML::Key << "T_i1_c1" << YAML::Value;
  pose_to_yaml(out, T_i1_c1);
  out << YAML::Key << "T_i2_c2" << YAML::Value;
  pose_to_yaml(out, T_i2_c2);
  out << YAML::Key << "T_i1_i2_nominal" << YAML::Value;
  pose_to_yaml(out, T_i1_i2_nominal);
  out << YAML::Key << "imus" << YAML::Value << static_cast<int>(imus);
  if (timeshift_c1_i1_s != 0.0 || timeshift_c2_i2_s != 0.0) {
    out << YAML::Key << "timeshift_cam_imu_s" << YAML::Value << YAML::Flow
        << std::vector<double>{timeshift_c1_i1_s, timeshift_c2_i2_s};
  }
  if (T_b_i1) {
    out << YAML::Key << "T_b_i1" << YAML::Value;
    pose_to_yaml(out, *T_b_i1);
  }
  out << YAML::EndMap;
}

void StereoRig::save(const std::string& path) const {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  to_yaml(out);
  std::ofstream f(path);
  if (!f) throw ConfigError(path + ": cannot write");
  f << "# flexstereo sensor.yaml: cam0 = left (rig 1), cam1 = right (rig 2); poses T_a_b {p [m], q [w,x,y,z]}\n";
  f << out.c_str() << "\n";
}

}  // namespace flexstereo
