#pragma once
// The procedural world the cameras see: terrain with relief (fields, roads), a flat far ring to the
// horizon, villages of buildings, towers, poles and forests. Geometry is a triangle soup bucketed
// into square chunks for frustum culling; surfaces carry a material whose texture is evaluated
// procedurally and band-limited to the pixel footprint (see renderer.hpp).
#include <cstdint>
#include <vector>

#include "flexstereo/common/geometry.hpp"
#include "flexstereo/sim/options.hpp"

namespace flexstereo::sim {

enum class Material : uint8_t { kTerrain, kFarTerrain, kWall, kRoof, kTower, kPole, kTrunk, kCrown, kWater };

struct Triangle {
  Eigen::Vector3f v[3];  // world, counter-clockwise seen from outside
  Eigen::Vector3f n;     // unit outward normal
  float d;               // plane: n . x = d
  Material material;
  uint32_t object;  // per-object id: colour variation, facade layout
};

struct Chunk {
  Eigen::Vector3f lo, hi;  // bounding box
  uint32_t begin, end;     // triangle range
};

class Scene {
 public:
  static Scene build(const SceneOptions& o, uint64_t seed);

  /// Smooth terrain height function [m] (the mesh interpolates it linearly per cell).
  double terrain_height(double x, double y) const;
  /// Whether (x, y) lies within `margin` of the lake (SceneOptions::lake_radius_m; never without one).
  bool in_lake(double x, double y, double margin) const;
  /// Height of the terrain mesh itself at (x, y) (piecewise-linear), inside the detailed square.
  double terrain_mesh_height(double x, double y) const;
  const std::vector<Triangle>& triangles() const { return tris_; }
  const std::vector<Chunk>& chunks() const { return chunks_; }
  const SceneOptions& options() const { return o_; }
  /// Roof corners of all buildings: exactly known 3D points for tests.
  const std::vector<Vec3>& landmarks() const { return landmarks_; }

 private:
  double relief(double x, double y) const;  // the hills, before the lake flattens them
  double lake_distance(double x, double y) const;
  SceneOptions o_;
  uint64_t seed_ = 0;
  double lake_level_ = 0.0;  // the water's height: the relief at the lake's centre
  std::vector<Triangle> tris_;
  std::vector<Chunk> chunks_;
  std::vector<Vec3> landmarks_;
};

/// Deterministic lattice value noise in [0, 1) (hash of integer coordinates and a layer id).
double value_noise(double x, double y, uint32_t layer);
uint32_t hash_u32(uint32_t a, uint32_t b, uint32_t c);

}  // namespace flexstereo::sim
