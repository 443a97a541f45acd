// Surface paths (urcam/core/surface_path.hpp), poses (path_poses.hpp) and the closest-point
// index (urcam/solvers/mesh_query.hpp) against analytic truth on meshes built here, plus the
// shared third-party meshes (skipped when ../shared/data is absent).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/path_poses.hpp"
#include "urcam/core/surface_path.hpp"
#include "urcam/solvers/mesh_query.hpp"

namespace urcam {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

TriangleMesh build(std::vector<Vector3> v, const std::vector<Triangle>& t,
                   const MeshBuildOptions& o = {}) {
  return build_triangle_mesh(std::move(v), t, o).mesh;
}

/// Square [0, a]² at z = 0 from 2 triangles, normal +z.
TriangleMesh two_triangle_plane(double a) {
  return build({{0, 0, 0}, {a, 0, 0}, {a, a, 0}, {0, a, 0}}, {{{0, 1, 2}}, {{0, 2, 3}}});
}

/// Open cylinder, radius r, n facets round, `rings` + 1 rings over height h, normals outward.
TriangleMesh cylinder(double r, int n, double h, int rings) {
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  for (int j = 0; j <= rings; ++j) {
    for (int i = 0; i < n; ++i) {
      const double th = 2.0 * kPi * i / n;
      v.emplace_back(r * std::cos(th), r * std::sin(th), h * j / rings);
    }
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * n + (i % n)); };
  for (int j = 0; j < rings; ++j) {
    for (int i = 0; i < n; ++i) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return build(std::move(v), t);  // open: the input order (outward) is kept
}

/// Icosphere of radius r with `levels` subdivisions (vertices on the sphere).
TriangleMesh icosphere(double r, int levels) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0},
                            {0, -1, p}, {0, 1, p}, {0, -1, -p}, {0, 1, -p},
                            {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  for (auto& x : v) x.normalize();
  std::vector<Triangle> t = {{{0, 11, 5}}, {{0, 5, 1}},  {{0, 1, 7}},   {{0, 7, 10}}, {{0, 10, 11}},
                             {{1, 5, 9}},  {{5, 11, 4}}, {{11, 10, 2}}, {{10, 7, 6}}, {{7, 1, 8}},
                             {{3, 9, 4}},  {{3, 4, 2}},  {{3, 2, 6}},   {{3, 6, 8}},  {{3, 8, 9}},
                             {{4, 9, 5}},  {{2, 4, 11}}, {{6, 2, 10}},  {{8, 6, 7}},  {{9, 8, 1}}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto m = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const auto id = static_cast<std::uint32_t>(v.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<Triangle> next;
    for (const Triangle& f : t) {
      const std::uint32_t a = m(f[0], f[1]), b = m(f[1], f[2]), c = m(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    t.swap(next);
  }
  for (auto& x : v) x *= r;
  return build(std::move(v), t);
}

/// Box [0, a]³ with each side split into n × n squares (two triangles each).
TriangleMesh box(double a, int n) {
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  // Each side: origin o, in-plane axes u, w with u × w outward.
  const std::array<std::array<Vector3, 3>, 6> sides = {{
      {Vector3(0, 0, a), Vector3(1, 0, 0), Vector3(0, 1, 0)},       // top
      {Vector3(0, 1, 0) * a, Vector3(1, 0, 0), Vector3(0, -1, 0)},  // bottom (z = 0)
      {Vector3(a, 0, 0), Vector3(0, 1, 0), Vector3(0, 0, 1)},       // x = a
      {Vector3(0, a, 0), Vector3(0, -1, 0), Vector3(0, 0, 1)},      // x = 0
      {Vector3(0, 0, 0), Vector3(1, 0, 0), Vector3(0, 0, 1)},       // y = 0 (u × w = −y)
      {Vector3(a, a, 0), Vector3(-1, 0, 0), Vector3(0, 0, 1)},      // y = a
  }};
  for (const auto& s : sides) {
    const auto base = static_cast<std::uint32_t>(v.size());
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) v.push_back(s[0] + a * (s[1] * i + s[2] * j) / n);
    }
    auto id = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  }
  return build(std::move(v), t);  // closed: oriented outward by signed volume
}

double polyline_length(const std::vector<SurfacePathPoint>& p) {
  double s = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) s += (p[i].p_P - p[i - 1].p_P).norm();
  return s;
}

void expect_frames_orthonormal(const PathPoses& poses) {
  for (std::size_t i = 0; i < poses.X_BT.size(); ++i) {
    const Matrix3 R = poses.X_BT[i].linear();
    EXPECT_LE((R.transpose() * R - Matrix3::Identity()).norm(), 1e-12) << "waypoint " << i;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12) << "waypoint " << i;
    if (i > 0) {
      EXPECT_GE(poses.R_PS[i].col(0).dot(poses.R_PS[i - 1].col(0)), 0.0) << "X flip at " << i;
    }
  }
}

std::vector<SurfacePoint> snap(const MeshClosestPointIndex& index, const std::vector<Vector3>& p,
                               double tol = 1e-3) {
  const SnapResult r = snap_picks(index, p, tol);
  EXPECT_TRUE(r.ok()) << r.message;
  return r.picks;
}

TEST(SurfacePath, TwoTrianglePlaneIsStraightWithPointsInsideFaces) {
  const TriangleMesh mesh = two_triangle_plane(0.1);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  const Vector3 a(0.01, 0.07, 0.0), b(0.09, 0.02, 0.0);
  const auto picks = snap(index, {a, b});
  SurfacePathOptions o;
  o.step = 0.005;
  const SurfacePath p = find_surface_path(topo, picks, o);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_NEAR(p.length, (b - a).norm(), 1e-15);
  // The exact path: start, the diagonal crossing, end.
  ASSERT_EQ(p.exact.size(), 3U);
  EXPECT_NEAR(p.exact[1].p_P.x(), p.exact[1].p_P.y(), 1e-15);  // on the diagonal x = y
  const auto pieces = static_cast<std::size_t>(std::ceil((b - a).norm() / 0.005));
  EXPECT_EQ(p.points.size(), pieces + 1);
  std::size_t inside = 0;
  for (const auto& q : p.points) {
    // On the segment a–b.
    EXPECT_LE(((q.p_P - a).cross(b - a)).norm() / (b - a).norm(), 1e-15);
    EXPECT_NEAR(q.p_P.z(), 0.0, 1e-15);
    if (q.point.barycentric.minCoeff() > 1e-6) ++inside;
    EXPECT_NEAR(q.n_P.z(), 1.0, 1e-12);
  }
  EXPECT_GE(inside, pieces - 2);  // interior points lie inside faces, not on nodes or edges
  // Arc lengths increase by at most the step.
  for (std::size_t i = 1; i < p.points.size(); ++i) {
    EXPECT_LE(p.points[i].s - p.points[i - 1].s, 0.005 + 1e-15);
  }
}

TEST(SurfacePath, CylinderGeodesicIsTheHelix) {
  const double r = 0.05, h = 0.1;
  const TriangleMesh mesh = cylinder(r, 128, h, 24);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> th(0.0, 2.0 * kPi), dth(-0.95 * kPi, 0.95 * kPi),
      z(0.005, h - 0.005);
  double worst = 0.0, worst_paper = 0.0;
  SurfacePathOptions paper;
  paper.method = SurfaceMethod::kPaper;
  paper.project = [&](const Vector3& q) { return index.closest_point(q).point; };
  for (int k = 0; k < 20; ++k) {
    const double t0 = th(rng), dt = dth(rng), z0 = z(rng), z1 = z(rng);
    const Vector3 a(r * std::cos(t0), r * std::sin(t0), z0);
    const Vector3 b(r * std::cos(t0 + dt), r * std::sin(t0 + dt), z1);
    const auto picks = snap(index, {a, b});
    const double truth = std::hypot(r * dt, z1 - z0);
    const SurfacePath p = find_surface_path(topo, picks);
    ASSERT_TRUE(p.ok()) << p.message;
    EXPECT_EQ(p.stats.fallback_segments, 0U);
    EXPECT_NEAR(p.length, polyline_length(p.exact), 1e-12);
    worst = std::max(worst, std::abs(p.length - truth) / truth);
    const SurfacePath q = find_surface_path(topo, picks, paper);
    ASSERT_TRUE(q.ok()) << q.message;
    worst_paper = std::max(worst_paper, std::abs(q.length - truth) / truth);
  }
  EXPECT_LE(worst, 1e-3);
  RecordProperty("geodesic_worst_rel_err", std::to_string(worst));
  RecordProperty("paper_worst_rel_err", std::to_string(worst_paper));
  std::printf(
      "cylinder R=50mm, 128 facets, 20 random pairs: geodesic worst %.3e, paper worst %.3e\n",
      worst, worst_paper);
  EXPECT_GT(worst_paper, worst);  // the node-only baseline is clearly worse
}

TEST(SurfacePath, IcosphereGeodesicIsTheGreatCircleWithinTheFacetingBound) {
  const double R = 0.1;
  const TriangleMesh mesh = icosphere(R, 5);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  // Inradius: the faceted sphere lies between it and R, so any surface path is ≥ r_in · angle.
  double r_in = R;
  for (std::size_t f = 0; f < mesh.triangles().size(); ++f) {
    r_in = std::min(r_in, mesh.face_normals()[f].dot(mesh.vertices()[mesh.triangles()[f][0]]));
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  int tested = 0;
  double worst = 0.0;
  while (tested < 12) {
    const Vector3 u = Vector3(g(rng), g(rng), g(rng)).normalized();
    const Vector3 w = Vector3(g(rng), g(rng), g(rng)).normalized();
    const double angle = std::atan2(u.cross(w).norm(), u.dot(w));
    if (angle > 0.9 * kPi || angle < 0.1) continue;
    ++tested;
    const auto picks = snap(index, {R * u, R * w});
    const Vector3 pa = surface_position(mesh, picks[0]), pb = surface_position(mesh, picks[1]);
    const double pick_angle = std::atan2(pa.cross(pb).norm(), pa.dot(pb));
    const SurfacePath p = find_surface_path(topo, picks);
    ASSERT_TRUE(p.ok()) << p.message;
    EXPECT_GE(p.length, r_in * pick_angle * (1.0 - 1e-12));
    EXPECT_LE(p.length, R * pick_angle * (1.0 + 1e-4));
    worst = std::max(worst, std::abs(p.length - R * angle) / (R * angle));
    // The plane method on a sphere is the great-circle section: never shorter than the geodesic.
    SurfacePathOptions plane;
    plane.method = SurfaceMethod::kPlane;
    const SurfacePath s = find_surface_path(topo, picks, plane);
    ASSERT_TRUE(s.ok()) << s.message;
    EXPECT_GE(s.length, p.length * (1.0 - 1e-12));
    EXPECT_LE(std::abs(s.length - R * angle) / (R * angle), 5e-3);
    const Vector3 m = (pb - pa)
                          .cross(surface_normal(mesh, picks[0]) + surface_normal(mesh, picks[1]))
                          .normalized();
    for (const auto& q : s.exact) EXPECT_LE(std::abs(m.dot(q.p_P - pa)), 1e-12);
  }
  EXPECT_LE(worst, 1.0 - r_in / R + 1e-4);
  EXPECT_LE(worst, 5e-3);
  std::printf("icosphere R=100mm, 5 levels: geodesic worst %.3e vs great circle (bound %.3e)\n",
              worst, 1.0 - r_in / R);
}

TEST(SurfacePath, BoxEdgeUnfoldsStraightAndNormalsSwitch) {
  const double a = 0.1;
  const TriangleMesh mesh = box(a, 6);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  // Top (z = a) to side x = a; unfolded about the edge x = z = a the side point is at
  // x = 2a − z.
  const Vector3 pa(0.031, 0.017, a), pb(a, 0.083, 0.042);
  const auto picks = snap(index, {pa, pb});
  SurfacePathOptions o;
  o.step = 0.004;
  const SurfacePath p = find_surface_path(topo, picks, o);
  ASSERT_TRUE(p.ok()) << p.message;
  const double truth = std::hypot(2.0 * a - pb.z() - pa.x(), pb.y() - pa.y());
  EXPECT_NEAR(p.length, truth, 1e-12);
  EXPECT_EQ(p.stats.feature_crossings, 1U);
  PathPoseOptions po;
  const PathPoses poses = compute_path_poses(p.points, po);
  expect_frames_orthonormal(poses);
  bool crossed = false;
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    crossed = crossed || p.points[i].feature;  // from the crossing on, the side's normal
    const Vector3 n_true = crossed ? Vector3::UnitX() : Vector3::UnitZ();
    const Vector3 z = poses.X_BT[i].linear().col(2);
    EXPECT_GE(z.dot(-n_true), std::cos(kPi / 180.0)) << "waypoint " << i;
  }
  EXPECT_TRUE(crossed);
  EXPECT_NEAR(poses.max_normal_change, 0.5 * kPi, 1e-12);
}

TEST(PathPoses, LeadWorkStandoffAndPartPoseMeasuredBack) {
  const TriangleMesh mesh = two_triangle_plane(0.1);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  const auto picks = snap(index, {{0.01, 0.01, 0.0}, {0.09, 0.05, 0.0}, {0.02, 0.09, 0.0}});
  PathPoseOptions po;
  po.lead_angle = 0.2;
  po.work_angle = -0.35;
  po.standoff = 0.003;
  po.X_BP.linear() = Eigen::AngleAxisd(0.7, Vector3(1, 2, 3).normalized()).toRotationMatrix();
  po.X_BP.translation() = Vector3(0.3, -0.2, 0.1);
  const SurfaceToolpath tp = plan_surface_toolpath(topo, picks, {}, po);
  ASSERT_TRUE(tp.ok()) << tp.path.message;
  ASSERT_EQ(tp.trajectory.waypoints.size(), tp.path.points.size());
  expect_frames_orthonormal(tp.poses);
  for (std::size_t i = 0; i < tp.path.points.size(); ++i) {
    const Isometry3 X_PT = po.X_BP.inverse() * tp.poses.X_BT[i];
    const Matrix3& S = tp.poses.R_PS[i];
    EXPECT_LE((S.col(2) + Vector3::UnitZ()).norm(), 1e-12);  // Z into the part
    const Vector3 z = S.transpose() * X_PT.linear().col(2);  // tool Z in the surface frame
    EXPECT_NEAR(std::atan2(z.x(), z.z()), po.lead_angle, 1e-9) << i;
    EXPECT_NEAR(std::asin(-z.y()), po.work_angle, 1e-9) << i;
    EXPECT_LE((X_PT.translation() - (tp.path.points[i].p_P + 0.003 * Vector3::UnitZ())).norm(),
              1e-12);
    // X along travel (the path is piecewise straight: compare with the piece direction).
    if (i > 0 && i + 1 < tp.path.points.size() && tp.path.points[i].pick < 0) {
      const Vector3 d = (tp.path.points[i + 1].p_P - tp.path.points[i - 1].p_P).normalized();
      EXPECT_NEAR(S.col(0).dot(d), 1.0, 1e-12) << i;
    }
  }
}

TEST(PathPoses, CuspKeepsFramesContinuous) {
  const TriangleMesh mesh = two_triangle_plane(0.1);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  const auto picks = snap(index, {{0.01, 0.05, 0.0}, {0.09, 0.05, 0.0}, {0.01, 0.05, 0.0}});
  const SurfaceToolpath tp = plan_surface_toolpath(topo, picks);
  ASSERT_TRUE(tp.ok());
  EXPECT_GT(tp.poses.reversed_frames, 0U);
  expect_frames_orthonormal(tp.poses);
  for (std::size_t i = 1; i < tp.poses.X_BT.size(); ++i) {
    const Matrix3 d = tp.poses.X_BT[i - 1].linear().transpose() * tp.poses.X_BT[i].linear();
    EXPECT_LE(std::acos(std::clamp((d.trace() - 1.0) / 2.0, -1.0, 1.0)), 1e-9) << i;
  }
}

/// Closed prism round the Z axis as scripts/make-example-parts.sh builds it: n facets, each
/// wall facet two triangles spanning the full height (vertices only on the two rings), caps as
/// fans to a centre vertex, so the ring edges are 90° feature edges. Vertices: bottom ring
/// 0..n−1 (angle 2πi/n), top ring n..2n−1, bottom centre 2n, top centre 2n+1.
TriangleMesh closed_prism(double r, int n, double h) {
  std::vector<Vector3> v;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < n; ++i) {
      const double th = 2.0 * kPi * i / n;
      v.emplace_back(r * std::cos(th), r * std::sin(th), h * j);
    }
  }
  v.emplace_back(0.0, 0.0, 0.0);
  v.emplace_back(0.0, 0.0, h);
  const auto un = static_cast<std::uint32_t>(n);
  std::vector<Triangle> t;
  for (std::uint32_t i = 0; i < un; ++i) {
    const std::uint32_t i1 = (i + 1) % un;
    t.push_back({i, i1, un + i1});
    t.push_back({i, un + i1, un + i});
    t.push_back({2 * un + 1, un + i, un + i1});
    t.push_back({2 * un, i1, i});
  }
  return build(std::move(v), t);
}

/// Exact shortest length between two wall points of that prism (independent of the path code).
/// A wall point is (s, z): s the arc length along the polygon from vertex 0 (s ∈ [0, n·e),
/// e = 2r·sin(π/n)), z the height. A shortest path either stays on the wall, which unrolls to a
/// plane (length √(Δs² + Δz²), either way round), or goes down (up) the wall to a ring point X,
/// straight across the flat convex cap to a ring point Y (the chord, a lower bound for any
/// path between them) and up (down) the wall: min over X, Y of √((s_a − s_X)² + z_a²) + |XY| +
/// √((s_Y − s_b)² + z_b²), minimised by a 512² grid and 40 halvings of a local 5² grid. Crossing
/// a cap twice is never shorter (the second chord would shortcut the wall between).
double prism_truth(double r, int n, double h, double sa, double za, double sb, double zb) {
  const double e = 2.0 * r * std::sin(kPi / n);
  const double per = n * e;
  auto ring = [&](double s) {
    s = std::fmod(std::fmod(s, per) + per, per);
    const int k = std::min(static_cast<int>(s / e), n - 1);
    const double f = (s - k * e) / e;
    const double a0 = 2.0 * kPi * k / n, a1 = 2.0 * kPi * (k + 1) / n;
    return Eigen::Vector2d((1 - f) * r * std::cos(a0) + f * r * std::cos(a1),
                           (1 - f) * r * std::sin(a0) + f * r * std::sin(a1));
  };
  auto wrap = [&](double d) {  // shorter way round
    d = std::fmod(std::abs(d), per);
    return std::min(d, per - d);
  };
  double best = std::hypot(wrap(sb - sa), zb - za);
  for (const double cap_z : {0.0, h}) {
    const double ha = std::abs(za - cap_z), hb = std::abs(zb - cap_z);
    auto f = [&](double x, double y) {
      return std::hypot(wrap(sa - x), ha) + (ring(x) - ring(y)).norm() +
             std::hypot(wrap(y - sb), hb);
    };
    double bx = 0.0, by = 0.0, bf = f(0.0, 0.0);
    constexpr int kGrid = 512;
    for (int i = 0; i < kGrid; ++i) {
      for (int j = 0; j < kGrid; ++j) {
        const double x = per * i / kGrid, y = per * j / kGrid;
        const double v = f(x, y);
        if (v < bf) bf = v, bx = x, by = y;
      }
    }
    double step = per / kGrid;
    for (int level = 0; level < 40; ++level, step *= 0.5) {
      const double cx = bx, cy = by;
      for (int i = -2; i <= 2; ++i) {
        for (int j = -2; j <= 2; ++j) {
          const double v = f(cx + i * step, cy + j * step);
          if (v < bf) bf = v, bx = cx + i * step, by = cy + j * step;
        }
      }
    }
    best = std::min(best, bf);
  }
  return best;
}

bool uses(const Triangle& t, std::uint32_t v) { return t[0] == v || t[1] == v || t[2] == v; }

/// The point of that prism's wall at arc length s (from vertex 0) and height z.
Vector3 prism_wall_point(double r, int n, double s, double z) {
  const double e = 2.0 * r * std::sin(kPi / n);
  const int k = std::min(static_cast<int>(s / e), n - 1);
  const double f = (s - k * e) / e;
  const double a0 = 2.0 * kPi * k / n, a1 = 2.0 * kPi * (k + 1) / n;
  return {(1 - f) * r * std::cos(a0) + f * r * std::cos(a1),
          (1 - f) * r * std::sin(a0) + f * r * std::sin(a1), z};
}

// Regression: picks 1 mm above the bottom ring of a closed 128-facet cylinder (wall triangles
// spanning the full height, the ring a 90° feature edge) gave 235 mm instead of 62.8 mm: a pick
// on a vertical edge lay on the strip's first portal, the funnel's 180° wedge pinned the path to
// the top vertex and the reroutes then cycled until the pass cap.
TEST(SurfacePath, ClosedCylinderPicksNearTheBottomRingAreShortest) {
  const double r = 0.04, h = 0.11;
  const int n = 128;
  const double e = 2.0 * r * std::sin(kPi / n);
  const TriangleMesh mesh = closed_prism(r, n, h);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> vertex(0, n - 1), facets(1, 20), kind(0, 2);
  std::uniform_real_distribution<double> frac(0.0, 1.0), dz(0.0, 0.01);
  double worst = 0.0, worst_cap = 0.0;
  int cap_shorter = 0, wall_shortest = 0;
  for (int k = 0; k < 16; ++k) {
    // At a vertex angle (on a vertical edge), halfway between, or anywhere on the facet.
    auto offset = [&]() {
      const int c = kind(rng);
      return c == 0 ? 0.0 : (c == 1 ? 0.5 * e : frac(rng) * e);
    };
    const double sa = vertex(rng) * e + offset();
    const int d = facets(rng) * (k % 2 == 0 ? 1 : -1);
    const double sb = std::fmod(sa + d * e + offset() + n * e, n * e);
    const double za = 0.001, zb = k < 8 ? 0.001 : 0.001 + dz(rng);
    const auto picks =
        snap(index, {prism_wall_point(r, n, sa, za), prism_wall_point(r, n, sb, zb)}, 1e-9);
    const double truth = prism_truth(r, n, h, sa, za, sb, zb);
    const double wall = std::hypot(std::min(std::abs(sb - sa), n * e - std::abs(sb - sa)), zb - za);
    const SurfacePath p = find_surface_path(topo, picks);
    ASSERT_TRUE(p.ok()) << p.message;
    EXPECT_EQ(p.stats.pass_cap_hits, 0U) << "pair " << k;
    EXPECT_EQ(p.stats.fallback_segments, 0U) << "pair " << k;
    EXPECT_NEAR(p.length, polyline_length(p.exact), 1e-12);
    // The true shortest path on the closed part: on the wall for some pairs, over the cap (in
    // across the ring, a chord, out again) for the others, where that is shorter.
    EXPECT_GE(p.length, truth * (1.0 - 1e-9)) << "pair " << k;
    EXPECT_NEAR(p.length, truth, 1e-3 * truth) << "pair " << k << ": s " << sa << " -> " << sb;
    worst = std::max(worst, std::abs(p.length - truth) / truth);
    if (truth < wall * (1.0 - 1e-9)) {
      ++cap_shorter;
      worst_cap = std::max(worst_cap, (p.length - truth) / truth);
    } else {
      EXPECT_NEAR(p.length, wall, 1e-9 * wall) << "pair " << k;
      ++wall_shortest;
    }
  }
  std::printf(
      "closed prism R=40mm, 128 facets, 16 pairs 1 mm above the ring: worst %.3e vs the exact "
      "shortest path; %d pairs on the wall, %d over the cap (worst %.3e there)\n",
      worst, wall_shortest, cap_shorter, worst_cap);
  EXPECT_GE(wall_shortest, 4);  // both kinds of shortest path occur
  EXPECT_GE(cap_shorter, 2);
  RecordProperty("worst_rel_err", std::to_string(worst));

  // The reported picks: 0° and 90° at z = 1 mm, on vertical edges (gave 234.8 mm). The shortest
  // path is not the 32-facet arc on the wall (62.83 mm) but dips over the bottom cap (57.95 mm).
  const auto quarter = snap(index, {{r, 0.0, 0.001}, {0.0, r, 0.001}}, 1e-9);
  const SurfacePath q = find_surface_path(topo, quarter);
  ASSERT_TRUE(q.ok()) << q.message;
  EXPECT_EQ(q.stats.pass_cap_hits, 0U);
  const double quarter_truth = prism_truth(r, n, h, 0.0, 0.001, 32 * e, 0.001);
  EXPECT_LT(quarter_truth, 32 * e - 0.004);
  EXPECT_NEAR(q.length, quarter_truth, 1e-3 * quarter_truth);
  EXPECT_GE(q.length, quarter_truth * (1.0 - 1e-9));
  std::printf("quarter at z = 1 mm: %.6f mm (exact %.6f mm, wall arc %.6f mm)\n", 1e3 * q.length,
              1e3 * quarter_truth, 1e3 * 32 * e);
}

TEST(SurfacePath, ClosedCylinderPicksOnRingVerticesAndVerticalEdges) {
  const double r = 0.04, h = 0.11;
  const int n = 128;
  const double e = 2.0 * r * std::sin(kPi / n);
  const TriangleMesh mesh = closed_prism(r, n, h);
  const SurfaceTopology topo(mesh);
  // Mesh vertex at ring position i (welding may renumber): bottom ring, or top with `top`.
  auto ring_vertex = [&](int i, bool top) {
    const double th = 2.0 * kPi * i / n;
    const Vector3 q(r * std::cos(th), r * std::sin(th), top ? h : 0.0);
    const auto& V = mesh.vertices();
    std::uint32_t best = 0;
    for (std::uint32_t v = 1; v < V.size(); ++v) {
      if ((V[v] - q).norm() < (V[best] - q).norm()) best = v;
    }
    EXPECT_LE((V[best] - q).norm(), 1e-12);
    return best;
  };
  // Two bottom ring vertices: the chord across the flat cap (the Euclidean distance, a lower
  // bound for any path), for near and far pairs.
  const std::uint32_t v0 = ring_vertex(0, false);
  for (const int k : {1, 5, 32, 64, 100}) {
    const std::uint32_t v = ring_vertex(k, false);
    const SurfacePath p = find_surface_path(
        topo, {surface_point_at_vertex(topo, v0), surface_point_at_vertex(topo, v)});
    ASSERT_TRUE(p.ok()) << p.message;
    EXPECT_EQ(p.stats.pass_cap_hits, 0U);
    EXPECT_NEAR(p.length, (mesh.vertices()[v] - mesh.vertices()[v0]).norm(), 1e-12) << k;
  }
  // Bottom ring vertex to the top ring vertex above it: the vertical edge, length h.
  {
    const SurfacePath p =
        find_surface_path(topo, {surface_point_at_vertex(topo, ring_vertex(3, false)),
                                 surface_point_at_vertex(topo, ring_vertex(3, true))});
    ASSERT_TRUE(p.ok()) << p.message;
    EXPECT_NEAR(p.length, h, 1e-12);
  }
  // A ring vertex to a wall point 1 mm up, 6.5 facets on: against the exact truth.
  {
    const MeshClosestPointIndex index(mesh);
    const auto b = snap(index, {prism_wall_point(r, n, 6.5 * e, 0.001)}, 1e-9);
    const SurfacePath p = find_surface_path(topo, {surface_point_at_vertex(topo, v0), b[0]});
    ASSERT_TRUE(p.ok()) << p.message;
    const double truth = prism_truth(r, n, h, 0.0, 0.0, 6.5 * e, 0.001);
    EXPECT_NEAR(p.length, truth, 1e-9 * truth);
  }
  // Picks exactly on vertical edges (a barycentric coordinate exactly 0), each given in either
  // triangle holding the edge: 8 facets apart at z = 1 mm (the arc 8e), and up the same edge.
  const auto& tris = mesh.triangles();
  auto on_edge = [&](int i, double z, int which) {
    const std::uint32_t lo = ring_vertex(i, false), hi = ring_vertex(i, true);
    int seen = 0;
    for (std::uint32_t f = 0; f < tris.size(); ++f) {
      if (!(uses(tris[f], lo) && uses(tris[f], hi)) || seen++ != which) continue;
      SurfacePoint p;
      p.face = f;
      p.barycentric.setZero();
      for (int c = 0; c < 3; ++c) {
        if (tris[f][c] == lo) p.barycentric[c] = 1.0 - z / h;
        if (tris[f][c] == hi) p.barycentric[c] = z / h;
      }
      return p;
    }
    ADD_FAILURE() << "no triangle " << which << " on the vertical edge " << i;
    return SurfacePoint{};
  };
  for (const int la : {0, 1}) {
    for (const int lb : {0, 1}) {
      const SurfacePath p =
          find_surface_path(topo, {on_edge(10, 0.001, la), on_edge(18, 0.001, lb)});
      ASSERT_TRUE(p.ok()) << p.message;
      EXPECT_EQ(p.stats.pass_cap_hits, 0U);
      EXPECT_NEAR(p.length, 8 * e, 1e-12) << la << lb;
      const SurfacePath q =
          find_surface_path(topo, {on_edge(10, 0.001, la), on_edge(10, 0.05, lb)});
      ASSERT_TRUE(q.ok()) << q.message;
      EXPECT_NEAR(q.length, 0.049, 1e-12) << la << lb;
    }
  }
}

TEST(SurfacePath, DeterministicAndBadInputs) {
  const TriangleMesh mesh = icosphere(0.1, 3);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  const auto picks = snap(index, {{0.1, 0, 0}, {0, 0.1, 0}, {0, 0, -0.1}});
  const SurfacePath p1 = find_surface_path(topo, picks);
  const SurfacePath p2 = find_surface_path(topo, picks);
  ASSERT_EQ(p1.points.size(), p2.points.size());
  for (std::size_t i = 0; i < p1.points.size(); ++i) {
    EXPECT_EQ(p1.points[i].p_P, p2.points[i].p_P);
    EXPECT_EQ(p1.points[i].n_P, p2.points[i].n_P);
  }
  EXPECT_THROW((void)find_surface_path(topo, {picks[0]}), std::invalid_argument);
  std::vector<SurfacePoint> bad = picks;
  bad[1].face = static_cast<std::uint32_t>(mesh.triangles().size());
  try {
    (void)find_surface_path(topo, bad);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pick 2: expected a triangle index"), std::string::npos)
        << e.what();
  }
  bad = picks;
  bad[2].barycentric = Vector3(0.5, 0.6, -0.1);
  EXPECT_THROW((void)find_surface_path(topo, bad), std::invalid_argument);
  SurfacePathOptions o;
  o.step = 0.0;
  EXPECT_THROW((void)find_surface_path(topo, picks, o), std::invalid_argument);
  o = {};
  o.method = SurfaceMethod::kPaper;
  EXPECT_THROW((void)find_surface_path(topo, picks, o), std::invalid_argument);
  // A pick 1 m away from the part: named by index with its distance.
  const SnapResult s = snap_picks(index, {{0.1, 0, 0}, {1.1, 0, 0}}, 1e-3);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.bad_index, 1U);
  EXPECT_NEAR(s.distances[1], 1.0, 1e-12);
  EXPECT_NE(s.message.find("pick 2"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("1000.000 mm from the part"), std::string::npos) << s.message;
  // Two unconnected bodies: no route, naming the picks.
  std::vector<Vector3> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 0, 0}, {6, 0, 0}, {5, 1, 0}};
  const TriangleMesh two = build(v, {{{0, 1, 2}}, {{3, 4, 5}}});
  const SurfaceTopology t2(two);
  SurfacePoint q0, q1;
  q0.face = 0;
  q1.face = 1;
  const SurfacePath none = find_surface_path(t2, {q0, q1});
  EXPECT_EQ(none.status, SurfacePathStatus::kNoRoute);
  EXPECT_NE(none.message.find("picks 1 and 2"), std::string::npos) << none.message;
}

/// A closed L bracket (mm sizes): the profile (0,0) (a,0) (a,t) (t,t) (t,a) (0,a) in the x–z
/// plane extruded along y over [0, len] in n slices, then rotated by R and moved by o. Its only
/// concave edge is the inner corner x = z = t; the inner faces have normals +z (horizontal
/// plate) and +x (vertical plate) before R.
TriangleMesh l_bracket(double a, double t, double len, int n, const Matrix3& R, const Vector3& o,
                       std::vector<Vector3>* raw = nullptr,
                       std::vector<Triangle>* raw_t = nullptr) {
  const std::array<std::array<double, 2>, 6> prof = {
      {{0, 0}, {a, 0}, {a, t}, {t, t}, {t, a}, {0, a}}};
  std::vector<Vector3> v;
  std::vector<Triangle> tr;
  for (int j = 0; j <= n; ++j) {
    for (const auto& q : prof) v.push_back(o + R * Vector3(q[0], len * j / n, q[1]));
  }
  auto id = [](int i, int j) { return static_cast<std::uint32_t>(6 * j + (i % 6)); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < 6; ++i) {
      tr.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      tr.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  for (int j : {0, n}) {  // end caps: two quads (0,1,2,3) and (0,3,4,5)
    for (const auto& q : std::array<std::array<int, 4>, 2>{{{0, 1, 2, 3}, {0, 3, 4, 5}}}) {
      tr.push_back({id(q[0], j), id(q[1], j), id(q[2], j)});
      tr.push_back({id(q[0], j), id(q[2], j), id(q[3], j)});
    }
  }
  if (raw != nullptr) *raw = v;
  if (raw_t != nullptr) *raw_t = tr;
  return build(std::move(v), tr);  // closed: oriented outward by signed volume
}

/// Angle (rad) between a direction and a plane with unit normal n.
double angle_to_plane(const Vector3& d, const Vector3& n) {
  return std::asin(std::min(1.0, std::abs(d.normalized().dot(n))));
}

std::string sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

TEST(SurfaceSeam, LBracketFollowsTheInnerCornerWithZBisectingThePlates) {
  const Matrix3 R =
      Eigen::AngleAxisd(0.7, Vector3(1, 2, 3).normalized()).toRotationMatrix();  // not axis-aligned
  const Vector3 o(0.3, -0.2, 0.1);
  const double a = 0.06, t = 0.01, len = 0.1;
  const TriangleMesh mesh = l_bracket(a, t, len, 10, R, o);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  // Picks on the inner faces 0.5 mm and 0.7 mm from the corner; a third further along.
  const auto picks =
      snap(index, {o + R * Vector3(t + 0.0005, 0.015, t), o + R * Vector3(t, 0.055, t + 0.0007),
                   o + R * Vector3(t + 0.0003, 0.085, t)});
  SurfacePathOptions so;
  so.method = SurfaceMethod::kSeam;
  so.step = 0.003;
  const SurfaceToolpath tp = plan_surface_toolpath(topo, picks, so);
  ASSERT_TRUE(tp.ok()) << tp.path.message;
  EXPECT_EQ(tp.path.stats.seam_edges, 10U);  // the 10 corner slices, nothing else
  EXPECT_EQ(tp.path.stats.seam_contact_edges, 0U);
  EXPECT_NEAR(tp.path.stats.max_seam_snap, 0.0007, 1e-12);
  EXPECT_NEAR(tp.path.length, 0.07, 1e-12);
  ASSERT_EQ(tp.path.segment_lengths.size(), 2U);
  EXPECT_NEAR(tp.path.segment_lengths[0], 0.04, 1e-12);
  EXPECT_GE(tp.path.points.size(), 25U);        // 70 mm at ≤ 3 mm
  const Vector3 c0 = o + R * Vector3(t, 0, t);  // the corner line c0 + s · e
  const Vector3 e = R * Vector3::UnitY();
  const Vector3 n_h = R * Vector3::UnitZ();  // horizontal plate's inner face
  const Vector3 n_v = R * Vector3::UnitX();  // vertical plate's inner face
  double worst_off = 0.0, worst_angle = 0.0;
  for (std::size_t i = 0; i < tp.path.points.size(); ++i) {
    const Vector3 p = tp.path.points[i].p_P;
    const Vector3 d = p - c0;
    worst_off = std::max(worst_off, (d - d.dot(e) * e).norm());
    const Vector3 z = tp.poses.R_PS[i].col(2);
    worst_angle = std::max({worst_angle, std::abs(angle_to_plane(z, n_h) - kPi / 4),
                            std::abs(angle_to_plane(z, n_v) - kPi / 4)});
    // Z into the corner (towards both plates' material), X along the travel (+e).
    EXPECT_LT(z.dot(n_h), 0.0) << i;
    EXPECT_LT(z.dot(n_v), 0.0) << i;
    EXPECT_NEAR(tp.poses.R_PS[i].col(0).dot(e), 1.0, 1e-9) << i;
  }
  EXPECT_LE(worst_off, 1e-5);  // the 0.01 mm; measured at rounding level
  EXPECT_LE(worst_off, 1e-12);
  EXPECT_LE(worst_angle, 0.5 * kPi / 180.0);
  EXPECT_LE(worst_angle, 1e-9);
  RecordProperty("worst_off_line_m", sci(worst_off));
  RecordProperty("worst_angle_rad", sci(worst_angle));
  EXPECT_NEAR((tp.path.points.front().p_P - c0).dot(e), 0.015, 1e-12);
  EXPECT_NEAR((tp.path.points.back().p_P - c0).dot(e), 0.085, 1e-12);
  EXPECT_EQ(tp.path.points[tp.path.points.size() / 2].seam_face != kNoFace, true);
  expect_frames_orthonormal(tp.poses);

  // Deterministic: the same points and normals bit for bit.
  const SurfaceToolpath tp2 = plan_surface_toolpath(topo, picks, so);
  ASSERT_EQ(tp2.path.points.size(), tp.path.points.size());
  for (std::size_t i = 0; i < tp.path.points.size(); ++i) {
    EXPECT_EQ(tp2.path.points[i].p_P, tp.path.points[i].p_P);
    EXPECT_EQ(tp2.path.points[i].n_P, tp.path.points[i].n_P);
  }
}

TEST(SurfaceSeam, PicksOffTheSeamAndUnjoinedChainsAreErrors) {
  const Matrix3 I = Matrix3::Identity();
  const double a = 0.06, t = 0.01, len = 0.1;
  const TriangleMesh mesh = l_bracket(a, t, len, 4, I, Vector3::Zero());
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  SurfacePathOptions so;
  so.method = SurfaceMethod::kSeam;
  // Pick 2 on the outer end face x = a: √(50² + 5²) = 50.249 mm from the corner.
  auto picks = snap(index, {{t, 0.02, t + 0.001}, {a, 0.05, 0.005}});
  SurfacePath p = find_surface_path(topo, picks, so);
  EXPECT_EQ(p.status, SurfacePathStatus::kSeamPickOff);
  EXPECT_EQ(p.bad_pick, 1U);
  EXPECT_NE(p.message.find("pick 2 (60.000, 50.000, 5.000 mm) is 50.249 mm from the nearest "
                           "concave feature edge (seam tolerance 2.000 mm)"),
            std::string::npos)
      << p.message;
  // 2.5 mm off: refused by default, accepted with a 3 mm tolerance.
  picks = snap(index, {{t, 0.02, t + 0.0025}, {t + 0.001, 0.05, t}});
  p = find_surface_path(topo, picks, so);
  EXPECT_EQ(p.status, SurfacePathStatus::kSeamPickOff);
  EXPECT_EQ(p.bad_pick, 0U);
  so.seam_tolerance = 0.003;
  p = find_surface_path(topo, picks, so);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_NEAR(p.length, 0.03, 1e-12);
  so.seam_tolerance = -1.0;
  EXPECT_THROW((void)find_surface_path(topo, picks, so), std::invalid_argument);
  // A part without concave edges (a box): every pick is off the seam.
  const TriangleMesh cube = box(0.1, 2);
  const SurfaceTopology ct(cube);
  SurfacePoint q0, q1;
  q1.face = 3;
  so.seam_tolerance = 0.002;
  p = find_surface_path(ct, {q0, q1}, so);
  EXPECT_EQ(p.status, SurfacePathStatus::kSeamPickOff);
  EXPECT_NE(p.message.find("no concave feature edge"), std::string::npos) << p.message;
  // Two brackets 1 m apart: two separate chains, no route, naming the segment.
  std::vector<Vector3> v1, v2;
  std::vector<Triangle> t1, t2;
  (void)l_bracket(a, t, len, 4, I, Vector3::Zero(), &v1, &t1);
  (void)l_bracket(a, t, len, 4, I, Vector3(1, 0, 0), &v2, &t2);
  const auto off = static_cast<std::uint32_t>(v1.size());
  for (const Triangle& f : t2) t1.push_back({f[0] + off, f[1] + off, f[2] + off});
  v1.insert(v1.end(), v2.begin(), v2.end());
  const TriangleMesh two = build(v1, t1);
  const SurfaceTopology tt(two);
  const MeshClosestPointIndex ti(two);
  picks = snap(ti, {{t, 0.02, t}, {t, 0.08, t}, {1 + t, 0.05, t}});
  p = find_surface_path(tt, picks, so);
  EXPECT_EQ(p.status, SurfacePathStatus::kNoRoute);
  EXPECT_EQ(p.bad_segment, 1U);
  EXPECT_EQ(p.stats.seam_edges, 8U);
  EXPECT_NE(p.message.find("picks 2 and 3 are not joined by a chain of seam"), std::string::npos)
      << p.message;
}

/// A 250 × 250 × 10 mm plate (top at z = 0) with a closed tube R = 25 mm, 150 mm tall, n
/// facets, standing on it (two components touching, as scripts/make-example-parts.sh builds
/// examples/fillet_weld/plate_tube.stl).
TriangleMesh plate_and_tube(int n) {
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  const double h = 0.125;
  for (int k = 0; k < 8; ++k) {
    v.emplace_back((k & 1) != 0 ? h : -h, (k & 2) != 0 ? h : -h, (k & 4) != 0 ? 0.0 : -0.01);
  }
  const std::array<std::array<std::uint32_t, 4>, 6> quads = {
      {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}}};
  for (const auto& q : quads) {
    t.push_back({q[0], q[1], q[2]});
    t.push_back({q[0], q[2], q[3]});
  }
  const auto b = static_cast<std::uint32_t>(v.size());
  const auto un = static_cast<std::uint32_t>(n);
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < n; ++i) {
      const double th = 2.0 * kPi * i / n;
      v.emplace_back(0.025 * std::cos(th), 0.025 * std::sin(th), 0.15 * j);
    }
  }
  v.emplace_back(0.0, 0.0, 0.0);
  v.emplace_back(0.0, 0.0, 0.15);
  for (std::uint32_t i = 0; i < un; ++i) {
    const std::uint32_t i1 = (i + 1) % un;
    t.push_back({b + i, b + i1, b + un + i1});
    t.push_back({b + i, b + un + i1, b + un + i});
    t.push_back({b + 2 * un + 1, b + un + i, b + un + i1});
    t.push_back({b + 2 * un, b + i1, b + i});
  }
  return build(std::move(v), t);  // each closed component oriented outward
}

TEST(SurfaceSeam, TubeFootOnAPlateIsAContactSeam) {
  const int n = 96;
  const TriangleMesh mesh = plate_and_tube(n);
  ASSERT_EQ(mesh.component_count(), 2U);
  const SurfaceTopology topo(mesh);
  const MeshClosestPointIndex index(mesh);
  // The fillet-weld example's picks: on the wall 1 mm above the plate at 0°, 90°, 180°.
  const auto picks = snap(index, {{0.025, 0, 0.001}, {0, 0.025, 0.001}, {-0.025, 0, 0.001}});
  SurfacePathOptions so;
  so.method = SurfaceMethod::kSeam;
  const SurfaceToolpath tp = plan_surface_toolpath(topo, picks, so);
  ASSERT_TRUE(tp.ok()) << tp.path.message;
  EXPECT_EQ(tp.path.stats.seam_edges, static_cast<std::size_t>(n));  // the bottom ring only
  EXPECT_EQ(tp.path.stats.seam_contact_edges, static_cast<std::size_t>(n));
  EXPECT_NEAR(tp.path.stats.max_seam_snap, 0.001, 1e-12);
  // Half the 96-gon's perimeter: n · 2R sin(π/n) / 2.
  EXPECT_NEAR(tp.path.length, n * 0.025 * std::sin(kPi / n), 1e-12);
  double worst_r = 0.0, worst_z = 0.0, worst_angle = 0.0, worst_wall = 0.0;
  for (std::size_t i = 0; i < tp.path.points.size(); ++i) {
    const Vector3 p = tp.path.points[i].p_P;
    worst_r = std::max(worst_r, std::abs(std::hypot(p.x(), p.y()) - 0.025));
    worst_z = std::max(worst_z, std::abs(p.z()));
    EXPECT_GE(p.y(), -1e-12) << i;  // the half facing +y (through 90°)
    const Vector3 z = tp.poses.R_PS[i].col(2);
    // The wall's interpolated normal at the point is radial at vertices; Z must be at 45° to the
    // plate and lie in the vertical plane through the wall normal.
    const Vector3 radial = Vector3(p.x(), p.y(), 0).normalized();
    worst_angle = std::max(worst_angle, std::abs(angle_to_plane(z, Vector3::UnitZ()) - kPi / 4));
    worst_wall = std::max(worst_wall, std::abs(z.dot(radial) + std::sqrt(0.5)));
    EXPECT_LT(z.z(), 0.0) << i;  // down, into the corner
  }
  EXPECT_LE(worst_r, 0.025 * (1 - std::cos(kPi / n)) + 1e-12);  // chords of the 96-gon: 13 µm
  EXPECT_LE(worst_z, 1e-12);
  EXPECT_LE(worst_angle, 1e-9);
  // Against the radial direction: cos 45° within the chord's normal interpolation (< 0.5°).
  EXPECT_LE(worst_wall, 1e-3);
  RecordProperty("worst_radius_error_m", sci(worst_r));
  RecordProperty("worst_wall_cos_error", sci(worst_wall));
  expect_frames_orthonormal(tp.poses);
}

TEST(MeshQuery, ClosestPointMatchesBruteForce) {
  const TriangleMesh mesh = icosphere(0.1, 2);
  const MeshClosestPointIndex index(mesh);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int k = 0; k < 200; ++k) {
    const Vector3 q(u(rng), u(rng), u(rng));
    double best = 1e9;
    for (std::uint32_t f = 0; f < mesh.triangles().size(); ++f) {
      best = std::min(best, (surface_position(mesh, surface_point_in_face(mesh, f, q)) - q).norm());
    }
    const MeshClosestPoint c = index.closest_point(q);
    EXPECT_NEAR(c.distance, best, 1e-12) << k;
    EXPECT_NEAR((c.p_P - q).norm(), c.distance, 1e-15);
    EXPECT_NEAR(c.point.barycentric.sum(), 1.0, 1e-12);
  }
  EXPECT_THROW(MeshClosestPointIndex{TriangleMesh{}}, std::invalid_argument);
}

fs::path shared_mesh(const char* name) { return fs::path(URCAM_SHARED_DATA_DIR) / "meshes" / name; }

TEST(SurfaceShared, MugWallPathStaysOnTheSurface) {
  const fs::path file = shared_mesh("mug.stl");
  if (!fs::exists(file)) GTEST_SKIP() << "shared test data absent: " << file.string();
  MeshLoadOptions lo;
  lo.units = LengthUnit::kCentimetre;
  lo.up = UpAxis::kY;
  const MeshLoadResult r = load_stl(file, lo);
  ASSERT_TRUE(r.ok()) << r.message;
  const SurfaceTopology topo(r.mesh);
  const MeshClosestPointIndex index(r.mesh);
  const Vector3 c = 0.5 * (r.mesh.bbox_min() + r.mesh.bbox_max());
  // Points outside the wall at mid height, snapped on (big tolerance: they are off on purpose).
  std::vector<Vector3> q;
  for (double deg : {-60.0, 0.0, 60.0, 120.0}) {
    const double t = deg * kPi / 180.0;
    q.push_back(c + Vector3(0.2 * std::cos(t), 0.2 * std::sin(t), 0.0));
  }
  const SnapResult s = snap_picks(index, q, 1.0);
  ASSERT_TRUE(s.ok());
  SurfacePathOptions o;
  o.step = 0.002;
  const SurfaceToolpath tp = plan_surface_toolpath(topo, s.picks, o);
  ASSERT_TRUE(tp.ok()) << tp.path.message;
  EXPECT_GT(tp.path.length, 0.05);
  for (const auto& p : tp.path.points) {
    EXPECT_LE(index.closest_point(p.p_P).distance, 1e-6);
  }
  expect_frames_orthonormal(tp.poses);
}

TEST(SurfaceShared, DefectiveMotorSurvives) {
  const fs::path file = shared_mesh("occt_motor_ascii_defects.stl");
  if (!fs::exists(file)) GTEST_SKIP() << "shared test data absent: " << file.string();
  const MeshLoadResult r = load_stl(file);
  ASSERT_TRUE(r.ok()) << r.message;
  const SurfaceTopology topo(r.mesh);
  const MeshClosestPointIndex index(r.mesh);
  const Vector3 lo = r.mesh.bbox_min(), hi = r.mesh.bbox_max();
  const auto s = snap_picks(index, {lo + 0.3 * (hi - lo), lo + 0.7 * (hi - lo)}, 1.0);
  ASSERT_TRUE(s.ok());
  const SurfacePath p = find_surface_path(topo, s.picks);
  // Either a path or a clear no-route message (the picks may be on different bodies).
  if (p.ok()) {
    EXPECT_GT(p.length, 0.0);
    for (const auto& q : p.points) EXPECT_LE(index.closest_point(q.p_P).distance, 1e-6);
  } else {
    EXPECT_NE(p.message.find("picks 1 and 2"), std::string::npos) << p.message;
  }
}

TEST(SurfaceShared, PuzzleBentGeodesicFollowsTheReferenceOnShortSpans) {
  const fs::path file = shared_mesh("puzzle_bent.stl");
  const fs::path ref_file = shared_mesh("puzzle_bent_toolpath.csv");
  if (!fs::exists(file) || !fs::exists(ref_file)) {
    GTEST_SKIP() << "shared test data absent: " << file.string();
  }
  MeshLoadOptions lo;
  lo.units = LengthUnit::kMetre;
  const MeshLoadResult r = load_stl(file, lo);
  ASSERT_TRUE(r.ok()) << r.message;
  const SurfaceTopology topo(r.mesh);
  const MeshClosestPointIndex index(r.mesh);
  // Reference: 2 header lines, then index,x,y,z,i,j,k in mm.
  std::ifstream in(ref_file);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  std::vector<Vector3> ref;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double v[7];
    char c = 0;
    ss >> v[0];
    for (int k = 1; k < 7; ++k) ss >> c >> v[k];
    ref.emplace_back(v[1] * 1e-3, v[2] * 1e-3, v[3] * 1e-3);
  }
  ASSERT_EQ(ref.size(), 437U);
  auto seg_dist = [](const Vector3& p, const Vector3& a, const Vector3& b) {
    const Vector3 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (p - a - t * ab).norm();
  };
  double worst = 0.0;
  for (int i0 : {0, 50, 120, 200, 300, 400}) {
    const int i1 = i0 + 4;
    const SnapResult s = snap_picks(index, {ref[i0], ref[i1]}, 0.004);
    ASSERT_TRUE(s.ok()) << s.message;  // the reference lies up to 3.35 mm off the mesh
    const SurfacePath p = find_surface_path(topo, s.picks);
    ASSERT_TRUE(p.ok()) << p.message;
    for (const auto& q : p.points) {
      double best = 1e9;
      for (int k = i0; k < i1; ++k) best = std::min(best, seg_dist(q.p_P, ref[k], ref[k + 1]));
      worst = std::max(worst, best);
      EXPECT_LE(index.closest_point(q.p_P).distance, 1e-9);
    }
  }
  std::printf("puzzle_bent: geodesic vs reference on 10 mm spans: worst %.3f mm\n", worst * 1e3);
  EXPECT_LE(worst, 0.0045);
}

}  // namespace
}  // namespace urcam
