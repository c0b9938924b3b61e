#pragma once
// Datasets in the EuRoC/ASL layout (docs/dataset.md): the simulator writes them, every stage reads them.
//   DIR/sensor.yaml                    StereoRig (intrinsics, T_i1_c1, T_i2_c2, nominal T_i1_i2)
//   DIR/sim_config.yaml                the simulator configuration that produced the data
//   DIR/mav0/cam0|cam1/data.csv        "#timestamp [ns],filename" + data/<t_ns>.png (mono8)
//   DIR/mav0/imu0|imu1/data.csv        EuRoC IMU columns (rig 1 | rig 2), each in its own IMU frame
//   DIR/mav0/depth0/data.csv           + data/<t_ns>.tiff: left-camera z depth, CV_32FC1 metres, NaN = sky
//   DIR/mav0/groundtruth/T_w_i1.csv, T_w_i2.csv, T_i1_i2.csv, T_c1_c2.csv   (pose CSV format below)
// Real EuRoC sequences (DIR/mav0/cam0/sensor.yaml, one IMU, state_groundtruth_estimate0) are read too;
// they have no second IMU, no relative ground truth and no depth (is_euroc(), warnings logged).
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/measurements.hpp"

namespace flexstereo::dataset {

/// Every read/write failure: the message names the file (and the line for CSV content).
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One synchronised stereo capture. Paths are absolute-or-as-opened; depth_path empty when absent.
struct FrameRecord {
  int64_t t_ns = 0;
  std::string cam0_path, cam1_path, depth_path;
};

struct StampedPose {
  int64_t t_ns = 0;
  Pose T;
};

// ---- Pose CSV: "timestamp_ns, px, py, pz, qw, qx, qy, qz" (metres, Hamilton unit quaternion). ----
// Lines starting with '#' are comments; timestamps must be strictly increasing.
std::vector<StampedPose> read_pose_csv(const std::string& path);
void write_pose_csv(const std::string& path, const std::vector<StampedPose>& poses);
/// Pose at t_ns by the rule of common/stamped_history.hpp (the sample itself at its stamp, else slerp /
/// linear between the neighbouring samples), with no gap limit; nullopt outside [front, back].
std::optional<Pose> interpolate_pose(const std::vector<StampedPose>& poses, int64_t t_ns);

// ---- IMU CSV (EuRoC): "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y,w_RS_S_z,a_RS_S_x [m s^-2],..." ----
std::vector<ImuSample> read_imu_csv(const std::string& path, RigId rig);
void write_imu_csv(const std::string& path, const std::vector<ImuSample>& samples);

// ---- Depth maps: 32-bit float single-channel TIFF, metres along the optical axis, NaN = no surface. ----
cv::Mat read_depth_tiff(const std::string& path);
void write_depth_tiff(const std::string& path, const cv::Mat& depth_m);

class Dataset {
 public:
  /// Opens a flexstereo dataset (DIR/sensor.yaml) or a real EuRoC sequence (DIR/mav0/cam0/sensor.yaml).
  /// Throws DatasetError naming the offending file/line.
  static Dataset open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  bool is_euroc() const { return euroc_; }
  /// Human-readable list of what this dataset lacks (e.g. "imu2", "relative ground truth", "depth").
  const std::vector<std::string>& unavailable() const { return unavailable_; }

  const StereoRig& rig() const { return rig_; }
  const std::vector<ImuSample>& imu1() const { return imu1_; }
  const std::vector<ImuSample>& imu2() const { return imu2_; }  // empty for real EuRoC
  /// Both IMUs merged in time order (rig 1 first at equal stamps).
  std::vector<ImuSample> imu_merged() const;

  /// Frames with both cam0 and cam1 images, in time order.
  const std::vector<FrameRecord>& frames() const { return frames_; }
  cv::Mat load_left(size_t i) const;   // CV_8UC1
  cv::Mat load_right(size_t i) const;  // CV_8UC1
  cv::Mat load_depth(size_t i) const;  // CV_32FC1 metres, NaN = sky; empty Mat if the frame has none

  // Ground truth (empty vectors where unavailable: real EuRoC has only T_w_i1).
  const std::vector<StampedPose>& gt_T_w_i1() const { return gt_T_w_i1_; }
  const std::vector<StampedPose>& gt_T_w_i2() const { return gt_T_w_i2_; }
  const std::vector<StampedPose>& gt_T_i1_i2() const { return gt_T_i1_i2_; }
  const std::vector<StampedPose>& gt_T_c1_c2() const { return gt_T_c1_c2_; }
  std::optional<Pose> gt_T_i1_i2_at(int64_t t_ns) const { return interpolate_pose(gt_T_i1_i2_, t_ns); }
  std::optional<Pose> gt_T_c1_c2_at(int64_t t_ns) const { return interpolate_pose(gt_T_c1_c2_, t_ns); }

  /// Text of DIR/sim_config.yaml ("" if absent).
  const std::string& sim_config_text() const { return sim_config_text_; }
  /// Real EuRoC only: distortion coefficients of cam0/cam1 as in the file (images are raw). The same
  /// values, with their model, are on rig().cam1/cam2.
  const std::vector<double>& distortion(int cam) const { return cam == 0 ? dist0_ : dist1_; }

 private:
  void open_flexstereo();
  void open_euroc();
  void read_frames(bool with_depth);

  std::string dir_;
  bool euroc_ = false;
  std::vector<std::string> unavailable_;
  StereoRig rig_;
  std::vector<ImuSample> imu1_, imu2_;
  std::vector<FrameRecord> frames_;
  std::vector<StampedPose> gt_T_w_i1_, gt_T_w_i2_, gt_T_i1_i2_, gt_T_c1_c2_;
  std::string sim_config_text_;
  std::vector<double> dist0_, dist1_;
};

/// Writes a flexstereo dataset. Images are written immediately (add_frame is safe to call from several
/// threads for different stamps); CSVs are sorted by stamp and written by close(), so output is
/// byte-identical whatever the thread interleaving.
/// Present while a DatasetWriter writes the directory; Dataset::open refuses a directory holding it.
inline constexpr const char* kIncompleteMarker = "INCOMPLETE";

class DatasetWriter {
 public:
  /// Creates the directory layout (DIR may exist but must not already hold a dataset) and sensor.yaml.
  /// Until close() finishes, the directory holds kIncompleteMarker: a writer killed or left by an
  /// exception (its destructor then does not finish it) leaves a dataset that is refused, not a
  /// shorter one that looks whole.
  DatasetWriter(const std::string& dir, const StereoRig& rig);
  ~DatasetWriter();  // calls close() if needed (errors then only logged), except during an exception
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  void write_sim_config(const std::string& yaml_text);
  void add_imu(const ImuSample& s);  // routed to imu0/imu1 by s.rig
  /// left/right CV_8UC1; depth CV_32FC1 or empty.
  void add_frame(int64_t t_ns, const cv::Mat& left, const cv::Mat& right, const cv::Mat& depth);
  /// Ground truth of both rigs in the world; T_i1_i2 and T_c1_c2 are derived with the rig's extrinsics.
  void add_ground_truth(int64_t t_ns, const Pose& T_w_i1, const Pose& T_w_i2);
  void close();

  const std::string& dir() const { return dir_; }

 private:
  struct Impl;
  std::string dir_;
  StereoRig rig_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexstereo::dataset
