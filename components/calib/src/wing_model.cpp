#include "flexstereo/calib/wing_model.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace flexstereo::calib {

CalibOptions CalibOptions::from_config(const ConfigNode& c) {
  CalibOptions o;
  o.variance_inflation = c.get_in_range("variance_inflation", o.variance_inflation, 1.0, 100.0);
  o.min_sigma_rot_rad = c.get_in_range("min_sigma_rot_rad", o.min_sigma_rot_rad, 1e-12, 0.1);
  o.min_sigma_pos_m = c.get_in_range("min_sigma_pos_m", o.min_sigma_pos_m, 1e-12, 0.1);
  o.skip_initial_s = c.get_in_range("skip_initial_s", o.skip_initial_s, 0.0, 1e6);
  o.min_samples = c.get_int_in_range("min_samples", o.min_samples, 2, 100000000);
  o.correlated = c.get<bool>("correlated", o.correlated);
  o.correlation_shrinkage = c.get_in_range("correlation_shrinkage", o.correlation_shrinkage, 1e-6, 1.0);
  return o;
}

CalibOptions CalibOptions::load(const std::string& path) {
  const ConfigNode c = ConfigNode::load_file(path);
  CalibOptions o = from_config(c);
  c.check_all_used();
  return o;
}

std::string CalibOptions::to_string() const {
  std::ostringstream os;
  os << "calib: variance_inflation=" << variance_inflation << " min_sigma_rot_rad=" << min_sigma_rot_rad
     << " min_sigma_pos_m=" << min_sigma_pos_m << " skip_initial_s=" << skip_initial_s
     << " min_samples=" << min_samples << " correlated=" << correlated
     << " correlation_shrinkage=" << correlation_shrinkage;
  return os.str();
}

BaselinePrior identify_prior(const std::vector<Pose>& samples, const CalibOptions& o) {
  if (static_cast<int>(samples.size()) < o.min_samples) {
    throw std::invalid_argument("identify_prior: " + std::to_string(samples.size()) +
                                " pose samples, need at least " + std::to_string(o.min_samples));
  }
  if (!(o.variance_inflation >= 1.0 && std::isfinite(o.variance_inflation))) {
    throw std::invalid_argument("identify_prior: variance_inflation must be finite and >= 1");
  }
  std::vector<Quat> qs;
  qs.reserve(samples.size());
  Vec3 p_sum = Vec3::Zero();
  for (size_t i = 0; i < samples.size(); ++i) {
    const Pose& T = samples[i];
    if (!T.p.allFinite() || !T.q.coeffs().allFinite() || std::abs(T.q.norm() - 1.0) > 1e-3) {
      throw std::invalid_argument("identify_prior: sample " + std::to_string(i) + " is not a finite unit pose");
    }
    qs.push_back(T.q);
    p_sum += T.p;
  }
  BaselinePrior prior;
  prior.T_mu = Pose(mean_quaternion(qs), p_sum / static_cast<double>(samples.size()));
  // Sample variance of delta_T around its own mean (the rotation part is ~0 mean by construction).
  Vec6 mean = Vec6::Zero();
  Mat6 sq = Mat6::Zero();
  for (const Pose& T : samples) mean += pose_error(prior.T_mu, T);
  mean /= static_cast<double>(samples.size());
  for (const Pose& T : samples) {
    const Vec6 d = pose_error(prior.T_mu, T) - mean;
    sq += d * d.transpose();
  }
  const Mat6 cov = sq / static_cast<double>(samples.size() - 1);
  for (int i = 0; i < 6; ++i) {
    const double floor = i < 3 ? o.min_sigma_rot_rad : o.min_sigma_pos_m;
    prior.sigma(i) = std::max(std::sqrt(cov(i, i) * o.variance_inflation), floor);
  }
  if (o.correlated) {
    // Correlations of the data; an axis at its floor (no motion) stays uncorrelated. Shrunk towards
    // identity so a near-deterministic relation (|rho| -> 1) stays positive definite.
    const double keep = 1.0 - o.correlation_shrinkage;
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) {
        const double si = std::sqrt(cov(i, i)), sj = std::sqrt(cov(j, j));
        const bool moving = si * std::sqrt(o.variance_inflation) >= prior.sigma(i) * (1 - 1e-12) &&
                            sj * std::sqrt(o.variance_inflation) >= prior.sigma(j) * (1 - 1e-12);
        prior.correlation(i, j) = i == j ? 1.0 : (moving && si > 0 && sj > 0 ? keep * cov(i, j) / (si * sj) : 0.0);
      }
    }
  }
  prior.variance_inflation = o.variance_inflation;
  prior.num_samples = static_cast<int>(samples.size());
  prior.validate("identify_prior");
  return prior;
}

BaselinePrior identify_prior(const std::vector<Pose>& samples, double variance_inflation) {
  CalibOptions o;
  o.variance_inflation = variance_inflation;
  return identify_prior(samples, o);
}

std::string format_prior_table(const BaselinePrior& prior) {
  constexpr double kDeg = 180.0 / M_PI;
  const Vec3 rpy = rpy_from_quat(prior.T_mu.q) * kDeg;
  const Vec6 s_data = prior.sigma / std::sqrt(prior.variance_inflation);
  std::ostringstream os;
  os << std::setprecision(4);
  auto row = [&os](const char* name, double x, double y, double z, const char* unit) {
    os << std::left << std::setw(22) << name << std::right << std::setw(12) << x << std::setw(12) << y
       << std::setw(12) << z << "  " << unit << "\n";
  };
  os << std::left << std::setw(22) << "" << std::right << std::setw(12) << "x" << std::setw(12) << "y"
     << std::setw(12) << "z" << "\n";
  row("mean rpy", rpy.x(), rpy.y(), rpy.z(), "deg");
  row("sigma dtheta (data)", s_data(0) * kDeg, s_data(1) * kDeg, s_data(2) * kDeg, "deg");
  row("sigma dtheta (prior)", prior.sigma(0) * kDeg, prior.sigma(1) * kDeg, prior.sigma(2) * kDeg, "deg");
  row("mean p", prior.T_mu.p.x() * 1e3, prior.T_mu.p.y() * 1e3, prior.T_mu.p.z() * 1e3, "mm");
  row("sigma dp (data)", s_data(3) * 1e3, s_data(4) * 1e3, s_data(5) * 1e3, "mm");
  row("sigma dp (prior)", prior.sigma(3) * 1e3, prior.sigma(4) * 1e3, prior.sigma(5) * 1e3, "mm");
  os << "model of " << to_string(prior.frames) << ", samples " << prior.num_samples << ", variance inflation "
     << prior.variance_inflation << "\n";
  return os.str();
}

}  // namespace flexstereo::calib
