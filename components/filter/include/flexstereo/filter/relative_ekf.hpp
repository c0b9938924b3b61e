#pragma once
// RelativeEkf: the relative EKF with its time handling (merge of the two IMU streams, late vision
// measurements applied at their image stamp by roll-back and replay), input gating, health and modes.
// No DDS: the filter component feeds add_imu()/add_measurement() and publishes the output callback.
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/measurements.hpp"
#include "flexstereo/common/stamped_history.hpp"
#include "flexstereo/filter/ekf_core.hpp"
#include "flexstereo/filter/options.hpp"

namespace flexstereo::filter {

using flexstereo::HealthStatus;  // common/measurements.hpp: the enum and its message codes

/// Estimate::sources bits.
enum SourceBits : uint8_t { kSourceImu1 = 1, kSourceImu2 = 2, kSourceVision = 4, kSourcePrior = 8 };

struct Health {
  HealthStatus status = HealthStatus::kUninitialized;
  double nis = 0.0;                // NIS of the latest vision update
  double nis_prior = 0.0;          // NIS of the latest prior pseudo-measurement (before down-weighting)
  double prior_scale = 1.0;        // largest variance scale covariance matching gives the prior (1: calm-day model)
  double max_sigma_rot_rad = 0.0;  // sqrt of the largest eigenvalue-free bound: max diagonal sigma
  double max_sigma_pos_m = 0.0;
  uint64_t rejected_imu = 0;       // all IMU rejections so far
  uint64_t rejected_measurements = 0;
  uint64_t resets = 0;
};

struct Estimate {
  int64_t t_ns = 0;
  Pose T_i1_i2;
  Mat6 covariance = Mat6::Zero();  // over [delta_theta (rad), delta_p (m)], local error
  Vec3 v_i1 = Vec3::Zero();        // relative velocity in frame i1
  Vec3 omega_i1 = Vec3::Zero(), omega_i2 = Vec3::Zero();
  Vec3 b_gyro = Vec3::Zero(), b_accel = Vec3::Zero();  // relative IMU 2 biases (ekf_core.hpp)
  uint8_t sources = 0;             // SourceBits
  Health health;
};

/// Counted diagnostics; `last_message` says what happened most recently (for logs / DiagnosticStatus).
struct Diagnostics {
  uint64_t imu_accepted = 0, imu_processed = 0;
  uint64_t imu_rejected_nonfinite = 0, imu_rejected_saturated = 0, imu_rejected_duplicate = 0;
  uint64_t imu_rejected_out_of_order = 0;  // older than that rig's newest sample
  uint64_t imu_rejected_late = 0;          // older than what the filter already processed
  uint64_t imu_rejected_time_jump = 0, imu_resyncs = 0, imu_ignored_mode = 0;
  uint64_t imu1_silent_events = 0, imu2_silent_events = 0;
  uint64_t vision_applied = 0, vision_rejected_nis = 0, prior_applied = 0;
  uint64_t vision_held = 0;  // visual_prior: pairs without a solution that held the last vision measurement
  uint64_t bias_hold_events = 0;  // full mode: vision absent for bias_hold_without_vision_s, biases held
  uint64_t prior_downweighted = 0;  // prior updates with NIS > robust_nis: the wing outside its model
  uint64_t meas_rejected_invalid = 0, meas_rejected_too_old = 0, meas_rejected_time_jump = 0;
  uint64_t meas_ignored_mode = 0, meas_dropped_overflow = 0, meas_numerical_failures = 0;
  uint64_t replays = 0, replay_steps = 0;
  uint64_t resets_divergence = 0, resets_gap = 0, resets_resync = 0;
  uint64_t resets_requested = 0;  // reset() calls (an operator's ~/reset)
  std::string last_message;
  int64_t last_message_t_ns = 0;

  uint64_t imu_rejected() const;
  uint64_t meas_rejected() const;
  uint64_t resets() const { return resets_divergence + resets_gap + resets_resync + resets_requested; }
};

class RelativeEkf {
 public:
  using OutputFn = std::function<void(const Estimate&)>;

  /// Throws std::invalid_argument if the options or the prior are invalid.
  RelativeEkf(const BaselinePrior& prior, const RelativeEkfOptions& options);

  /// Called for every estimate produced (IMU rate in the IMU modes), in time order.
  void set_output(OutputFn fn) { output_ = std::move(fn); }

  /// Any order of the two rigs; a sample is processed once both streams passed its stamp (or after
  /// merge_timeout_s if one IMU is silent). Bad samples are rejected and counted, never thrown.
  void add_imu(const ImuSample& s);
  /// A vision (or prior-substitute) measurement for a past image stamp.
  void add_measurement(const RelativePoseMeasurement& m);
  /// End of stream: process everything buffered.
  void flush();
  /// Re-initialises from the prior now (an operator's request), as a divergence reset does: the wing
  /// state restarts at T_mu with the prior's covariance (the IMU biases, which belong to the sensors,
  /// are kept), visual_prior forgets the measurement it held. Counted in Diagnostics::resets_requested;
  /// the next estimate carries status RESET.
  void reset(const std::string& why);

  Estimate latest() const { return latest_; }
  /// Estimate at a recent stamp, by the rule of common/stamped_history.hpp: the snapshot itself at
  /// its stamp, else the pose interpolated between the bracketing snapshots with the rest of the
  /// state and the covariance of the earlier one. Fixed: T_mu; visual_prior: the latest measurement
  /// at or before t, held. nullopt if t is outside the buffered history.
  std::optional<Estimate> estimate_at(int64_t t_ns) const;

  const Diagnostics& diagnostics() const { return diag_; }
  const RelativeEkfOptions& options() const { return opt_; }
  const BaselinePrior& prior() const { return prior_; }
  bool initialized() const { return initialized_; }
  const EkfState& state() const { return x_; }
  const ErrMat& covariance() const { return P_; }
  int64_t time_ns() const { return t_ns_; }

 private:
  /// Covariance matching of the prior (part of the filter's state: snapshots carry it, replays redo it).
  struct PriorMatch {
    Vec6 ms_u = Vec6::Zero();       // running mean of the squared innovation per principal direction
    Vec6 lambda = Vec6::Ones();     // matched variances (>= prior_lambda_ * covariance_scale)
    int64_t t_ns = -1;              // stamp of the last step
  };
  struct Snapshot {
    int64_t t_ns;
    ImuSample sample;     // the sample processed at t (replayed after a late measurement)
    double prior_r_scale; // a prior pseudo-measurement with R = Sigma_c * scale * this followed (0: none)
    double r_gyro, r_accel;  // per-sample IMU variances used (replays repeat them exactly)
    EkfState x;
    ErrMat P;
    PriorMatch prior_match;
  };

  bool check_imu(const ImuSample& s);
  void process_ready(bool flush_all);
  void process_sample(const ImuSample& s, bool emit);
  void initialize(int64_t t_ns, const ImuSample* s1, const ImuSample* s2);
  void reset_to_prior(int64_t t_ns, const std::string& why);
  void propagate_to(int64_t t_ns);
  void imu_update(const ImuSample& s, double r_gyro, double r_accel);
  bool bias_held(int64_t t_ns) const;  // full mode without vision for bias_hold_without_vision_s
  bool apply_prior(int64_t t_ns, double r_scale);
  bool apply_vision(const RelativePoseMeasurement& m);
  bool apply_measurement_at(const RelativePoseMeasurement& m);
  void apply_pending();
  void check_divergence(int64_t t_ns);
  bool validate_measurement(const RelativePoseMeasurement& m, std::string& why) const;
  void note(int64_t t_ns, const std::string& msg);
  Estimate make_estimate(int64_t t_ns, const EkfState& x, const ErrMat& P) const;
  Estimate prior_estimate(int64_t t_ns) const;
  Estimate measurement_estimate(const RelativePoseMeasurement& m) const;
  void emit(const Estimate& e);
  void replay_from(size_t i);

  BaselinePrior prior_;
  RelativeEkfOptions opt_;
  ProcessNoise noise_;
  double dt_imu_s_[2] = {0.0, 0.0};  // smoothed sample interval per rig: R = density^2 / dt
  OutputFn output_;

  bool initialized_ = false;
  EkfState x_;
  ErrMat P_ = ErrMat::Identity();
  int64_t t_ns_ = 0;                 // filter time
  int64_t last_prior_ns_ = 0;
  Mat6 prior_axes_ = Mat6::Identity();   // principal directions of Sigma_c (robust weighting)
  Vec6 prior_lambda_ = Vec6::Ones();
  PriorMatch prior_match_;
  std::optional<RelativePoseMeasurement> last_vision_;  // visual_prior: the measurement a failed pair holds
  bool bias_hold_active_ = false;  // last IMU update held the biases (for the diagnostics' transitions)
  int64_t last_vision_ns_ = INT64_MIN / 2, last_sample_ns_[2] = {INT64_MIN / 2, INT64_MIN / 2};
  bool silent_[2] = {false, false};
  bool reset_pending_output_ = false;
  double last_nis_ = 0.0, last_prior_nis_ = 0.0;
  int64_t prior_over_since_ns_ = -1;  // first prior update of a run above divergence_prior_nis
  int consecutive_nis_rejects_ = 0;

  // Input side.
  std::deque<ImuSample> imu_buffer_;      // accepted, not yet processed, sorted by stamp
  int64_t newest_[2] = {INT64_MIN, INT64_MIN};  // newest accepted stamp per rig
  int64_t jump_candidate_ns_ = 0;
  int jump_count_ = 0;
  std::deque<RelativePoseMeasurement> pending_meas_;  // stamps ahead of the filter time

  // History for late measurements and estimate_at (ring of fixed capacity, no allocation per step).
  // Not a StampedHistory: it keeps one snapshot per IMU sample, and the two IMUs' samples can share a
  // stamp (each is replayed on its own after a late measurement), so its stamps only do not decrease;
  // replays also rewrite the snapshots in place. Its lookups use the same bracket_stamp rule.
  std::vector<Snapshot> ring_;
  size_t ring_head_ = 0, ring_size_ = 0;
  const Snapshot& ring_at(size_t i) const { return ring_[(ring_head_ + i) % ring_.size()]; }
  Snapshot& ring_at(size_t i) { return ring_[(ring_head_ + i) % ring_.size()]; }
  void ring_push(const Snapshot& s);
  StampBracket ring_bracket(int64_t t_ns) const {
    return bracket_stamp(ring_size_, t_ns, kNoGapLimit, [this](size_t i) { return ring_at(i).t_ns; });
  }

  std::deque<RelativePoseMeasurement> applied_meas_;  // applied within the history (for replays)
  ImuSample last_imu_[2];
  bool have_last_imu_[2] = {false, false};
  bool replaying_ = false;
  std::deque<RelativePoseMeasurement> meas_history_;  // visual_prior: held measurements
  Estimate latest_;
  Diagnostics diag_;
};

}  // namespace flexstereo::filter
