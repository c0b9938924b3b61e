#pragma once
// What `flexstereo monitor` shows, computed without DDS (the monitor component feeds it): per-topic rate,
// latency and drops, the live baseline against the prior's σ, filter health, the obstacle summary and the
// latest diagnostics levels. All times are ns since the Unix epoch, passed in (testable, no clock here).
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo::monitor {

struct StatsOptions {
  double rate_window_s = 2.0;          ///< rates count the messages received in this sliding window
  std::size_t latency_samples = 1000;  ///< latency percentiles over the most recent samples
  /// A larger |reception − header stamp| means the stamps are not wall-clock time (simulated or
  /// replayed data): such samples are left out of the stamp age.
  double max_stamp_age_s = 3600.0;
};

struct Percentiles {
  std::size_t n = 0;
  double p50_ms = 0.0, p99_ms = 0.0;
};

/// Rate, latency and drops of one topic.
class TopicStats {
 public:
  /// `subscribed_ns`: when the reader was created. A sample written before it (DDS source timestamp) is
  /// history a transient-local writer replays on match (the latched prior): counted, but its age is not
  /// a latency. With writers on another host this relies on synchronised clocks (NTP/PTP), as every
  /// latency figure here does.
  explicit TopicStats(StatsOptions o = {}, int64_t subscribed_ns = 0) : o_(o), subscribed_ns_(subscribed_ns) {}
  /// One sample: DDS source and reception timestamps, the header stamp if the type has one, the samples
  /// the reader reported lost before it, and the message's own sequence number where the type has one.
  void add(int64_t source_ns, int64_t reception_ns, std::optional<int64_t> header_stamp_ns = std::nullopt,
           uint64_t lost_before = 0, std::optional<uint64_t> sequence = std::nullopt);
  /// Messages per second over the window ending at `now_ns` (0 when fewer than two are in it).
  double rate_hz(int64_t now_ns) const;
  Percentiles transport_latency() const { return summarise(transport_ms_); }  ///< reception − source stamp
  Percentiles stamp_age() const { return summarise(stamp_ms_); }              ///< reception − header stamp
  uint64_t count() const { return count_; }
  uint64_t historical() const { return historical_; }  ///< written before the reader existed
  uint64_t lost() const { return lost_; }           ///< reported by DDS (sample_lost)
  uint64_t seq_gaps() const { return seq_gaps_; }   ///< missing sequence numbers
  int64_t last_reception_ns() const { return times_.empty() ? 0 : times_.back(); }

 private:
  Percentiles summarise(const std::deque<double>& v) const;
  void prune(int64_t now_ns) const;

  StatsOptions o_;
  int64_t subscribed_ns_ = 0;
  mutable std::deque<int64_t> times_;
  std::deque<double> transport_ms_, stamp_ms_;
  uint64_t count_ = 0, historical_ = 0, lost_ = 0, seq_gaps_ = 0;
  std::optional<uint64_t> last_seq_;
};

/// Header stamp of a serialized sample whose type starts with std_msgs/Header (encapsulation LE or BE);
/// nullopt if the payload is too short.
std::optional<int64_t> header_stamp_ns(const uint8_t* cdr, std::size_t size);
/// ROS types whose first field is a std_msgs/Header.
bool starts_with_header(const std::string& ros_type);

/// The live estimate against the wing model: δT = pose_error(T_μ, T) (local, q = q_μ ⊗ Exp(δθ)).
struct Deviation {
  Vec3 rot_deg = Vec3::Zero();  ///< δθ about x, y, z ("roll, pitch, yaw") [deg]
  Vec3 pos_mm = Vec3::Zero();   ///< δp along x, y, z [mm]
  Vec6 in_sigma = Vec6::Zero(); ///< δT ⊘ σ_prior per axis
  double max_abs_sigma = 0.0;   ///< largest |δ/σ|
};
Deviation deviation(const BaselinePrior& prior, const Pose& T_i1_i2);

/// BaselineEstimate health fields.
struct FilterHealth {
  int64_t stamp_ns = 0;
  std::string status, mode;           ///< status: OK / DEGRADED / RESET / UNINITIALIZED
  std::vector<std::string> sources;   ///< IMU1, IMU2, VISION, PRIOR
  double nis_vision = 0.0, max_sigma_rot_deg = 0.0, max_sigma_pos_mm = 0.0;
  uint32_t imu_rejected = 0, vision_rejected = 0, resets = 0;
};
std::string status_name(uint8_t status);
std::vector<std::string> source_names(uint8_t sources);

/// DepthSummary obstacle summary.
struct Obstacle {
  int64_t stamp_ns = 0;
  bool valid = false;
  double nearest_depth_m = 0, azimuth_deg = 0, elevation_deg = 0, median_depth_m = 0, valid_fraction = 0;
  uint32_t frame_seq = 0;
};

struct DiagnosticEntry {
  int level = 0;  ///< 0 OK, 1 WARN, 2 ERROR, 3 STALE
  std::string message;
  int64_t received_ns = 0;
};
std::string level_name(int level);

/// A topic on the domain as discovery lists it, with its stats when the monitor subscribes it.
struct TopicRow {
  std::string topic, type;
  std::size_t writers = 0, readers = 0;
  bool reliable = false, transient_local = false;
  std::string skipped;                 ///< why it is not subscribed ("" when it is)
  const TopicStats* stats = nullptr;
};

/// Everything one report shows.
struct Snapshot {
  int64_t now_ns = 0;
  std::vector<TopicRow> topics;
  std::optional<BaselinePrior> prior;
  std::optional<Pose> estimate_T_i1_i2;
  std::optional<FilterHealth> health;
  std::optional<Obstacle> obstacle;
  std::map<std::string, DiagnosticEntry> diagnostics;
  std::vector<std::string> participants;
};

/// `flexstereo monitor --json`: one JSON object (a single line).
std::string render_json(const Snapshot& s);
/// Plain-text report; `ansi` prefixes a clear-screen so a terminal shows it as a refreshing screen.
std::string render_text(const Snapshot& s, bool ansi);

}  // namespace flexstereo::monitor
