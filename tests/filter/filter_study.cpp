// filter_study: the relative EKF on simulated flights without rendering, for choosing parameters on
// tuning flights (seeds >= 100) and checking them on others. Prints per-axis RMSE, NEES and the bias
// error of each mode. Example:
//   filter_study --seed 101 --scenario bringup/scenarios/gusts_x2.yaml --vision-sigma-deg 0.05
#include <CLI/CLI.hpp>

#include <cstdio>
#include <sstream>

#include "sim_study.hpp"

using namespace flexstereo;
using namespace flexstereo::filter;

int main(int argc, char** argv) {
  CLI::App app{"Relative EKF on simulated flights (IMU + truth only; optional synthetic vision rotations)"};
  std::vector<long long> seeds{101};
  long long calib_seed = 7;
  double duration = 60.0, calib_duration = 120.0, vision_sigma_deg = 0.0, outliers = 0.0, skip_s = 5.0;
  std::vector<std::string> scenarios, modes{"fixed", "imu_prior", "full"};
  std::string filter_params, calib_params;
  std::vector<std::string> filter_overlays;
  bool tell_noise = true, correlated = false;
  app.add_option("--seed", seeds, "flight seeds (repeatable)");
  app.add_option("--calib-seed", calib_seed, "seed of the calm calibration flight the prior comes from");
  app.add_option("--duration", duration, "flight duration [s]");
  app.add_option("--calib-duration", calib_duration, "calibration flight duration [s]");
  app.add_option("--scenario", scenarios, "scenario overlays for the evaluated flight (not the calibration one)");
  app.add_option("--filter-params", filter_params, "filter.yaml (default: built-in defaults)");
  app.add_option("--filter-overlay", filter_overlays, "YAML files applied on top of --filter-params, in order");
  app.add_option("--modes", modes, "modes to run");
  app.add_option("--vision-sigma-deg", vision_sigma_deg, "synthetic vision rotation noise (0: none)");
  app.add_option("--vision-outliers", outliers, "fraction of synthetic vision outliers (3 deg)");
  app.add_option("--skip", skip_s, "seconds excluded at the start");
  app.add_flag("!--no-tell-noise", tell_noise, "do not give the filter the flight's IMU rate and noise");
  app.add_flag("--correlated-prior", correlated, "identify the prior with the axes' correlations");
  app.add_option("--calib-params", calib_params, "calib.yaml the prior is identified with (default: built-in defaults)");
  CLI11_PARSE(app, argc, argv);

  RelativeEkfOptions opt = filter_params.empty() ? RelativeEkfOptions{} : RelativeEkfOptions::load(filter_params);
  for (const auto& f : filter_overlays) opt = opt.overlay(f);
  sim::SimOptions calib_flight;
  calib_flight.seed = static_cast<uint64_t>(calib_seed);
  calib_flight.duration_s = calib_duration;
  const BaselinePrior prior = study::calibration_prior(calib_flight, correlated, calib_params);
  if (correlated) {
    std::ostringstream os;
    os << prior.correlation;
    std::printf("prior correlation [dtheta, dp]:\n%s\n", os.str().c_str());
  }
  for (long long seed : seeds) {
    sim::SimOptions so;
    for (const auto& s : scenarios) so = so.overlay(s);
    so.seed = static_cast<uint64_t>(seed);
    so.duration_s = duration;
    const study::Flight f = study::simulate(so);
    RelativeEkfOptions o = opt;
    if (tell_noise) {
      o.imu_rate_hz = so.imu.rate_hz;
      o.gyro_noise_density = so.imu.gyro_noise_density * so.imu.noise_scale;
      o.accel_noise_density = so.imu.accel_noise_density * so.imu.noise_scale;
    }
    const auto meas = study::synthetic_vision(f, prior, {vision_sigma_deg * M_PI / 180.0, 20.0, outliers, 1});
    std::printf("seed %lld (%zu IMU samples, %zu vision)\n", seed, f.imu.size(), meas.size());
    std::printf("  %-10s %9s %9s %9s %8s %8s %8s %7s %7s %9s %9s %6s  resets prior_dw vis_rej\n", "mode", "roll_deg",
                "pitch_deg", "yaw_deg", "x_mm", "y_mm", "z_mm", "NEES6", "NEES3", "bg_mrad/s", "ba_mm/s2", "NRMSE");
    for (const std::string& m : modes) {
      Diagnostics d;
      const auto est = run_filter_on(prior, f.imu, meas, mode_from_string(m), o, &d);
      const study::Result r = study::evaluate(f, est, skip_s);
      const double deg = 180.0 / M_PI;
      std::printf("  %-10s %9.4f %9.5f %9.5f %8.3f %8.3f %8.2f %7.2f %7.2f %9.4f %9.3f %6.3f  %6lu %8lu %7lu\n", m.c_str(),
                  r.rmse(0) * deg, r.rmse(1) * deg, r.rmse(2) * deg, r.rmse(3) * 1e3, r.rmse(4) * 1e3, r.rmse(5) * 1e3,
                  r.nees_mean, r.nees_rot_mean, r.bias_gyro_rmse * 1e3, r.bias_accel_rmse * 1e3, r.nrmse_median,
                  (unsigned long)d.resets(), (unsigned long)d.prior_downweighted, (unsigned long)d.vision_rejected_nis);
      std::printf("  %-10s %9.2f %9.2f %9.2f %8.2f %8.2f %8.2f   (per-axis NEES, 1 = consistent)\n", "", r.nees_axis(0),
                  r.nees_axis(1), r.nees_axis(2), r.nees_axis(3), r.nees_axis(4), r.nees_axis(5));
    }
  }
  return 0;
}
