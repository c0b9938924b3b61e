// Second-order terms of the wing model (QuadraticWingTerms): monomials, the conditional residual and
// its Jacobian. Identification is flexstereo::calib's; the filter's prior update is their user.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "flexstereo/common/baseline_prior.hpp"

namespace flexstereo {

namespace {
constexpr const char* kAxisNames[6] = {"roll", "pitch", "yaw", "x", "y", "z"};
}

int wing_axis_index(const std::string& name) {
  for (int i = 0; i < 6; ++i) {
    if (name == kAxisNames[i]) return i;
  }
  return -1;
}

const char* wing_axis_name(int axis) { return axis >= 0 && axis < 6 ? kAxisNames[axis] : "?"; }

std::vector<int> wing_axes_from_config(const ConfigNode& c, const std::string& key) {
  std::vector<int> out;
  for (const std::string& name : c.require<std::vector<std::string>>(key)) {
    const int a = wing_axis_index(name);
    if (a < 0) throw c.error(key, "'" + name + "' is not an axis (roll, pitch, yaw, x, y, z)");
    out.push_back(a);
  }
  return out;
}

std::vector<std::string> wing_axis_names(const std::vector<int>& axes) {
  std::vector<std::string> out;
  for (int a : axes) out.emplace_back(wing_axis_name(a));
  return out;
}

std::string join_wing_axes(const std::vector<int>& axes, const char* separator) {
  std::string out;
  for (size_t i = 0; i < axes.size(); ++i) out += (i ? separator : "") + std::string(wing_axis_name(axes[i]));
  return out;
}

void validate_wing_term_axes(const std::vector<int>& axes, const std::vector<int>& regressors, const std::string& where) {
  auto valid_axes = [&](const std::vector<int>& v, const char* what) {
    for (size_t i = 0; i < v.size(); ++i) {
      if (v[i] < 0 || v[i] > 5) throw ConfigError(where + ": quadratic " + what + " must be axes 0..5");
      if (std::count(v.begin(), v.end(), v[i]) > 1) throw ConfigError(where + ": quadratic " + what + " repeat an axis");
    }
  };
  valid_axes(axes, "axes");
  valid_axes(regressors, "regressors");
  if (regressors.empty()) throw ConfigError(where + ": quadratic terms need at least one regressor");
  for (int a : axes) {
    if (std::count(regressors.begin(), regressors.end(), a)) {
      throw ConfigError(where + ": quadratic axis " + wing_axis_name(a) + " is also a regressor");
    }
  }
}

int QuadraticWingTerms::num_coeffs() const {
  const int n = static_cast<int>(regressors.size());
  return 1 + n + n * (n + 1) / 2;
}

Eigen::VectorXd QuadraticWingTerms::monomials(const Vec6& delta, Eigen::Matrix<double, Eigen::Dynamic, 6>* d_delta) const {
  const int n = static_cast<int>(regressors.size());
  Eigen::VectorXd u(n);
  for (int i = 0; i < n; ++i) u(i) = delta(regressors[i]) / scale[i];
  Eigen::VectorXd m(num_coeffs());
  if (d_delta) d_delta->setZero(num_coeffs(), 6);
  int c = 0;
  m(c++) = 1.0;
  for (int i = 0; i < n; ++i, ++c) {
    m(c) = u(i);
    if (d_delta) (*d_delta)(c, regressors[i]) = 1.0 / scale[i];
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j, ++c) {
      m(c) = u(i) * u(j);
      if (d_delta) {
        (*d_delta)(c, regressors[i]) += u(j) / scale[i];
        (*d_delta)(c, regressors[j]) += u(i) / scale[j];
      }
    }
  }
  return m;
}

Vec6 QuadraticWingTerms::residual(const Vec6& delta, Mat6* G) const {
  Vec6 h = delta;
  if (G) G->setIdentity();
  if (empty()) return h;
  Eigen::Matrix<double, Eigen::Dynamic, 6> dm;
  const Eigen::VectorXd m = monomials(delta, G ? &dm : nullptr);
  const int nc = num_coeffs();
  for (size_t k = 0; k < axes.size(); ++k) {
    const Eigen::Map<const Eigen::VectorXd> c(coeffs.data() + k * nc, nc);
    h(axes[k]) -= c.dot(m);
    if (G) G->row(axes[k]) -= c.transpose() * dm;
  }
  return h;
}

void QuadraticWingTerms::validate(const std::string& where) const {
  if (empty()) {
    if (!regressors.empty() || !coeffs.empty() || !residual_sigma.empty() || !scale.empty() || !residual_correlation.empty()) {
      throw ConfigError(where + ": quadratic terms without axes");
    }
    return;
  }
  validate_wing_term_axes(axes, regressors, where);
  if (scale.size() != regressors.size()) throw ConfigError(where + ": quadratic scale needs one value per regressor");
  if (residual_sigma.size() != axes.size()) throw ConfigError(where + ": quadratic residual_sigma needs one value per axis");
  if (coeffs.size() != axes.size() * num_coeffs()) {
    throw ConfigError(where + ": quadratic coeffs need " + std::to_string(num_coeffs()) + " values per axis");
  }
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!std::all_of(scale.begin(), scale.end(), positive) || !std::all_of(residual_sigma.begin(), residual_sigma.end(), positive)) {
    throw ConfigError(where + ": quadratic scale and residual_sigma must be finite and > 0");
  }
  if (!std::all_of(coeffs.begin(), coeffs.end(), [](double v) { return std::isfinite(v); })) {
    throw ConfigError(where + ": quadratic coeffs must be finite");
  }
  if (residual_correlation.empty()) return;
  if (residual_correlation.size() != 6 * axes.size()) {
    throw ConfigError(where + ": quadratic residual_correlation needs 6 values per axis");
  }
  for (size_t k = 0; k < axes.size(); ++k) {
    for (int j = 0; j < 6; ++j) {
      const double r = residual_correlation[6 * k + j];
      if (!(std::abs(r) <= 1.0)) throw ConfigError(where + ": quadratic residual_correlation must be in [-1, 1]");
      if (j == axes[k] && std::abs(r - 1.0) > 1e-9) throw ConfigError(where + ": quadratic residual_correlation must be 1 on its own axis");
      const auto other = std::find(axes.begin(), axes.end(), j);
      if (other != axes.end() && std::abs(residual_correlation[6 * (other - axes.begin()) + axes[k]] - r) > 1e-9) {
        throw ConfigError(where + ": quadratic residual_correlation must be symmetric between modelled axes");
      }
    }
  }
}

std::string BaselinePrior::describe() const {
  std::ostringstream os;
  os << "model of " << to_string(frames) << ": Gaussian, " << (correlated() ? "correlated axes" : "diagonal (the paper's)");
  if (!quadratic.empty()) {
    os << "; second-order terms " << join_wing_axes(quadratic.axes, ", ") << " given "
       << join_wing_axes(quadratic.regressors, ", ") << " (residual sigma";
    for (size_t k = 0; k < quadratic.axes.size(); ++k) {
      const bool rot = quadratic.axes[k] < 3;
      os << (k ? ", " : " ") << std::setprecision(3) << quadratic.residual_sigma[k] * (rot ? 180.0 / M_PI : 1e3)
         << (rot ? " deg" : " mm");
    }
    os << ")";
  }
  return os.str();
}

Mat6 BaselinePrior::conditional_covariance() const {
  const QuadraticWingTerms& q = quadratic;
  Vec6 sd = sigma;  // standard deviations of h's axes
  for (size_t k = 0; k < q.axes.size(); ++k) sd(q.axes[k]) = q.residual_sigma[k];
  Mat6 C = correlation;
  for (size_t k = 0; k < q.axes.size(); ++k) {
    const int a = q.axes[k];
    for (int j = 0; j < 6; ++j) {
      const double r = q.residual_correlation.empty() ? (j == a ? 1.0 : 0.0) : q.residual_correlation[6 * k + j];
      C(a, j) = C(j, a) = r;
    }
  }
  return sd.asDiagonal() * C * sd.asDiagonal();
}

}  // namespace flexstereo
