// run_offline_evaluation: simulate (optional) -> prior -> vision per frame -> EKF per mode -> metrics.
#include "flexstereo/eval/runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/filter/run.hpp"
#include "flexstereo/sim/run.hpp"
#include "flexstereo/vision/vision.hpp"
#include <spdlog/spdlog.h>

#include "flexstereo/common/data_dir.hpp"

namespace flexstereo::eval {
namespace fs = std::filesystem;

std::string default_params_file(const std::string& stage) {
  return find_data("bringup/params/" + stage + ".yaml");
}

std::string scenario_file(const std::string& s) {
  if (fs::exists(s)) return s;
  try {
    return find_data("bringup/scenarios/" + s + ".yaml");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("eval: scenario '" + s + "' is neither a file nor a name in bringup/scenarios/: " + e.what());
  }
}

namespace {

std::string params_or_default(const std::string& given, const std::string& stage) {
  const std::string p = given.empty() ? default_params_file(stage) : given;
  if (!given.empty() && !fs::exists(given)) throw std::runtime_error("eval: parameter file not found: " + given);
  spdlog::info("eval: {} parameters: {}", stage, p);
  return p;
}

std::vector<StampedPose> to_series(const std::vector<filter::Estimate>& est) {
  std::vector<StampedPose> out;
  out.reserve(est.size());
  for (const filter::Estimate& e : est) {
    if (!out.empty() && e.t_ns <= out.back().t_ns) {
      if (e.t_ns == out.back().t_ns) out.back().T = e.T_i1_i2;  // same stamp: keep the newest
      continue;
    }
    out.push_back({e.t_ns, e.T_i1_i2});
  }
  return out;
}

/// The evaluated flight's simulator options: sim.yaml, the scenario overlays, the duration and seed given.
sim::SimOptions simulated_flight_options(const RunnerOptions& ro) {
  sim::SimOptions so = sim::SimOptions::load(params_or_default(ro.sim_params, "sim"));
  for (const std::string& s : ro.scenarios) so = so.overlay(scenario_file(s));
  if (ro.sim_duration_s > 0) so.duration_s = ro.sim_duration_s;
  if (ro.sim_seed >= 0) so.seed = static_cast<uint64_t>(ro.sim_seed);
  return so;
}

/// Vision once per frame, in time order: one stage sees the flight as the vision component does, so
/// its prior is matched to the day by the pairs before each one (DayMatchedPrior).
std::vector<RelativePoseMeasurement> run_vision(const dataset::Dataset& ds, const vision::VisionOptions& vo,
                                                const BaselinePrior& prior) {
  const size_t n = ds.frames().size();
  std::vector<RelativePoseMeasurement> out(n);
  int accepted = 0;
  vision::VisionRelativePose stage(vo, ds.rig(), prior);
  for (size_t i = 0; i < n; ++i) {
    const vision::VisionResult r = stage.process(ds.load_left(i), ds.load_right(i), ds.frames()[i].t_ns);
    out[i] = r.measurement;
    out[i].t_ns = ds.frames()[i].t_ns;
    accepted += r.status == VisionStatus::kAccepted;
    if ((i + 1) % std::max<size_t>(1, n / 20) == 0 || i + 1 == n) spdlog::info("eval: vision {}/{} frames", i + 1, n);
  }
  spdlog::info("eval: vision accepted {} of {} pairs (prior matched to the day: x{:.2g} at the end)", accepted, n,
               stage.day_prior().scale());
  return out;
}

std::map<std::string, std::vector<StampedPose>> run_filters(const dataset::Dataset& ds, const BaselinePrior& prior,
                                                            const std::vector<RelativePoseMeasurement>& meas,
                                                            const filter::RelativeEkfOptions& fo,
                                                            const std::vector<std::string>& configs) {
  std::map<std::string, std::vector<StampedPose>> est;
  const std::vector<ImuSample> imu = ds.imu_merged();
  for (const std::string& c : configs) {
    const filter::Mode mode = filter::mode_from_string(c);
    const bool uses_vision = mode == filter::Mode::kVisualPrior || mode == filter::Mode::kFull;
    // fixed: one estimate per input stamp; give it the frame stamps as measurements so the series
    // covers every image even without IMU input.
    filter::Diagnostics diag;
    const auto e = filter::run_filter_on(prior, imu, uses_vision || mode == filter::Mode::kFixed ? meas
                                                                                                   : std::vector<RelativePoseMeasurement>{},
                                         mode, fo, &diag);
    est[c] = to_series(e);
    spdlog::info("eval: filter {:<12} {} estimates, {} resets, {} vision applied", c, est[c].size(), diag.resets(),
                 diag.vision_applied);
    if (est[c].empty()) throw std::runtime_error("eval: filter mode '" + c + "' produced no estimate");
  }
  return est;
}

}  // namespace

EvalOptions load_eval_options(const std::string& path_in) {
  const std::string path = params_or_default(path_in, "eval");
  const ConfigNode c = ConfigNode::load_file(path);
  EvalOptions o = EvalOptions::from_config(c);
  c.check_all_used();
  return o;
}

PreparedFlight prepare_flight(const RunnerOptions& ro) {
  if (ro.out_dir.empty()) throw std::runtime_error("eval: --out DIR is required");
  for (const std::string& c : ro.configs) filter::mode_from_string(c);  // names checked before hours of work
  fs::create_directories(ro.out_dir);
  PreparedFlight f;

  // ---- Dataset: given or simulated. ----
  f.dataset_dir = ro.dataset_dir;
  if (f.dataset_dir.empty()) {
    const sim::SimOptions so = simulated_flight_options(ro);
    f.dataset_dir = ro.out_dir + "/dataset";
    if (fs::exists(f.dataset_dir + "/sensor.yaml")) {
      spdlog::info("eval: reusing the simulated dataset in {} (delete it to re-simulate)", f.dataset_dir);
    } else {
      spdlog::info("eval: simulating {:.0f} s into {}", so.duration_s, f.dataset_dir);
      sim::run_to_dataset(so, f.dataset_dir, ro.threads, [](int done, int total) {
        if (total > 0 && (done % std::max(1, total / 20) == 0 || done == total)) {
          spdlog::info("eval: rendering {}/{} frames", done, total);
        }
      });
    }
  }
  const dataset::Dataset ds = dataset::Dataset::open(f.dataset_dir);
  if (ds.gt_T_i1_i2().size() < 2) throw std::runtime_error("eval: dataset " + f.dataset_dir + " has no relative ground truth");
  if (ds.frames().empty()) throw std::runtime_error("eval: dataset " + f.dataset_dir + " has no stereo frames");

  // ---- Prior: given, or from a separate calm calibration flight (as a user calibrates on the ground
  // or on a calm day); the evaluated flight's ground truth never enters the estimate. ----
  if (!ro.prior_file.empty()) {
    f.prior_file = ro.prior_file;
    f.prior = BaselinePrior::load_for_rig(ro.prior_file, ds.rig());
    spdlog::info("eval: wing prior from {}", ro.prior_file);
  } else {
    sim::SimOptions co = sim::SimOptions::load(params_or_default(ro.sim_params, "sim"));
    co.seed = static_cast<uint64_t>(ro.calib_seed);
    co.duration_s = ro.calib_duration_s;
    co.camera.enabled = false;
    const std::string calib_dir = ro.out_dir + "/calibration_seed" + std::to_string(ro.calib_seed);
    if (!fs::exists(calib_dir + "/sensor.yaml")) sim::run_to_dataset(co, calib_dir, ro.threads);
    const dataset::Dataset calib_ds = dataset::Dataset::open(calib_dir);  // named: the range below refers into it
    std::vector<Pose> samples;
    for (const StampedPose& s : calib_ds.gt_T_i1_i2()) samples.push_back(s.T);
    const BaselinePrior identified =
        calib::identify_prior(samples, calib::CalibOptions::load(params_or_default(ro.calib_params, "calib")));
    f.prior_file = ro.out_dir + "/prior.yaml";
    identified.save(f.prior_file);
    f.prior = BaselinePrior::load_for_rig(f.prior_file, ds.rig());  // what the components will read
    spdlog::info("eval: wing prior from the calibration flight (seed {}, {:.0f} s): {}", ro.calib_seed,
                 ro.calib_duration_s, f.prior_file);
  }
  spdlog::info("eval: wing prior\n{}", calib::format_prior_table(f.prior));
  return f;
}

EvalResult run_offline_evaluation(const RunnerOptions& ro, const EvalOptions& eo) {
  const PreparedFlight flight = prepare_flight(ro);
  const std::string& data_dir = flight.dataset_dir;
  const BaselinePrior& prior = flight.prior;
  const dataset::Dataset ds = dataset::Dataset::open(data_dir);

  // ---- Vision once (shared by visual_prior and full); the prior substitute otherwise. ----
  // A rig with fewer than two IMUs cannot feed the IMU configurations; the report says which ran.
  std::vector<std::string> configs;
  for (const std::string& c : ro.configs) {
    if (filter::needs_two_imus(filter::mode_from_string(c)) && ds.rig().imus != RigImus::kTwo) {
      spdlog::warn("eval: {} needs two IMUs; this rig has {}: not run", c, static_cast<int>(ds.rig().imus));
      continue;
    }
    configs.push_back(c);
  }
  const auto needs = [&](const char* c) { return std::find(configs.begin(), configs.end(), c) != configs.end(); };
  const vision::VisionOptions vo = vision::VisionOptions::load(params_or_default(ro.vision_params, "vision"));
  std::vector<RelativePoseMeasurement> meas;
  if (needs("visual_prior") || needs("full")) {
    meas = run_vision(ds, vo, prior);
  } else {
    for (const dataset::FrameRecord& f : ds.frames()) {
      RelativePoseMeasurement m;
      m.t_ns = f.t_ns;
      m.T_i1_i2 = prior.T_mu;
      m.covariance = prior.covariance();
      meas.push_back(m);
    }
  }

  // ---- EKF per configuration. ----
  filter::RelativeEkfOptions fo = filter::RelativeEkfOptions::load(params_or_default(ro.filter_params, "filter"));
  for (const std::string& f : ro.filter_overlays) fo = fo.overlay(f);
  // imu_rate_hz stays as configured, as in the component: the EKF tracks the IMU period from the stamps.
  const auto est = run_filters(ds, prior, meas, fo, configs);

  EvalOptions with_model = eo;
  with_model.wing_model = prior.describe();
  EvalResult r = evaluate_estimates(ds, est, with_model, ro.out_dir);

  // ---- IMU-noise sweep: re-simulate IMU + ground truth only (no images), same seed and flight. ----
  if (ro.noise_sweep) {
    sim::SimOptions base = ro.dataset_dir.empty() ? simulated_flight_options(ro) : sim::SimOptions();
    if (!ro.dataset_dir.empty()) {
      if (ds.sim_config_text().empty()) throw std::runtime_error("eval: --noise-sweep needs DIR/sim_config.yaml in " + data_dir);
      base = sim::SimOptions::from_config(ConfigNode::from_node(YAML::Load(ds.sim_config_text()), data_dir + "/sim_config.yaml"));
    }
    const Vec6 sigma = r.true_sigma.cwiseMax(
        (Vec6() << Vec3::Constant(eo.min_true_sigma_rot_rad), Vec3::Constant(eo.min_true_sigma_pos_m)).finished());
    for (double m : ro.noise_multipliers) {
      // The paper's axis is multiples of the noise variances: densities scale with sqrt(m).
      const double k = std::sqrt(m);
      sim::SimOptions s = base;
      s.imu.noise_scale = base.imu.noise_scale * k;
      s.camera.enabled = false;
      const std::string dir = ro.out_dir + "/noise_sweep/x" + std::to_string(int(std::lround(m)));
      if (!fs::exists(dir + "/sensor.yaml")) sim::run_to_dataset(s, dir, ro.threads);
      const dataset::Dataset dm = dataset::Dataset::open(dir);
      filter::RelativeEkfOptions fm = fo;  // the filter is told the true (scaled) noise
      fm.scale_imu_noise(k);
      std::vector<std::string> cs;
      for (const std::string& c : ro.sweep_configs) if (needs(c.c_str())) cs.push_back(c);
      EvalResult::SweepPoint p;
      p.multiplier = m;
      for (const auto& [c, series] : run_filters(dm, prior, meas, fm, cs)) p.configs[c] = evaluate_pose(dm.gt_T_i1_i2(), series, sigma);
      for (const auto& [c, cm] : p.configs) spdlog::info("eval: noise x{} {} nrmse median {:.3f}", m, c, cm.nrmse_median);
      r.noise_sweep.push_back(p);
    }
    write_outputs(r, eo);
  }
  return r;
}

}  // namespace flexstereo::eval
