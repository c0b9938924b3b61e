#include "flexstereo/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

namespace flexstereo::sim {

namespace {
inline int64_t fast_floor(double x) {
  // std::floor is a libm call on the x86-64 baseline ISA (no SSE4.1 round): do it by conversion.
  const auto i = static_cast<int64_t>(x);
  return x < static_cast<double>(i) ? i - 1 : i;
}
inline uint32_t finish(uint32_t h) {
  h ^= h >> 15;
  h *= 0x2c1b3c6du;
  h ^= h >> 12;
  h *= 0x297a2d39u;
  h ^= h >> 15;
  return h;
}
}  // namespace

uint32_t hash_u32(uint32_t a, uint32_t b, uint32_t c) {
  // Multiply-xorshift finaliser over a mixed word: cheap and well distributed.
  return finish(a * 0x8da6b343u ^ b * 0xd8163841u ^ c * 0xcb1ab31fu);
}

double value_noise(double x, double y, uint32_t layer) {
  const int64_t ix = fast_floor(x), iy = fast_floor(y);
  const double tx = x - double(ix), ty = y - double(iy);
  const uint32_t hx0 = static_cast<uint32_t>(ix) * 0x8da6b343u, hx1 = hx0 + 0x8da6b343u;
  const uint32_t hy0 = static_cast<uint32_t>(iy) * 0xd8163841u ^ layer * 0xcb1ab31fu;
  const uint32_t hy1 = (static_cast<uint32_t>(iy) + 1u) * 0xd8163841u ^ layer * 0xcb1ab31fu;
  constexpr double kInv = 1.0 / 4294967296.0;
  const double a = finish(hx0 ^ hy0) * kInv, b = finish(hx1 ^ hy0) * kInv;
  const double c = finish(hx0 ^ hy1) * kInv, d = finish(hx1 ^ hy1) * kInv;
  const double sx = tx * tx * (3.0 - 2.0 * tx), sy = ty * ty * (3.0 - 2.0 * ty);
  const double ab = a + (b - a) * sx;
  return ab + ((c + (d - c) * sx) - ab) * sy;
}

namespace {

struct Builder {
  std::vector<Triangle> tris;
  void tri(const Vec3& a, const Vec3& b, const Vec3& c, Material m, uint32_t obj) {
    const Vec3 n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) return;
    Triangle t;
    t.v[0] = a.cast<float>();
    t.v[1] = b.cast<float>();
    t.v[2] = c.cast<float>();
    const Vec3 nn = n.normalized();
    t.n = nn.cast<float>();
    t.d = static_cast<float>(nn.dot(a));
    t.material = m;
    t.object = obj;
    tris.push_back(t);
  }
  void quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, Material m, uint32_t obj) {
    tri(a, b, c, m, obj);
    tri(a, c, d, m, obj);
  }
  // Vertical prism: polygon base (counter-clockwise from above) from z0 to z1, sides only (+ top if asked).
  void prism(const std::vector<Vec3>& base, double z0, double z1, Material m, uint32_t obj, bool top) {
    const size_t n = base.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec3& p = base[i];
      const Vec3& q = base[(i + 1) % n];
      quad(Vec3(p.x(), p.y(), z0), Vec3(q.x(), q.y(), z0), Vec3(q.x(), q.y(), z1), Vec3(p.x(), p.y(), z1), m, obj);
    }
    if (top) {
      for (size_t i = 1; i + 1 < n; ++i) {
        tri(Vec3(base[0].x(), base[0].y(), z1), Vec3(base[i].x(), base[i].y(), z1),
            Vec3(base[i + 1].x(), base[i + 1].y(), z1), m, obj);
      }
    }
  }
};

std::vector<Vec3> rect(double cx, double cy, double hw, double hd, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  std::vector<Vec3> out;
  for (auto [u, v] : {std::pair{-hw, -hd}, {hw, -hd}, {hw, hd}, {-hw, hd}}) {
    out.emplace_back(cx + c * u - s * v, cy + s * u + c * v, 0.0);
  }
  return out;
}

std::vector<Vec3> ngon(double cx, double cy, double r, int n, double phase) {
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2.0 * M_PI * i / n;
    out.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a), 0.0);
  }
  return out;
}

}  // namespace

double Scene::terrain_height(double x, double y) const {
  const double h = relief(x, y);
  if (!(o_.lake_radius_m > 0.0)) return h;
  // Flat water at the centre's level, the terrain rising back to the relief across the shore.
  const double t = std::clamp((lake_distance(x, y) - o_.lake_radius_m) / o_.lake_shore_m, 0.0, 1.0);
  return lake_level_ + (h - lake_level_) * t * t * (3.0 - 2.0 * t);
}

double Scene::lake_distance(double x, double y) const {
  return std::hypot(x - o_.lake_center_m[0], y - o_.lake_center_m[1]);
}

bool Scene::in_lake(double x, double y, double margin) const {
  return o_.lake_radius_m > 0.0 && lake_distance(x, y) < o_.lake_radius_m + margin;
}

double Scene::relief(double x, double y) const {
  const double L = o_.relief_wavelength_m, A = o_.relief_amplitude_m;
  double h = 0.0, amp = A, f = 1.0 / L;
  for (uint32_t oct = 0; oct < 4; ++oct) {
    h += amp * (2.0 * value_noise(x * f + 17.3, y * f - 5.1, 1000u + oct + static_cast<uint32_t>(seed_)) - 1.0);
    amp *= 0.45;
    f *= 2.1;
  }
  // Fade the relief out towards the edge of the detailed square so it meets the flat far ring.
  const double e = o_.terrain_half_extent_m, r = std::max(std::abs(x), std::abs(y));
  const double fade = std::clamp((e - r) / (0.15 * e), 0.0, 1.0);
  return h * fade * fade * (3.0 - 2.0 * fade);
}

double Scene::terrain_mesh_height(double x, double y) const {
  const double c = o_.terrain_cell_m, e = o_.terrain_half_extent_m;
  const double gx = (x + e) / c, gy = (y + e) / c;
  const double ix = std::floor(gx), iy = std::floor(gy);
  const double u = gx - ix, v = gy - iy;
  const double x0 = -e + ix * c, y0 = -e + iy * c;
  const double h00 = terrain_height(x0, y0), h10 = terrain_height(x0 + c, y0);
  const double h01 = terrain_height(x0, y0 + c), h11 = terrain_height(x0 + c, y0 + c);
  // Cells are split along the (0,0)-(1,1) diagonal.
  if (u >= v) return h00 + u * (h10 - h00) + v * (h11 - h10);
  return h00 + v * (h01 - h00) + u * (h11 - h01);
}

Scene Scene::build(const SceneOptions& o, uint64_t seed) {
  Scene s;
  s.o_ = o;
  s.seed_ = seed;
  s.lake_level_ = s.relief(o.lake_center_m[0], o.lake_center_m[1]);  // once, not per terrain vertex
  Builder b;
  b.tris.reserve(1024);
  const double e = o.terrain_half_extent_m, c = o.terrain_cell_m;
  const int n = static_cast<int>(std::ceil(2.0 * e / c));
  // Chunk grid (for culling) over the detailed square; objects join the chunk of their centre.
  const int chunk_cells = 20;
  const int nc = (n + chunk_cells - 1) / chunk_cells;
  std::vector<std::vector<Triangle>> bucket(nc * nc + 1);  // last bucket: far ring
  auto bucket_of = [&](double x, double y) {
    const int ix = std::clamp(static_cast<int>((x + e) / (c * chunk_cells)), 0, nc - 1);
    const int iy = std::clamp(static_cast<int>((y + e) / (c * chunk_cells)), 0, nc - 1);
    return iy * nc + ix;
  };
  auto flush = [&](int k) {
    for (auto& t : b.tris) bucket[k].push_back(t);
    b.tris.clear();
  };

  std::vector<double> H((n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) H[j * (n + 1) + i] = s.terrain_height(-e + i * c, -e + j * c);
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x0 = -e + i * c, y0 = -e + j * c;
      const Vec3 p00(x0, y0, H[j * (n + 1) + i]), p10(x0 + c, y0, H[j * (n + 1) + i + 1]);
      const Vec3 p01(x0, y0 + c, H[(j + 1) * (n + 1) + i]), p11(x0 + c, y0 + c, H[(j + 1) * (n + 1) + i + 1]);
      // Water where a triangle lies wholly inside the lake.
      auto surface = [&](const Vec3& a, const Vec3& q, const Vec3& r) {
        const bool wet = s.in_lake(a.x(), a.y(), 0.0) && s.in_lake(q.x(), q.y(), 0.0) && s.in_lake(r.x(), r.y(), 0.0);
        return wet ? Material::kWater : Material::kTerrain;
      };
      b.tri(p00, p10, p11, surface(p00, p10, p11), 0);
      b.tri(p00, p11, p01, surface(p00, p11, p01), 0);
      flush(bucket_of(x0 + 0.5 * c, y0 + 0.5 * c));
    }
  }
  // Far ring: flat cells of size 2e around the detailed square out to the horizon extent.
  const int nf = static_cast<int>(std::ceil(o.horizon_extent_m / (2.0 * e)));
  for (int j = -nf; j < nf; ++j) {
    for (int i = -nf; i < nf; ++i) {
      const double x0 = e * (2 * i + 1), y0 = e * (2 * j + 1), w = 2.0 * e;
      if (std::abs(x0 + e) < 1e-6 && std::abs(y0 + e) < 1e-6) continue;  // the detailed square
      b.quad(Vec3(x0, y0, 0), Vec3(x0 + w, y0, 0), Vec3(x0 + w, y0 + w, 0), Vec3(x0, y0 + w, 0), Material::kFarTerrain,
             0);
    }
  }
  flush(nc * nc);

  std::mt19937_64 rng(seed * 0xD1B54A32D192ED03ULL + 5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto in_disk = [&](double R, double& x, double& y) {
    const double r = R * std::sqrt(U(rng)), a = 2.0 * M_PI * U(rng);
    x = r * std::cos(a);
    y = r * std::sin(a);
  };
  auto min_ground = [&](const std::vector<Vec3>& base) {
    double h = 1e9;
    for (const auto& p : base) h = std::min(h, s.terrain_mesh_height(p.x(), p.y()));
    return h;
  };
  uint32_t obj = 1;
  const double R = o.scatter_radius_m;
  // Villages: clusters of houses (gable roofs) and blocks (flat roofs).
  for (int v = 0; v < o.num_villages; ++v) {
    double vx, vy;
    in_disk(R, vx, vy);
    const double street_yaw = U(rng) * M_PI;
    for (int k = 0; k < o.buildings_per_village; ++k, ++obj) {
      const double bx = vx + (U(rng) - 0.5) * 220.0, by = vy + (U(rng) - 0.5) * 220.0;
      const double hw = 4.0 + 8.0 * U(rng), hd = 4.0 + 6.0 * U(rng);
      const double ht = 5.0 + (U(rng) < 0.2 ? 22.0 : 8.0) * U(rng);
      const double yaw = street_yaw + (U(rng) < 0.7 ? 0.0 : M_PI / 2) + 0.05 * (U(rng) - 0.5);
      if (s.in_lake(bx, by, hw + hd)) continue;
      const auto base = rect(bx, by, hw, hd, yaw);
      const double z0 = min_ground(base) - 1.0;
      const double z1 = std::max(z0 + 3.0, std::min(z0 + 1.0 + ht, o.max_object_top_m - 0.6 * hd));
      const bool gable = U(rng) < 0.6;
      b.prism(base, z0, z1, Material::kWall, obj, false);
      if (gable) {
        // Ridge along the long (u) axis.
        const double ridge = z1 + 0.6 * hd;
        const double cyaw = std::cos(yaw), syaw = std::sin(yaw);
        const Vec3 r0(bx - cyaw * hw, by - syaw * hw, ridge), r1(bx + cyaw * hw, by + syaw * hw, ridge);
        const Vec3 a(base[0].x(), base[0].y(), z1), bb(base[1].x(), base[1].y(), z1);
        const Vec3 cc(base[2].x(), base[2].y(), z1), d(base[3].x(), base[3].y(), z1);
        b.quad(a, bb, r1, r0, Material::kRoof, obj);
        b.quad(cc, d, r0, r1, Material::kRoof, obj);
        b.tri(bb, cc, r1, Material::kWall, obj);
        b.tri(d, a, r0, Material::kWall, obj);
        for (const Vec3& p : {a, bb, cc, d, r0, r1}) s.landmarks_.push_back(p);
      } else {
        b.quad(Vec3(base[0].x(), base[0].y(), z1), Vec3(base[1].x(), base[1].y(), z1),
               Vec3(base[2].x(), base[2].y(), z1), Vec3(base[3].x(), base[3].y(), z1), Material::kRoof, obj);
        for (const Vec3& p : base) s.landmarks_.emplace_back(p.x(), p.y(), z1);
      }
      flush(bucket_of(bx, by));
    }
  }
  // Lattice-less towers (square, tapering) and poles (thin, along lines).
  for (int k = 0; k < o.num_towers; ++k, ++obj) {
    double x, y;
    in_disk(R, x, y);
    const double w = 1.0 + 1.5 * U(rng), ht = 15.0 + 22.0 * U(rng);
    const auto base = rect(x, y, w, w, U(rng) * M_PI);
    if (s.in_lake(x, y, w)) continue;
    const double z0 = min_ground(base) - 0.5;
    b.prism(base, z0, std::min(z0 + ht, o.max_object_top_m), Material::kTower, obj, true);
    flush(bucket_of(x, y));
  }
  double lx = 0, ly = 0, lyaw = 0;  // current pole line
  for (int k = 0; k < o.num_poles; ++k, ++obj) {
    if (k % 12 == 0) {
      in_disk(R, lx, ly);
      lyaw = U(rng) * 2.0 * M_PI;
    }
    const double x = lx + std::cos(lyaw) * 40.0 * (k % 12), y = ly + std::sin(lyaw) * 40.0 * (k % 12);
    if (s.in_lake(x, y, 1.0)) continue;
    const auto base = rect(x, y, 0.15, 0.15, lyaw);
    const double z0 = min_ground(base) - 0.5;
    b.prism(base, z0, z0 + 9.0 + 0.5, Material::kPole, obj, true);
    flush(bucket_of(x, y));
  }
  // Forests: conifers (6-sided cone crown on a trunk), clustered.
  for (int f = 0; f < o.num_forests; ++f) {
    double fx, fy;
    in_disk(R, fx, fy);
    const double fr = 40.0 + 80.0 * U(rng);
    for (int k = 0; k < o.trees_per_forest; ++k, ++obj) {
      double x, y;
      in_disk(fr, x, y);
      x += fx;
      y += fy;
      const double ht = 6.0 + 12.0 * U(rng), cr = 1.2 + 1.8 * U(rng);
      const double phase = U(rng);
      if (s.in_lake(x, y, cr)) continue;
      const double zg = s.terrain_mesh_height(x, y) - 0.3;
      b.prism(rect(x, y, 0.2, 0.2, 0.0), zg, zg + 0.3 * ht, Material::kTrunk, obj, false);
      const auto ring = ngon(x, y, cr, 6, phase);
      const Vec3 apex(x, y, zg + ht);
      const double zb = zg + 0.25 * ht;
      for (size_t i = 0; i < ring.size(); ++i) {
        const Vec3 p(ring[i].x(), ring[i].y(), zb), q(ring[(i + 1) % 6].x(), ring[(i + 1) % 6].y(), zb);
        b.tri(p, q, apex, Material::kCrown, obj);
        b.tri(q, p, Vec3(x, y, zb - 0.2), Material::kCrown, obj);
      }
      flush(bucket_of(x, y));
    }
  }

  for (auto& bk : bucket) {
    if (bk.empty()) continue;
    Chunk ch;
    ch.begin = static_cast<uint32_t>(s.tris_.size());
    ch.lo = Eigen::Vector3f::Constant(1e30f);
    ch.hi = Eigen::Vector3f::Constant(-1e30f);
    for (const auto& t : bk) {
      for (const auto& v : t.v) {
        ch.lo = ch.lo.cwiseMin(v);
        ch.hi = ch.hi.cwiseMax(v);
      }
      s.tris_.push_back(t);
    }
    ch.end = static_cast<uint32_t>(s.tris_.size());
    s.chunks_.push_back(ch);
  }
  return s;
}

}  // namespace flexstereo::sim
