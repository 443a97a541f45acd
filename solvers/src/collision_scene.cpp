// Building the immutable collision scene: robot links, tool (split at the tip allowance), part,
// table, obstacles, and the list of checked pairs.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "collision_internal.hpp"
#include "urcam/core/mesh.hpp"

// qhull (reentrant C API) last: its headers define macros (True, False, FORALLfacets, ...).
extern "C" {
#include <libqhull_r/libqhull_r.h>
}

namespace urcam::solvers {
namespace {

constexpr double kPi = 3.14159265358979323846;
/// Sides of the polygonal prism that stands in for a truncated cone (FCL has no frustum). The
/// polygon circumscribes the circle, so the model contains the true cone (conservative); its
/// corners stick out by r (1/cos(π/N) − 1) = 0.48 % of r.
constexpr int kFrustumSides = 32;
/// Table box: 20 m × 20 m × 1 m, far larger than any UR reach (1.75 m for the UR20/30).
constexpr double kTableSide = 20.0;
constexpr double kTableThickness = 1.0;

std::string shape_name(const ShapeSpec& s, const std::string& body) {
  return s.source.empty() ? "a shape of " + body : s.source;
}

void require_positive(double v, const char* what, const ShapeSpec& s, const std::string& body) {
  if (!(std::isfinite(v) && v > 0.0)) {
    std::string m = shape_name(s, body);
    m.append(": expected ").append(what).append(" > 0, got ").append(std::to_string(v));
    throw CollisionSceneError(m);
  }
}

template <typename BV>
std::shared_ptr<fcl::CollisionGeometryd> make_bvh(const std::vector<Vector3>& vertices,
                                                  const std::vector<Triangle>& triangles) {
  auto model = std::make_shared<fcl::BVHModel<BV>>();
  std::vector<fcl::Triangle> tris;
  tris.reserve(triangles.size());
  for (const Triangle& t : triangles) tris.emplace_back(t[0], t[1], t[2]);
  model->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  model->addSubModel(vertices, tris);
  model->endModel();
  model->computeLocalAABB();
  return model;
}

std::shared_ptr<fcl::CollisionGeometryd> make_bvh(BvhKind kind, const std::vector<Vector3>& v,
                                                  const std::vector<Triangle>& t) {
  switch (kind) {
    case BvhKind::kRss:
      return make_bvh<fcl::RSSd>(v, t);
    case BvhKind::kKios:
      return make_bvh<fcl::kIOSd>(v, t);
    case BvhKind::kObbRss:
      break;
  }
  return make_bvh<fcl::OBBRSSd>(v, t);
}

/// A closed convex polygonal frustum: radius r0 at z = −h/2, r1 at z = +h/2 (both > 0).
std::shared_ptr<fcl::CollisionGeometryd> make_frustum(double r0, double r1, double h) {
  auto vertices = std::make_shared<std::vector<Vector3>>();
  const double grow = 1.0 / std::cos(kPi / kFrustumSides);
  for (int ring = 0; ring < 2; ++ring) {
    const double r = (ring == 0 ? r0 : r1) * grow;
    const double z = ring == 0 ? -0.5 * h : 0.5 * h;
    for (int k = 0; k < kFrustumSides; ++k) {
      const double a = 2.0 * kPi * k / kFrustumSides;
      vertices->emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  auto faces = std::make_shared<std::vector<int>>();
  const int n = kFrustumSides;
  faces->push_back(n);  // bottom, outward −z: clockwise seen from +z
  for (int k = n - 1; k >= 0; --k) faces->push_back(k);
  faces->push_back(n);  // top, outward +z
  for (int k = 0; k < n; ++k) faces->push_back(n + k);
  for (int k = 0; k < n; ++k) {
    const int k1 = (k + 1) % n;
    faces->insert(faces->end(), {4, k, k1, n + k1, n + k});
  }
  return std::make_shared<fcl::Convexd>(vertices, n + 2, faces);
}

/// The convex hull of `points` as an FCL convex polytope (triangulated faces, outward), or
/// null when it has no volume (fewer than 4 points, all on a plane): qhull ("Qt": merged
/// coplanar facets, then triangulated). Every vertex is one of `points`; every point is inside
/// or on the hull (qhull checks it to round-off). `error` receives qhull's message on failure.
std::shared_ptr<fcl::Convexd> convex_hull(const std::vector<Vector3>& points, std::string& error) {
  error.clear();
  if (points.size() < 4) {
    error = "fewer than 4 vertices";
    return nullptr;
  }
  std::vector<coordT> coords;
  coords.reserve(3 * points.size());
  for (const Vector3& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  char* text = nullptr;
  std::size_t text_size = 0;
  std::FILE* err = open_memstream(&text, &text_size);  // qhull's messages, never printed
  if (err == nullptr) {  // qhull would write to stderr: keep the mesh instead
    error = "cannot open a message stream for qhull";
    return nullptr;
  }
  qhT storage;
  qhT* qh = &storage;
  qh_zero(qh, err);
  char command[] = "qhull Qt";
  const int code = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False,
                                command, nullptr, err);
  auto vertices = std::make_shared<std::vector<Vector3>>();
  auto faces = std::make_shared<std::vector<int>>();
  int num_faces = 0;
  if (code == 0) {
    std::vector<int> index(points.size(), -1);
    facetT* facet = nullptr;
    vertexT* vertex = nullptr;
    vertexT** vertexp = nullptr;
    FORALLfacets {
      std::array<int, 3> f{};
      int k = 0;
      FOREACHvertex_(facet->vertices) {
        const int id = qh_pointid(qh, vertex->point);
        if (k < 3 && id >= 0 && id < static_cast<int>(points.size())) {
          if (index[id] < 0) {
            index[id] = static_cast<int>(vertices->size());
            vertices->push_back(points[id]);
          }
          f[k] = index[id];
        }
        ++k;
      }
      if (k != 3) continue;  // "Qt" makes every facet a triangle
      // qhull's vertex order is counter-clockwise seen from outside when toporient is set.
      if (!facet->toporient) std::swap(f[0], f[1]);
      faces->insert(faces->end(), {3, f[0], f[1], f[2]});
      ++num_faces;
    }
  }
  int curlong = 0;
  int totlong = 0;
  qh_freeqhull(qh, !qh_ALL);
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fclose(err);
  if (text != nullptr) {
    error.assign(text, text_size);
    std::free(text);  // open_memstream allocates with malloc
  }
  if (code != 0 || num_faces < 4) {
    if (error.empty()) error = "qhull exit code " + std::to_string(code);
    return nullptr;
  }
  return std::make_shared<fcl::Convexd>(vertices, num_faces, faces);
}

struct BuiltShape {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  bool is_bvh = false;
  Isometry3 X_FS = Isometry3::Identity();  // may differ from the spec (flipped cone)
  double radius = 0.0;                     // bounding radius about the body frame origin
  std::size_t triangles = 0;
  std::shared_ptr<fcl::Convexd> bound;  // convex hull around a mesh kept as a BVH
  std::array<FlatEnd, 2> ends{};        // flat ends facing ±z, in the geometry's frame
  int num_ends = 0;
  int frustum_sides = 0;
  void add_end(double z, double sign, double disk_radius) {
    FlatEnd& e = ends[static_cast<std::size_t>(num_ends++)];
    e.normal = Vector3(0.0, 0.0, sign);
    e.centre = Vector3(0.0, 0.0, z);
    e.offset = sign * z;
    e.radius = disk_radius;
  }
};

/// `hull`: a mesh becomes its convex hull (robot links with LinkGeometry::kHull); a mesh without
/// a 3-d hull (flat) stays a mesh. `bound`: a mesh kept as a BVH also gets its convex hull as
/// `BuiltShape::bound` (robot links with LinkGeometry::kMesh).
BuiltShape build_shape(const ShapeSpec& s, const std::string& body, BvhKind bvh, bool hull,
                       bool bound = false) {
  BuiltShape b;
  b.X_FS = s.X_FS;
  const double t = s.X_FS.translation().norm();
  switch (s.kind) {
    case ShapeSpec::Kind::kSphere:
      require_positive(s.radius, "a radius", s, body);
      // A zero-length capsule rather than fcl::Sphere: FCL 0.7's sphere-triangle distance
      // returns its points in the local frames and leaves the distance uninitialised on
      // penetration; the capsule takes the general GJK path, which does neither.
      b.geometry = std::make_shared<fcl::Capsuled>(s.radius, 0.0);
      b.radius = t + s.radius;
      break;
    case ShapeSpec::Kind::kBox:
      require_positive(s.size.x(), "a box size x", s, body);
      require_positive(s.size.y(), "a box size y", s, body);
      require_positive(s.size.z(), "a box size z", s, body);
      b.geometry = std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
      b.radius = t + 0.5 * s.size.norm();
      b.add_end(-0.5 * s.size.z(), -1.0, 0.5 * std::min(s.size.x(), s.size.y()));
      b.add_end(0.5 * s.size.z(), 1.0, 0.5 * std::min(s.size.x(), s.size.y()));
      break;
    case ShapeSpec::Kind::kCylinder:
      require_positive(s.radius, "a radius", s, body);
      require_positive(s.length, "a length", s, body);
      b.geometry = std::make_shared<fcl::Cylinderd>(s.radius, s.length);
      b.radius = t + std::hypot(s.radius, 0.5 * s.length);
      b.add_end(-0.5 * s.length, -1.0, s.radius);
      b.add_end(0.5 * s.length, 1.0, s.radius);
      break;
    case ShapeSpec::Kind::kCapsule:
      require_positive(s.radius, "a radius", s, body);
      if (!(std::isfinite(s.length) && s.length >= 0.0)) {
        throw CollisionSceneError(shape_name(s, body) + ": expected a length >= 0, got " +
                                  std::to_string(s.length));
      }
      b.geometry = std::make_shared<fcl::Capsuled>(s.radius, s.length);
      b.radius = t + 0.5 * s.length + s.radius;
      break;
    case ShapeSpec::Kind::kCone: {
      require_positive(s.length, "a length", s, body);
      const double r0 = s.radius;
      const double r1 = s.radius_top;
      if (!(std::isfinite(r0) && std::isfinite(r1) && r0 >= 0.0 && r1 >= 0.0 &&
            std::max(r0, r1) > 0.0)) {
        throw CollisionSceneError(shape_name(s, body) +
                                  ": expected cone radii >= 0, not both 0, got " +
                                  std::to_string(r0) + " and " + std::to_string(r1));
      }
      // The ends in the geometry's own frame (the flipped cone's base is at its −z too).
      const double h = 0.5 * s.length;
      if (r0 == r1) {
        b.geometry = std::make_shared<fcl::Cylinderd>(r0, s.length);
        b.add_end(-h, -1.0, r0);
        b.add_end(h, 1.0, r0);
      } else if (r1 == 0.0) {
        // fcl::Cone: base (radius) at z = −lz/2, apex at +lz/2.
        b.geometry = std::make_shared<fcl::Coned>(r0, s.length);
        b.add_end(-h, -1.0, r0);
      } else if (r0 == 0.0) {
        b.geometry = std::make_shared<fcl::Coned>(r1, s.length);
        b.X_FS = s.X_FS * Eigen::AngleAxisd(kPi, Vector3::UnitX());
        b.add_end(-h, -1.0, r1);
      } else {
        // The polygon's vertices are on circles 1/cos(pi/sides) larger: it contains the disks.
        b.geometry = make_frustum(r0, r1, s.length);
        b.frustum_sides = kFrustumSides;
        b.add_end(-h, -1.0, r0);
        b.add_end(h, 1.0, r1);
      }
      b.radius = t + std::hypot(std::max(r0, r1) / std::cos(kPi / kFrustumSides), 0.5 * s.length);
      break;
    }
    case ShapeSpec::Kind::kMesh: {
      if (!s.mesh || s.mesh->triangles().empty()) {
        throw CollisionSceneError(shape_name(s, body) + ": expected a mesh with triangles, got " +
                                  "none");
      }
      for (const Vector3& v : s.mesh->vertices())
        b.radius = std::max(b.radius, (s.X_FS * v).norm());
      if (hull) {
        std::string error;
        std::shared_ptr<fcl::Convexd> h = convex_hull(s.mesh->vertices(), error);
        if (h) {
          b.triangles = static_cast<std::size_t>(h->getFaceCount());
          b.geometry = std::move(h);
          break;
        }
      }
      b.geometry = make_bvh(bvh, s.mesh->vertices(), s.mesh->triangles());
      b.is_bvh = true;
      b.triangles = s.mesh->triangles().size();
      if (bound) {
        std::string error;  // no 3-d hull (a flat mesh): no bound, the traversal decides
        b.bound = convex_hull(s.mesh->vertices(), error);
        if (b.bound) b.bound->computeLocalAABB();
      }
      break;
    }
  }
  if (!b.is_bvh) b.geometry->computeLocalAABB();
  return b;
}

/// z range of a shape in its frame F, from its bounding radius when it is not axis-aligned.
std::pair<double, double> z_extent(const ShapeSpec& s) {
  const double z = s.X_FS.translation().z();
  const bool axial = std::abs(s.X_FS.linear()(2, 2) - 1.0) < 1e-12;
  switch (s.kind) {
    case ShapeSpec::Kind::kSphere:
      return {z - s.radius, z + s.radius};
    case ShapeSpec::Kind::kMesh: {
      double lo = std::numeric_limits<double>::infinity();
      double hi = -lo;
      if (s.mesh) {
        for (const Vector3& v : s.mesh->vertices()) {
          const double vz = (s.X_FS * v).z();
          lo = std::min(lo, vz);
          hi = std::max(hi, vz);
        }
      }
      return {lo, hi};
    }
    case ShapeSpec::Kind::kBox:
      if (axial) return {z - 0.5 * s.size.z(), z + 0.5 * s.size.z()};
      return {z - 0.5 * s.size.norm(), z + 0.5 * s.size.norm()};
    case ShapeSpec::Kind::kCapsule:
      return {z - 0.5 * s.length - s.radius, z + 0.5 * s.length + s.radius};
    case ShapeSpec::Kind::kCylinder:
    case ShapeSpec::Kind::kCone: {
      const double r = std::max(s.radius, s.radius_top);
      if (axial) return {z - 0.5 * s.length, z + 0.5 * s.length};
      const double e = std::hypot(r, 0.5 * s.length);
      return {z - e, z + e};
    }
  }
  return {z, z};
}

/// Splits a tool shape at the flange-z plane z_cut into the part below (tool) and above
/// (tool_tip). Only axis-aligned cylinders, boxes and cones are cut; others go whole to the side
/// that contains them, or to the tool when they cross the plane.
void split_tool_shape(const ShapeSpec& s, double z_cut, std::vector<ShapeSpec>& tool,
                      std::vector<ShapeSpec>& tip) {
  const auto [lo, hi] = z_extent(s);
  if (lo >= z_cut) {
    tip.push_back(s);
    return;
  }
  if (hi <= z_cut) {
    tool.push_back(s);
    return;
  }
  const bool axial = std::abs(s.X_FS.linear()(2, 2) - 1.0) < 1e-12;
  const bool cuttable =
      axial && (s.kind == ShapeSpec::Kind::kCylinder || s.kind == ShapeSpec::Kind::kBox ||
                s.kind == ShapeSpec::Kind::kCone);
  if (!cuttable) {
    tool.push_back(s);
    return;
  }
  const double h = hi - lo;
  auto piece = [&](double z0, double z1) {
    ShapeSpec p = s;
    p.X_FS.translation().z() = 0.5 * (z0 + z1);  // axial: z is the shape's axis
    if (s.kind == ShapeSpec::Kind::kBox) {
      p.size.z() = z1 - z0;
    } else {
      p.length = z1 - z0;
    }
    if (s.kind == ShapeSpec::Kind::kCone) {
      auto radius_at = [&](double z) {
        return s.radius + (s.radius_top - s.radius) * (z - lo) / h;
      };
      p.radius = radius_at(z0);
      p.radius_top = radius_at(z1);
    }
    return p;
  };
  tool.push_back(piece(lo, z_cut));
  tip.push_back(piece(z_cut, hi));
}

}  // namespace

CollisionScene::CollisionScene(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CollisionScene::~CollisionScene() = default;

const std::vector<BodyInfo>& CollisionScene::bodies() const { return impl_->infos; }
const std::vector<std::pair<int, int>>& CollisionScene::pairs() const { return impl_->pairs; }
double CollisionScene::margin() const { return impl_->margin; }
const KinematicChain& CollisionScene::chain() const { return impl_->chain; }

std::vector<TriangleMesh> CollisionScene::hulls(int body) const {
  if (body < 0 || body >= static_cast<int>(impl_->bodies.size())) {
    throw std::out_of_range("hulls: expected a body index in [0, " +
                            std::to_string(impl_->bodies.size()) + "), got " +
                            std::to_string(body));
  }
  std::vector<TriangleMesh> out;
  for (int i : impl_->bodies[static_cast<std::size_t>(body)].pieces) {
    const CollisionPiece& p = impl_->pieces[static_cast<std::size_t>(i)];
    if (!p.hull) continue;
    const auto& c = static_cast<const fcl::Convexd&>(*p.geometry);
    std::vector<Vector3> v;
    for (const Vector3& x : c.getVertices()) v.push_back(p.X_FS * x);
    std::vector<Triangle> t;
    const std::vector<int>& f = c.getFaces();
    for (std::size_t k = 0; k + 3 < f.size(); k += 4) {
      t.push_back({static_cast<std::uint32_t>(f[k + 1]), static_cast<std::uint32_t>(f[k + 2]),
                   static_cast<std::uint32_t>(f[k + 3])});
    }
    MeshBuildOptions o;
    o.weld_tolerance = 0.0;
    out.push_back(build_triangle_mesh(std::move(v), t, o).mesh);
  }
  return out;
}

std::shared_ptr<const CollisionScene> CollisionScene::build(const RobotModel& robot,
                                                            const CollisionSceneSpec& spec) {
  if (!(std::isfinite(spec.margin) && spec.margin >= 0.0)) {
    throw CollisionSceneError("margin: expected a length >= 0 m, got " +
                              std::to_string(spec.margin));
  }
  if (!(std::isfinite(spec.self_activation) && spec.self_activation > 0.0)) {
    throw CollisionSceneError("self activation: expected a length > 0 m, got " +
                              std::to_string(spec.self_activation));
  }
  if (!(std::isfinite(spec.tool.tip_allowance) && spec.tool.tip_allowance >= 0.0)) {
    throw CollisionSceneError("tip allowance: expected a length >= 0 m, got " +
                              std::to_string(spec.tool.tip_allowance));
  }
  auto impl = std::make_unique<Impl>();
  impl->chain = robot.chain();
  impl->margin = spec.margin;
  const KinematicChain& chain = impl->chain;

  // Joint-origin offsets |o_{i+1} − o_i| (constant), for the motion bound.
  std::array<double, kNumJoints> offset{};
  for (int i = 0; i < kNumJoints; ++i) offset[i] = chain.joint_origin(i).translation().norm();

  std::set<std::string> names;
  auto add_body = [&](const std::string& name, int frame, bool is_robot,
                      const std::vector<ShapeSpec>& shapes, bool hull = false) {
    if (shapes.empty()) return;
    if (!names.insert(name).second) {
      throw CollisionSceneError("body '" + name + "': expected unique body names, got it twice");
    }
    CollisionBody body;
    body.info.name = name;
    body.info.frame = frame;
    body.robot = is_robot;
    const int index = static_cast<int>(impl->bodies.size());
    for (const ShapeSpec& s : shapes) {
      const BuiltShape b = build_shape(s, name, spec.bvh, hull, is_robot && !hull);
      CollisionPiece p;
      p.geometry = b.geometry;
      p.bound = b.bound;
      p.is_bvh = b.is_bvh;
      p.hull = hull && s.kind == ShapeSpec::Kind::kMesh && !b.is_bvh;
      p.body = index;
      p.X_FS = b.X_FS;
      const fcl::AABBd& box = b.geometry->aabb_local;
      p.aabb_center = 0.5 * (box.min_ + box.max_);
      p.aabb_half = 0.5 * (box.max_ - box.min_);
      p.ends = b.ends;
      p.num_ends = b.num_ends;
      p.frustum_sides = b.frustum_sides;
      body.pieces.push_back(static_cast<int>(impl->pieces.size()));
      impl->pieces.push_back(std::move(p));
      body.info.radius = std::max(body.info.radius, b.radius);
      body.info.triangles += b.triangles;
      ++body.info.shapes;
    }
    if (frame >= 0) {
      // |p − o_j| ≤ |p − o_frame| + Σ_{i=j+1..frame} |o_i − o_{i−1}| for j ≤ frame.
      for (int j = 0; j <= frame; ++j) {
        double r = body.info.radius;
        for (int i = j + 1; i <= frame; ++i) r += offset[i];
        body.reach[j] = r;
      }
    }
    impl->bodies.push_back(std::move(body));
  };

  // Robot links.
  for (const LinkCollision& link : robot.collision()) {
    std::vector<ShapeSpec> shapes;
    for (const CollisionShape& cs : link.shapes) {
      ShapeSpec s;
      s.X_FS = cs.X_FS;
      s.source = "link '" + link.link + "'";
      switch (cs.kind) {
        case CollisionShape::Kind::kBox:
          s.kind = ShapeSpec::Kind::kBox;
          s.size = cs.box_size;
          break;
        case CollisionShape::Kind::kCylinder:
          s.kind = ShapeSpec::Kind::kCylinder;
          s.radius = cs.radius;
          s.length = cs.length;
          break;
        case CollisionShape::Kind::kSphere:
          s.kind = ShapeSpec::Kind::kSphere;
          s.radius = cs.radius;
          break;
        case CollisionShape::Kind::kMesh: {
          MeshLoadOptions o;
          o.units = LengthUnit::kMetre;
          MeshLoadResult r = load_stl(cs.mesh_file, o);
          if (!r.ok()) {
            throw CollisionSceneError("link '" + link.link + "' collision mesh: " + r.message);
          }
          std::vector<Vector3> v = r.mesh.vertices();
          for (Vector3& x : v) x = x.cwiseProduct(cs.mesh_scale);
          MeshBuildOptions bo;
          bo.weld_tolerance = 0.0;
          auto mesh = std::make_shared<TriangleMesh>(
              build_triangle_mesh(std::move(v), r.mesh.triangles(), bo).mesh);
          s.kind = ShapeSpec::Kind::kMesh;
          s.mesh = std::move(mesh);
          s.source = cs.mesh_file;
          break;
        }
      }
      shapes.push_back(std::move(s));
    }
    add_body(link.link, link.frame, true, shapes, spec.link_geometry == LinkGeometry::kHull);
  }

  // Tool, split at the tip allowance; its shapes move with L6: compose with X_L6T.
  {
    std::vector<ShapeSpec> tool;
    std::vector<ShapeSpec> tip;
    const double z_cut = spec.tool.X_TC.translation().z() - spec.tool.tip_allowance;
    for (const ShapeSpec& s : spec.tool.shapes) {
      if (spec.tool.tip_allowance > 0.0) {
        split_tool_shape(s, z_cut, tool, tip);
      } else {
        tool.push_back(s);
      }
    }
    for (auto* list : {&tool, &tip}) {
      for (ShapeSpec& s : *list) s.X_FS = chain.tip_offset() * s.X_FS;
    }
    add_body("tool", kNumJoints - 1, true, tool);
    add_body("tool_tip", kNumJoints - 1, true, tip);
  }

  // Static bodies.
  if (spec.part) {
    ShapeSpec s;
    s.kind = ShapeSpec::Kind::kMesh;
    s.mesh = spec.part;
    s.X_FS = spec.X_BP;
    s.source = "part";
    add_body("part", -1, false, {s});
  }
  if (spec.table_z) {
    if (!std::isfinite(*spec.table_z)) {
      throw CollisionSceneError("table: expected a finite height, got " +
                                std::to_string(*spec.table_z));
    }
    ShapeSpec s;
    s.kind = ShapeSpec::Kind::kBox;
    s.size = Vector3(kTableSide, kTableSide, kTableThickness);
    s.X_FS.translation() = Vector3(0.0, 0.0, *spec.table_z - 0.5 * kTableThickness);
    s.source = "table";
    add_body("table", -1, false, {s});
  }
  for (const ObstacleSpec& o : spec.obstacles) {
    if (o.name.empty()) throw CollisionSceneError("obstacle: expected a name, got ''");
    add_body(o.name, -1, false, {o.shape});
  }

  for (const CollisionBody& b : impl->bodies) impl->infos.push_back(b.info);

  // Allowed pairs.
  std::set<std::pair<std::string, std::string>> allowed;
  auto key = [](const std::string& x, const std::string& y) {
    return x < y ? std::make_pair(x, y) : std::make_pair(y, x);
  };
  allowed.insert(key("tool_tip", "part"));
  for (const auto& [x, y] : spec.allowed_pairs) {
    for (const std::string* n : {&x, &y}) {
      if (names.count(*n) == 0 && *n != "tool_tip") {
        std::string list;
        for (const std::string& m : names) list.append(list.empty() ? "" : ", ").append(m);
        throw CollisionSceneError("allowed pair " + x + ":" + y + ": unknown body '" + *n +
                                  "' (bodies: " + list + ")");
      }
    }
    allowed.insert(key(x, y));
  }

  auto tool_pair = [](const CollisionBody& x, const CollisionBody& y) {
    return x.info.name.rfind("tool", 0) == 0 || y.info.name.rfind("tool", 0) == 0;
  };
  if (!(std::isfinite(spec.self_margin) && spec.self_margin >= 0.0)) {
    throw CollisionSceneError("self margin: expected a length >= 0 m, got " +
                              std::to_string(spec.self_margin));
  }
  const int n = static_cast<int>(impl->bodies.size());
  for (int i = 0; i < n; ++i) {
    for (int k = i + 1; k < n; ++k) {
      const CollisionBody& p = impl->bodies[i];
      const CollisionBody& q = impl->bodies[k];
      const int fa = p.info.frame;
      const int fb = q.info.frame;
      if (fa == fb) continue;  // one rigid body (or both static)
      if (p.robot && q.robot) {
        if (!spec.self_collision) continue;
        if (!tool_pair(p, q) && std::abs(fa - fb) == 1) continue;  // adjacent links
      }
      if (allowed.count(key(p.info.name, q.info.name)) != 0) continue;
      CollisionPairInfo pi;
      // a = the body on the later frame (moving), b = the other.
      pi.a = fa > fb ? i : k;
      pi.b = fa > fb ? k : i;
      const bool self = p.robot && q.robot && !tool_pair(p, q);
      pi.required = self ? spec.self_margin : spec.margin;
      if (self) pi.activation_cap = spec.self_margin + spec.self_activation;
      // Every shape pair must have an FCL distance algorithm (the queries put meshes first).
      const auto& table =
          fcl::getDistanceFunctionLookTable<fcl::detail::GJKSolver_libccd<double>>();
      for (int ia : p.pieces) {
        for (int ib : q.pieces) {
          const CollisionPiece& x = impl->pieces[ia];
          const CollisionPiece& y = impl->pieces[ib];
          const bool swap = y.is_bvh && !x.is_bvh;
          const fcl::NODE_TYPE t1 = (swap ? y : x).geometry->getNodeType();
          const fcl::NODE_TYPE t2 = (swap ? x : y).geometry->getNodeType();
          if (table.distance_matrix[t1][t2] == nullptr) {
            throw CollisionSceneError("FCL has no distance algorithm for " + p.info.name + " vs " +
                                      q.info.name + " (node types " + std::to_string(t1) + ", " +
                                      std::to_string(t2) + ")");
          }
        }
      }
      impl->pair_info.push_back(pi);
      impl->pairs.emplace_back(pi.a, pi.b);
    }
  }
  return std::shared_ptr<const CollisionScene>(new CollisionScene(std::move(impl)));
}

}  // namespace urcam::solvers
