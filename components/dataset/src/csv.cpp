// CSV and TIFF helpers of the dataset layout: strict parsing, errors name the file and the line.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "flexstereo/common/stamped_history.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/imageio/image_io.hpp"
#include "internal.hpp"

namespace flexstereo::dataset {
namespace detail {

static std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<CsvRow> read_csv(const std::string& path, size_t min_cols) {
  std::ifstream f(path);
  if (!f) throw DatasetError(path + ": cannot open (missing file?)");
  std::vector<CsvRow> rows;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    CsvRow row;
    row.line = n;
    std::stringstream ss(t);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.cells.push_back(trim(cell));
    if (row.cells.size() < min_cols) {
      throw DatasetError(path + ":" + std::to_string(n) + ": expected at least " + std::to_string(min_cols) +
                         " comma-separated columns, got " + std::to_string(row.cells.size()));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

int64_t parse_int64(const std::string& path, const CsvRow& r, size_t col) {
  const std::string& s = r.cells[col];
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || errno != 0 || *end != '\0') {
    throw DatasetError(path + ":" + std::to_string(r.line) + ": column " + std::to_string(col + 1) +
                       " is not an integer timestamp: '" + s + "'");
  }
  return v;
}

double parse_double(const std::string& path, const CsvRow& r, size_t col) {
  const std::string& s = r.cells[col];
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v)) {
    throw DatasetError(path + ":" + std::to_string(r.line) + ": column " + std::to_string(col + 1) +
                       " is not a finite number: '" + s + "'");
  }
  return v;
}

std::vector<StampedPose> read_pose_rows(const std::string& path, size_t min_cols) {
  std::vector<StampedPose> out;
  for (const CsvRow& r : read_csv(path, min_cols)) {
    StampedPose sp;
    sp.t_ns = parse_int64(path, r, 0);
    Vec3 p(parse_double(path, r, 1), parse_double(path, r, 2), parse_double(path, r, 3));
    Quat q(parse_double(path, r, 4), parse_double(path, r, 5), parse_double(path, r, 6), parse_double(path, r, 7));
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw DatasetError(path + ":" + std::to_string(r.line) + ": quaternion [qw,qx,qy,qz] is not unit length");
    }
    if (!out.empty() && sp.t_ns <= out.back().t_ns) {
      throw DatasetError(path + ":" + std::to_string(r.line) + ": timestamps must be strictly increasing");
    }
    sp.T = Pose(q, p);
    out.push_back(sp);
  }
  return out;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw DatasetError(path + ": cannot write");
}

}  // namespace detail

std::vector<StampedPose> read_pose_csv(const std::string& path) { return detail::read_pose_rows(path, 8); }

void write_pose_csv(const std::string& path, const std::vector<StampedPose>& poses) {
  std::string s = "# timestamp_ns, px [m], py [m], pz [m], qw, qx, qy, qz\n";
  char buf[320];
  for (const auto& sp : poses) {
    // %.17g round-trips doubles exactly; the canonical sign (qw >= 0) keeps files comparable.
    const Quat q = sp.T.q.w() < 0 ? Quat(-sp.T.q.coeffs()) : sp.T.q;
    std::snprintf(buf, sizeof(buf), "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(sp.t_ns),
                  sp.T.p.x(), sp.T.p.y(), sp.T.p.z(), q.w(), q.x(), q.y(), q.z());
    s += buf;
  }
  detail::write_text(path, s);
}

std::optional<Pose> interpolate_pose(const std::vector<StampedPose>& poses, int64_t t_ns) {
  const AtStamp<Pose> at = value_at_stamp<Pose>(
      poses.size(), t_ns, kNoGapLimit, [&](size_t i) { return poses[i].t_ns; },
      [&](size_t i) -> const Pose& { return poses[i].T; });
  if (!at.ok()) return std::nullopt;
  return at.value;
}

std::vector<ImuSample> read_imu_csv(const std::string& path, RigId rig) {
  std::vector<ImuSample> out;
  for (const auto& r : detail::read_csv(path, 7)) {
    ImuSample s;
    s.rig = rig;
    s.t_ns = detail::parse_int64(path, r, 0);
    for (int k = 0; k < 3; ++k) {
      s.omega[k] = detail::parse_double(path, r, 1 + k);
      s.specific_force[k] = detail::parse_double(path, r, 4 + k);
    }
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      throw DatasetError(path + ":" + std::to_string(r.line) + ": timestamps must be strictly increasing");
    }
    out.push_back(s);
  }
  return out;
}

void write_imu_csv(const std::string& path, const std::vector<ImuSample>& samples) {
  std::string s =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  char buf[320];
  for (const auto& m : samples) {
    std::snprintf(buf, sizeof(buf), "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(m.t_ns),
                  m.omega.x(), m.omega.y(), m.omega.z(), m.specific_force.x(), m.specific_force.y(),
                  m.specific_force.z());
    s += buf;
  }
  detail::write_text(path, s);
}

cv::Mat detail::read_image(const std::string& path, imageio::ReadMode mode) {
  try {
    return imageio::read_image(path, mode);
  } catch (const imageio::ImageError& e) {
    throw DatasetError(e.what());
  }
}

cv::Mat read_depth_tiff(const std::string& path) {
  const cv::Mat d = detail::read_image(path, imageio::ReadMode::kUnchanged);
  if (d.type() != CV_32FC1) throw DatasetError(path + ": depth must be 32-bit float single channel");
  return d;
}

void write_depth_tiff(const std::string& path, const cv::Mat& depth_m) {
  if (depth_m.type() != CV_32FC1) throw DatasetError(path + ": depth to write must be CV_32FC1");
  try {
    imageio::write_float_tiff(path, depth_m);  // uncompressed: exact and fast
  } catch (const imageio::ImageError& e) {
    throw DatasetError(e.what());  // names the file and the reason
  }
}

}  // namespace flexstereo::dataset
