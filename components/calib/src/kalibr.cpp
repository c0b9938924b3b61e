// Kalibr camchain / imu YAML -> sensor.yaml + filter IMU overlay (+ a prior on T_c1_c2 when asked).
#include "flexstereo/calib/kalibr.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "flexstereo/common/baseline_prior.hpp"

namespace flexstereo::calib {
namespace {

// T_cn_cnm1 and the T_cam_imu pair must describe the same camera baseline: Kalibr writes them from one
// estimate, so any disagreement beyond print rounding means a hand-edited or mixed-up file.
constexpr double kMaxBaselineMismatchM = 1e-4;
constexpr double kMaxBaselineMismatchRad = 1e-4;
constexpr double kMaxOrthonormalityError = 1e-5;

Pose pose_from_4x4(const ConfigNode& c, const std::string& key) {
  std::vector<std::vector<double>> rows;
  rows = c.require<std::vector<std::vector<double>>>(key);
  if (rows.size() != 4 || std::any_of(rows.begin(), rows.end(), [](const auto& r) { return r.size() != 4; })) {
    throw c.error(key, "must be a 4x4 matrix (4 rows of 4 numbers)");
  }
  Mat3 R;
  Vec3 t;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) R(r, k) = rows[r][k];
    t(r) = rows[r][3];
  }
  for (const auto& row : rows)
    for (double v : row)
      if (!std::isfinite(v)) throw c.error(key, "holds a non-finite number");
  if (rows[3][0] != 0.0 || rows[3][1] != 0.0 || rows[3][2] != 0.0 || rows[3][3] != 1.0) {
    throw c.error(key, "last row must be [0, 0, 0, 1]");
  }
  const double err = (R * R.transpose() - Mat3::Identity()).norm();
  if (!(err < kMaxOrthonormalityError) || R.determinant() < 0) {
    throw c.error(key, "rotation block is not a rotation (|R R^T - I| = " + std::to_string(err) + ")");
  }
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return Pose(Quat(svd.matrixU() * svd.matrixV().transpose()), t);
}

PinholeCamera camera_from_kalibr(const ConfigNode& c, const std::string& name) {
  const std::string model = c.require<std::string>("camera_model");
  if (model != "pinhole") {
    throw c.error("camera_model", "Kalibr camera model '" + model +
                                      "' cannot be represented (flexstereo cameras are pinhole with radtan or "
                                      "equidistant distortion; recalibrate with pinhole-radtan or pinhole-equi)");
  }
  PinholeCamera cam;
  const auto in = c.require<std::vector<double>>("intrinsics");
  if (in.size() != 4) throw c.error("intrinsics", "pinhole intrinsics must be [fu, fv, pu, pv]");
  cam.fx = in[0];
  cam.fy = in[1];
  cam.cx = in[2];
  cam.cy = in[3];
  const auto res = c.require<std::vector<int>>("resolution");
  if (res.size() != 2) throw c.error("resolution", "must be [width, height]");
  cam.width = res[0];
  cam.height = res[1];
  const std::string dmodel = c.get<std::string>("distortion_model", "none");
  if (dmodel != "radtan" && dmodel != "equidistant" && dmodel != "none") {
    throw c.error("distortion_model", "Kalibr distortion model '" + dmodel +
                                          "' cannot be represented (radtan, equidistant or none)");
  }
  cam.distortion_model = distortion_model_from_string(dmodel);
  cam.distortion = c.get<std::vector<double>>("distortion_coeffs", {});
  cam.validate(c.source() + ": camera '" + name + "'");  // names the file; says intrinsics or distortion
  if (!cam.has_distortion()) {
    cam.distortion_model = DistortionModel::kNone;
    cam.distortion.clear();
  }
  return cam;
}

double positive(const ConfigNode& c, const std::string& key) {
  const double v = c.require<double>(key);
  if (!(std::isfinite(v) && v > 0.0)) throw c.error(key, "must be a positive number");
  return v;
}

}  // namespace

KalibrCamchain read_kalibr_camchain(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  KalibrCamchain out;
  for (const char* name : {"cam0", "cam1"}) {
    if (!root.has(name)) throw root.error(name, "missing: a stereo camchain needs cam0 (left) and cam1 (right)");
  }
  for (const auto& k : root.keys()) {
    if (k != "cam0" && k != "cam1") out.notes.push_back("'" + k + "' ignored (flexstereo uses cam0 and cam1)");
  }
  const ConfigNode c0 = root.child("cam0"), c1 = root.child("cam1");
  out.rig.cam1 = camera_from_kalibr(c0, "cam0");
  out.rig.cam2 = camera_from_kalibr(c1, "cam1");
  out.rig.timeshift_c1_i1_s = c0.get<double>("timeshift_cam_imu", 0.0);
  out.rig.timeshift_c2_i2_s = c1.get<double>("timeshift_cam_imu", 0.0);
  for (const double s : {out.rig.timeshift_c1_i1_s, out.rig.timeshift_c2_i2_s}) {
    if (!std::isfinite(s)) throw root.error("timeshift_cam_imu", "is not finite");
  }
  const bool imu0 = c0.has("T_cam_imu"), imu1 = c1.has("T_cam_imu");
  if (imu0 != imu1) {
    throw root.error(imu0 ? "cam1.T_cam_imu" : "cam0.T_cam_imu",
                     "missing: T_cam_imu must be given for both cameras or for neither");
  }
  const bool has_chain = c1.has("T_cn_cnm1");
  if (imu0) {
    const Pose T_c1_i = pose_from_4x4(c0, "T_cam_imu"), T_c2_i = pose_from_4x4(c1, "T_cam_imu");
    out.rig.T_i1_c1 = T_c1_i.inverse();
    out.rig.T_i2_c2 = T_c2_i.inverse();
    out.rig.T_i1_i2_nominal = Pose::identity();  // one IMU: i1 and i2 are the same frame
    out.rig.imus = RigImus::kOne;
    if (has_chain) {
      const Pose T_c2_c1 = pose_from_4x4(c1, "T_cn_cnm1");
      const Pose T_c2_c1_from_imu = T_c2_i * T_c1_i.inverse();
      const double dp = (T_c2_c1.p - T_c2_c1_from_imu.p).norm();
      const double dq = log_so3(T_c2_c1.q.conjugate() * T_c2_c1_from_imu.q).norm();
      if (dp > kMaxBaselineMismatchM || dq > kMaxBaselineMismatchRad) {
        throw c1.error("T_cn_cnm1", "disagrees with cam0/cam1 T_cam_imu by " + std::to_string(dp * 1e3) + " mm, " +
                                        std::to_string(dq * 180.0 / M_PI) + " deg");
      }
    }
    out.notes.push_back("one IMU shared by both cameras: T_i1_i2_nominal = identity");
  } else {
    if (!has_chain) throw c1.error("T_cn_cnm1", "missing: without T_cam_imu the camera baseline must be given");
    const Pose T_c2_c1 = pose_from_4x4(c1, "T_cn_cnm1");
    out.rig.T_i1_c1 = Pose::identity();
    out.rig.T_i2_c2 = Pose::identity();
    out.rig.T_i1_i2_nominal = T_c2_c1.inverse();
    out.rig.imus = RigImus::kNone;
    out.notes.push_back("no T_cam_imu: camera-only rig, i1 = c1, i2 = c2, T_i1_i2_nominal = T_c1_c2");
  }
  return out;
}

KalibrImu read_kalibr_imu(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  const ConfigNode c = root.has("imu0") ? root.child("imu0") : root;
  KalibrImu imu;
  imu.rate_hz = positive(c, "update_rate");
  imu.gyro_noise_density = positive(c, "gyroscope_noise_density");
  imu.accel_noise_density = positive(c, "accelerometer_noise_density");
  imu.gyro_bias_random_walk = positive(c, "gyroscope_random_walk");
  imu.accel_bias_random_walk = positive(c, "accelerometer_random_walk");
  return imu;
}

void write_filter_imu_overlay(const std::string& path, const KalibrImu& imu, const std::string& source) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "imu" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rate_hz" << YAML::Value << imu.rate_hz;
  out << YAML::Key << "gyro_noise_density" << YAML::Value << imu.gyro_noise_density;
  out << YAML::Key << "accel_noise_density" << YAML::Value << imu.accel_noise_density;
  out << YAML::Key << "gyro_bias_random_walk" << YAML::Value << imu.gyro_bias_random_walk;
  out << YAML::Key << "accel_bias_random_walk" << YAML::Value << imu.accel_bias_random_walk;
  out << YAML::EndMap << YAML::EndMap;
  std::ofstream f(path);
  if (!f) throw ConfigError(path + ": cannot write");
  f << "# flexstereo filter parameter overlay, imported from Kalibr " << source << "\n"
    << "# rate_hz <- update_rate [Hz]; *_noise_density <- gyroscope/accelerometer_noise_density;\n"
    << "# *_bias_random_walk <- gyroscope/accelerometer_random_walk (continuous-time, per sqrt(Hz))\n"
    << out.c_str() << "\n";
  if (!f) throw ConfigError(path + ": write failed");
}

std::vector<std::string> import_kalibr(const std::string& camchain, const std::string& imu_yaml,
                                       const std::string& out_dir, const RigidPriorSigma& prior_sigma) {
  // Read everything before writing anything: a bad input leaves the output folder untouched.
  const KalibrCamchain chain = read_kalibr_camchain(camchain);
  std::optional<KalibrImu> imu;
  if (!imu_yaml.empty()) imu = read_kalibr_imu(imu_yaml);
  std::optional<BaselinePrior> prior;
  if (prior_sigma.rot_rad > 0.0 || prior_sigma.pos_m > 0.0) {
    prior.emplace();
    prior->frames = PriorFrames::kC1C2;
    prior->T_mu = chain.rig.T_c1_c2(chain.rig.T_i1_i2_nominal);
    prior->sigma << Vec3::Constant(prior_sigma.rot_rad), Vec3::Constant(prior_sigma.pos_m);
    prior->variance_inflation = 1.0;
    prior->validate(camchain + " with --prior-sigma-deg/--prior-sigma-mm");
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw ConfigError(out_dir + ": cannot create: " + ec.message());
  std::vector<std::string> written;
  const std::string sensor = (std::filesystem::path(out_dir) / "sensor.yaml").string();
  chain.rig.save(sensor);
  written.push_back(sensor);
  if (imu) {
    const std::string overlay = (std::filesystem::path(out_dir) / "filter_imu.yaml").string();
    write_filter_imu_overlay(overlay, *imu, imu_yaml);
    written.push_back(overlay);
  }
  if (prior) {
    const std::string path = (std::filesystem::path(out_dir) / "prior.yaml").string();
    prior->save(path);
    written.push_back(path);
  }
  return written;
}

}  // namespace flexstereo::calib
