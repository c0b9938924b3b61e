// summarize_evaluations: mean and spread of several held-out evaluations, with the floors they must meet.
#include "flexstereo/eval/summary.hpp"

#include "flexstereo/common/measurements.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "flexstereo/eval/evaluate.hpp"
#include "paper.hpp"

namespace flexstereo::eval {
namespace {

// The product's floors over held-out flights with the paper's 100 Hz IMUs (docs/evaluation.md).
constexpr double kFloorFullRollDeg = 0.05, kFloorFullZMm = 10.0, kFloorFullDzFraction = 0.015,
                 kFloorFullIncomplete = 0.09;

struct Metric {
  const char* key;
  const char* title;
  double scale;  // from metrics.json's unit to the table's
  std::function<double(const nlohmann::json& run, const nlohmann::json& config)> get;
};

double number(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : NAN; }

double at(const nlohmann::json& j, const char* key, int index = -1) {
  if (!j.is_object() || !j.contains(key)) return NAN;
  const nlohmann::json& v = j.at(key);
  if (index < 0) return number(v);
  return v.is_array() && int(v.size()) > index ? number(v.at(size_t(index))) : NAN;
}

const std::vector<Metric>& metrics() {
  static const std::vector<Metric> m = {
      {"roll_rmse_deg", "roll RMSE [deg]", 1.0, [](const auto&, const auto& c) { return at(c, "rmse_rot_deg", 0); }},
      {"z_rmse_mm", "z RMSE [mm]", 1.0, [](const auto&, const auto& c) { return at(c, "rmse_pos_mm", 2); }},
      {"nrmse_median", "NRMSE median", 1.0, [](const auto&, const auto& c) { return at(c, "nrmse_median"); }},
      {"nees_mean", "NEES mean (6 dof)", 1.0, [](const auto&, const auto& c) { return at(c, "nees_mean"); }},
      {"dz_fraction", "Δz mean [% of scene depth]", 100.0,
       [](const auto& run, const auto& c) {
         return c.contains("depth") ? at(c.at("depth"), "dz_mean_m") / at(run, "scene_depth_mean_m") : NAN;
       }},
      {"incomplete_mean", "Δ# mean [%]", 100.0,
       [](const auto&, const auto& c) { return c.contains("depth") ? at(c.at("depth"), "incomplete_mean") : NAN; }},
      {"coverage_mean", "coverage [%]", 100.0,
       [](const auto&, const auto& c) { return c.contains("depth") ? at(c.at("depth"), "coverage_mean") : NAN; }},
      {"coverage_near", "coverage, nearest band [%]", 100.0,
       [](const auto&, const auto& c) { return c.contains("depth") ? at(c.at("depth"), "coverage_band_mean", 0) : NAN; }},
  };
  return m;
}

/// The metric named `key` of one configuration of a run, in the table's unit (NaN if absent or unknown).
double metric_value(const std::string& key, const nlohmann::json& run, const nlohmann::json& config) {
  for (const Metric& m : metrics())
    if (key == m.key) return m.get(run, config) * m.scale;
  return NAN;
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

struct Spread {
  double mean = NAN, min = NAN, max = NAN;
  size_t n = 0;
};

Spread spread(const std::vector<double>& v) {
  Spread s;
  double sum = 0;
  s.min = std::numeric_limits<double>::infinity();
  s.max = -s.min;
  for (const double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x;
    s.min = std::min(s.min, x);
    s.max = std::max(s.max, x);
    ++s.n;
  }
  if (!s.n) return Spread{};
  s.mean = sum / double(s.n);
  return s;
}

std::string fmt(double x) {
  if (!std::isfinite(x)) return "–";
  char b[32];
  std::snprintf(b, sizeof b, std::abs(x) >= 100 ? "%.0f" : "%.3g", x);
  return b;
}

nlohmann::json load(const std::string& dir) {
  const std::string path = dir + "/metrics.json";
  std::ifstream f(path);
  if (!f) throw std::runtime_error("eval --summarize: cannot read " + path);
  try {
    nlohmann::json j = nlohmann::json::parse(f);
    if (!j.contains("configs") || !j.at("configs").is_object()) throw std::runtime_error("no 'configs' object");
    return j;
  } catch (const std::exception& e) {
    throw std::runtime_error("eval --summarize: " + path + " is not an evaluation's metrics.json: " + e.what());
  }
}

void write(Summary& out, const std::string& out_dir, const std::string& stem) {
  std::filesystem::create_directories(out_dir);
  out.markdown_path = out_dir + "/" + stem + ".md";
  out.json_path = out_dir + "/" + stem + ".json";
  std::ofstream mf(out.markdown_path), jf(out.json_path);
  if (!mf || !jf) throw std::runtime_error("eval: cannot write " + out.markdown_path + " / .json");
  mf << out.markdown;
  jf << out.json.dump(2) << "\n";
}

}  // namespace

Summary compare_evaluations(const std::vector<std::pair<std::string, std::string>>& runs, const std::string& out_dir) {
  if (runs.empty()) throw std::runtime_error("eval --compare: name at least one NAME=DIR");
  Summary out;
  out.json = nlohmann::json::object();
  std::ostringstream md;
  md << "# flexstereo: scenarios\n\nEach row is one flight scored from the recording of the path that flies. "
        "Full's metrics, then the fixed baseline's for scale.\n\n"
     << "| scenario | full roll RMSE [deg] | full z RMSE [mm] | full NEES | full Δz [% of scene] | full Δ# [%] | "
        "full coverage [%] | nearest band [%] | depth maps published | fixed roll [deg] | fixed z [mm] |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, dir] : runs) {
    const nlohmann::json run = load(dir);
    const nlohmann::json& configs = run.at("configs");
    const nlohmann::json none = nlohmann::json::object();
    const nlohmann::json& full = configs.contains("full") ? configs.at("full") : none;
    const nlohmann::json& fixed = configs.contains("fixed") ? configs.at("fixed") : none;
    auto get = [&](const char* key, const nlohmann::json& c) { return metric_value(key, run, c); };
    const double published = run.contains("flown") ? at(run.at("flown"), "depth_maps") / at(run.at("flown"), "pairs") : NAN;
    nlohmann::json row = {{"dir", dir}};
    for (const char* k : {"roll_rmse_deg", "z_rmse_mm", "nees_mean", "dz_fraction", "incomplete_mean", "coverage_mean", "coverage_near"})
      row["full"][k] = number_or_null(get(k, full));
    for (const char* k : {"roll_rmse_deg", "z_rmse_mm"}) row["fixed"][k] = number_or_null(get(k, fixed));
    row["depth_maps_published_fraction"] = number_or_null(published);
    out.json[name] = row;
    md << "| [" << name << "](" << dir << "/report.md) | " << fmt(get("roll_rmse_deg", full)) << " | "
       << fmt(get("z_rmse_mm", full)) << " | " << fmt(get("nees_mean", full)) << " | " << fmt(get("dz_fraction", full))
       << " | " << fmt(get("incomplete_mean", full)) << " | " << fmt(get("coverage_mean", full)) << " | "
       << fmt(get("coverage_near", full)) << " | " << (std::isfinite(published) ? fmt(100 * published) + " %" : "–")
       << " | " << fmt(get("roll_rmse_deg", fixed)) << " | " << fmt(get("z_rmse_mm", fixed)) << " |\n";
  }
  out.markdown = md.str();
  write(out, out_dir, "scenarios");
  return out;
}

Summary summarize_evaluations(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw std::runtime_error("eval --summarize: name at least one evaluation directory");
  std::vector<nlohmann::json> runs;
  for (const std::string& d : dirs) runs.push_back(load(d));
  Summary out;
  out.json = {{"runs", dirs}, {"configs", nlohmann::json::object()}};
  std::ostringstream table;
  table << "| configuration |";
  for (const Metric& m : metrics()) table << " " << m.title << " |";
  table << "\n|---|";
  for (size_t i = 0; i < metrics().size(); ++i) table << "---|";
  table << "\n";
  std::map<std::string, Spread> full;
  for (const std::string& c : all_configs()) {
    bool any = false;
    std::ostringstream row;
    row << "| " << c << " |";
    for (const Metric& m : metrics()) {
      std::vector<double> v;
      for (const nlohmann::json& run : runs) {
        const auto& configs = run.at("configs");
        v.push_back(configs.contains(c) ? m.get(run, configs.at(c)) * m.scale : NAN);
      }
      const Spread s = spread(v);
      any = any || s.n > 0;
      if (s.n) {
        out.json["configs"][c][m.key] = {{"mean", s.mean}, {"min", s.min}, {"max", s.max}, {"flights", s.n}};
      }
      row << " " << fmt(s.mean) << (s.n > 1 ? " (" + fmt(s.min) + "–" + fmt(s.max) + ")" : "") << " |";
      if (c == "full") full[m.key] = s;
    }
    if (any) table << row.str() << "\n";
  }

  std::ostringstream md;
  md << "# flexstereo: " << runs.size() << " held-out flight" << (runs.size() == 1 ? "" : "s") << "\n\n"
     << "## What to read first\n\n";
  struct Floor {
    const char* text;
    double value, floor, paper;
    const char* unit;
  };
  const Floor floors[] = {
      {"full roll RMSE", full["roll_rmse_deg"].mean, kFloorFullRollDeg, paper::kImuPrior.rot_deg[0], "°"},
      {"full z RMSE", full["z_rmse_mm"].mean, kFloorFullZMm, paper::kImuPrior.pos_mm[2], " mm"},
      {"full Δz mean", full["dz_fraction"].mean, 100 * kFloorFullDzFraction,
       100 * paper::kDepthFull.dz_mean_m / paper::kSceneDepthM, " % of scene depth"},
      {"full Δ# mean", full["incomplete_mean"].mean, 100 * kFloorFullIncomplete, 100 * paper::kDepthFull.incomplete_mean, " %"},
  };
  md << "| headline (mean over the flights) | flexstereo | floor | paper | |\n|---|---|---|---|---|\n";
  nlohmann::json fj = nlohmann::json::object();
  for (const Floor& f : floors) {
    const bool available = std::isfinite(f.value), pass = available && f.value <= f.floor;
    md << "| " << f.text << " | " << fmt(f.value) << f.unit << " | ≤ " << fmt(f.floor) << f.unit << " | " << fmt(f.paper)
       << f.unit << " | " << (available ? (pass ? "**pass**" : "**FAIL**") : "not evaluated") << " |\n";
    fj[f.text] = {{"value", available ? nlohmann::json(f.value) : nlohmann::json(nullptr)}, {"floor", f.floor}, {"pass", pass}};
  }
  out.json["floors"] = fj;
  // Vision's share of pairs that contributed information (accepted, not a prior substitute).
  std::vector<double> contributing;
  for (const nlohmann::json& run : runs) {
    if (!run.contains("flown") || !run.at("flown").contains("vision_status")) continue;
    const nlohmann::json& fl = run.at("flown");
    const double n = at(fl, "vision_measurements");
    const nlohmann::json& st = fl.at("vision_status");
    const char* accepted = to_string(VisionStatus::kAccepted);
    if (n > 0) contributing.push_back(100.0 * (st.contains(accepted) ? st.at(accepted).get<double>() : 0.0) / n);
  }
  if (!contributing.empty()) {
    const Spread c = spread(contributing);
    md << "\nVision contributed (accepted, not a prior substitute) on **" << fmt(c.mean) << " %** of the pairs"
       << (c.n > 1 ? " (" + fmt(c.min) + "–" + fmt(c.max) + ")" : "") << "; goal ≥ 95 %.\n";
    out.json["vision_contributing_percent"] = {{"mean", c.mean}, {"min", c.min}, {"max", c.max}, {"flights", c.n}};
  }
  md << "\nThe paper's roll is its IMU + prior figure (its table gives no per-axis full row); its depth figures are at "
     << paper::kSceneDepthM << " m.\n\n"
     << "## Every configuration: mean (min–max over the flights)\n\n" << table.str() << "\nFlights:\n\n";
  for (const std::string& d : dirs) md << "- [" << d << "](" << d << "/report.md)\n";
  out.markdown = md.str();
  write(out, out_dir, "summary");
  return out;
}

Summary sweep_evaluations(const std::vector<std::pair<double, std::string>>& runs, const std::string& out_dir) {
  if (runs.empty()) throw std::runtime_error("eval --sweep: name at least one MULTIPLE=DIR");
  // multiple -> configuration -> metric key -> one value per flight
  std::map<double, std::map<std::string, std::map<std::string, std::vector<double>>>> v;
  std::map<double, size_t> flights;
  const char* keys[] = {"roll_rmse_deg", "z_rmse_mm", "nrmse_median", "nees_mean"};
  for (const auto& [m, dir] : runs) {
    if (!(m > 0)) throw std::runtime_error("eval --sweep: the noise multiple of " + dir + " must be > 0");
    const nlohmann::json run = load(dir);
    ++flights[m];
    for (const auto& [c, cj] : run.at("configs").items()) {
      for (const char* k : keys) v[m][c][k].push_back(metric_value(k, run, cj));
      for (int i = 0; i < 3; ++i) {
        v[m][c]["rot" + std::to_string(i)].push_back(at(cj, "rmse_rot_deg", i));
        v[m][c]["pos" + std::to_string(i)].push_back(at(cj, "rmse_pos_mm", i));
      }
    }
  }
  Summary out;
  out.json = {{"noise_sweep", nlohmann::json::array()}};
  std::ostringstream table;
  table << "| noise variance × | flights | configuration | roll RMSE [deg] | z RMSE [mm] | NRMSE median | NEES mean |\n"
           "|---|---|---|---|---|---|---|\n";
  auto cell = [](const Spread& s) { return fmt(s.mean) + (s.n > 1 ? " (" + fmt(s.min) + "–" + fmt(s.max) + ")" : ""); };
  // The mean over the flights of one metric of one configuration at one multiple (NaN if absent).
  auto mean_at = [&](double m, const std::string& c, const std::string& k) {
    const auto mi = v.find(m);
    if (mi == v.end() || !mi->second.count(c) || !mi->second.at(c).count(k)) return double(NAN);
    return spread(mi->second.at(c).at(k)).mean;
  };
  for (const auto& [m, configs] : v) {
    nlohmann::json point = {{"multiplier", m}, {"flights", flights[m]}, {"configs", nlohmann::json::object()}};
    for (const std::string& c : all_configs()) {
      if (!configs.count(c)) continue;
      const auto& mv = configs.at(c);
      auto mean_of = [&](const std::string& k) { return mv.count(k) ? spread(mv.at(k)) : Spread{}; };
      nlohmann::json cj;
      for (const char* axis : {"rot", "pos"}) {
        nlohmann::json a = nlohmann::json::array();
        for (int i = 0; i < 3; ++i) a.push_back(number_or_null(mean_of(axis + std::to_string(i)).mean));
        cj[std::string(axis) == "rot" ? "rmse_rot_deg" : "rmse_pos_mm"] = a;
      }
      for (const char* k : keys) {
        const Spread s = mean_of(k);
        cj[k] = number_or_null(s.mean);
        cj["spread"][k] = {{"min", number_or_null(s.min)}, {"max", number_or_null(s.max)}};
      }
      point["configs"][c] = cj;
      table << "| " << fmt(m) << " | " << flights[m] << " | " << c << " | " << cell(mean_of("roll_rmse_deg")) << " | "
            << cell(mean_of("z_rmse_mm")) << " | " << cell(mean_of("nrmse_median")) << " | " << cell(mean_of("nees_mean"))
            << " |\n";
    }
    out.json["noise_sweep"].push_back(point);
  }

  // What the sweep must show (docs/evaluation.md): full below fixed at every multiple; x8 within 2x of x1.
  std::ostringstream md;
  md << "# flexstereo: IMU-noise sweep (paper Fig. \"noise\")\n\nThe IMUs' white noise and bias walk scaled so "
        "their variances are the given multiple of the ADIS16448's, the filter told the same; each flight "
        "scored from the recording of the path that flies.\n\n## What to read first\n\n| check | result |\n|---|---|\n";
  nlohmann::json checks = nlohmann::json::object();
  bool beats = true, any = false;
  std::string worst;
  for (const auto& [m, configs] : v) {
    if (!configs.count("full") || !configs.count("fixed")) continue;
    any = true;
    const double fr = mean_at(m, "full", "roll_rmse_deg"), fz = mean_at(m, "full", "z_rmse_mm");
    const double xr = mean_at(m, "fixed", "roll_rmse_deg"), xz = mean_at(m, "fixed", "z_rmse_mm");
    if (!(fr < xr && fz < xz)) {
      beats = false;
      worst += " ×" + fmt(m);
    }
  }
  md << "| full below fixed on roll and z at every multiple | "
     << (!any ? std::string("not evaluated") : beats ? std::string("**pass**") : "**FAIL** at" + worst) << " |\n";
  checks["full_beats_fixed_everywhere"] = any ? nlohmann::json(beats) : nlohmann::json(nullptr);
  const double rr = mean_at(8.0, "full", "roll_rmse_deg") / mean_at(1.0, "full", "roll_rmse_deg");
  const double rz = mean_at(8.0, "full", "z_rmse_mm") / mean_at(1.0, "full", "z_rmse_mm");
  if (v.count(1.0) && v.count(8.0) && v.at(1.0).count("full") && v.at(8.0).count("full")) {
    const bool pass = rr <= 2.0 && rz <= 2.0;
    md << "| full at ×8 within 2× of ×1 | roll " << fmt(rr) << "×, z " << fmt(rz) << "×: "
       << (pass ? "**pass**" : "**FAIL**") << " |\n";
    checks["full_x8_over_x1"] = {{"roll", rr}, {"z", rz}, {"pass", pass}};
  }
  out.json["checks"] = checks;
  md << "\n## Every configuration: mean (min–max over the flights)\n\n" << table.str()
     << "\n![noise sweep](plots/noise_sweep.png)\n\nFlights:\n\n";
  for (const auto& [m, dir] : runs) md << "- ×" << fmt(m) << ": [" << dir << "](" << dir << "/report.md)\n";
  out.markdown = md.str();
  write(out, out_dir, "noise_sweep");
  std::ofstream mj(out_dir + "/metrics.json");  // the plot script's input
  if (!(mj << nlohmann::json{{"noise_sweep", out.json.at("noise_sweep")}}.dump(2) << "\n"))
    throw std::runtime_error("eval --sweep: cannot write " + out_dir + "/metrics.json");
  return out;
}

}  // namespace flexstereo::eval
