#include "flexstereo/record/cli.hpp"

#include <yaml-cpp/yaml.h>

#include <iostream>
#include <memory>

#include "flexstereo/record/mcap.hpp"

namespace flexstereo::record {
namespace {

/// One line about rosbag2's serialized metadata (what `ros2 bag info` would show first).
std::string rosbag2_summary(const std::string& yaml) {
  try {
    const YAML::Node n = YAML::Load(yaml)["rosbag2_bagfile_information"];
    if (!n) return "no rosbag2_bagfile_information";
    return "rosbag2 metadata version " + n["version"].as<std::string>() + ", storage " +
           n["storage_identifier"].as<std::string>() + ", " + n["message_count"].as<std::string>() + " messages on " +
           std::to_string(n["topics_with_message_count"].size()) + " topics, " +
           std::to_string(n["duration"]["nanoseconds"].as<uint64_t>() * 1e-9) + " s from " +
           n["starting_time"]["nanoseconds_since_epoch"].as<std::string>() + " ns" +
           (n["ros_distro"] ? ", ros_distro " + n["ros_distro"].as<std::string>() : "");
  } catch (const YAML::Exception& e) {
    return std::string("unreadable YAML: ") + e.what();
  }
}

}  // namespace

void add_mcap_command(CLI::App& app) {
  auto* mcap = app.add_subcommand("mcap", "Inspect and replay MCAP recordings");
  mcap->require_subcommand(1);
  auto* info = mcap->add_subcommand("info", "Summarise an MCAP file (also one cut short by power loss)");
  auto file = std::make_shared<std::string>();
  auto full_metadata = std::make_shared<bool>(false);
  info->add_option("file", *file, "MCAP file")->required()->check(CLI::ExistingFile);
  info->add_flag("--metadata", *full_metadata, "print every Metadata record in full (rosbag2's metadata.yaml)");
  info->callback([file, full_metadata] {
    Reader r(*file);
    for (const auto& w : r.warnings()) std::cerr << "warning: " << w << "\n";
    std::map<uint16_t, uint64_t> counts;
    uint64_t t0 = 0, t1 = 0, n = 0;
    // Counted, not trusted from the summary: every chunk is read (one at a time), so CRCs get checked.
    r.for_each([&](const MessageView& v) {
      ++counts[v.message.channel_id];
      t0 = n == 0 ? v.message.log_time : std::min(t0, v.message.log_time);
      t1 = std::max(t1, v.message.log_time);
      ++n;
    });
    std::cout << *file << ": profile '" << r.profile() << "', "
              << (r.has_summary() ? "complete" : r.truncated() ? "cut short (recovered complete chunks)"
                                                                : "summary missing (data section complete)")
              << ", " << r.chunks().size() << " chunks, " << n << " messages";
    if (n > 0) std::cout << ", " << double(t1 - t0) * 1e-9 << " s";
    std::cout << "\n";
    for (const auto& [id, ch] : r.channels()) {
      const auto s = r.schemas().find(ch.schema_id);
      std::cout << "  " << ch.topic << "  " << (s == r.schemas().end() ? "-" : s->second.name) << "  ["
                << ch.message_encoding << "]  " << counts[id] << " msgs\n";
    }
    for (const auto& ix : r.metadata_indexes()) {
      const Metadata m = r.read_metadata(ix);
      std::cout << "metadata '" << m.name << "':";
      for (const auto& [k, v] : m.metadata) {
        if (*full_metadata) std::cout << "\n  " << k << ":\n" << v;
        else if (m.name == "rosbag2" && k == "serialized_metadata") std::cout << " " << k << " (" << rosbag2_summary(v) << ")";
        else std::cout << " " << k << "=" << (v.size() <= 60 ? v : v.substr(0, 57) + "...");
      }
      std::cout << "\n";
    }
  });
}

}  // namespace flexstereo::record
