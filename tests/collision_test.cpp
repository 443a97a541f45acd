// The collision model against independent truth: closed-form distances of primitives to planes,
// mesh vertices for the UR5 links, central finite differences for every gradient, and dense
// sampling for the segment check.
#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/robots/robot_loader.hpp"
#include "urcam/solvers/collision.hpp"

namespace urcam {
namespace {

using solvers::CellClearance;
using solvers::CollisionQuery;
using solvers::CollisionScene;
using solvers::CollisionSceneError;
using solvers::CollisionSceneSpec;
using solvers::SegmentStatus;
using solvers::ShapeSpec;

constexpr double kPi = std::numbers::pi;

const RobotModel& ur5() {
  static const RobotModel model = robots::load_robot("ur5");
  return model;
}

/// The UR5 kinematics without any link geometry: only the tool and the cell are checked.
const RobotModel& bare_ur5() {
  static const RobotModel model = [] {
    RobotDescription d;
    d.name = "ur5-bare";
    d.source = "test";
    d.base_link = ur5().base_link();
    d.tip_link = ur5().tip_link();
    d.joint_names = ur5().joint_names();
    d.chain = ur5().chain();
    d.limits = ur5().limits();
    return RobotModel(d);
  }();
  return model;
}

// Tool shapes as `urcam collide --tool` builds them: along the flange z from z = 0.
ShapeSpec tool_cylinder(double r, double l) {
  ShapeSpec s;
  s.kind = ShapeSpec::Kind::kCylinder;
  s.radius = r;
  s.length = l;
  s.X_FS.translation() = Vector3(0, 0, 0.5 * l);
  return s;
}
ShapeSpec tool_sphere(double r, double z) {
  ShapeSpec s;
  s.kind = ShapeSpec::Kind::kSphere;
  s.radius = r;
  s.X_FS.translation() = Vector3(0, 0, z);
  return s;
}
ShapeSpec tool_box(const Vector3& size) {
  ShapeSpec s;
  s.kind = ShapeSpec::Kind::kBox;
  s.size = size;
  s.X_FS.translation() = Vector3(0, 0, 0.5 * size.z());
  return s;
}
ShapeSpec obstacle_box(const Vector3& centre, const Vector3& size,
                       const Matrix3& R = Matrix3::Identity()) {
  ShapeSpec s;
  s.kind = ShapeSpec::Kind::kBox;
  s.size = size;
  s.X_FS.linear() = R;
  s.X_FS.translation() = centre;
  return s;
}

/// A closed triangle mesh of an axis-aligned box centred at the origin.
std::shared_ptr<const TriangleMesh> box_mesh(const Vector3& size) {
  std::vector<Vector3> v;
  for (int i = 0; i < 8; ++i) {
    v.emplace_back((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
                   (i & 4 ? 0.5 : -0.5) * size.z());
  }
  const std::vector<Triangle> t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                                   {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                                   {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return std::make_shared<const TriangleMesh>(build_triangle_mesh(v, t).mesh);
}

/// Lowest Base z of each primitive tool at flange pose X_BT (closed form).
double lowest_z(const ShapeSpec& s, const Isometry3& X_BT) {
  const Isometry3 X = X_BT * s.X_FS;
  const Vector3 c = X.translation();
  const Matrix3& R = X.linear();
  switch (s.kind) {
    case ShapeSpec::Kind::kSphere:
      return c.z() - s.radius;
    case ShapeSpec::Kind::kCylinder: {
      const double az = R(2, 2);
      return c.z() - 0.5 * s.length * std::abs(az) -
             s.radius * std::sqrt(std::max(0.0, 1.0 - az * az));
    }
    case ShapeSpec::Kind::kBox:
      return c.z() - 0.5 * (std::abs(R(2, 0)) * s.size.x() + std::abs(R(2, 1)) * s.size.y() +
                            std::abs(R(2, 2)) * s.size.z());
    default:
      ADD_FAILURE() << "no closed form";
      return 0.0;
  }
}

/// Distance of pair (a, b) at q from a fresh evaluate, +inf when the pair is not reported.
double pair_distance(CollisionQuery& query, const JointVector& q, const std::string& a,
                     const std::string& b, double activation) {
  std::vector<ClearanceWitness> w;
  EXPECT_TRUE(query.evaluate(q, activation, w));
  for (const ClearanceWitness& x : w) {
    if (x.body_a == a && x.body_b == b) return x.distance;
  }
  return std::numeric_limits<double>::infinity();
}

/// Largest |gradient − central difference| over the joints for every reported pair farther than
/// `min_distance`, relative to max(1, |gradient|).
double worst_gradient_error(CollisionQuery& query, const JointVector& q, double min_distance,
                            int* checked) {
  std::vector<ClearanceWitness> w;
  EXPECT_TRUE(query.evaluate(q, 1e9, w));
  double worst = 0.0;
  const double h = 1e-6;
  for (const ClearanceWitness& x : w) {
    if (x.distance < min_distance) continue;
    ++*checked;
    for (int j = 0; j < kNumJoints; ++j) {
      JointVector qp = q;
      JointVector qm = q;
      qp[j] += h;
      qm[j] -= h;
      // Activation just above this pair's distance: farther pairs are pruned (speed only).
      const double act = x.distance + 0.01;
      const double fd = (pair_distance(query, qp, x.body_a, x.body_b, act) -
                         pair_distance(query, qm, x.body_a, x.body_b, act)) /
                        (2.0 * h);
      worst = std::max(worst, std::abs(fd - x.gradient_q[j]) / std::max(1.0, std::abs(fd)));
    }
  }
  return worst;
}

JointVector random_q(std::mt19937_64& rng) { return test::random_joints(rng, kPi); }

// --- Analytic distances ----------------------------------------------------------------------

TEST(Collision, PrimitiveToolsAboveTableAreExactAtRandomPoses) {
  std::mt19937_64 rng(1);
  const std::vector<ShapeSpec> tools = {tool_cylinder(0.02, 0.12), tool_sphere(0.03, 0.05),
                                        tool_box(Vector3(0.04, 0.06, 0.1))};
  int n = 0;
  for (const ShapeSpec& tool : tools) {
    for (int k = 0; k < 12; ++k) {
      const JointVector q = random_q(rng);
      const Isometry3 X_BT = ur5().forward(q);
      const double gap = 0.02 + 0.01 * k;
      CollisionSceneSpec spec;
      spec.tool.shapes = {tool};
      spec.table_z = lowest_z(tool, X_BT) - gap;
      CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
      const CellClearance c = query.query(q);
      ASSERT_TRUE(c.ok) << c.message;
      EXPECT_FALSE(c.collision);
      EXPECT_NEAR(c.min_margin, gap, 1e-6) << "tool " << static_cast<int>(tool.kind) << " k " << k;
      EXPECT_EQ(c.worst.body_a, "tool");
      EXPECT_EQ(c.worst.body_b, "table");
      // Witnesses: on the table top and at the tool's lowest point, straight above each other.
      EXPECT_NEAR(c.worst.p_B_b.z(), *spec.table_z, 1e-6);
      EXPECT_NEAR(c.worst.p_B_a.z(), *spec.table_z + gap, 1e-6);
      EXPECT_NEAR((c.worst.p_B_a - c.worst.p_B_b).head<2>().norm(), 0.0, 1e-5);
      ++n;
    }
  }
  EXPECT_EQ(n, 36);
}

TEST(Collision, PrimitiveToolsBesideABoxAreExactAndPenetrationIsMeasured) {
  std::mt19937_64 rng(2);
  const std::vector<ShapeSpec> tools = {tool_cylinder(0.02, 0.12), tool_sphere(0.03, 0.05),
                                        tool_box(Vector3(0.04, 0.06, 0.1))};
  for (const ShapeSpec& tool : tools) {
    for (int k = 0; k < 8; ++k) {
      const JointVector q = random_q(rng);
      const Isometry3 X_BT = ur5().forward(q);
      // A 1 m box whose top face lies `gap` below the tool; rotated about z (keeps the face).
      const double gap = k < 4 ? 0.01 * (k + 1) : -0.002 * (k - 3);
      const double top = lowest_z(tool, X_BT) - gap;
      const Vector3 c = X_BT.translation();
      const Matrix3 Rz = rotation_from_vector(Vector3(0, 0, 0.3 * k));
      CollisionSceneSpec spec;
      spec.tool.shapes = {tool};
      spec.obstacles.push_back(
          {"block", obstacle_box(Vector3(c.x(), c.y(), top - 0.5), Vector3(1, 1, 1), Rz)});
      CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
      const CellClearance r = query.query(q);
      ASSERT_TRUE(r.ok) << r.message;
      EXPECT_NEAR(r.min_margin, gap, 1e-6);
      EXPECT_EQ(r.worst.body_b, "block");
      EXPECT_EQ(r.collision, gap <= 0.0);
      if (gap < 0.0) {
        // Two primitives: EPA gives the exact depth.
        EXPECT_NEAR(r.penetration_depth, -gap, 1e-6);
      }
    }
  }
}

TEST(Collision, Ur5AtZeroAgainstABoxAboveTheHighestLinkVertex) {
  // Independent truth: the closest point of a mesh to a plane is a vertex, so with a wide box
  // above the arm the clearance is (box bottom − highest link vertex).
  ChainWorkspace ws;
  const JointVector q = JointVector::Zero();
  ur5().chain().forward(q, ws);
  double top = -1e9;
  std::string top_link;
  for (const LinkCollision& link : ur5().collision()) {
    for (const CollisionShape& s : link.shapes) {
      ASSERT_EQ(s.kind, CollisionShape::Kind::kMesh);
      MeshLoadOptions o;
      o.units = LengthUnit::kMetre;
      const MeshLoadResult m = load_stl(s.mesh_file, o);
      ASSERT_TRUE(m.ok()) << m.message;
      const Isometry3 X = (link.frame < 0 ? Isometry3::Identity() : ws.X_BL[link.frame]) * s.X_FS;
      for (const Vector3& v : m.mesh.vertices()) {
        const double z = (X * v.cwiseProduct(s.mesh_scale)).z();
        if (z > top) {
          top = z;
          top_link = link.link;
        }
      }
    }
  }
  for (const double gap : {0.03, 0.2}) {
    CollisionSceneSpec spec;
    spec.obstacles.push_back(
        {"ceiling", obstacle_box(Vector3(-0.4, 0, top + gap + 0.5), Vector3(4, 4, 1))});
    CollisionQuery query(CollisionScene::build(ur5(), spec));
    std::vector<ClearanceWitness> w;
    ASSERT_TRUE(query.evaluate(q, 1e9, w));
    double best = 1e9;
    std::string best_link;
    for (const ClearanceWitness& x : w) {
      if (x.body_b != "ceiling") continue;
      if (x.distance < best) {
        best = x.distance;
        best_link = x.body_a;
      }
    }
    EXPECT_NEAR(best, gap, 1e-6);
    EXPECT_EQ(best_link, top_link);
  }
}

// --- Link hulls -------------------------------------------------------------------------------

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vector3 closest_on_triangle(const Vector3& p, const Vector3& a, const Vector3& b,
                            const Vector3& c) {
  const Vector3 ab = b - a;
  const Vector3 ac = c - a;
  const Vector3 ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3 bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3 cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// The UR5 link meshes in their body frames (as the scene reads them), by link name.
std::vector<std::pair<std::string, TriangleMesh>> ur5_link_meshes() {
  std::vector<std::pair<std::string, TriangleMesh>> out;
  for (const LinkCollision& link : ur5().collision()) {
    for (const CollisionShape& s : link.shapes) {
      MeshLoadOptions o;
      o.units = LengthUnit::kMetre;
      const MeshLoadResult m = load_stl(s.mesh_file, o);
      EXPECT_TRUE(m.ok()) << m.message;
      std::vector<Vector3> v;
      for (const Vector3& x : m.mesh.vertices()) v.push_back(s.X_FS * x.cwiseProduct(s.mesh_scale));
      MeshBuildOptions bo;
      bo.weld_tolerance = 0.0;
      out.emplace_back(link.link, build_triangle_mesh(std::move(v), m.mesh.triangles(), bo).mesh);
    }
  }
  return out;
}

/// Upper bound on the one-sided Hausdorff distance from the surface of `hull` to the surface of
/// `mesh` (m): the largest distance of a sample on the hull's triangles (every hull point lies
/// within `spacing` of one) to the mesh, brute force over the mesh triangles, plus `spacing`.
double hull_deviation(const TriangleMesh& hull, const TriangleMesh& mesh, double spacing) {
  const auto& hv = hull.vertices();
  const auto& mv = mesh.vertices();
  double worst = 0.0;
  for (const Triangle& t : hull.triangles()) {
    const Vector3& a = hv[t[0]];
    const Vector3& b = hv[t[1]];
    const Vector3& c = hv[t[2]];
    const double edge = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(edge / spacing)));
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Vector3 p =
            a + (b - a) * (static_cast<double>(i) / n) + (c - a) * (static_cast<double>(j) / n);
        double d = 1e9;
        for (const Triangle& u : mesh.triangles()) {
          d = std::min(d, (p - closest_on_triangle(p, mv[u[0]], mv[u[1]], mv[u[2]])).norm());
        }
        worst = std::max(worst, d);
      }
    }
  }
  return worst + spacing;
}

TEST(Collision, Ur5LinkHullsContainTheirMeshesAndUseOnlyTheirVertices) {
  CollisionSceneSpec hull_spec;
  hull_spec.link_geometry = solvers::LinkGeometry::kHull;
  const auto scene = CollisionScene::build(ur5(), hull_spec);
  const auto meshes = ur5_link_meshes();
  ASSERT_EQ(meshes.size(), 7U);
  int checked = 0;
  for (int b = 0; b < static_cast<int>(scene->bodies().size()); ++b) {
    const std::string& name = scene->bodies()[b].name;
    const auto it =
        std::find_if(meshes.begin(), meshes.end(), [&](const auto& m) { return m.first == name; });
    ASSERT_NE(it, meshes.end()) << name;
    const TriangleMesh& mesh = it->second;
    const std::vector<TriangleMesh> hulls = scene->hulls(b);
    ASSERT_EQ(hulls.size(), 1U) << name;
    const TriangleMesh& hull = hulls[0];
    EXPECT_GE(hull.vertices().size(), 4U);
    EXPECT_LT(hull.vertices().size(), mesh.vertices().size()) << name;
    EXPECT_EQ(scene->bodies()[b].triangles, hull.triangles().size()) << name;
    // Every hull vertex is a mesh vertex.
    for (const Vector3& h : hull.vertices()) {
      double d = 1e9;
      for (const Vector3& v : mesh.vertices()) d = std::min(d, (h - v).norm());
      EXPECT_LT(d, 1e-12) << name;
    }
    // Every mesh vertex is inside (or on) every face plane of the hull, faces outward.
    double outside = -1e9;
    for (const Triangle& t : hull.triangles()) {
      const Vector3& a = hull.vertices()[t[0]];
      const Vector3 n = (hull.vertices()[t[1]] - a).cross(hull.vertices()[t[2]] - a).normalized();
      for (const Vector3& v : mesh.vertices()) outside = std::max(outside, n.dot(v - a));
    }
    EXPECT_LT(outside, 1e-9) << name;
    EXPECT_GT(outside, -1e-9) << name;  // some vertex lies on a face
    // The hull is closed and holds the (closed) mesh.
    EXPECT_TRUE(hull.closed()) << name;
    if (mesh.closed()) {
      EXPECT_GE(hull.volume(), mesh.volume()) << name;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 7);
  // Mesh mode has no hulls.
  CollisionSceneSpec mesh_spec;
  mesh_spec.link_geometry = solvers::LinkGeometry::kMesh;
  const auto mesh_scene = CollisionScene::build(ur5(), mesh_spec);
  for (int b = 0; b < static_cast<int>(mesh_scene->bodies().size()); ++b) {
    EXPECT_TRUE(mesh_scene->hulls(b).empty());
  }
  EXPECT_THROW((void)scene->hulls(99), std::out_of_range);
}

TEST(Collision, HullDistancesAreConservativeAndWithinTheHullDeviation) {
  // Independent truth: the mesh distances (LinkGeometry::kMesh, FCL's exact mesh traversal) and
  // the hulls' deviation from the meshes (brute-force sampling, above). For disjoint hulls
  //   d_hull ≤ d_mesh ≤ d_hull + H_a + H_b,
  // H the largest distance of a hull surface point from its mesh (0 for primitives).
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.02, 0.1)};
  spec.table_z = -0.1;
  spec.obstacles.push_back({"wall", obstacle_box(Vector3(0.55, 0, 0.3), Vector3(0.1, 2, 2))});
  spec.link_geometry = solvers::LinkGeometry::kHull;
  const auto hull_scene = CollisionScene::build(ur5(), spec);
  spec.link_geometry = solvers::LinkGeometry::kMesh;
  const auto mesh_scene = CollisionScene::build(ur5(), spec);
  ASSERT_EQ(hull_scene->pairs(), mesh_scene->pairs());
  const auto meshes = ur5_link_meshes();
  std::vector<double> deviation(hull_scene->bodies().size(), 0.0);
  for (int b = 0; b < static_cast<int>(hull_scene->bodies().size()); ++b) {
    const auto hulls = hull_scene->hulls(b);
    if (hulls.empty()) continue;
    for (const auto& [name, mesh] : meshes) {
      if (name == hull_scene->bodies()[b].name) {
        deviation[b] = hull_deviation(hulls[0], mesh, 0.01);
      }
    }
    EXPECT_GT(deviation[b], 0.01) << hull_scene->bodies()[b].name;  // the meshes are not convex
    EXPECT_LT(deviation[b], 0.1) << hull_scene->bodies()[b].name;
  }
  CollisionQuery hq(hull_scene);
  CollisionQuery mq(mesh_scene);
  std::mt19937_64 rng(11);
  int compared = 0;
  int tighter = 0;
  double worst_ratio = 0.0;
  for (int k = 0; k < 12; ++k) {
    const JointVector q = random_q(rng);
    for (int i = 0; i < static_cast<int>(hull_scene->pairs().size()); ++i) {
      const solvers::PairDistance h = hq.pair_distance(q, i);
      const solvers::PairDistance m = mq.pair_distance(q, i);
      ASSERT_TRUE(h.ok && h.exact && m.ok && m.exact) << h.message << m.message;
      const auto [a, b] = hull_scene->pairs()[i];
      // An overlap of the meshes is an overlap of the hulls. (Their depths are not compared:
      // the hulls' is EPA's minimum translation, the meshes' FCL's per-triangle estimate.)
      if (m.witness.distance <= 0.0) {
        EXPECT_LE(h.witness.distance, 0.0) << h.witness.body_a << " vs " << h.witness.body_b;
      } else {
        // Where hull and mesh share the closest feature both are exact up to GJK's convergence,
        // which can stop ~1e-7 m above the distance on faces parallel to each other (a link's
        // flat bottom above the table).
        EXPECT_LE(h.witness.distance, m.witness.distance + 1e-6)
            << h.witness.body_a << " vs " << h.witness.body_b << " k " << k << " excess "
            << h.witness.distance - m.witness.distance;
      }
      if (h.witness.distance > 0.0) {
        const double slack = deviation[a] + deviation[b];
        EXPECT_LE(m.witness.distance - h.witness.distance, slack)
            << h.witness.body_a << " vs " << h.witness.body_b << " k " << k;
        if (slack > 0.0) {
          worst_ratio = std::max(worst_ratio, (m.witness.distance - h.witness.distance) / slack);
        }
      }
      // Consistent witnesses: the points are distance apart (disjoint bodies).
      if (h.witness.distance > 1e-6) {
        EXPECT_NEAR((h.witness.p_B_a - h.witness.p_B_b).norm(), h.witness.distance, 1e-8);
      }
      tighter += m.witness.distance - h.witness.distance > 1e-4 ? 1 : 0;
      ++compared;
    }
  }
  EXPECT_GT(compared, 200);
  EXPECT_GT(tighter, 0);  // the hulls do differ from the meshes somewhere
  EXPECT_GT(worst_ratio, 0.0);
}

// --- Gradients -------------------------------------------------------------------------------

TEST(Collision, GradientsMatchFiniteDifferencesForPrimitiveTools) {
  std::mt19937_64 rng(3);
  int checked = 0;
  double worst = 0.0;
  for (int k = 0; k < 10; ++k) {
    const JointVector q = random_q(rng);
    const Isometry3 X_BT = ur5().forward(q);
    CollisionSceneSpec spec;
    spec.tool.shapes = {tool_cylinder(0.02, 0.12), tool_sphere(0.025, 0.15)};
    spec.table_z = lowest_z(spec.tool.shapes[0], X_BT) - 0.05;
    const Vector3 c = X_BT.translation();
    spec.obstacles.push_back(
        {"pillar", obstacle_box(c + Vector3(0.25, 0.1, 0), Vector3(0.1, 0.2, 2),
                                rotation_from_vector(Vector3(0, 0, 0.4)))});
    CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
    worst = std::max(worst, worst_gradient_error(query, q, 1e-3, &checked));
  }
  EXPECT_GE(checked, 20);
  EXPECT_LT(worst, 1e-5);
}

TEST(Collision, GradientsMatchFiniteDifferencesForUr5LinkMeshes) {
  // Links (meshes, and their hulls) against a box and the tool against the table, and self
  // pairs; away from contact the distance is smooth where one vertex/face pair stays closest.
  for (const auto geometry : {solvers::LinkGeometry::kMesh, solvers::LinkGeometry::kHull}) {
    std::mt19937_64 rng(4);
    int checked = 0;
    double worst = 0.0;
    for (int k = 0; k < 2; ++k) {
      const JointVector q = random_q(rng);
      CollisionSceneSpec spec;
      spec.tool.shapes = {tool_cylinder(0.02, 0.1)};
      spec.obstacles.push_back({"wall", obstacle_box(Vector3(1.3, 0, 0), Vector3(0.2, 4, 4))});
      spec.link_geometry = geometry;
      CollisionQuery query(CollisionScene::build(ur5(), spec));
      worst = std::max(worst, worst_gradient_error(query, q, 5e-3, &checked));
    }
    EXPECT_GE(checked, 20);
    EXPECT_LT(worst, 1e-4) << (geometry == solvers::LinkGeometry::kHull ? "hull" : "mesh");
  }
}

TEST(Collision, GradientOfAPenetratingSphereRaisesItOutOfTheTable) {
  // Sphere 3 mm into the table: distance −0.003 and d(distance)/dq = the z row of the sphere
  // centre's Jacobian (moving the sphere up by dz increases the distance by dz).
  const JointVector q = (JointVector() << 0.3, -1.2, 1.4, -1.8, -1.5708, 0.2).finished();
  const Isometry3 X_BT = ur5().forward(q);
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_sphere(0.03, 0.1)};
  spec.table_z = lowest_z(spec.tool.shapes[0], X_BT) + 0.003;
  CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
  const CellClearance c = query.query(q);
  ASSERT_TRUE(c.collision);
  EXPECT_NEAR(c.worst.distance, -0.003, 1e-6);
  ChainWorkspace ws;
  ur5().chain().forward(q, ws);
  Eigen::Matrix<double, 3, kNumJoints> J;
  ur5().chain().point_jacobian(ws, kNumJoints, X_BT * Vector3(0, 0, 0.1), J);
  EXPECT_LT((c.worst.gradient_q - J.row(2).transpose()).cwiseAbs().maxCoeff(), 1e-5);
}

// --- Self-collision, tip allowance -------------------------------------------------------------

void self_collision_case(const CollisionSceneSpec& spec);

TEST(Collision, SelfCollisionAtAFoldedElbowNotAtZeroOrHome) {
  for (const auto geometry : {solvers::LinkGeometry::kMesh, solvers::LinkGeometry::kHull}) {
    SCOPED_TRACE(geometry == solvers::LinkGeometry::kHull ? "hull" : "mesh");
    CollisionSceneSpec spec;
    spec.link_geometry = geometry;
    self_collision_case(spec);
  }
}

void self_collision_case(const CollisionSceneSpec& spec) {
  const bool hull = spec.link_geometry == solvers::LinkGeometry::kHull;
  CollisionQuery query(CollisionScene::build(ur5(), spec));
  const JointVector zero = JointVector::Zero();
  const JointVector home = (JointVector() << 0, -kPi / 2, 0, -kPi / 2, 0, 0).finished();
  const JointVector folded = (JointVector() << 0, -kPi / 2, 3.0, 0, 0, 0).finished();
  for (const JointVector& q : {zero, home}) {
    const CellClearance c = query.query(q);
    EXPECT_FALSE(c.collision);
    EXPECT_GT(c.min_margin, 0.005);
  }
  const CellClearance c = query.query(folded);
  EXPECT_TRUE(c.collision);
  // Folded by 3 rad at the elbow, the wrist lies on the upper arm (the deepest overlap) and the
  // forearm's far end dips into the shoulder: the worst pair is the deepest of all pairs, and
  // every pair's own distance agrees in sign. The meshes' depth is FCL's per-triangle estimate,
  // the hulls' EPA's minimum translation: with hulls the deepest wrist link is wrist_2_link.
  EXPECT_EQ(c.worst.body_a, hull ? "wrist_2_link" : "wrist_1_link");
  EXPECT_EQ(c.worst.body_b, "upper_arm_link");
  EXPECT_GT(c.penetration_depth, 0.01);
  EXPECT_NEAR(c.worst.distance, -c.penetration_depth, 1e-12);
  int overlapping = 0;
  for (int i = 0; i < static_cast<int>(query.scene().pairs().size()); ++i) {
    const solvers::PairDistance pd = query.pair_distance(folded, i);
    ASSERT_TRUE(pd.ok && pd.exact) << pd.message;
    EXPECT_GE(pd.witness.distance, c.worst.distance)
        << pd.witness.body_a << " vs " << pd.witness.body_b;
    if (pd.witness.body_a == "forearm_link" && pd.witness.body_b == "shoulder_link") {
      EXPECT_LT(pd.witness.distance, -0.01);
    }
    overlapping += pd.witness.distance < 0.0 ? 1 : 0;
  }
  EXPECT_GE(overlapping, 2);
  // Adjacent links are never paired; the forearm is checked against the shoulder and the base.
  const CollisionScene& scene = query.scene();
  for (const auto& [a, b] : scene.pairs()) {
    const int fa = scene.bodies()[a].frame;
    const int fb = scene.bodies()[b].frame;
    EXPECT_GE(fa - fb, 2) << scene.bodies()[a].name << " vs " << scene.bodies()[b].name;
  }
  // Link-link pairs keep self_margin (default 0), not the global margin.
  CollisionSceneSpec margins = spec;
  margins.margin = 0.05;
  {
    CollisionQuery mq(CollisionScene::build(ur5(), margins));
    EXPECT_NEAR(mq.query(home).min_margin, query.query(home).min_margin, 1e-15);
  }
  margins.self_margin = 0.05;
  {
    CollisionQuery mq(CollisionScene::build(ur5(), margins));
    EXPECT_NEAR(mq.query(home).min_margin, query.query(home).min_margin - 0.05, 1e-12);
  }
  // Turning self-collision off leaves nothing to check on the bare arm.
  CollisionSceneSpec off = spec;
  off.self_collision = false;
  EXPECT_TRUE(CollisionScene::build(ur5(), off)->pairs().empty());
}

TEST(Collision, TipAllowanceLetsOnlyTheTipTouchThePart) {
  // Pen: cylinder r 5 mm, 100 mm, TCP at its end. A 200 mm cube is placed across the tool axis
  // with its face 97 mm from the flange: the tip is 3 mm inside.
  const JointVector q = (JointVector() << 0.2, -1.3, 1.5, -1.7, -1.5708, 0.4).finished();
  const Isometry3 X_BT = ur5().forward(q);
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.005, 0.1)};
  spec.tool.X_TC.translation() = Vector3(0, 0, 0.1);
  spec.part = box_mesh(Vector3(0.2, 0.2, 0.2));
  spec.X_BP = X_BT * Eigen::Translation3d(0, 0, 0.097 + 0.1);

  spec.tool.tip_allowance = 0.005;
  {
    CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
    const CellClearance c = query.query(q);
    EXPECT_FALSE(c.collision);
    EXPECT_EQ(c.worst.body_a, "tool");
    EXPECT_EQ(c.worst.body_b, "part");
    EXPECT_NEAR(c.min_margin, 0.002, 1e-6);  // the tool body ends 95 mm from the flange
    bool has_tip = false;
    for (const auto& b : query.scene().bodies()) has_tip = has_tip || b.name == "tool_tip";
    EXPECT_TRUE(has_tip);
  }
  spec.margin = 0.005;
  {
    CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
    EXPECT_NEAR(query.query(q).min_margin, -0.003, 1e-6);
  }
  spec.margin = 0.0;
  spec.tool.tip_allowance = 0.0;
  {
    CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
    const CellClearance c = query.query(q);
    EXPECT_TRUE(c.collision);
    EXPECT_LT(c.min_margin, 0.0);
    EXPECT_GT(c.penetration_depth, 0.0);
  }
  // The tip is still checked against everything else: a table 1 mm above the tip.
  spec.tool.tip_allowance = 0.005;
  spec.part = nullptr;
  spec.table_z = lowest_z(tool_cylinder(0.005, 0.1), X_BT) + 0.001;
  {
    CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
    const CellClearance c = query.query(q);
    EXPECT_TRUE(c.collision);
    EXPECT_EQ(c.worst.body_a, "tool_tip");
  }
}

/// A flat square sheet of 2·n² triangles, side `side` (m), in its z = 0 plane, centred at the
/// origin.
std::shared_ptr<const TriangleMesh> sheet_mesh(double side, int n) {
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j)
      v.emplace_back(side * (i / double(n) - 0.5), side * (j / double(n) - 0.5), 0.0);
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return std::make_shared<const TriangleMesh>(build_triangle_mesh(v, t).mesh);
}

ShapeSpec tool_cone(double r_flange, double r_end, double l) {
  ShapeSpec s;
  s.kind = ShapeSpec::Kind::kCone;
  s.radius = r_flange;
  s.radius_top = r_end;
  s.length = l;
  s.X_FS.translation() = Vector3(0, 0, 0.5 * l);
  return s;
}

/// max over the shape of d·x, d in the shape frame (closed form). Cones with both radii > 0 are
/// the documented 32-sided prism circumscribing the frustum, vertex k at angle 2πk/32 from x.
double shape_support(const ShapeSpec& s, const Vector3& d) {
  const double h = 0.5 * s.length;
  switch (s.kind) {
    case ShapeSpec::Kind::kBox:
      return 0.5 * d.cwiseAbs().dot(s.size);
    case ShapeSpec::Kind::kCylinder:
      return h * std::abs(d.z()) + s.radius * d.head<2>().norm();
    case ShapeSpec::Kind::kCone: {
      if (s.radius == 0.0 || s.radius_top == 0.0) {
        return std::max(-h * d.z() + s.radius * d.head<2>().norm(),
                        h * d.z() + s.radius_top * d.head<2>().norm());
      }
      double best = -std::numeric_limits<double>::infinity();
      const double grow = 1.0 / std::cos(kPi / 32);
      for (int k = 0; k < 32; ++k) {
        const double a = 2.0 * kPi * k / 32;
        const double radial = d.x() * std::cos(a) + d.y() * std::sin(a);
        best = std::max({best, -h * d.z() + grow * s.radius * radial,
                         h * d.z() + grow * s.radius_top * radial});
      }
      return best;
    }
    default:
      ADD_FAILURE() << "no closed form";
      return 0.0;
  }
}

TEST(Collision, FlatToolEndsOverAMeshedSheetAreExactIncludingTies) {
  // Tools (cylinder, box, cones with the apex or the base at the end, the torch frustum) over a
  // 0.6 m sheet of 5 000 triangles at known gaps. Tilt 0: the tool's end face is parallel to
  // the sheet, so hundreds of triangles tie at the minimum (the case the flat-end shortcut and
  // the tie slack of the mesh traversal exist for); other tilts put a rim or a corner lowest.
  // Truth: the plane distance from the closed-form support of each shape; witnesses on the
  // sheet and on the tool, along the sheet normal.
  std::mt19937_64 rng(20261223);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<ShapeSpec> tools = {
      tool_cylinder(0.015, 0.12), tool_box(Vector3(0.04, 0.06, 0.1)), tool_cone(0.02, 0.0, 0.1),
      tool_cone(0.0, 0.02, 0.1), tool_cone(0.02, 0.006, 0.16)};
  const JointVector q = (JointVector() << 0.2, -1.3, 1.5, -1.7, -1.5708, 0.4).finished();
  const Isometry3 X_BT = ur5().forward(q);
  int cases = 0;
  for (const ShapeSpec& tool : tools) {
    const Isometry3 X_BS = X_BT * tool.X_FS;
    for (const double tilt : {0.0, 0.05, 0.3, 1.2}) {
      for (const double gap : {0.003, 0.02, 0.2}) {
        // Sheet normal n (towards the tool) = −(tool axis) tilted by `tilt` about a random axis.
        const Vector3 axis = Vector3(u(rng), u(rng), 0.0).normalized();
        const Vector3 down_S = Eigen::AngleAxisd(tilt, axis) * Vector3(0, 0, 1);
        const Vector3 down_B = X_BS.linear() * down_S;  // from the tool to the sheet
        const double reach = down_B.dot(X_BS.translation()) + shape_support(tool, down_S);
        Isometry3 X_BP = Isometry3::Identity();
        // Any rotation taking P's +z to −down_B; then a random in-plane shift (ties move).
        const Vector3 z = -down_B;
        const Vector3 x =
            (std::abs(z.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY()).cross(z).normalized();
        X_BP.linear().col(0) = x;
        X_BP.linear().col(1) = z.cross(x);
        X_BP.linear().col(2) = z;
        X_BP.translation() = X_BS.translation() +
                             (reach + gap - down_B.dot(X_BS.translation())) * down_B +
                             0.01 * u(rng) * x + 0.01 * u(rng) * z.cross(x);
        CollisionSceneSpec spec;
        spec.tool.shapes = {tool};
        spec.part = sheet_mesh(0.6, 50);
        spec.X_BP = X_BP;
        CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
        const CellClearance c = query.query(q);
        ASSERT_TRUE(c.ok) << c.message;
        const std::string what = "kind " + std::to_string(static_cast<int>(tool.kind)) + " tilt " +
                                 std::to_string(tilt) + " gap " + std::to_string(gap);
        EXPECT_NEAR(c.min_margin, gap, 1e-9) << what;
        EXPECT_EQ(c.worst.body_b, "part") << what;
        // The witness on the sheet lies in its plane; the tool's is straight above it.
        EXPECT_NEAR(z.dot(c.worst.p_B_b - X_BP.translation()), 0.0, 1e-9) << what;
        const Vector3 w = c.worst.p_B_a - c.worst.p_B_b;
        EXPECT_NEAR(w.dot(z), gap, 1e-9) << what;
        EXPECT_NEAR((w - w.dot(z) * z).norm(), 0.0, 1e-5) << what;
        // A second query at the same q (the traversal then starts from the last triangle).
        EXPECT_NEAR(query.query(q).min_margin, gap, 1e-9) << what;
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 60);
}

TEST(Collision, ToolAgainstCurvedAndBoxMeshesMatchesFclsOwnTraversal) {
  // The mesh–primitive distance takes shortcuts (flat ends, a triangle's plane, a cylinder's
  // distance to a triangle's edges by its convexity along each edge) before GJK. Oracle: FCL's
  // own mesh–shape traversal with libccd's GJK on every candidate triangle. Parts: a wavy sheet
  // (3 200 triangles, curvature both ways) and a box (its edges and corners are the closest
  // features); tools: the cylinder, the torch frustum and a box; 100 random poses each (fixed
  // seed) with the tool 0.5-40 mm from the part.
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  const int n = 40;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double x = 0.3 * (i / double(n) - 0.5);
      const double y = 0.3 * (j / double(n) - 0.5);
      v.emplace_back(x, y, 0.01 * std::sin(25.0 * x) * std::cos(18.0 * y));
    }
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  const std::vector<std::shared_ptr<const TriangleMesh>> parts = {
      std::make_shared<const TriangleMesh>(build_triangle_mesh(v, t).mesh),
      box_mesh(Vector3(0.1, 0.08, 0.06))};
  const std::vector<ShapeSpec> tools = {tool_cylinder(0.015, 0.12), tool_cone(0.02, 0.006, 0.16),
                                        tool_box(Vector3(0.03, 0.02, 0.08))};
  const JointVector q = (JointVector() << 0.2, -1.3, 1.5, -1.7, -1.5708, 0.4).finished();
  const Isometry3 X_BT = ur5().forward(q);
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int compared = 0;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const TriangleMesh& mesh = *parts[p];
    auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    std::vector<fcl::Triangle> ft;
    for (const Triangle& f : mesh.triangles()) ft.emplace_back(f[0], f[1], f[2]);
    model->beginModel();
    model->addSubModel(mesh.vertices(), ft);
    model->endModel();
    for (const ShapeSpec& tool : tools) {
      CollisionSceneSpec spec;
      spec.tool.shapes = {tool};
      spec.part = parts[p];
      // The tool as FCL sees it, rebuilt from its spec (a frustum: the documented 32-gon).
      std::shared_ptr<fcl::CollisionGeometryd> shape;
      if (tool.kind == ShapeSpec::Kind::kCylinder) {
        shape = std::make_shared<fcl::Cylinderd>(tool.radius, tool.length);
      } else if (tool.kind == ShapeSpec::Kind::kBox) {
        shape = std::make_shared<fcl::Boxd>(tool.size.x(), tool.size.y(), tool.size.z());
      } else {
        auto verts = std::make_shared<std::vector<Vector3>>();
        const double grow = 1.0 / std::cos(kPi / 32);
        for (int ring = 0; ring < 2; ++ring) {
          const double r = (ring == 0 ? tool.radius : tool.radius_top) * grow;
          for (int m = 0; m < 32; ++m) {
            const double a = 2.0 * kPi * m / 32;
            verts->emplace_back(r * std::cos(a), r * std::sin(a), (ring - 0.5) * tool.length);
          }
        }
        auto faces = std::make_shared<std::vector<int>>();
        faces->push_back(32);
        for (int m = 31; m >= 0; --m) faces->push_back(m);
        faces->push_back(32);
        for (int m = 0; m < 32; ++m) faces->push_back(32 + m);
        for (int m = 0; m < 32; ++m)
          faces->insert(faces->end(), {4, m, (m + 1) % 32, 32 + (m + 1) % 32, 32 + m});
        shape = std::make_shared<fcl::Convexd>(verts, 34, faces);
      }
      for (int k = 0; k < 100; ++k) {
        // The part at a random attitude, slid along a random direction from the tool's end
        // until FCL measures the wanted gap (0.5-40 mm); then the scene at that pose.
        const Matrix3 R = rotation_from_vector(Vector3(u(rng), u(rng), u(rng)) * 2.0);
        const Vector3 dir = Vector3(u(rng), u(rng), u(rng)).normalized();
        Isometry3 X_BP = Isometry3::Identity();
        X_BP.linear() = X_BT.linear() * R;
        const Vector3 end = X_BT * Vector3(0, 0, tool.length > 0 ? tool.length : tool.size.z());
        const double want = 0.0005 + 0.0395 * (0.5 + 0.5 * u(rng));
        fcl::DistanceRequestd request(true, true, 0.0, 0.0, 1e-10, fcl::GST_LIBCCD);
        double offset = 0.2;
        fcl::DistanceResultd result;
        for (int it = 0; it < 4; ++it) {
          X_BP.translation() = end + offset * dir;
          result.clear();
          fcl::distance(model.get(), X_BP, shape.get(), X_BT * tool.X_FS, request, result);
          offset += want - result.min_distance;
        }
        X_BP.translation() = end + offset * dir;
        result.clear();
        fcl::distance(model.get(), X_BP, shape.get(), X_BT * tool.X_FS, request, result);
        if (!(result.min_distance > 1e-4)) continue;  // touching: not this test's subject
        spec.X_BP = X_BP;
        CollisionQuery query(CollisionScene::build(bare_ur5(), spec));
        const solvers::PairDistance pd = query.pair_distance(q, 0);
        ASSERT_TRUE(pd.ok && pd.exact) << pd.message;
        EXPECT_NEAR(pd.witness.distance, result.min_distance, 1e-8)
            << "part " << p << " tool " << static_cast<int>(tool.kind) << " k " << k;
        // The witnesses are points of the two bodies the distance apart.
        EXPECT_NEAR((pd.witness.p_B_a - pd.witness.p_B_b).norm(), pd.witness.distance, 1e-9);
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 500);
}

// --- Segments: no tunnelling -----------------------------------------------------------------

struct PlateCase {
  JointVector q0;
  JointVector q1;
  CollisionSceneSpec spec;
};

/// The tool sweeps about joint 1 from q0 to q1; a 2 mm plate stands across its path at the
/// middle, `offset` (m) beside the path along the tool axis direction (0: in the way).
PlateCase plate_case(double offset) {
  PlateCase c;
  c.q0 = (JointVector() << -0.3, -1.3, 1.5, -1.7, -1.5708, 0.0).finished();
  c.q1 = c.q0;
  c.q1[0] += 0.6;
  const Isometry3 X0 = ur5().forward(c.q0);
  const Isometry3 X1 = ur5().forward(c.q1);
  const Isometry3 Xm = ur5().forward(0.5 * (c.q0 + c.q1));
  c.spec.tool.shapes = {tool_cylinder(0.01, 0.1)};
  const Vector3 motion = (X1.translation() - X0.translation()).normalized();
  const Vector3 axis = Xm.linear().col(2);
  Matrix3 R;
  R.col(0) = motion;
  R.col(2) = (axis - axis.dot(motion) * motion).normalized();
  R.col(1) = R.col(2).cross(R.col(0));
  // The plate: 2 mm along the motion, 0.3 m across, 0.3 m along the tool; moved along the tool
  // axis by 0.05 + 0.15 + offset so that offset > 0 leaves the tool's end above it.
  const Vector3 centre = Xm * Vector3(0, 0, 0.1) + R.col(2) * (0.15 + offset);
  c.spec.obstacles.push_back({"plate", obstacle_box(centre, Vector3(0.002, 0.3, 0.3), R)});
  return c;
}

TEST(Collision, SegmentThroughAThinPlateIsCaughtThoughBothEndsClear) {
  PlateCase c = plate_case(-0.03);  // the tool's last 30 mm cross the plate
  CollisionQuery query(CollisionScene::build(bare_ur5(), c.spec));
  const CellClearance a = query.query(c.q0);
  const CellClearance b = query.query(c.q1);
  EXPECT_FALSE(a.collision);
  EXPECT_FALSE(b.collision);
  EXPECT_GT(a.min_margin, 0.05);
  EXPECT_GT(b.min_margin, 0.05);
  const solvers::SegmentClearance s = query.check_segment(c.q0, c.q1);
  EXPECT_EQ(s.status, SegmentStatus::kViolation);
  EXPECT_EQ(s.worst.body_a, "tool");
  EXPECT_EQ(s.worst.body_b, "plate");
  EXPECT_LT(s.worst.distance, 0.0);
  EXPECT_GT(s.s, 0.3);
  EXPECT_LT(s.s, 0.7);
}

TEST(Collision, SegmentPassingNearThePlateIsCertifiedAndDenseSamplingAgrees) {
  for (const double offset : {0.004, 0.02}) {
    PlateCase c = plate_case(offset);
    CollisionQuery query(CollisionScene::build(bare_ur5(), c.spec));
    const solvers::SegmentClearance s = query.check_segment(c.q0, c.q1);
    EXPECT_EQ(s.status, SegmentStatus::kClear) << s.message;
    // Independent check: 2001 samples never go below −tolerance, and the smallest sample is
    // close to the offset (the tool end passes the plate edge at the middle).
    double dense = 1e9;
    for (int i = 0; i <= 2000; ++i) {
      dense = std::min(dense, query.query(c.q0 + (i / 2000.0) * (c.q1 - c.q0)).min_margin);
    }
    EXPECT_GE(dense, 0.0);
    EXPECT_LT(dense, offset + 1e-3);
    EXPECT_LE(s.min_margin, dense + 1e-3);
  }
  // With a margin above the offset the same segment violates it.
  PlateCase c = plate_case(0.004);
  c.spec.margin = 0.01;
  CollisionQuery query(CollisionScene::build(bare_ur5(), c.spec));
  EXPECT_EQ(query.check_segment(c.q0, c.q1).status, SegmentStatus::kViolation);
}

TEST(Collision, SegmentOfTheFullUr5CellIsCertifiedWithFewEvaluations) {
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.02, 0.1)};
  spec.table_z = -0.2;
  CollisionQuery query(CollisionScene::build(ur5(), spec));
  const JointVector q0 = (JointVector() << 0, -kPi / 2, 0, -kPi / 2, 0, 0).finished();
  const JointVector q1 = (JointVector() << 0.5, -1.2, 0.8, -1.4, -0.5, 0.3).finished();
  const solvers::SegmentClearance s = query.check_segment(q0, q1);
  EXPECT_EQ(s.status, SegmentStatus::kClear) << s.message;
  EXPECT_GT(s.evaluations, 0);
  EXPECT_LT(s.evaluations, 5000);
}

/// The solver-hook tests' sweep: it starts here, the tool pointing down.
JointVector sweep_start() {
  return (JointVector() << -0.3, -1.3, 1.5, -1.7, -1.5708, 0.0).finished();
}

/// A 15 × 120 mm cylinder tool, a table, a 5 mm margin and a 0.3 × 0.3 × 0.2 m box whose top is
/// 15 mm below the tool's end at q0.
CollisionSceneSpec box_under_sweep(const JointVector& q0) {
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
  spec.table_z = -0.05;
  spec.margin = 0.005;
  spec.part = box_mesh(Vector3(0.3, 0.3, 0.2));
  const Isometry3 X_BT = ur5().forward(q0);
  spec.X_BP = Eigen::Translation3d(X_BT.translation() - Vector3(0, 0, 0.12 + 0.1 + 0.015));
  return spec;
}

TEST(Collision, SolverHookReusesBoundsOnlyWhereTheyProveTheFreshAnswer) {
  // evaluate() keeps per-waypoint bounds and skips pairs whose bound less the motion bound is
  // still above the activation. Truth: a new CollisionQuery per call (nothing cached). An
  // NLP-like sequence: 5 passes over 40 waypoints along a sweep, each pass perturbed by less.
  const JointVector q0 = sweep_start();
  CollisionSceneSpec spec = box_under_sweep(q0);
  spec.self_activation = 0.025;  // the link–link pairs stay in the active set as well
  const auto scene = CollisionScene::build(ur5(), spec);
  CollisionQuery cached(scene);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double activation = 0.025;
  int reported = 0;
  int calls = 0;
  for (int pass = 0; pass < 5; ++pass) {
    const double step = 0.02 * std::pow(0.1, pass);
    for (int k = 0; k < 40; ++k) {
      JointVector q = q0;
      q[0] += 0.4 * k / 39.0;
      q[1] += 0.1 * std::sin(0.3 * k);
      for (int j = 0; j < kNumJoints; ++j) q[j] += step * u(rng);
      std::vector<ClearanceWitness> a;
      std::vector<ClearanceWitness> b;
      ASSERT_TRUE(cached.evaluate(q, activation, a));
      CollisionQuery fresh(scene);
      ASSERT_TRUE(fresh.evaluate(q, activation, b));
      ASSERT_EQ(a.size(), b.size()) << "pass " << pass << " k " << k;
      for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].body_a, b[i].body_a);
        EXPECT_EQ(a[i].body_b, b[i].body_b);
        EXPECT_NEAR(a[i].distance, b[i].distance, 1e-12);
        // Gradients to 1e-7: where two triangles tie (a part's edge), the order the cache
        // gives decides which one's witness is kept, and GJK's witness points (when GJK measured
        // one of them) are accurate to ~1e-8 m along the tie, not to round-off.
        EXPECT_LT((a[i].gradient_q - b[i].gradient_q).cwiseAbs().maxCoeff(), 1e-7)
            << a[i].body_a << " vs " << a[i].body_b << " pass " << pass << " k " << k;
      }
      reported += static_cast<int>(a.size());
      ++calls;
    }
  }
  EXPECT_EQ(calls, 200);
  EXPECT_GT(reported, 200);  // the tool is near the part and the arm near itself
}

TEST(Collision, SolverRowIsTheLeastScaledMarginOfTheReportedPairs) {
  // evaluate_row() prunes every pair that cannot come below the least value so far; truth:
  // the documented reduction of a fresh evaluate() (every pair within its activation, scaled
  // by activation / (its activation − required) when that is smaller). Waypoints along a
  // sweep over a box part (the tool decides) and past a folding elbow (link pairs with their
  // 5 mm activation decide, scaled), 4 passes each perturbed by less, as the NLP asks.
  const JointVector q0 = sweep_start();
  const auto scene = CollisionScene::build(ur5(), box_under_sweep(q0));
  CollisionQuery cached(scene);
  CollisionQuery unkeyed(scene);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double activation = 0.025;
  int tool_rows = 0;
  int link_rows = 0;
  for (int pass = 0; pass < 4; ++pass) {
    const double step = 0.02 * std::pow(0.1, pass);
    for (int k = 0; k < 60; ++k) {
      JointVector q = q0;
      if (k < 30) {
        q[0] += 0.4 * k / 29.0;
        q[1] += 0.1 * std::sin(0.3 * k);
      } else {
        q << 0.2, -kPi / 2, 2.5 + 0.6 * (k - 30) / 29.0, 0.3, 0.4, 0.0;
      }
      for (int j = 0; j < kNumJoints; ++j) q[j] += step * u(rng);
      double value = 0.0;
      JointVector gradient;
      // Keyed by waypoint as the solver does, and on a second query by proximity alone.
      ASSERT_TRUE(cached.evaluate_row(q, activation, value, gradient, k));
      double value_unkeyed = 0.0;
      JointVector gradient_unkeyed;
      ASSERT_TRUE(unkeyed.evaluate_row(q, activation, value_unkeyed, gradient_unkeyed, -1));
      EXPECT_NEAR(value_unkeyed, value, 1e-12);
      CollisionQuery fresh(scene);
      // The final margin from the row's bounds at this q: a fresh query's minimum.
      EXPECT_NEAR(cached.margin_at(q, k), fresh.min_margin(q, nullptr), 1e-12)
          << "pass " << pass << " k " << k;
      std::vector<ClearanceWitness> all;
      ASSERT_TRUE(fresh.evaluate(q, activation, all));
      double truth = activation;
      JointVector truth_gradient = JointVector::Zero();
      const ClearanceWitness* decides = nullptr;
      for (const ClearanceWitness& w : all) {
        const double a = w.activation > 0.0 ? w.activation : activation;
        const double scale = a < activation ? activation / (a - w.required) : 1.0;
        if (scale * (w.distance - w.required) < truth) {
          truth = scale * (w.distance - w.required);
          truth_gradient = scale * w.gradient_q;
          decides = &w;
        }
      }
      EXPECT_NEAR(value, truth, 1e-12) << "pass " << pass << " k " << k;
      // Gradients to 1e-7, as in SolverHookReusesBoundsOnlyWhereTheyProveTheFreshAnswer.
      EXPECT_LT((gradient - truth_gradient).cwiseAbs().maxCoeff(), 1e-7)
          << "pass " << pass << " k " << k;
      if (decides == nullptr) continue;
      if (decides->body_a == "tool" || decides->body_b == "tool") {
        ++tool_rows;
      } else if (decides->body_a.find("link") != std::string::npos &&
                 decides->body_b.find("link") != std::string::npos) {
        ++link_rows;
      }
    }
  }
  // Both kinds of pair decide rows, so both the pruning and the scaled cutoff are exercised.
  EXPECT_GT(tool_rows, 40);
  EXPECT_GT(link_rows, 40);
}

TEST(Collision, LinkPairsEnterTheSolverHookOnlyWithinTheirOwnActivation) {
  // At home the UR5's housings are 10-15 mm apart (upper arm / base the closest): inside the
  // solver's 25 mm but outside self_margin + self_activation (5 mm), so evaluate() reports no
  // link–link pair. With self_activation 30 mm they are reported, at their exact distances
  // (pair_distance) and with the caller's activation, the smaller one. At the folded elbow the
  // overlapping link pairs are reported with activation 5 mm.
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
  const JointVector home = (JointVector() << 0, -kPi / 2, 0, -kPi / 2, 0, 0).finished();
  const JointVector folded = (JointVector() << 0, -kPi / 2, 3.0, 0, 0, 0).finished();
  const double activation = 0.025;
  auto link_pairs = [](const std::vector<ClearanceWitness>& w) {
    std::vector<ClearanceWitness> out;
    for (const ClearanceWitness& x : w) {
      if (x.body_a.find("link") != std::string::npos && x.body_b.find("link") != std::string::npos)
        out.push_back(x);
    }
    return out;
  };
  CollisionQuery tight(CollisionScene::build(ur5(), spec));
  std::vector<ClearanceWitness> w;
  ASSERT_TRUE(tight.evaluate(home, activation, w));
  EXPECT_TRUE(link_pairs(w).empty());
  w.clear();
  ASSERT_TRUE(tight.evaluate(folded, activation, w));
  const std::vector<ClearanceWitness> overlapping = link_pairs(w);
  ASSERT_FALSE(overlapping.empty());
  for (const ClearanceWitness& x : overlapping) {
    EXPECT_LT(x.distance, 0.005) << x.body_a << " vs " << x.body_b;
    EXPECT_DOUBLE_EQ(x.activation, 0.005);
  }

  spec.self_activation = 0.03;
  CollisionQuery wide(CollisionScene::build(ur5(), spec));
  w.clear();
  ASSERT_TRUE(wide.evaluate(home, activation, w));
  const std::vector<ClearanceWitness> near = link_pairs(w);
  ASSERT_FALSE(near.empty());
  const auto& pairs = wide.scene().pairs();
  const auto& bodies = wide.scene().bodies();
  for (const ClearanceWitness& x : near) {
    EXPECT_GT(x.distance, 0.005) << x.body_a << " vs " << x.body_b;
    EXPECT_LT(x.distance, activation);
    EXPECT_DOUBLE_EQ(x.activation, activation);
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
      const auto [a, b] = pairs[static_cast<std::size_t>(i)];
      if (bodies[static_cast<std::size_t>(a)].name != x.body_a ||
          bodies[static_cast<std::size_t>(b)].name != x.body_b)
        continue;
      EXPECT_NEAR(wide.pair_distance(home, i).witness.distance, x.distance, 1e-12);
    }
  }
  spec.self_activation = 0.0;
  EXPECT_THROW((void)CollisionScene::build(ur5(), spec), solvers::CollisionSceneError);
}

TEST(Collision, LinkMeshPairsPrunedByTheirHullsKeepALowerBound) {
  // With link meshes each link also carries its convex hull; a pair whose hull distance is
  // already past the cutoff is pruned with that distance as its bound. Truth: the exact mesh
  // distance (no cutoff). At 60 random configurations (fixed seed) and three cutoffs every
  // pruned bound lies in [cutoff, exact] and every exact answer matches.
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
  spec.table_z = -0.3;
  CollisionQuery query(CollisionScene::build(ur5(), spec));
  const auto& pairs = query.scene().pairs();
  const auto& bodies = query.scene().bodies();
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  int pruned = 0;
  int tight = 0;
  for (int t = 0; t < 60; ++t) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) q[j] = u(rng);
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
      const auto [a, b] = pairs[static_cast<std::size_t>(i)];
      const std::string& na = bodies[static_cast<std::size_t>(a)].name;
      const std::string& nb = bodies[static_cast<std::size_t>(b)].name;
      if (na.find("link") == std::string::npos) continue;
      const solvers::PairDistance exact = query.pair_distance(q, i);
      ASSERT_TRUE(exact.ok && exact.exact) << exact.message;
      for (const double cutoff : {0.002, 0.005, 0.02}) {
        const solvers::PairDistance pd = query.pair_distance(q, i, cutoff);
        ASSERT_TRUE(pd.ok);
        if (pd.exact) {
          EXPECT_NEAR(pd.witness.distance, exact.witness.distance, 1e-12) << na << " vs " << nb;
        } else {
          ++pruned;
          EXPECT_GE(pd.witness.distance, cutoff) << na << " vs " << nb;
          EXPECT_LE(pd.witness.distance, exact.witness.distance + 1e-9) << na << " vs " << nb;
          tight += pd.witness.distance > 0.8 * exact.witness.distance ? 1 : 0;
        }
      }
    }
  }
  EXPECT_GT(pruned, 1000);
  EXPECT_GT(tight, pruned / 4);  // the bound is informative, not just the cutoff
}

/// Distance between segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection, 5.1.9).
double segment_distance(const Vector3& p1, const Vector3& q1, const Vector3& p2,
                        const Vector3& q2) {
  const Vector3 d1 = q1 - p1;
  const Vector3 d2 = q2 - p2;
  const Vector3 r = p1 - p2;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  double s = 0.0;
  double t = 0.0;
  if (a <= 1e-30 && e <= 1e-30) return r.norm();
  if (a <= 1e-30) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-30) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).norm();
}

/// Distance of two disjoint triangles: the least of the vertex–triangle and edge–edge distances.
double triangle_distance(const std::array<Vector3, 3>& x, const std::array<Vector3, 3>& y) {
  double d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    d = std::min(d, (x[i] - closest_on_triangle(x[i], y[0], y[1], y[2])).norm());
    d = std::min(d, (y[i] - closest_on_triangle(y[i], x[0], x[1], x[2])).norm());
    for (int j = 0; j < 3; ++j) {
      d = std::min(d, segment_distance(x[i], x[(i + 1) % 3], y[j], y[(j + 1) % 3]));
    }
  }
  return d;
}

/// Triangles of `mesh` posed by X, with their bounding boxes.
struct PosedTriangles {
  std::vector<std::array<Vector3, 3>> t;
  std::vector<Eigen::AlignedBox3d> box;
};
PosedTriangles posed(const TriangleMesh& mesh, const Isometry3& X) {
  PosedTriangles out;
  for (const Triangle& f : mesh.triangles()) {
    std::array<Vector3, 3> t;
    Eigen::AlignedBox3d b;
    for (int i = 0; i < 3; ++i) {
      t[i] = X * mesh.vertices()[f[i]];
      b.extend(t[i]);
    }
    out.t.push_back(t);
    out.box.push_back(b);
  }
  return out;
}

TEST(Collision, LinkMeshPairsAreExactAgainstABruteForceTriangleSearch) {
  // Link mesh pairs take the hulls' GJK answer when both witness points lie on the meshes (the
  // hulls contain the meshes, so the hull distance is then attained) and FCL's traversal
  // otherwise. Truth: the minimum over all triangle pairs (closed-form vertex–triangle and
  // edge–edge distances, pairs whose boxes are farther apart than the answer skipped: a closer
  // pair would not be). 40 random configurations (fixed seed), every pair of two links that is
  // apart.
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
  CollisionQuery query(CollisionScene::build(ur5(), spec));
  const auto& pairs = query.scene().pairs();
  const auto& bodies = query.scene().bodies();
  std::map<std::string, TriangleMesh> meshes;
  for (auto& [name, mesh] : ur5_link_meshes()) meshes.emplace(name, std::move(mesh));
  std::map<std::string, int> frame;
  for (const LinkCollision& link : ur5().collision()) frame[link.link] = link.frame;
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  ChainWorkspace ws;
  int compared = 0;
  for (int k = 0; k < 40; ++k) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) q[j] = u(rng);
    ur5().chain().forward(q, ws);
    auto pose = [&](const std::string& name) {
      const int f = frame.at(name);
      return f < 0 ? Isometry3::Identity() : ws.X_BL[f];
    };
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
      const std::string& na = bodies[static_cast<std::size_t>(pairs[i].first)].name;
      const std::string& nb = bodies[static_cast<std::size_t>(pairs[i].second)].name;
      if (meshes.count(na) == 0 || meshes.count(nb) == 0) continue;
      const solvers::PairDistance pd = query.pair_distance(q, i);
      ASSERT_TRUE(pd.ok && pd.exact) << pd.message;
      const double d = pd.witness.distance;
      if (d < 1e-4) continue;
      const PosedTriangles a = posed(meshes.at(na), pose(na));
      const PosedTriangles b = posed(meshes.at(nb), pose(nb));
      const double cull = d + 1e-6;
      Eigen::AlignedBox3d b_all;
      for (const auto& box : b.box) b_all.extend(box);
      double truth = std::numeric_limits<double>::infinity();
      for (std::size_t x = 0; x < a.t.size(); ++x) {
        if (a.box[x].exteriorDistance(b_all) > cull) continue;
        for (std::size_t y = 0; y < b.t.size(); ++y) {
          if (a.box[x].exteriorDistance(b.box[y]) > cull) continue;
          truth = std::min(truth, triangle_distance(a.t[x], b.t[y]));
        }
      }
      // GJK may stop up to ~1e-7 m above the distance on parallel faces (see above).
      EXPECT_NEAR(d, truth, 2e-7) << na << " vs " << nb << " k " << k;
      EXPECT_NEAR((pd.witness.p_B_a - pd.witness.p_B_b).norm(), d, 1e-9) << na << " vs " << nb;
      ++compared;
    }
  }
  EXPECT_GT(compared, 200);
}

TEST(Collision, IsClearAgreesWithTheSignOfTheMinimumMargin) {
  // is_clear stops at the first pair that misses its margin and prunes the others at their
  // margin; min_margin measures the minimum. 200 random configurations (fixed seed) of the UR5
  // with a tool, a 5 mm margin, a table and a box part, link meshes and hulls: both kinds of
  // answer occur and always agree.
  for (const auto geometry : {solvers::LinkGeometry::kMesh, solvers::LinkGeometry::kHull}) {
    CollisionSceneSpec spec;
    spec.link_geometry = geometry;
    spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
    spec.margin = 0.005;
    spec.table_z = -0.2;
    spec.part = box_mesh(Vector3(0.3, 0.3, 0.2));
    spec.X_BP = Eigen::Translation3d(0.45, 0.0, -0.1);
    CollisionQuery a(CollisionScene::build(ur5(), spec));
    CollisionQuery b(CollisionScene::build(ur5(), spec));
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-kPi, kPi);
    int clear = 0;
    for (int t = 0; t < 200; ++t) {
      JointVector q;
      for (int j = 0; j < kNumJoints; ++j) q[j] = u(rng);
      const bool c = a.is_clear(q);
      EXPECT_EQ(c, b.min_margin(q, nullptr) >= 0.0) << "configuration " << t;
      clear += c ? 1 : 0;
    }
    EXPECT_GT(clear, 10);
    EXPECT_LT(clear, 190);
  }
}

TEST(Collision, QueryShortcutsNeverSkipAPairThatAttainsTheMinimum) {
  // query() orders the pairs by the witness points of earlier answers, skips a pair when its
  // box gap or its last bound less the relative motion since (only the joints between its two
  // frames) exceeds the smallest margin so far, and seeds mesh traversals with the last
  // answer's triangles. Truth: every pair's exact distance (pair_distance without a cutoff, a
  // fresh CollisionQuery each time: nothing cached). A random walk with small steps (the
  // bounds of the last configuration prune) and jumps (they must not), link meshes, a part.
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
  spec.table_z = -0.05;
  spec.margin = 0.005;
  const JointVector q0 = (JointVector() << -0.3, -1.3, 1.5, -1.7, -1.5708, 0.0).finished();
  spec.part = box_mesh(Vector3(0.3, 0.3, 0.2));
  const Isometry3 X_BT = ur5().forward(q0);
  spec.X_BP = Eigen::Translation3d(X_BT.translation() - Vector3(0, 0, 0.12 + 0.1 + 0.012));
  const auto scene = CollisionScene::build(ur5(), spec);
  const auto& pairs = scene->pairs();
  const auto& bodies = scene->bodies();
  CollisionQuery cached(scene);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  JointVector q = q0;
  int queries = 0;
  int skipped = 0;
  for (int k = 0; k < 60; ++k) {
    const double step = k % 10 == 9 ? 0.3 : (k % 2 == 0 ? 0.002 : 0.02);
    for (int j = 0; j < kNumJoints; ++j) q[j] += step * u(rng);
    const CellClearance c = cached.query(q);
    ASSERT_TRUE(c.ok) << c.message;
    CollisionQuery fresh(scene);
    double truth = std::numeric_limits<double>::infinity();
    std::size_t arg = pairs.size();
    bool touching = false;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const solvers::PairDistance d = fresh.pair_distance(q, static_cast<int>(p));
      ASSERT_TRUE(d.ok && d.exact) << d.message;
      touching = touching || d.witness.distance <= 0.0;
      const double m = d.witness.distance - d.witness.required;
      if (m < truth) {
        truth = m;
        arg = p;
      }
    }
    ASSERT_LT(arg, pairs.size());
    EXPECT_NEAR(c.min_margin, truth, 1e-12) << "step " << k;
    EXPECT_EQ(c.worst.body_a, bodies[static_cast<std::size_t>(pairs[arg].first)].name) << k;
    EXPECT_EQ(c.worst.body_b, bodies[static_cast<std::size_t>(pairs[arg].second)].name) << k;
    EXPECT_EQ(c.collision, touching) << k;
    skipped += static_cast<int>(pairs.size()) - c.fcl_queries;
    ++queries;
  }
  EXPECT_EQ(queries, 60);
  // The shortcuts are in use: most pairs are never handed to FCL.
  EXPECT_GT(skipped, 60 * static_cast<int>(pairs.size()) / 2);
}

TEST(Collision, ZeroCutoffAsksOnlyForOverlap) {
  // pair_distance with cutoff 0: a clear pair is pruned with a positive lower bound (never
  // read as touching), an overlapping pair is measured as without a cutoff.
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.015, 0.12)};
  const JointVector q0 = (JointVector() << -0.3, -1.3, 1.5, -1.7, -1.5708, 0.0).finished();
  spec.part = box_mesh(Vector3(0.3, 0.3, 0.2));
  const Isometry3 X_BT = ur5().forward(q0);
  // The tool end 4 mm inside the box top.
  spec.X_BP = Eigen::Translation3d(X_BT.translation() - Vector3(0, 0, 0.12 + 0.1 - 0.004));
  const auto scene = CollisionScene::build(ur5(), spec);
  CollisionQuery query(scene);
  int clear = 0;
  int overlapping = 0;
  for (std::size_t p = 0; p < scene->pairs().size(); ++p) {
    const int i = static_cast<int>(p);
    const solvers::PairDistance exact = query.pair_distance(q0, i);
    const solvers::PairDistance zero = query.pair_distance(q0, i, 0.0);
    ASSERT_TRUE(exact.ok && zero.ok);
    ASSERT_TRUE(exact.exact);
    if (exact.witness.distance > 0.0) {
      EXPECT_FALSE(zero.exact) << exact.witness.body_a << " " << exact.witness.body_b;
      EXPECT_GT(zero.witness.distance, 0.0);
      EXPECT_LE(zero.witness.distance, exact.witness.distance);
      ++clear;
    } else {
      EXPECT_TRUE(zero.exact);
      EXPECT_EQ(zero.witness.distance, exact.witness.distance);
      ++overlapping;
    }
  }
  EXPECT_EQ(overlapping, 1);  // the tool in the part
  EXPECT_GT(clear, 10);
  const CellClearance c = query.query(q0);
  EXPECT_TRUE(c.collision);
  EXPECT_EQ(c.worst.body_a, "tool");
  EXPECT_EQ(c.worst.body_b, "part");
  EXPECT_GT(c.penetration_depth, 0.0);
}

// --- Bad input, determinism ------------------------------------------------------------------

TEST(Collision, BadInputIsNamed) {
  CollisionSceneSpec spec;
  spec.allowed_pairs = {{"tool", "tabel"}};
  spec.tool.shapes = {tool_cylinder(0.01, 0.1)};
  spec.table_z = 0.0;
  try {
    (void)CollisionScene::build(ur5(), spec);
    FAIL() << "expected CollisionSceneError";
  } catch (const CollisionSceneError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown body 'tabel'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("table"), std::string::npos) << e.what();
  }
  CollisionSceneSpec bad_shape;
  ShapeSpec s = tool_sphere(0.0, 0.0);
  s.source = "--tool sphere:0";
  bad_shape.tool.shapes = {s};
  try {
    (void)CollisionScene::build(ur5(), bad_shape);
    FAIL() << "expected CollisionSceneError";
  } catch (const CollisionSceneError& e) {
    EXPECT_NE(std::string(e.what()).find("--tool sphere:0"), std::string::npos) << e.what();
  }
  CollisionSceneSpec negative;
  negative.margin = -0.001;
  EXPECT_THROW((void)CollisionScene::build(ur5(), negative), CollisionSceneError);

  // A link whose collision mesh is missing names the file.
  RobotDescription d;
  d.name = "broken";
  d.chain = ur5().chain();
  LinkCollision link;
  link.link = "forearm_link";
  link.frame = 2;
  CollisionShape mesh;
  mesh.kind = CollisionShape::Kind::kMesh;
  mesh.mesh_file = "/nonexistent/forearm.stl";
  link.shapes = {mesh};
  d.collision = {link};
  try {
    (void)CollisionScene::build(RobotModel(d), {});
    FAIL() << "expected CollisionSceneError";
  } catch (const CollisionSceneError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/forearm.stl"), std::string::npos)
        << e.what();
  }
}

TEST(Collision, QueriesAreDeterministicAcrossInstancesAndOrder) {
  CollisionSceneSpec spec;
  spec.tool.shapes = {tool_cylinder(0.02, 0.1)};
  spec.table_z = -0.05;
  spec.obstacles.push_back({"wall", obstacle_box(Vector3(0.6, 0, 0), Vector3(0.1, 2, 2))});
  const auto scene = CollisionScene::build(ur5(), spec);
  CollisionQuery a(scene);
  CollisionQuery b(scene);
  std::mt19937_64 rng(5);
  std::vector<JointVector> qs;
  for (int k = 0; k < 30; ++k) qs.push_back(random_q(rng));
  std::vector<CellClearance> first;
  for (const JointVector& q : qs) first.push_back(a.query(q));
  for (int k = 29; k >= 0; --k) {
    const CellClearance c = b.query(qs[k]);
    EXPECT_EQ(c.min_margin, first[k].min_margin);
    EXPECT_EQ(c.worst.body_a, first[k].worst.body_a);
    EXPECT_EQ(c.worst.p_B_a, first[k].worst.p_B_a);
    EXPECT_EQ(c.worst.gradient_q, first[k].worst.gradient_q);
    EXPECT_EQ(c.collision, first[k].collision);
  }
  // min_margin (the solver hook) agrees with query.
  ClearanceWitness w;
  EXPECT_EQ(a.min_margin(qs[3], &w), first[3].min_margin);
  EXPECT_EQ(w.body_b, first[3].worst.body_b);
}

}  // namespace
}  // namespace urcam
