#pragma once
// Pairs the frames of two free-running cameras (left = camera 1, right = camera 2) by capture stamp:
// exactly equal stamps, or approximately, the closest frames within a tolerance. No DDS here; the
// stereo_sync component (components/sync/component) feeds it the frames it receives.
//
// Rules (docs/sync.md):
// - A frame pairs with the queued frame of the other camera whose stamp is closest to its own, if that
//   one is within the tolerance (0 for exact). With a tolerance below half the frame period that
//   partner is unique, so a pair is emitted as soon as its second frame arrives (no added latency).
// - Pairs come out with increasing stamps. A frame not newer than the last pair of its camera can never
//   pair again: it is counted `late` and dropped. Frames older than a new pair are counted `unpaired`.
// - Each camera's queue holds at most `queue_size` frames; the oldest is dropped (unpaired) beyond that,
//   so a silent camera costs bounded memory and shows up in the other camera's `unpaired` count.
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <iterator>
#include <optional>
#include <string>
#include <utility>

#include "flexstereo/common/config.hpp"

namespace flexstereo::sync {

enum class SyncPolicy { kExact, kApproximate };
const char* to_string(SyncPolicy p);
/// "exact" | "approximate"; throws std::invalid_argument naming the value otherwise.
SyncPolicy sync_policy_from_string(const std::string& s);

struct SyncOptions {
  SyncPolicy policy = SyncPolicy::kApproximate;
  double tolerance_s = 1e-3;  // approximate: largest |t_left - t_right| of a pair
  int queue_size = 8;         // frames kept per camera while they wait for a partner

  /// Keys `policy`, `tolerance_s`, `queue_size` (bringup/params/sync.yaml); missing keys keep the defaults.
  static SyncOptions from_config(const ConfigNode& c);
  /// Throws std::invalid_argument on out-of-range values.
  void validate() const;
  /// The tolerance in ns that applies (0 for exact).
  int64_t tolerance_ns() const;
};

enum class Side { kLeft = 0, kRight = 1 };

struct SyncCounters {
  uint64_t pairs = 0;
  uint64_t unpaired[2] = {0, 0};  // frames dropped without a partner, per side
  uint64_t late[2] = {0, 0};      // frames arriving not newer than the last pair of their side
  int64_t max_skew_ns = 0;        // largest |t_left - t_right| among the pairs emitted
};

template <class T>
struct StampedFrame {
  int64_t t_ns = 0;
  T payload;
};

template <class T>
struct FramePair {
  StampedFrame<T> left, right;
};

template <class T>
class StereoPairer {
 public:
  explicit StereoPairer(const SyncOptions& o) : options_(o), tolerance_ns_(o.tolerance_ns()) { o.validate(); }

  /// Offers a frame of one camera; returns the pair it completes, if any.
  std::optional<FramePair<T>> add(Side side, int64_t t_ns, T payload) {
    const int s = static_cast<int>(side);
    const int o = 1 - s;
    if (last_pair_ns_[s] && t_ns <= *last_pair_ns_[s]) {
      ++counters_.late[s];
      return std::nullopt;
    }
    auto& mine = queue_[s];
    auto& other = queue_[o];
    // Closest frame of the other camera within the tolerance.
    auto best = other.end();
    int64_t best_skew = 0;
    for (auto it = other.begin(); it != other.end(); ++it) {
      const int64_t skew = std::llabs(it->t_ns - t_ns);
      if (skew <= tolerance_ns_ && (best == other.end() || skew < best_skew)) {
        best = it;
        best_skew = skew;
      }
    }
    if (best == other.end()) {
      insert_sorted(mine, StampedFrame<T>{t_ns, std::move(payload)});
      while (mine.size() > static_cast<size_t>(options_.queue_size)) {
        mine.pop_front();
        ++counters_.unpaired[s];
      }
      return std::nullopt;
    }
    StampedFrame<T> partner = std::move(*best);
    other.erase(best);
    FramePair<T> pair;
    StampedFrame<T> own{t_ns, std::move(payload)};
    if (side == Side::kLeft) {
      pair.left = std::move(own);
      pair.right = std::move(partner);
    } else {
      pair.left = std::move(partner);
      pair.right = std::move(own);
    }
    last_pair_ns_[0] = pair.left.t_ns;
    last_pair_ns_[1] = pair.right.t_ns;
    drop_older(0, pair.left.t_ns);
    drop_older(1, pair.right.t_ns);
    ++counters_.pairs;
    if (best_skew > counters_.max_skew_ns) counters_.max_skew_ns = best_skew;
    return pair;
  }

  const SyncCounters& counters() const { return counters_; }
  const SyncOptions& options() const { return options_; }
  size_t queued(Side side) const { return queue_[static_cast<int>(side)].size(); }

 private:
  static void insert_sorted(std::deque<StampedFrame<T>>& q, StampedFrame<T> f) {
    auto it = q.end();
    while (it != q.begin() && std::prev(it)->t_ns > f.t_ns) --it;
    q.insert(it, std::move(f));
  }
  void drop_older(int s, int64_t t_ns) {
    auto& q = queue_[s];
    while (!q.empty() && q.front().t_ns <= t_ns) {
      q.pop_front();
      ++counters_.unpaired[s];
    }
  }

  SyncOptions options_;
  int64_t tolerance_ns_;
  std::deque<StampedFrame<T>> queue_[2];
  std::optional<int64_t> last_pair_ns_[2];
  SyncCounters counters_;
};

}  // namespace flexstereo::sync
