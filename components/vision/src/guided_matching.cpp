#include "flexstereo/vision/guided_matching.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace flexstereo::vision {
namespace {

// Keypoints of image 2 bucketed by their normalised coordinates.
class Grid {
 public:
  Grid(const std::vector<Eigen::Vector2d>& x, double cell) : cell_(cell) {
    lo_ = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
    Eigen::Vector2d hi = -lo_;
    for (const auto& p : x) {
      lo_ = lo_.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (x.empty()) lo_ = hi = Eigen::Vector2d::Zero();
    nx_ = static_cast<int>((hi.x() - lo_.x()) / cell_) + 1;
    ny_ = static_cast<int>((hi.y() - lo_.y()) / cell_) + 1;
    hi_ = lo_ + cell_ * Eigen::Vector2d(nx_, ny_);
    start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
    std::vector<int> cell_of(x.size());
    for (size_t j = 0; j < x.size(); ++j) {
      cell_of[j] = index(cell_x(x[j].x()), cell_y(x[j].y()));
      ++start_[cell_of[j] + 1];
    }
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(x.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (size_t j = 0; j < x.size(); ++j) items_[fill[cell_of[j]]++] = static_cast<int>(j);
  }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int cell_x(double x) const { return std::clamp(static_cast<int>(std::floor((x - lo_.x()) / cell_)), 0, nx_ - 1); }
  int cell_y(double y) const { return std::clamp(static_cast<int>(std::floor((y - lo_.y()) / cell_)), 0, ny_ - 1); }
  int index(int cx, int cy) const { return cy * nx_ + cx; }
  const Eigen::Vector2d& lo() const { return lo_; }
  const Eigen::Vector2d& hi() const { return hi_; }
  template <typename F>
  void for_each_in(int c, F&& f) const {
    for (int k = start_[c]; k < start_[c + 1]; ++k) f(items_[k]);
  }

 private:
  double cell_;
  Eigen::Vector2d lo_, hi_;
  int nx_ = 1, ny_ = 1;
  std::vector<int> start_, items_;
};

// Descriptor distances, inlined (the inner loop runs ~10^5 times per pair; cv::hal::normHamming measured
// slower here). On x86-64 the baseline ISA has no POPCNT, so __builtin_popcountll becomes a libgcc call:
// the matcher compiled for POPCNT is 3x faster and is chosen once, at run time, where the CPU has it.
__attribute__((always_inline)) inline int hamming_loop(const uchar* a, const uchar* b, int n) {
  int d = 0, k = 0;
  for (; k + 8 <= n; k += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + k, 8);
    std::memcpy(&y, b + k, 8);
    d += __builtin_popcountll(x ^ y);
  }
  for (; k < n; ++k) d += __builtin_popcount(static_cast<unsigned>(a[k] ^ b[k]));
  return d;
}

float l2_squared(const float* a, const float* b, int n) {
  float d = 0.0f;
  for (int k = 0; k < n; ++k) d += (a[k] - b[k]) * (a[k] - b[k]);
  return d;
}

// Parameter interval [s0, s1] of the line x0 + s d inside the box [lo, hi] (Liang-Barsky); false if none.
bool clip_line(const Eigen::Vector2d& x0, const Eigen::Vector2d& d, const Eigen::Vector2d& lo,
               const Eigen::Vector2d& hi, double& s0, double& s1) {
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d(a)) < 1e-12) {
      if (x0(a) < lo(a) || x0(a) > hi(a)) return false;
      continue;
    }
    double u0 = (lo(a) - x0(a)) / d(a), u1 = (hi(a) - x0(a)) / d(a);
    if (u0 > u1) std::swap(u0, u1);
    s0 = std::max(s0, u0);
    s1 = std::min(s1, u1);
  }
  return s0 <= s1;
}

// How far along the epipolar line, from the point at infinity x_inf towards finite depth (dir), lies the
// bearing whose parallax against the ray at infinity `a` is `max_parallax` (the points of the ray z a + b
// sweep the epipolar plane from a towards the baseline b). Infinite when that bearing is at or beyond the
// epipole, or leaves the front of camera 2.
double parallax_limit(const Vec3& a, const Vec3& b, const Eigen::Vector2d& x_inf, const Eigen::Vector2d& dir,
                      double max_parallax) {
  constexpr double kNone = std::numeric_limits<double>::max();
  if (!std::isfinite(max_parallax)) return kNone;
  const Vec3 a_hat = a.normalized();
  const Vec3 b_perp = b - b.dot(a_hat) * a_hat;
  if (b_perp.norm() < 1e-12) return kNone;
  if (max_parallax >= std::atan2(b_perp.norm(), b.dot(a_hat))) return kNone;  // beyond the epipole
  const Vec3 u = std::cos(max_parallax) * a_hat + std::sin(max_parallax) * b_perp.normalized();
  if (u.z() <= 1e-9) return kNone;
  return (u.head<2>() / u.z() - x_inf).dot(dir);
}

// The matcher, inlined into one copy per instruction set (the descriptor distance, run ~10^5 times per
// pair, is inlined with it: through a function pointer it was not).
__attribute__((always_inline)) inline std::vector<cv::DMatch> match_band(
    const cv::Mat& d1, const cv::Mat& d2, const Bearings& f1, const Bearings& f2, const CameraRelativePose& prior,
    const std::vector<double>& half_width_rad, int norm, const BandMatchOptions& o) {
  std::vector<cv::DMatch> out;
  if (f1.empty() || f2.empty()) return out;
  std::vector<Eigen::Vector2d> x2(f2.size());
  for (size_t j = 0; j < f2.size(); ++j) x2[j] = f2[j].head<2>() / std::max(f2[j].z(), 1e-9);
  const Grid grid(x2, o.cell_rad);
  const Mat3 E = essential(prior);
  const Mat3 Rt = prior.q_c1_c2.toRotationMatrix().transpose();
  const Vec3 b = -(Rt * prior.t_c1_c2);  // camera 1's centre in camera 2 (the epipole direction)
  const bool binary = norm == cv::NORM_HAMMING;
  auto distance = [&](int i, int j) -> float {
    if (binary) return static_cast<float>(hamming_loop(d1.ptr<uchar>(i), d2.ptr<uchar>(j), d1.cols));
    return std::sqrt(l2_squared(d1.ptr<float>(i), d2.ptr<float>(j), d1.cols));
  };

  constexpr float kInf = std::numeric_limits<float>::max();
  std::vector<float> best_of_j(f2.size(), kInf);
  std::vector<int> best_i_of_j(f2.size(), -1);
  struct Best { int j = -1; float d1 = kInf, d2 = kInf; };
  std::vector<Best> best(f1.size());

  for (size_t i = 0; i < f1.size(); ++i) {
    const Vec3 l = E.transpose() * f1[i];  // epipolar line in image 2: l . [x y 1] = 0
    const double ln = l.head<2>().norm();
    const Vec3 a = Rt * f1[i];             // point at infinity of keypoint i, in camera 2
    if (ln < 1e-12 || a.z() <= 1e-6) continue;
    const Eigen::Vector2d x_inf = a.head<2>() / a.z();
    Eigen::Vector2d dir(l.y() / ln, -l.x() / ln);  // along the line, towards finite depth
    const Vec3 near = 10.0 * a + b;                    // a point 10 baselines away
    if (near.z() > 1e-9 && (near.head<2>() / near.z() - x_inf).dot(dir) < 0.0) dir = -dir;
    // Angles vs normalised-plane distances: the plane stretches them by up to 1 + |x|^2.
    const double w = half_width_rad[i] * (1.0 + x_inf.squaredNorm());
    const double radius = w;
    double s0 = -w, s1 = std::numeric_limits<double>::max();
    if (!clip_line(x_inf, dir, grid.lo() - Eigen::Vector2d::Constant(radius),
                   grid.hi() + Eigen::Vector2d::Constant(radius), s0, s1)) {
      continue;
    }
    s1 = std::min(s1, parallax_limit(a, b, x_inf, dir, o.max_parallax_rad) + w);
    if (s0 > s1) continue;
    Best& bi = best[i];
    auto visit = [&](int j) {
      const Eigen::Vector2d& x = x2[j];
      if (std::abs(l.x() * x.x() + l.y() * x.y() + l.z()) > w * ln) return;
      const double along = (x - x_inf).dot(dir);
      if (along < -w || along > s1) return;  // beyond infinity, or nearer than the parallax limit
      const float dist = distance(static_cast<int>(i), j);
      if (dist < bi.d1) {
        bi.d2 = bi.d1;
        bi.d1 = dist;
        bi.j = j;
      } else if (dist < bi.d2) {
        bi.d2 = dist;
      }
      if (dist < best_of_j[j]) {
        best_of_j[j] = dist;
        best_i_of_j[j] = static_cast<int>(i);
      }
    };
    // Walk the strip along its major axis: per grid column (row), the cells within w of the segment.
    const Eigen::Vector2d pa = x_inf + s0 * dir, pb = x_inf + s1 * dir;
    const int major = std::abs(dir.x()) >= std::abs(dir.y()) ? 0 : 1, minor = 1 - major;
    const double half = w / std::abs(dir(major));  // strip half-extent along the minor axis
    const double slope = dir(minor) / dir(major);
    const double m_lo = std::min(pa(major), pb(major)), m_hi = std::max(pa(major), pb(major));
    const int n_major = major == 0 ? grid.nx() : grid.ny();
    const double lo_major = grid.lo()(major);
    const int c0 = std::clamp(static_cast<int>(std::floor((m_lo - w - lo_major) / o.cell_rad)), 0, n_major - 1);
    const int c1 = std::clamp(static_cast<int>(std::floor((m_hi + w - lo_major) / o.cell_rad)), 0, n_major - 1);
    for (int c = c0; c <= c1; ++c) {
      const double a0 = std::max(m_lo, lo_major + c * o.cell_rad), a1 = std::min(m_hi, lo_major + (c + 1) * o.cell_rad);
      const double y0 = pa(minor) + slope * (std::clamp(a0, m_lo, m_hi) - pa(major));
      const double y1 = pa(minor) + slope * (std::clamp(a1, m_lo, m_hi) - pa(major));
      const double lo_minor = std::min(y0, y1) - half, hi_minor = std::max(y0, y1) + half;
      const int r0 = major == 0 ? grid.cell_y(lo_minor) : grid.cell_x(lo_minor);
      const int r1 = major == 0 ? grid.cell_y(hi_minor) : grid.cell_x(hi_minor);
      for (int rr = r0; rr <= r1; ++rr) grid.for_each_in(major == 0 ? grid.index(c, rr) : grid.index(rr, c), visit);
    }
  }
  for (size_t i = 0; i < f1.size(); ++i) {
    const Best& bi = best[i];
    if (bi.j < 0) continue;
    if (bi.d2 < kInf && bi.d1 > o.ratio * bi.d2) continue;
    if (o.cross_check && best_i_of_j[bi.j] != static_cast<int>(i)) continue;
    out.emplace_back(static_cast<int>(i), bi.j, bi.d1);
  }
  return out;
}

using MatchFn = std::vector<cv::DMatch> (*)(const cv::Mat&, const cv::Mat&, const Bearings&, const Bearings&,
                                            const CameraRelativePose&, const std::vector<double>&, int,
                                            const BandMatchOptions&);
std::vector<cv::DMatch> match_portable(const cv::Mat& d1, const cv::Mat& d2, const Bearings& f1, const Bearings& f2,
                                       const CameraRelativePose& prior, const std::vector<double>& w, int norm,
                                       const BandMatchOptions& o) {
  return match_band(d1, d2, f1, f2, prior, w, norm, o);
}
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("popcnt"))) std::vector<cv::DMatch> match_popcnt(
    const cv::Mat& d1, const cv::Mat& d2, const Bearings& f1, const Bearings& f2, const CameraRelativePose& prior,
    const std::vector<double>& w, int norm, const BandMatchOptions& o) {
  return match_band(d1, d2, f1, f2, prior, w, norm, o);
}
MatchFn pick_matcher() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("popcnt") ? match_popcnt : match_portable;
}
#else
MatchFn pick_matcher() { return match_portable; }
#endif

}  // namespace

std::vector<cv::DMatch> match_in_epipolar_band(const cv::Mat& d1, const cv::Mat& d2, const Bearings& f1,
                                               const Bearings& f2, const CameraRelativePose& prior,
                                               const std::vector<double>& half_width_rad, int norm,
                                               const BandMatchOptions& o) {
  static const MatchFn match = pick_matcher();
  return match(d1, d2, f1, f2, prior, half_width_rad, norm, o);
}

}  // namespace flexstereo::vision
