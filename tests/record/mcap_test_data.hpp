#pragma once
// Shared by the record tests: a deterministic multi-topic recording and the messages it holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

#include "flexstereo/record/ros2.hpp"

namespace flexstereo::record::test {

inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("flexstereo_record_" + std::to_string(::getpid()) + "_" + name + ".mcap")).string();
}

inline std::vector<uint8_t> slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}
/// The first `n` bytes of `b` to file `p` (a cut recording).
inline void dump(const std::string& p, const std::vector<uint8_t>& b, std::size_t n) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(n));
}
inline void dump(const std::string& p, const std::vector<uint8_t>& b) { dump(p, b, b.size()); }

/// Every field of every message equal, in order (publish_time only with `publish_time`: messages built
/// by hand leave it 0 where the writer stamps it).
inline void expect_same(const std::vector<Message>& got, const std::vector<Message>& want, bool publish_time = true) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].channel_id, want[i].channel_id) << i;
    ASSERT_EQ(got[i].log_time, want[i].log_time) << i;
    if (publish_time) {
      ASSERT_EQ(got[i].publish_time, want[i].publish_time) << i;
    }
    ASSERT_EQ(got[i].sequence, want[i].sequence) << i;
    ASSERT_EQ(got[i].data, want[i].data) << i;
  }
}

struct Written {
  std::vector<std::pair<std::string, std::string>> topics;  // (ROS topic, ROS type), channel id = index+1
  std::vector<Message> messages;                            // in write order
  std::vector<Message> sorted() const {
    auto s = messages;
    std::stable_sort(s.begin(), s.end(), [](auto& a, auto& b) { return a.log_time < b.log_time; });
    return s;
  }
};

/// `n` messages round-robin on four topics (two share a type), random sizes 4..2000 bytes starting with a
/// CDR little-endian encapsulation header. With shuffle_times some log times go backwards.
inline Written write_sample(const std::string& path, WriterOptions opt, int n, bool shuffle_times) {
  Written w;
  w.topics = {{"/flexstereo/imu1", "sensor_msgs/msg/Imu"},
              {"/flexstereo/imu2", "sensor_msgs/msg/Imu"},
              {"/flexstereo/image", "sensor_msgs/msg/Image"},
              {"/flexstereo/clock", "builtin_interfaces/msg/Time"}};
  Ros2Writer rec(path, opt);
  for (const auto& [topic, type] : w.topics) rec.add_topic(topic, type, {topic != "/flexstereo/image", false, 10});
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> size(0, 1996), byte(0, 255), jitter(0, 3);
  std::vector<uint32_t> seq(w.topics.size(), 0);
  for (int i = 0; i < n; ++i) {
    Message m;
    m.channel_id = uint16_t(1 + i % w.topics.size());
    m.log_time = 1'000'000'000ull + uint64_t(i) * 1000 + (shuffle_times && jitter(rng) == 0 ? 2500 : 0);
    m.publish_time = m.log_time;
    m.sequence = seq[m.channel_id - 1]++;
    m.data = std::vector<uint8_t>{0x00, 0x01, 0x00, 0x00};  // CDR_LE encapsulation, options 0
    for (int k = size(rng); k > 0; --k) m.data.push_back(uint8_t(byte(rng)));
    rec.write(m.channel_id, m.log_time, m.data.data(), m.data.size());
    w.messages.push_back(std::move(m));
  }
  rec.close();
  return w;
}

}  // namespace flexstereo::record::test
