#include "flexstereo/calib/wing_model.hpp"

#include <Eigen/QR>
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
  if (c.has("quadratic")) {
    const ConfigNode q = c.child("quadratic");
    if (q.has("axes")) o.quadratic_axes = wing_axes_from_config(q, "axes");
    if (q.has("regressors")) o.quadratic_regressors = wing_axes_from_config(q, "regressors");
    o.min_quadratic_residual_fraction = q.get_in_range("min_residual_fraction", o.min_quadratic_residual_fraction, 0.0, 1.0);
    o.quadratic_max_information_share =
        q.get_in_range("max_information_share", o.quadratic_max_information_share, 0.0, 1.0);
  }
  if (!o.quadratic_axes.empty()) validate_wing_term_axes(o.quadratic_axes, o.quadratic_regressors, c.source());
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
     << " correlation_shrinkage=" << correlation_shrinkage << " quadratic.axes=[" << join_wing_axes(quadratic_axes, ",")
     << "] quadratic.regressors=[" << join_wing_axes(quadratic_regressors, ",") << "] quadratic.min_residual_fraction=" << min_quadratic_residual_fraction
     << " quadratic.max_information_share=" << quadratic_max_information_share;
  return os.str();
}

namespace {
// Sample covariance of 6-vectors (n - 1 in the denominator).
template <class Rows>
Mat6 sample_covariance(const Rows& rows, size_t n) {
  Vec6 mean = Vec6::Zero();
  for (size_t i = 0; i < n; ++i) mean += rows(i);
  mean /= static_cast<double>(n);
  Mat6 sq = Mat6::Zero();
  for (size_t i = 0; i < n; ++i) sq += (rows(i) - mean) * (rows(i) - mean).transpose();
  return sq / static_cast<double>(n - 1);
}

// Correlation (i, j) of a sample covariance as the prior keeps it: shrunk towards the identity so a
// near-deterministic relation (|rho| -> 1) stays positive definite, and 0 where either axis does not
// move (its inflated sigma at the floor).
double kept_correlation(const Mat6& cov, int i, int j, const Vec6& floors, const CalibOptions& o) {
  if (i == j) return 1.0;
  const double si = std::sqrt(cov(i, i)), sj = std::sqrt(cov(j, j)), inflate = std::sqrt(o.variance_inflation);
  const bool moving = si * inflate >= floors(i) * (1 - 1e-12) && sj * inflate >= floors(j) * (1 - 1e-12);
  return moving && si > 0 && sj > 0 ? (1.0 - o.correlation_shrinkage) * cov(i, j) / (si * sj) : 0.0;
}
}  // namespace

double gaussian_conditional_sigma(const Mat6& S, int axis, const std::vector<int>& given) {
  Eigen::MatrixXd S_gg(given.size(), given.size());
  Eigen::VectorXd S_ag(given.size());
  for (size_t i = 0; i < given.size(); ++i) {
    S_ag(i) = S(axis, given[i]);
    for (size_t j = 0; j < given.size(); ++j) S_gg(i, j) = S(given[i], given[j]);
  }
  return std::sqrt(std::max(0.0, S(axis, axis) - S_ag.dot(S_gg.ldlt().solve(S_ag))));
}

QuadraticWingTerms identify_quadratic_terms(const std::vector<Vec6>& deviations, const CalibOptions& o,
                                            const Mat6& prior_covariance, const Vec6& min_spread) {
  QuadraticWingTerms t;
  if (o.quadratic_axes.empty()) return t;
  t.axes = o.quadratic_axes;
  t.regressors = o.quadratic_regressors;
  const size_t n = deviations.size();
  for (int r : t.regressors) {
    double mean = 0.0, sq = 0.0;
    for (const Vec6& d : deviations) mean += d(r);
    mean /= static_cast<double>(n);
    for (const Vec6& d : deviations) sq += (d(r) - mean) * (d(r) - mean);
    const double spread = n > 1 ? std::sqrt(sq / static_cast<double>(n - 1)) : 0.0;
    if (!(spread > min_spread(r))) return {};  // a regressor that does not move explains nothing
    t.scale.push_back(spread);
  }
  const int nc = t.num_coeffs();
  // Ten samples per coefficient at least; a calibration flight has thousands.
  if (n < static_cast<size_t>(10 * nc)) return {};
  Eigen::MatrixXd X(n, nc);
  Eigen::MatrixXd Y(n, t.axes.size());
  for (size_t i = 0; i < n; ++i) {
    X.row(i) = t.monomials(deviations[i]).transpose();
    for (size_t k = 0; k < t.axes.size(); ++k) Y(i, k) = deviations[i](t.axes[k]);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  const Eigen::MatrixXd C = qr.solve(Y);
  const Eigen::MatrixXd res = Y - X * C;
  std::vector<int> kept;
  for (size_t k = 0; k < t.axes.size(); ++k) {
    const int a = t.axes[k];
    const double var = res.col(k).squaredNorm() / static_cast<double>(n - nc);
    const double s = std::max(std::sqrt(var * o.variance_inflation),
                              o.min_quadratic_residual_fraction * std::sqrt(prior_covariance(a, a)));
    // A term is kept only where the curve is at least as tight as the Gaussian's line given the same
    // regressors (within the share): a floored residual can be looser.
    const double share = std::pow(s / gaussian_conditional_sigma(prior_covariance, a, t.regressors), 2);
    if (!(share <= o.quadratic_max_information_share)) continue;
    kept.push_back(a);
    for (int j = 0; j < nc; ++j) t.coeffs.push_back(C(j, k));
    t.residual_sigma.push_back(s);
  }
  if (kept.empty()) return {};
  t.axes = kept;
  // The residuals' correlations with h's axes (the deviation, the terms subtracted), kept as the
  // Gaussian's are.
  std::vector<Vec6> h;
  h.reserve(n);
  for (const Vec6& d : deviations) h.push_back(t.residual(d));
  const Mat6 cov = sample_covariance([&h](size_t i) { return h[i]; }, n);
  for (int a : t.axes) {
    for (int j = 0; j < 6; ++j) {
      t.residual_correlation.push_back(j == a ? 1.0 : (o.correlated ? kept_correlation(cov, a, j, min_spread, o) : 0.0));
    }
  }
  return t;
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
  std::vector<Vec6> deviations;
  deviations.reserve(samples.size());
  for (const Pose& T : samples) deviations.push_back(pose_error(prior.T_mu, T));
  const Mat6 cov = sample_covariance([&deviations](size_t i) { return deviations[i]; }, deviations.size());
  Vec6 floors;
  floors << Vec3::Constant(o.min_sigma_rot_rad), Vec3::Constant(o.min_sigma_pos_m);
  for (int i = 0; i < 6; ++i) prior.sigma(i) = std::max(std::sqrt(cov(i, i) * o.variance_inflation), floors(i));
  if (o.correlated) {
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) prior.correlation(i, j) = kept_correlation(cov, i, j, floors, o);
    }
  }
  prior.variance_inflation = o.variance_inflation;
  prior.num_samples = static_cast<int>(samples.size());
  prior.quadratic = identify_quadratic_terms(deviations, o, prior.covariance(), floors);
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
  const QuadraticWingTerms& q = prior.quadratic;
  for (size_t k = 0; k < q.axes.size(); ++k) {
    const int a = q.axes[k];
    const double unit = a < 3 ? kDeg : 1e3;
    const double lin = gaussian_conditional_sigma(prior.covariance(), a, q.regressors);
    os << "second order: sigma " << wing_axis_name(a) << " given " << join_wing_axes(q.regressors, " ") << " "
       << q.residual_sigma[k] * unit << " (Gaussian alone " << lin * unit << ") " << (a < 3 ? "deg" : "mm") << "\n";
  }
  return os.str();
}

}  // namespace flexstereo::calib
