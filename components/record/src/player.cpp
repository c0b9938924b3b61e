#include "flexstereo/record/player.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flexstereo::record {

std::optional<OfferedQos> parse_offered_qos(const std::string& yaml) {
  try {
    const YAML::Node n = YAML::Load(yaml);
    if (!n.IsSequence() || n.size() == 0) return std::nullopt;
    OfferedQos q{true, true, 1};
    for (const auto& p : n) {
      // rmw enums: reliability 1 reliable, 2 best effort; durability 1 transient local, 2 volatile
      // (0 = system default, which is reliable / volatile in every rmw).
      const int rel = p["reliability"] ? p["reliability"].as<int>() : 0;
      const int dur = p["durability"] ? p["durability"].as<int>() : 0;
      q.reliable = q.reliable && rel != 2;
      q.transient_local = q.transient_local && dur == 1;
      if (p["depth"]) q.depth = std::max(q.depth, p["depth"].as<uint32_t>());
    }
    return q;
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

namespace {
uint64_t offset_ns(uint64_t base, double s) {
  // Integer arithmetic on the base: a double cannot hold epoch nanoseconds exactly.
  if (!(s * 1e9 < double(UINT64_MAX - base))) return UINT64_MAX;  // infinity / beyond any recording
  return base + uint64_t(s * 1e9);
}
}  // namespace

Playback::Playback(const std::string& path, PlaybackOptions options) : reader_(path), o_(std::move(options)) {
  if (!(o_.rate >= 0.0) || !std::isfinite(o_.rate)) throw std::invalid_argument("playback rate must be >= 0");
  if (!(o_.start_s >= 0.0) || !(o_.end_s >= o_.start_s))
    throw std::invalid_argument("playback range needs 0 <= start_s <= end_s");
  std::set<std::string> unknown = o_.topics;
  for (const auto& [id, ch] : reader_.channels()) {
    PlaybackChannel pc;
    pc.channel = &ch;
    const auto s = reader_.schemas().find(ch.schema_id);
    if (s != reader_.schemas().end()) pc.ros_type = s->second.name;
    const auto q = ch.metadata.find("offered_qos_profiles");
    if (q != ch.metadata.end()) pc.qos = parse_offered_qos(q->second);
    pc.selected = (o_.topics.empty() || o_.topics.count(ch.topic)) && ch.message_encoding == "cdr";
    unknown.erase(ch.topic);
    if (pc.selected) selected_.insert(id);
    channels_.push_back(pc);
  }
  if (!unknown.empty()) throw std::invalid_argument(path + " has no channel '" + *unknown.begin() + "'");
  chunks_ = reader_.chunks();
  std::stable_sort(chunks_.begin(), chunks_.end(),
                   [](const ChunkInfo& a, const ChunkInfo& b) { return a.message_start_time < b.message_start_time; });
  t_begin_ = chunks_.empty() ? 0 : chunks_.front().message_start_time;
  range_lo_ = offset_ns(t_begin_, o_.start_s);
  range_hi_ = offset_ns(t_begin_, o_.end_s);
}

bool Playback::in_range(const Message& m) const {
  return selected_.count(m.channel_id) && m.log_time >= range_lo_ && m.log_time <= range_hi_;
}

void Playback::restart() {
  // The next loop starts one mean message interval after the last message of this one.
  const uint64_t span = last_played_ - loop_origin_;
  const double gap = played_this_loop_ > 1 ? double(span) / double(played_this_loop_ - 1) : 0.0;
  if (o_.rate > 0.0) loop_offset_ns_ += int64_t((double(span) + gap) / o_.rate);
  next_chunk_ = 0;
  played_this_loop_ = 0;
  ++loop_;
}

bool Playback::next(PlaybackItem& out) {
  for (;;) {
    // Decode chunks until the earliest pending message cannot be preceded by one in an unread chunk.
    while (error_.empty() && next_chunk_ < chunks_.size() &&
           (heap_.empty() || chunks_[next_chunk_].message_start_time <= heap_.top().item.message.log_time)) {
      const ChunkInfo& c = chunks_[next_chunk_++];
      if (c.message_end_time < range_lo_ || c.message_start_time > range_hi_) continue;
      try {
        for (auto& m : reader_.chunk_messages(c)) {
          if (!in_range(m)) continue;
          Pending p{PlaybackItem{&reader_.channels().at(m.channel_id), std::move(m), 0, loop_}, order_++};
          heap_.push(std::move(p));
        }
      } catch (const std::out_of_range&) {
        error_ = "mcap: " + reader_.path() + ": chunk at offset " + std::to_string(c.offset) +
                 ": message on a channel that was never declared";
      } catch (const std::runtime_error& e) {
        error_ = e.what();
      }
    }
    if (!heap_.empty()) {
      // Move out of the top (keys are plain integers, so the heap stays ordered for pop).
      out = std::move(const_cast<Pending&>(heap_.top()).item);
      heap_.pop();
      const uint64_t t = out.message.log_time;
      if (played_this_loop_++ == 0) loop_origin_ = t;
      last_played_ = t;
      out.loop = loop_;
      out.due_ns = o_.rate > 0.0 ? loop_offset_ns_ + int64_t(double(t - loop_origin_) / o_.rate) : 0;
      return true;
    }
    if (!error_.empty()) throw std::runtime_error(error_);
    if (o_.loop && played_this_loop_ > 0) {
      restart();
      continue;
    }
    return false;
  }
}

}  // namespace flexstereo::record
