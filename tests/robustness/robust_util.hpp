#pragma once
// Shared by the robustness tests: a scratch folder with a prior and a sensor.yaml, a listener
// participant on a domain of its own, and components launched in a child `flexstereo launch` that is
// stopped with SIGTERM after `seconds` (exit code and output kept).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "dds_participant.hpp"

namespace flexstereo::robust {

inline const std::string kBin = FLEXSTEREO_BIN;
inline const std::string kSrc = FLEXSTEREO_SOURCE_DIR;

/// A folder with prior.yaml (at rest: T_mu = identity rotation, 3 m along -y) and sensor.yaml.
inline std::string scratch(const std::string& name, BaselinePrior* prior_out = nullptr) {
  const std::string dir = ::testing::TempDir() + "flexstereo_" + name + "_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  BaselinePrior prior;
  prior.T_mu = Pose(Quat::Identity(), Vec3(0.0, -3.0, 0.0134));
  prior.sigma << 0.033, 1.2e-4, 2.3e-4, 3e-4, 3e-3, 0.05;
  prior.save(dir + "/prior.yaml");
  StereoRig::paper_default().save(dir + "/sensor.yaml");
  if (prior_out) *prior_out = prior;
  return dir;
}

/// A participant like a ground station's on `domain` (the launched children join it via ROS_DOMAIN_ID).
inline std::shared_ptr<core::Participant> participant_on(int domain, const std::string& name) {
  test::export_domain(domain);
  return test::test_participant(domain, name);
}

/// `flexstereo launch FILE`, SIGTERM after `seconds`; join() before reading rc/out.
struct Launched {
  int rc = -1;
  std::string out;
  std::thread thread;
  Launched(const std::string& file, int seconds) {
    thread = std::thread([this, file, seconds] {
      const std::string log = file + ".log";
      rc = std::system(("timeout --preserve-status -s TERM " + std::to_string(seconds) + " " + kBin + " launch " + file +
                        " >" + log + " 2>&1").c_str());
      std::ifstream f(log);
      out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    });
  }
  void join() { thread.join(); }
};

/// Every DiagnosticStatus received, by node name.
struct DiagLog {
  std::mutex m;
  std::vector<msg::DiagnosticStatus> all;
  std::unique_ptr<core::Subscription<msg::DiagnosticArray>> sub;
  explicit DiagLog(core::Context& ctx) {
    sub = ctx.create_subscription<msg::DiagnosticArray>(
        "/diagnostics", "state", [this](const msg::DiagnosticArray& a, const core::MessageInfo&) {
          std::lock_guard<std::mutex> lock(m);
          for (const auto& s : a.status()) all.push_back(s);
        });
  }
  /// Messages of `node` at `level`, one per line.
  std::string messages(const std::string& node, int level) {
    std::lock_guard<std::mutex> lock(m);
    std::string text;
    for (const auto& s : all)
      if (s.name() == node && s.level() == level) text += s.message() + "\n";
    return text;
  }
  /// The latest value of `key` published by `node` (0 if never).
  uint64_t counter(const std::string& node, const std::string& key) {
    std::lock_guard<std::mutex> lock(m);
    for (auto it = all.rbegin(); it != all.rend(); ++it) {
      if (it->name() != node) continue;
      for (const auto& kv : it->values())
        if (kv.key() == key) return std::stoull(kv.value());
    }
    return 0;
  }
};

}  // namespace flexstereo::robust
