#include "flexstereo/sim/renderer.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace flexstereo::sim {
namespace {

constexpr double kNear = 0.3;  // m: closer geometry is clipped

// Box-filtered periodic pulse (1 on [0, duty*period) of each period) of filter width w.
double pulse(double x, double period, double duty, double w) {
  auto integral = [&](double y) {
    const double k = std::floor(y / period);
    return k * duty * period + std::min(y - k * period, duty * period);
  };
  if (w < 1e-6 * period) return (x - std::floor(x / period) * period) < duty * period ? 1.0 : 0.0;
  return (integral(x + 0.5 * w) - integral(x - 0.5 * w)) / w;
}

// Contrast weight of a feature of wavelength lambda seen through footprint fp: 1 when well resolved,
// 0 when below the pixel (its mean remains).
inline double resolve(double lambda, double fp) { return std::clamp(lambda / fp - 1.0, 0.0, 1.0); }

// Fractal detail in [-0.5, 0.5]-ish: octaves from lambda_max down to lambda_min, each faded by footprint.
double fbm(double x, double y, double lambda_max, double lambda_min, double roughness, double fp, uint32_t layer) {
  double sum = 0.0, amp = 1.0, norm = 0.0;
  for (double lambda = lambda_max; lambda >= lambda_min; lambda *= 0.5, amp *= roughness, ++layer) {
    norm += amp;
    const double wgt = resolve(lambda, fp);
    if (wgt <= 0.0) break;
    sum += amp * wgt * (value_noise(x / lambda, y / lambda, layer) - 0.5);
  }
  return norm > 0 ? sum / norm * 2.0 : 0.0;
}

// Piecewise-constant cell value (fields) with box-filtered boundaries of width fp.
double cells(double u, double v, double cu, double cv, double fp, uint32_t layer, double lo, double hi) {
  const double gu = u / cu, gv = v / cv;
  const double iu = std::floor(gu), iv = std::floor(gv);
  const double du0 = (gu - iu) * cu, du1 = cu - du0, dv0 = (gv - iv) * cv, dv1 = cv - dv0;
  const double h = 0.5 * fp;
  const double wu[3] = {std::clamp((h - du0) / fp, 0.0, 0.5), 0, std::clamp((h - du1) / fp, 0.0, 0.5)};
  const double wv[3] = {std::clamp((h - dv0) / fp, 0.0, 0.5), 0, std::clamp((h - dv1) / fp, 0.0, 0.5)};
  const double wu1 = 1.0 - wu[0] - wu[2], wv1 = 1.0 - wv[0] - wv[2];
  double sum = 0.0;
  for (int j = -1; j <= 1; ++j) {
    const double wj = j == 0 ? wv1 : wv[j + 1];
    if (wj <= 0.0) continue;
    for (int i = -1; i <= 1; ++i) {
      const double wi = i == 0 ? wu1 : wu[i + 1];
      if (wi <= 0.0) continue;
      const uint32_t hsh = hash_u32(static_cast<uint32_t>(static_cast<int64_t>(iu) + i),
                                    static_cast<uint32_t>(static_cast<int64_t>(iv) + j), layer);
      sum += wi * wj * (lo + (hi - lo) * (hsh * (1.0 / 4294967296.0)));
    }
  }
  return sum;
}

inline double unit_hash(uint32_t a, uint32_t b) { return hash_u32(a, b, 77u) * (1.0 / 4294967296.0); }

}  // namespace

Renderer::Renderer(const Scene& scene, const CameraOptions& camera) : scene_(scene), o_(camera) {
  const double az = scene.options().sun_azimuth_deg * M_PI / 180.0,
               el = scene.options().sun_elevation_deg * M_PI / 180.0;
  sun_w_ = Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

double Renderer::sky(const Vec3& d) const {
  const double e = d.z() / d.norm();
  return 0.86 - 0.25 * std::max(e, 0.0);
}

double Renderer::shade(const Triangle& t, const Vec3& P, double fp, const Vec3& dir) const {
  const Vec3 n = t.n.cast<double>();
  const double light = 0.55 + 0.65 * std::max(0.0, n.dot(sun_w_));  // Lambertian sun + ambient
  double albedo = 0.4;
  switch (t.material) {
    case Material::kTerrain:
    case Material::kFarTerrain: {
      // Fields on a rotated grid, crop-row stripes in some of them, fractal soil/vegetation detail.
      const double ca = std::cos(0.42), sa = std::sin(0.42);
      const double u = ca * P.x() + sa * P.y(), v = -sa * P.x() + ca * P.y();
      albedo = cells(u, v, 95.0, 63.0, fp, 5u, 0.22, 0.62);
      const double fu = std::floor(u / 95.0), fv = std::floor(v / 63.0);
      const double kind = unit_hash(static_cast<uint32_t>(int64_t(fu)), static_cast<uint32_t>(int64_t(fv)));
      if (kind < 0.4) {
        const double per = 1.5 + 3.0 * kind;
        albedo += 0.08 * resolve(per, 2.0 * fp) * std::sin(2.0 * M_PI * (kind > 0.2 ? u : v) / per);
      }
      const double contrast =
          0.6 + 0.8 * unit_hash(static_cast<uint32_t>(int64_t(fu)) + 7u, static_cast<uint32_t>(int64_t(fv)));
      albedo += 0.30 * contrast * fbm(P.x(), P.y(), 32.0, 0.05, 0.9, fp, 20u);
      albedo += 0.10 * (value_noise(P.x() / 300.0, P.y() / 300.0, 9u) - 0.5);
      break;
    }
    case Material::kWall: {
      const Vec3 tan = Vec3(-n.y(), n.x(), 0.0).normalized();
      const double s = tan.dot(P);
      const double base = 0.40 + 0.35 * unit_hash(t.object, 1);
      const double win = pulse(s + 7.0 * unit_hash(t.object, 2), 3.2, 0.45, fp) * pulse(P.z() + 1.2, 3.0, 0.5, fp);
      albedo = base * (1.0 - 0.6 * win) + 0.10 * fbm(s, P.z(), 4.0, 0.05, 0.7, fp, 40u);
      break;
    }
    case Material::kRoof: {
      const double base = 0.22 + 0.3 * unit_hash(t.object, 3);
      albedo = base + 0.06 * (pulse(P.z() * 3.0, 1.0, 0.5, 3.0 * fp) - 0.5) +
               0.12 * fbm(P.x(), P.y(), 8.0, 0.05, 0.7, fp, 50u);
      break;
    }
    case Material::kTower:
      albedo = 0.62 - 0.3 * pulse(P.z(), 4.0, 0.25, fp) + 0.08 * fbm(P.x() + P.y(), P.z(), 2.0, 0.05, 0.7, fp, 60u);
      break;
    case Material::kPole:
      albedo = 0.28 + 0.05 * fbm(P.x() + P.y(), P.z(), 1.0, 0.05, 0.7, fp, 70u);
      break;
    case Material::kTrunk:
      albedo = 0.22 + 0.06 * fbm(P.x() + P.y(), P.z(), 1.0, 0.05, 0.7, fp, 80u);
      break;
    case Material::kCrown:
      albedo = 0.16 + 0.10 * unit_hash(t.object, 4) +
               0.16 * fbm(P.x() + 0.7 * P.y(), P.z() + 0.3 * P.x(), 3.0, 0.05, 0.85, fp, 90u);
      break;
    case Material::kWater: {
      // Still water: a dark body under the sky's reflection, weighted by Fresnel (Schlick, n = 1.33),
      // and faint ripples: hardly any texture, and what there is depends on the view.
      const double cos_i = std::clamp(std::abs(n.dot(dir)) / dir.norm(), 0.0, 1.0);
      const double fresnel = 0.02 + 0.98 * std::pow(1.0 - cos_i, 5.0);
      const Vec3 reflected = dir - 2.0 * n.dot(dir) * n;
      const double body = (0.06 + 0.02 * fbm(P.x(), P.y(), 6.0, 0.3, 0.6, fp, 110u)) * light;
      return (1.0 - fresnel) * body + fresnel * sky(reflected);
    }
  }
  return std::clamp(albedo, 0.02, 1.0) * light;
}

int Renderer::blur_samples(const PinholeCamera& cam, const CameraMotion& m, const cv::Mat& depth) const {
  if (!(m.exposure_s > 0.0)) return 1;
  // Longest streak [px] over the image: rotation moves a pixel at radius r by |omega| (f + r^2 / f) at
  // most; translation by f |v| / z, bounded with the nearest percent of the stamp's depths.
  const double f = std::max(cam.fx, cam.fy);
  const double r2 = std::max(cam.cx * cam.cx, (cam.width - cam.cx) * (cam.width - cam.cx)) +
                    std::max(cam.cy * cam.cy, (cam.height - cam.cy) * (cam.height - cam.cy));
  double streak_px = m.omega_c.norm() * (f + r2 / f);
  std::vector<float> z;
  for (int y = 0; y < depth.rows; y += 4) {
    const float* d = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; x += 4)
      if (std::isfinite(d[x]) && d[x] > 0.f) z.push_back(d[x]);
  }
  if (!z.empty()) {
    const auto near = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 100);
    std::nth_element(z.begin(), near, z.end());
    streak_px += f * m.v_c.norm() / *near;
  }
  streak_px *= m.exposure_s;
  const int n = static_cast<int>(std::ceil(streak_px * o_.motion_blur_samples_per_px));
  const int cap = std::max(1, o_.motion_blur_max_samples - (o_.motion_blur_max_samples % 2 == 0 ? 1 : 0));
  return std::clamp(n + (n % 2 == 0 ? 1 : 0), 1, cap);  // odd: the middle view is the stamp's
}

void Renderer::render(const PinholeCamera& cam, const Pose& T_w_c, uint64_t noise_seed, cv::Mat& image, cv::Mat* depth,
                      cv::Mat* tri_ids, int camera, const CameraMotion* motion) const {
  // The stamp's view (pinhole, or the canvas a lens resamples), then the other sub-exposure views.
  const std::shared_ptr<const LensMap> lens = cam.has_distortion() ? lens_map(cam) : nullptr;
  const PinholeCamera& view = lens ? lens->canvas : cam;
  const bool blur = motion && motion->exposure_s > 0.0;
  cv::Mat img_v, depth_v, ids_v;
  render_pinhole(view, T_w_c, img_v, (depth || blur) ? &depth_v : nullptr, ids_v);
  const int n = blur ? blur_samples(view, *motion, depth_v) : 1;
  if (n > 1) {
    const Mat3 R_w_c = T_w_c.q.toRotationMatrix();
    cv::Mat sum, sample, unused_ids;
    img_v.convertTo(sum, CV_64FC1);
    for (int k = 0; k < n; ++k) {
      if (2 * k + 1 == n) continue;  // the middle view: already rendered
      const double dt = motion->exposure_s * ((k + 0.5) / n - 0.5);
      Pose T = T_w_c;
      T.q = (T_w_c.q * exp_so3(motion->omega_c * dt)).normalized();
      T.p = T_w_c.p + R_w_c * (motion->v_c * dt);
      render_pinhole(view, T, sample, nullptr, unused_ids);
      cv::accumulate(sample, sum);
    }
    sum.convertTo(img_v, CV_32FC1, 1.0 / n);
  }
  cv::Mat img_f, ids;
  if (!lens) {
    img_f = img_v;
    ids = ids_v;
    if (depth) *depth = depth_v;
  } else {
    cv::remap(img_v, img_f, lens->map_x, lens->map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    if (depth) {
      cv::remap(depth_v, *depth, lens->map_x, lens->map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    }
    if (tri_ids) {  // remap has no 32-bit integer path: through float (exact below 2^24 triangles)
      cv::Mat ids_f, out_f;
      ids_v.convertTo(ids_f, CV_32FC1);
      cv::remap(ids_f, out_f, lens->map_x, lens->map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(-1));
      out_f.convertTo(ids, CV_32SC1);
    }
  }
  // The sensor: vignetting (quadratic in the radius, `vignetting` lost at the corners), gain, black level.
  const int c = std::clamp(camera, 0, 1);
  const int W = cam.width, H = cam.height;
  if (o_.vignetting > 0.0) {
    const double r2_corner = std::max({cam.cx * cam.cx + cam.cy * cam.cy, (W - 1 - cam.cx) * (W - 1 - cam.cx) + cam.cy * cam.cy,
                                       cam.cx * cam.cx + (H - 1 - cam.cy) * (H - 1 - cam.cy),
                                       (W - 1 - cam.cx) * (W - 1 - cam.cx) + (H - 1 - cam.cy) * (H - 1 - cam.cy)});
    for (int y = 0; y < H; ++y) {
      float* row = img_f.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        const double r2 = (x - cam.cx) * (x - cam.cx) + (y - cam.cy) * (y - cam.cy);
        row[x] = float(row[x] * (1.0 - o_.vignetting * r2 / r2_corner));
      }
    }
  }
  if (o_.gain[c] != 1.0 || o_.offset_grey[c] != 0.0) img_f.convertTo(img_f, CV_32FC1, o_.gain[c], o_.offset_grey[c]);
  if (o_.pixel_noise_sigma > 0) {
    cv::Mat noise(H, W, CV_32FC1);
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, o_.pixel_noise_sigma);
    img_f += noise;
  }
  img_f.convertTo(image, CV_8UC1);  // rounds and saturates
  if (tri_ids) *tri_ids = ids;
}

std::shared_ptr<const Renderer::LensMap> Renderer::lens_map(const PinholeCamera& cam) const {
  std::vector<double> key = {double(cam.width), double(cam.height), cam.fx, cam.fy, cam.cx, cam.cy,
                             double(static_cast<int>(cam.distortion_model))};
  key.insert(key.end(), cam.distortion.begin(), cam.distortion.end());
  std::lock_guard<std::mutex> lock(lens_mutex_);
  for (const auto& [k, m] : lens_maps_) {
    if (k == key) return m;
  }
  auto m = std::make_shared<LensMap>();
  const int W = cam.width, H = cam.height;
  std::vector<cv::Point2f> raw;
  raw.reserve(size_t(W) * size_t(H));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) raw.emplace_back(float(x), float(y));
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat D(cam.distortion, true);
  std::vector<cv::Point2f> norm, back;
  const bool fisheye = cam.distortion_model == DistortionModel::kEquidistant;
  if (fisheye) {
    cv::fisheye::undistortPoints(raw, norm, K, D);
  } else {
    cv::undistortPoints(raw, norm, K, D, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
  }
  // The inverse must reproduce every raw pixel: a lens whose distortion folds over inside the image
  // cannot be rendered (nor undistorted by the pipeline).
  std::vector<cv::Point3f> rays;
  rays.reserve(norm.size());
  for (const cv::Point2f& n : norm) rays.emplace_back(n.x, n.y, 1.0f);
  if (fisheye) {
    cv::fisheye::projectPoints(rays, back, cv::Vec3d::all(0), cv::Vec3d::all(0), K, D);
  } else {
    cv::projectPoints(rays, cv::Vec3d::all(0), cv::Vec3d::all(0), K, D, back);
  }
  float lo_x = 1e30f, lo_y = 1e30f, hi_x = -1e30f, hi_y = -1e30f;
  for (size_t i = 0; i < raw.size(); ++i) {
    if (!(cv::norm(back[i] - raw[i]) < 0.05)) {
      throw std::invalid_argument("renderer: the lens distortion cannot be inverted at pixel (" + std::to_string(raw[i].x) +
                                  ", " + std::to_string(raw[i].y) + ")");
    }
    const float u = float(cam.fx * norm[i].x), v = float(cam.fy * norm[i].y);
    lo_x = std::min(lo_x, u), hi_x = std::max(hi_x, u), lo_y = std::min(lo_y, v), hi_y = std::max(hi_y, v);
  }
  PinholeCamera& c = m->canvas;
  c.fx = cam.fx, c.fy = cam.fy;
  c.cx = std::ceil(-lo_x) + 1.0, c.cy = std::ceil(-lo_y) + 1.0;
  c.width = int(std::ceil(hi_x + c.cx)) + 2, c.height = int(std::ceil(hi_y + c.cy)) + 2;
  if (c.width > 4 * W || c.height > 4 * H) throw std::invalid_argument("renderer: the lens sees more than 4x the pinhole view");
  m->map_x.create(H, W, CV_32FC1);
  m->map_y.create(H, W, CV_32FC1);
  for (int y = 0; y < H; ++y) {
    float* mx = m->map_x.ptr<float>(y);
    float* my = m->map_y.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const cv::Point2f& n = norm[size_t(y) * size_t(W) + size_t(x)];
      mx[x] = float(c.fx * n.x + c.cx);
      my[x] = float(c.fy * n.y + c.cy);
    }
  }
  lens_maps_.emplace_back(std::move(key), m);
  return m;
}

void Renderer::render_pinhole(const PinholeCamera& cam, const Pose& T_w_c, cv::Mat& img_f, cv::Mat* depth,
                              cv::Mat& ids_out) const {
  const int W = cam.width, H = cam.height;
  const double fx = cam.fx, fy = cam.fy, cx = cam.cx, cy = cam.cy;
  cv::Mat inv_z(H, W, CV_32FC1, cv::Scalar(0.0f));
  cv::Mat ids(H, W, CV_32SC1, cv::Scalar(-1));
  const Eigen::Matrix3f R_c_w = T_w_c.q.conjugate().toRotationMatrix().cast<float>();
  const Eigen::Vector3f o = T_w_c.p.cast<float>();
  // Frustum half-spaces a.x >= 0 in the camera frame (pixel centres -0.5 .. W-0.5).
  const Eigen::Vector3f planes[5] = {{0, 0, 1},
                                     {float(fx), 0, float(cx + 0.5)},
                                     {float(-fx), 0, float(W - 0.5 - cx)},
                                     {0, float(fy), float(cy + 0.5)},
                                     {0, float(-fy), float(H - 0.5 - cy)}};
  const float plane_off[5] = {float(-kNear), 0, 0, 0, 0};

  auto raster = [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, int id) {
    const double ax = fx * a.x() / a.z() + cx, ay = fy * a.y() / a.z() + cy;
    const double bx = fx * b.x() / b.z() + cx, by = fy * b.y() / b.z() + cy;
    const double qx = fx * c.x() / c.z() + cx, qy = fy * c.y() / c.z() + cy;
    const double area = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax);
    if (std::abs(area) < 1e-12) return;
    const double sgn = area > 0 ? 1.0 : -1.0, inv_area = 1.0 / std::abs(area);
    const int x0 = std::max(0, int(std::ceil(std::min({ax, bx, qx}))));
    const int x1 = std::min(W - 1, int(std::floor(std::max({ax, bx, qx}))));
    const int y0 = std::max(0, int(std::ceil(std::min({ay, by, qy}))));
    const int y1 = std::min(H - 1, int(std::floor(std::max({ay, by, qy}))));
    if (x0 > x1 || y0 > y1) return;
    const double wa = 1.0 / a.z(), wb = 1.0 / b.z(), wc = 1.0 / c.z();
    // Edge functions e_k(x, y) = A_k x + B_k y + C_k, positive inside (after the winding sign).
    const double A0 = sgn * (by - qy), B0 = sgn * (qx - bx), C0 = sgn * (bx * qy - by * qx);
    const double A1 = sgn * (qy - ay), B1 = sgn * (ax - qx), C1 = sgn * (qx * ay - qy * ax);
    const double A2 = sgn * (ay - by), B2 = sgn * (bx - ax), C2 = sgn * (ax * by - ay * bx);
    for (int y = y0; y <= y1; ++y) {
      double e0 = A0 * x0 + B0 * y + C0, e1 = A1 * x0 + B1 * y + C1, e2 = A2 * x0 + B2 * y + C2;
      float* zr = inv_z.ptr<float>(y);
      int* ir = ids.ptr<int>(y);
      for (int x = x0; x <= x1; ++x, e0 += A0, e1 += A1, e2 += A2) {
        if (e0 < 0 || e1 < 0 || e2 < 0) continue;
        const float w = float((e0 * wa + e1 * wb + e2 * wc) * inv_area);
        if (w > zr[x]) {
          zr[x] = w;
          ir[x] = id;
        }
      }
    }
  };

  const auto& tris = scene_.triangles();
  for (const Chunk& ch : scene_.chunks()) {
    // Cull the chunk if all 8 box corners are outside one frustum plane.
    Eigen::Vector3f corners[8];
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f w((k & 1) ? ch.hi.x() : ch.lo.x(), (k & 2) ? ch.hi.y() : ch.lo.y(),
                              (k & 4) ? ch.hi.z() : ch.lo.z());
      corners[k] = R_c_w * (w - o);
    }
    bool culled = false;
    for (int p = 0; p < 5 && !culled; ++p) {
      bool all_out = true;
      for (int k = 0; k < 8 && all_out; ++k) all_out = planes[p].dot(corners[k]) + plane_off[p] < 0;
      culled = all_out;
    }
    if (culled) continue;
    for (uint32_t ti = ch.begin; ti < ch.end; ++ti) {
      const Triangle& t = tris[ti];
      if (t.n.dot(t.v[0] - o) >= 0.0f) continue;  // back face
      Eigen::Vector3f p[3] = {R_c_w * (t.v[0] - o), R_c_w * (t.v[1] - o), R_c_w * (t.v[2] - o)};
      bool out = false;
      for (int q = 0; q < 5 && !out; ++q) {
        out = planes[q].dot(p[0]) + plane_off[q] < 0 && planes[q].dot(p[1]) + plane_off[q] < 0 &&
              planes[q].dot(p[2]) + plane_off[q] < 0;
      }
      if (out) continue;
      const float nz = float(kNear);
      if (p[0].z() >= nz && p[1].z() >= nz && p[2].z() >= nz) {
        raster(p[0], p[1], p[2], int(ti));
        continue;
      }
      // Sutherland-Hodgman against z = near: at most 4 vertices.
      Eigen::Vector3f poly[4];
      int m = 0;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3f& s = p[k];
        const Eigen::Vector3f& e = p[(k + 1) % 3];
        const bool s_in = s.z() >= nz, e_in = e.z() >= nz;
        if (s_in) poly[m++] = s;
        if (s_in != e_in) poly[m++] = s + (e - s) * ((nz - s.z()) / (e.z() - s.z()));
      }
      for (int k = 1; k + 1 < m; ++k) raster(poly[0], poly[k], poly[k + 1], int(ti));
    }
  }

  // Shading: one exact ray-plane intersection per pixel.
  const Mat3 R_w_c = T_w_c.q.toRotationMatrix();
  const Vec3 od = T_w_c.p;
  img_f.create(H, W, CV_32FC1);
  if (depth) depth->create(H, W, CV_32FC1);
  const double a = o_.footprint_anisotropy;
  for (int y = 0; y < H; ++y) {
    const int* ir = ids.ptr<int>(y);
    float* out = img_f.ptr<float>(y);
    float* dr = depth ? depth->ptr<float>(y) : nullptr;
    for (int x = 0; x < W; ++x) {
      const Vec3 dir = R_w_c * Vec3((x - cx) / fx, (y - cy) / fy, 1.0);
      const int id = ir[x];
      if (id < 0) {
        out[x] = float(255.0 * sky(dir));
        if (dr) dr[x] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      const Triangle& t = tris[id];
      const Vec3 n = t.n.cast<double>();
      const double nd = n.dot(dir);
      const double z = (n.dot(t.v[0].cast<double>()) - n.dot(od)) / nd;  // dir has unit optical z
      const Vec3 P = od + z * dir;
      const double cosi = std::max(std::abs(nd) / dir.norm(), 0.02);
      const double stretch = a == 0.5 ? 1.0 / std::sqrt(cosi) : (a == 0.0 ? 1.0 : std::pow(cosi, -a));
      const double fp = z * dir.norm() / fx * stretch;
      out[x] = float(255.0 * shade(t, P, fp, dir));
      if (dr) dr[x] = float(z);
    }
  }
  ids_out = ids;
}

}  // namespace flexstereo::sim
