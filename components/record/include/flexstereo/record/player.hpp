#pragma once
// Replay schedule of an MCAP recording (no DDS here; the mcap_player component publishes it): messages of
// the selected channels in log-time order, limited to a time range, with the wall-clock offset at which
// each is due at a rate factor, optionally looping. Chunks are decoded one at a time as the merge needs
// them, so a corrupt chunk stops the replay only after every message before it was handed out, and a
// recording cut short plays up to its last complete chunk (Reader's recovery).
#include <cstdint>
#include <limits>
#include <optional>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "flexstereo/record/mcap.hpp"
#include "flexstereo/record/ros2.hpp"

namespace flexstereo::record {

struct PlaybackOptions {
  std::set<std::string> topics;  ///< recorded topics to play; empty = every channel
  double start_s = 0.0;          ///< skip messages earlier than recording start + start_s
  double end_s = std::numeric_limits<double>::infinity();  ///< ... and later than recording start + end_s
  double rate = 1.0;             ///< speed factor; 0 = no pacing (every message due at once)
  bool loop = false;             ///< start over after the last message (forever)
};

/// A recorded channel as the player sees it.
struct PlaybackChannel {
  const Channel* channel = nullptr;
  std::string ros_type;            ///< schema name, e.g. sensor_msgs/msg/Imu ("" if the channel has none)
  std::optional<OfferedQos> qos;   ///< from offered_qos_profiles; nullopt when missing/unreadable
  bool selected = false;           ///< in PlaybackOptions::topics (or no whitelist) and cdr-encoded
};

struct PlaybackItem {
  const Channel* channel = nullptr;
  Message message;
  int64_t due_ns = 0;  ///< wall-clock offset from the start of playback at which it is due
  uint32_t loop = 0;   ///< how many times playback wrapped around before this message
};

/// rosbag2's offered_qos_profiles YAML -> the QoS to offer when replaying: reliable / transient local only
/// if every recorded profile was (rosbag2's own rule, so late and best-effort readers still match).
std::optional<OfferedQos> parse_offered_qos(const std::string& yaml);

class Playback {
 public:
  /// Opens `path` (throws std::runtime_error naming it on bad input) and validates the options.
  Playback(const std::string& path, PlaybackOptions options);
  Playback(const Playback&) = delete;  // channels point into reader_
  Playback& operator=(const Playback&) = delete;
  const Reader& reader() const { return reader_; }
  const std::vector<PlaybackChannel>& channels() const { return channels_; }
  /// The next message due, false at the end. Throws std::runtime_error (file and chunk offset named) at a
  /// corrupt chunk, after every message of the chunks before it.
  bool next(PlaybackItem& out);
  /// Log time of the first message of the recording (ns), the origin of start_s / end_s.
  uint64_t recording_start_ns() const { return t_begin_; }

 private:
  void restart();
  bool in_range(const Message& m) const;

  struct Pending {
    PlaybackItem item;
    uint64_t order;  // file order, so equal log times keep it (as Reader::read_messages)
  };
  struct Later {
    bool operator()(const Pending& a, const Pending& b) const {
      return a.item.message.log_time != b.item.message.log_time ? a.item.message.log_time > b.item.message.log_time
                                                                : a.order > b.order;
    }
  };

  Reader reader_;
  PlaybackOptions o_;
  std::vector<PlaybackChannel> channels_;
  std::vector<ChunkInfo> chunks_;  // sorted by message_start_time
  std::size_t next_chunk_ = 0;
  std::priority_queue<Pending, std::vector<Pending>, Later> heap_;
  std::set<uint16_t> selected_;
  std::string error_;  // a corrupt chunk met: thrown once the messages before it are out
  uint64_t order_ = 0;
  uint64_t t_begin_ = 0, range_lo_ = 0, range_hi_ = 0;
  uint64_t loop_origin_ = 0, last_played_ = 0, played_this_loop_ = 0;
  int64_t loop_offset_ns_ = 0;
  uint32_t loop_ = 0;
};

}  // namespace flexstereo::record
