#include "flexstereo/record/cli.hpp"

#include <iostream>
#include <memory>

#include "flexstereo/record/mcap.hpp"

namespace flexstereo::record {

void add_mcap_command(CLI::App& app) {
  auto* mcap = app.add_subcommand("mcap", "Inspect and replay MCAP recordings");
  mcap->require_subcommand(1);
  auto* info = mcap->add_subcommand("info", "Summarise an MCAP file (also one cut short by power loss)");
  auto file = std::make_shared<std::string>();
  info->add_option("file", *file, "MCAP file")->required()->check(CLI::ExistingFile);
  info->callback([file] {
    Reader r(*file);
    std::map<uint16_t, uint64_t> counts;
    uint64_t t0 = 0, t1 = 0, n = 0;
    for (const auto& m : r.read_messages()) {  // counted, not trusted from the summary: CRCs get checked
      ++counts[m.channel_id];
      t0 = n == 0 ? m.log_time : std::min(t0, m.log_time);
      t1 = std::max(t1, m.log_time);
      ++n;
    }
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
  });
}

}  // namespace flexstereo::record
