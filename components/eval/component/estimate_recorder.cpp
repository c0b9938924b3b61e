// estimate_recorder: records BaselineEstimate topics (one per configuration) to pose CSVs in the
// dataset ground-truth format, for `flexstereo eval --estimates DIR`. Files are rewritten every
// `flush_period_s` and at shutdown, so a killed run still leaves what it had.
//   parameters: out_dir, topics: {config_name: topic, ...}
#include <filesystem>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::eval {
namespace {

class EstimateRecorder : public core::Component {
 public:
  explicit EstimateRecorder(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    out_dir_ = p.resolve_path(p.require<std::string>("out_dir"));
    std::filesystem::create_directories(out_dir_);
    const ConfigNode topics = p.child("topics");
    for (const std::string& config : topics.keys()) {
      const std::string topic = topics.require<std::string>(config);
      auto& series = series_[config];
      subs_.push_back(ctx.create_subscription<msg::BaselineEstimate>(
          topic, "state", [this, &series](const msg::BaselineEstimate& m, const core::MessageInfo&) {
            const int64_t t = msg::to_ns(m.header().stamp());
            if (!series.empty() && t <= series.back().t_ns) return;
            series.push_back({t, core::from_pose_msg(m.pose_i1_i2().pose())});
          }));
    }
    if (series_.empty()) throw p.error("topics", "name at least one estimate topic");
    const double period = p.get_in_range("flush_period_s", 5.0, 0.1, 3600.0);
    ctx.create_timer(std::chrono::nanoseconds(static_cast<int64_t>(period * 1e9)), [this] { flush(); });
  }
  ~EstimateRecorder() override {
    subs_.clear();
    flush();
  }

 private:
  void flush() {
    for (const auto& [config, series] : series_) {
      if (series.empty()) continue;
      const std::string path = out_dir_ + "/" + config + "_T_i1_i2.csv";
      dataset::write_pose_csv(path + ".tmp", series);
      std::filesystem::rename(path + ".tmp", path);  // readers never see a half-written file
    }
  }

  std::string out_dir_;
  std::map<std::string, std::vector<dataset::StampedPose>> series_;
  std::vector<std::unique_ptr<core::Subscription<msg::BaselineEstimate>>> subs_;
};

}  // namespace

void register_eval_components() {
  core::register_component<EstimateRecorder>("estimate_recorder", "records baseline estimates to pose CSVs for eval");
}

}  // namespace flexstereo::eval
