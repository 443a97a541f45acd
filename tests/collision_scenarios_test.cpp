// Issue 7's collision scenarios end to end through the solver (solve_path with a CollisionQuery
// as the clearance hook of stage 1 and of the NLP), each result re-checked independently: a
// fresh CollisionQuery at the output joints, every joint-linear segment proven clear, and the
// geometry (which waypoint first collides, which rotations clear a wall) computed in closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urcam/core/branch_choice.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/path_poses.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/robots/robot_loader.hpp"
#include "urcam/solvers/collision.hpp"
#include "urcam/solvers/path_problem.hpp"

namespace urcam {
namespace {

using solvers::CellClearance;
using solvers::CollisionQuery;
using solvers::CollisionScene;
using solvers::CollisionSceneSpec;
using solvers::PathSolveOptions;
using solvers::PathSolveResult;
using solvers::PathSolveStatus;
using solvers::SegmentStatus;
using solvers::ShapeSpec;

constexpr double kPi = std::numbers::pi;

const RobotModel& ur5() {
  static const RobotModel model = robots::load_robot("ur5");
  return model;
}

/// A closed triangle mesh of the axis-aligned box [lo, hi] (Base coordinates).
std::shared_ptr<const TriangleMesh> box_mesh(const Vector3& lo, const Vector3& hi) {
  std::vector<Vector3> v;
  for (int i = 0; i < 8; ++i) {
    v.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  }
  const std::vector<Triangle> t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                                   {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                                   {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return std::make_shared<const TriangleMesh>(build_triangle_mesh(v, t).mesh);
}

/// Distance between two axis-aligned boxes given by their min/max corners (0 when they overlap).
double aabb_distance(const Vector3& a0, const Vector3& a1, const Vector3& b0, const Vector3& b1) {
  const Vector3 gap = (b0 - a1).cwiseMax(a0 - b1).cwiseMax(0.0);
  return gap.norm();
}

/// Rotation about the target's own Z from the target X to the reached X (rad).
double z_rotation(const Isometry3& X_reached, const Isometry3& X_target) {
  const Vector3 x = X_reached.linear().col(0);
  return std::atan2(x.dot(X_target.linear().col(1)), x.dot(X_target.linear().col(0)));
}

/// Every joint-linear segment of q proven clear by conservative advancement; returns how many.
int expect_segments_clear(CollisionQuery& query, const std::vector<JointVector>& q) {
  int clear = 0;
  for (std::size_t k = 1; k < q.size(); ++k) {
    const solvers::SegmentClearance s = query.check_segment(q[k - 1], q[k]);
    EXPECT_EQ(s.status, SegmentStatus::kClear)
        << "segment " << k - 1 << "-" << k << ": " << s.message << " (" << s.worst.body_a
        << " vs " << s.worst.body_b << ", margin " << s.min_margin << " m at s = " << s.s << ")";
    clear += s.status == SegmentStatus::kClear ? 1 : 0;
  }
  return clear;
}

// --- A seam along a wall: the freedom about the tool axis is used ----------------------------
//
// Base frame of a UR5 at the origin. A plate (top z = 0) in front of the robot; a straight seam
// along Base X at y = −0.5 m, x from −0.15 to +0.15 m; a 120 mm wall behind it (the side away
// from the robot), its face 20 mm beyond the seam, starting at x = kWallStart, so the first part
// of the seam is open and the wall runs alongside the rest.
//
// Torch (flange frame F, tool axis F z): a straight body, cylinder r 10 mm from the flange face
// to z = 230 mm, TCP at z = 250 mm (3 mm above the plate at every waypoint: the stick-out is
// not modelled), and a side unit (a gas nozzle / wire feeder block) bent off the axis: a box
// x ∈ [10, 70] mm, y ∈ [−20, 20] mm, z ∈ [170, 210] mm. The nominal tool pose (vertical, Z
// down) has its X pointing at the wall, so at the nominal rotation the side unit goes through
// the wall wherever the wall is; turned by more than ~111° about Z it clears the wall by the
// 5 mm margin (closed form below).

constexpr double kSeamY = -0.5;
constexpr double kSeamX0 = -0.15;
constexpr double kSeamX1 = 0.15;
constexpr double kSeamStep = 0.01;
constexpr double kTcpHeight = 0.003;  // TCP above the plate top (z = 0)
constexpr double kWallFace = kSeamY - 0.02;
constexpr double kWallStart = -0.0175;  // between grid points: no tie at the margin
constexpr double kWallHeight = 0.12;
constexpr double kMargin = 0.005;
constexpr double kTcpZ = 0.25;                                    // TCP in F
const Vector3 kSideMin(0.01, -0.02, 0.17), kSideMax(0.07, 0.02, 0.21);  // side unit in F
constexpr double kBodyRadius = 0.01;
constexpr double kBodyLength = 0.23;

const Vector3 kWallMin(kWallStart, kWallFace - 0.08, 0.0);
const Vector3 kWallMax(0.35, kWallFace, kWallHeight);

CollisionSceneSpec wall_cell() {
  CollisionSceneSpec spec;
  ShapeSpec body;
  body.kind = ShapeSpec::Kind::kCylinder;
  body.radius = kBodyRadius;
  body.length = kBodyLength;
  body.X_FS.translation() = Vector3(0, 0, 0.5 * kBodyLength);
  body.source = "torch body";
  // The side unit as a mesh in flange coordinates (`--tool mesh:...`): see the wall below.
  ShapeSpec side;
  side.kind = ShapeSpec::Kind::kMesh;
  side.mesh = box_mesh(kSideMin, kSideMax);
  side.source = "side unit";
  spec.tool.shapes = {body, side};
  spec.tool.X_TC.translation() = Vector3(0, 0, kTcpZ);
  // The plate: 0.6 x 0.4 m, 20 mm thick, top at z = 0, in front of the robot (its base stands
  // beside it, on the same table).
  ShapeSpec plate;
  plate.kind = ShapeSpec::Kind::kMesh;
  plate.mesh = box_mesh(Vector3(-0.3, -0.7, -0.02), Vector3(0.3, -0.3, 0.0));
  plate.source = "plate";
  spec.obstacles.push_back({"plate", plate});
  // Plate, wall and side unit are closed meshes, not box primitives: with FCL 0.7 an
  // overlapping box–box pair aborts in libccd's EPA (flexible-collision-library/fcl#578), and an
  // overlapping mesh–box pair aborts in fcl::distance's signed-distance fallback (a contact of
  // depth 0: distance-inl.h:177), and stage 1 does test overlapping candidates. Mesh–mesh
  // overlaps take collision_query.cpp's own collide() path.
  ShapeSpec wall;
  wall.kind = ShapeSpec::Kind::kMesh;
  wall.mesh = box_mesh(kWallMin, kWallMax);
  wall.source = "wall";
  spec.obstacles.push_back({"wall", wall});
  spec.margin = kMargin;
  return spec;
}

/// Nominal TCP targets along the seam: Z down, X towards the wall (−Base y).
std::vector<Isometry3> wall_seam_targets() {
  Matrix3 R;
  R.col(0) = Vector3(0, -1, 0);
  R.col(1) = Vector3(-1, 0, 0);
  R.col(2) = Vector3(0, 0, -1);
  std::vector<Isometry3> out;
  const int n = static_cast<int>(std::lround((kSeamX1 - kSeamX0) / kSeamStep));
  for (int k = 0; k <= n; ++k) {
    Isometry3 X = Isometry3::Identity();
    X.linear() = R;
    X.translation() = Vector3(kSeamX0 + k * kSeamStep, kSeamY, kTcpHeight);
    out.push_back(X);
  }
  return out;
}

/// Closed-form clearance of the torch at a vertical pose (Z down) with TCP position p_B and tool
/// X turned by theta from −Base y, against the wall: the side unit is then an axis-aligned box
/// only for theta = 0 or pi, which is all this is used for (the nominal pose).
double nominal_torch_wall_distance(const Vector3& p_B) {
  // F → Base at the nominal pose: x_F = −y_B, y_F = −x_B, z_F = −z_B, flange at p + kTcpZ z_B.
  const Vector3 o = p_B + Vector3(0, 0, kTcpZ);
  auto to_base = [&](const Vector3& f) { return Vector3(o.x() - f.y(), o.y() - f.x(), o.z() - f.z()); };
  const Vector3 a = to_base(kSideMin);
  const Vector3 b = to_base(kSideMax);
  const double side = aabb_distance(a.cwiseMin(b), a.cwiseMax(b), kWallMin, kWallMax);
  // Body: a vertical cylinder over z ∈ [o.z − L, o.z], which overlaps the wall's height range:
  // its distance is the horizontal distance from the axis to the wall's footprint minus r.
  const double dx = std::max({kWallMin.x() - o.x(), o.x() - kWallMax.x(), 0.0});
  const double dy = std::max({kWallMin.y() - o.y(), o.y() - kWallMax.y(), 0.0});
  const double body = std::hypot(dx, dy) - kBodyRadius;
  return std::min(side, body);
}

/// How far the side unit reaches towards the wall (along −Base y) from the tool axis when the
/// tool is turned by theta about its Z (the box's support function in that direction).
double side_reach_towards_wall(double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  // A point (x, y) of F's xy plane lies at x cos(theta) − y sin(theta) along the nominal X.
  return std::max(kSideMin.x() * c, kSideMax.x() * c) +
         std::max(-kSideMin.y() * s, -kSideMax.y() * s);
}

PathSolveOptions wall_options(CollisionQuery* query, double free_z) {
  PathSolveOptions o;
  o.stage1.free_z_range = free_z;
  // Stage 1 tries 0, ±90° and 180° (one clearance query per IK solution and sample: the test
  // stays fast); the NLP then turns the tool continuously within ±180°.
  o.stage1.free_z_samples = 4;
  o.stage1.X_FT = Isometry3::Identity();
  o.stage1.X_FT.translation() = Vector3(0, 0, kTcpZ);
  o.stage1.clearance = query;
  o.problem.clearance = query;
  o.problem.clearance_activation = kMargin + solvers::kClearanceLead;
  return o;
}

TEST(CollisionScenarios, WallSeamFreeZ180ClearsTheWallByTheMargin) {
  const auto scene = CollisionScene::build(ur5(), wall_cell());
  const std::vector<Isometry3> targets = wall_seam_targets();
  CollisionQuery query(scene);
  const PathSolveResult r = solvers::solve_path(ur5(), targets, wall_options(&query, kPi));
  ASSERT_EQ(r.status, PathSolveStatus::kSolved) << r.message;
  ASSERT_EQ(r.q.size(), targets.size());

  // Independent re-check with a query of its own.
  CollisionQuery check(scene);
  const Isometry3 X_FT = wall_options(nullptr, 0).stage1.X_FT;
  // Smallest |rotation| that keeps the side unit kMargin off the wall face (closed form).
  // (The reach falls monotonically on [pi/2, pi]: bisection.)
  double lo = kPi / 2;
  double hi = kPi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (side_reach_towards_wall(mid) > (kSeamY - kWallFace) - kMargin ? lo : hi) = mid;
  }
  const double theta_min = hi;
  double min_margin = std::numeric_limits<double>::infinity();
  double min_wall = std::numeric_limits<double>::infinity();
  int alongside = 0;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const CellClearance c = check.query(r.q[k]);
    ASSERT_TRUE(c.ok) << c.message;
    EXPECT_FALSE(c.collision) << k;
    EXPECT_GE(c.min_margin, -1e-6) << "waypoint " << k << ": " << c.worst.body_a << " vs "
                                   << c.worst.body_b;
    min_margin = std::min(min_margin, c.min_margin);
    std::vector<ClearanceWitness> w;
    ASSERT_TRUE(check.evaluate(r.q[k], 1.0, w));
    for (const ClearanceWitness& x : w) {
      if (x.body_b == "wall") {
        EXPECT_GE(x.distance, kMargin - 1e-6) << k << " " << x.body_a;
        min_wall = std::min(min_wall, x.distance);
      }
    }
    // The pose is the target's up to a rotation about its Z (no position or tilt tolerance).
    const Isometry3 X = ur5().forward(r.q[k]) * X_FT;
    EXPECT_LT((X.translation() - targets[k].translation()).norm(), 1e-6) << k;
    EXPECT_GT(X.linear().col(2).dot(targets[k].linear().col(2)), 1.0 - 1e-12) << k;
    // Where the wall runs alongside the whole side unit, the tool is turned away from it by at
    // least theta_min: the freedom was used.
    const double theta = z_rotation(X, targets[k]);
    if (targets[k].translation().x() - 0.02 > kWallStart) {
      ++alongside;
      EXPECT_GE(std::abs(theta), theta_min - 1e-6) << "waypoint " << k << " theta " << theta;
    }
  }
  // x = 0.01 .. 0.15 m: 15 waypoints have the wall beside the whole side unit.
  EXPECT_EQ(alongside, 15);
  EXPECT_GE(min_wall, kMargin - 1e-6);
  EXPECT_EQ(expect_segments_clear(check, r.q), static_cast<int>(targets.size()) - 1);
  std::printf("stage 1 %.2f s, stage 2 %.2f s, %d iterations\n", r.statistics.stage1_seconds,
              r.statistics.stage2_seconds, r.statistics.iterations);
  std::printf("wall seam, free-z 180 deg: %zu waypoints, min clearance - margin %.6f m, min "
              "distance to the wall %.6f m, rotation needed >= %.1f deg\n",
              targets.size(), min_margin, min_wall, theta_min * 180.0 / kPi);
}

TEST(CollisionScenarios, ClearanceThreadsChangeNeitherTheSolutionNorItsDeterminism) {
  // The clearance rows split over 1, 2, 3 or 7 threads (CollisionQuery workers, each with its own
  // caches). Each worker's values are exact, so the solves end at the same joints. Where the
  // side unit's face runs parallel to the wall the nearest points are not unique: which one a
  // query keeps (so which subgradient the row gets) depends on its history, and the iterates
  // may differ on the way (here 22 iterations with 1 or 3 threads, 14 with 2, 15 with 7).
  // With a fixed count two runs are bit for bit the same.
  const auto scene = CollisionScene::build(ur5(), wall_cell());
  const std::vector<Isometry3> targets = wall_seam_targets();
  auto solve = [&](int threads) {
    CollisionQuery query(scene);
    PathSolveOptions o = wall_options(&query, kPi);
    o.problem.clearance_threads = threads;
    return solvers::solve_path(ur5(), targets, o);
  };
  const PathSolveResult one = solve(1);
  ASSERT_EQ(one.status, PathSolveStatus::kSolved) << one.message;
  for (int threads : {2, 3, 7}) {
    const PathSolveResult r = solve(threads);
    ASSERT_EQ(r.status, PathSolveStatus::kSolved) << r.message;
    ASSERT_EQ(r.q.size(), one.q.size());
    double dq = 0.0;
    for (std::size_t k = 0; k < r.q.size(); ++k) {
      dq = std::max(dq, (r.q[k] - one.q[k]).cwiseAbs().maxCoeff());
      EXPECT_NEAR(r.margins[k].clearance, one.margins[k].clearance, 1e-9) << threads << " " << k;
    }
    std::printf("%d threads: %d iterations (1 thread: %d), max |q - q(1 thread)| = %.3g rad\n",
                threads, r.statistics.iterations, one.statistics.iterations, dq);
    EXPECT_LT(dq, 1e-7) << threads;
  }
  // Stage 1 on 1 and 3 threads: the same candidates and choice, bit for bit (its clearance
  // answers are yes/no and exact). The wall makes it query whole waypoints (lazy passes).
  for (double free_z : {kPi, 0.0}) {
    std::vector<urcam::BranchChoiceResult> stage1;
    for (int threads : {1, 3}) {
      CollisionQuery query(scene);
      PathSolveOptions o = wall_options(&query, free_z);
      o.stage1.clearance_threads = threads;
      stage1.push_back(urcam::choose_branches(ur5(), targets, o.stage1));
    }
    EXPECT_EQ(stage1[0].status, stage1[1].status) << free_z;
    EXPECT_EQ(stage1[0].failed_index, stage1[1].failed_index) << free_z;
    EXPECT_EQ(stage1[0].message, stage1[1].message) << free_z;
    EXPECT_EQ(stage1[0].candidate_counts, stage1[1].candidate_counts) << free_z;
    ASSERT_EQ(stage1[0].q.size(), stage1[1].q.size());
    for (std::size_t k = 0; k < stage1[0].q.size(); ++k) {
      EXPECT_TRUE(stage1[0].q[k] == stage1[1].q[k]) << free_z << " " << k;
    }
  }
  const PathSolveResult a = solve(2);
  const PathSolveResult b = solve(2);
  ASSERT_EQ(a.q.size(), b.q.size());
  EXPECT_EQ(a.statistics.iterations, b.statistics.iterations);
  for (std::size_t k = 0; k < a.q.size(); ++k) EXPECT_TRUE(a.q[k] == b.q[k]) << k;
}

TEST(CollisionScenarios, WallSeamFreeZ0ReportsTheFirstCollidingWaypointAndThePair) {
  const auto scene = CollisionScene::build(ur5(), wall_cell());
  const std::vector<Isometry3> targets = wall_seam_targets();
  // Independent truth: the first waypoint where the nominal torch is closer to the wall than
  // the margin (closed-form box and cylinder distances).
  std::size_t first = targets.size();
  for (std::size_t k = 0; k < targets.size(); ++k) {
    if (nominal_torch_wall_distance(targets[k].translation()) < kMargin) {
      first = k;
      break;
    }
  }
  ASSERT_GT(first, 5u);
  ASSERT_LT(first, targets.size() - 5);
  // ... and at that waypoint the side unit is inside the wall? Not necessarily: within margin.
  CollisionQuery query(scene);
  const PathSolveResult r = solvers::solve_path(ur5(), targets, wall_options(&query, 0.0));
  EXPECT_EQ(r.status, PathSolveStatus::kInfeasibleWaypoint) << r.message;
  ASSERT_TRUE(r.failed_index.has_value()) << r.message;
  EXPECT_EQ(*r.failed_index, first) << r.message;
  EXPECT_NE(r.message.find("waypoint " + std::to_string(first) + ":"), std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("tool - wall"), std::string::npos) << r.message;
  std::printf("wall seam, free-z 0: %s\n", r.message.c_str());
}

// --- A fillet weld round the foot of a tube (../shared) -------------------------------------
//
// plate_round_tube_fillet_weld.stl (metres; thillRobot/seam_detection, GPL-3.0, used as a test
// input only): a 250 x 500 x 25 mm plate, a tube 50 mm across and 150 mm tall standing on it,
// and a 1.5 mm weld bead round the tube's foot. Placed with the tube's axis 450 mm in front of
// the UR5 (Base -y), the plate on the robot's mounting plane. The torch (cone 20 -> 6 mm over
// 160 mm, TCP 180 mm from the flange) goes once round the foot, its axis in the plane of the
// tube's axis at 45 degrees to the tube wall and to the plate (the work angle of a fillet
// weld), the TCP 3 mm out from the corner along the bisector (on the bead), X along the seam.

TEST(CollisionScenarios, FilletWeldRoundTheTubeFootClearsPlateTubeAndLinks) {
  const std::filesystem::path file =
      std::filesystem::path(URCAM_SHARED_DATA_DIR) / "meshes" / "plate_round_tube_fillet_weld.stl";
  if (!std::filesystem::exists(file)) {
    GTEST_SKIP() << "shared test data absent: " << file.string()
                 << " (the ../shared/data folder beside the checkout)";
  }
  MeshLoadOptions lo;
  lo.units = LengthUnit::kMetre;
  MeshLoadResult loaded = load_stl(file, lo);
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  const auto part = std::make_shared<const TriangleMesh>(std::move(loaded.mesh));
  // The tube's axis and radius and the plate's top, from the vertices themselves: the tube's
  // top rim is every vertex above 170 mm, the plate's top face the highest vertex below 24 mm.
  Vector3 lo_rim = Vector3::Constant(1e9), hi_rim = Vector3::Constant(-1e9);
  double plate_top = -1e9;
  for (const Vector3& v : part->vertices()) {
    if (v.z() > 0.17) {
      lo_rim = lo_rim.cwiseMin(v);
      hi_rim = hi_rim.cwiseMax(v);
    } else if (v.z() < 0.0236) {
      plate_top = std::max(plate_top, v.z());
    }
  }
  const Vector3 axis_P(0.5 * (lo_rim.x() + hi_rim.x()), 0.5 * (lo_rim.y() + hi_rim.y()), 0.0);
  const double radius = 0.5 * (hi_rim.x() - lo_rim.x());
  ASSERT_NEAR(radius, 0.025, 1e-4);
  ASSERT_GT(plate_top, 0.02);
  Isometry3 X_BP = Isometry3::Identity();
  X_BP.translation() = Vector3(0.0, -0.45, 0.0) - axis_P;
  const Vector3 axis_B(0.0, -0.45, 0.0);

  // Targets: once round (2 mm steps), starting on the side facing the robot.
  constexpr double kOut = 0.003;  // TCP from the corner along the bisector
  const double r_tcp = radius + kOut / std::sqrt(2.0);
  const double z_tcp = plate_top + kOut / std::sqrt(2.0);
  const int n = static_cast<int>(std::ceil(2.0 * kPi * r_tcp / 0.002));
  std::vector<Isometry3> targets;
  for (int k = 0; k <= n; ++k) {
    const double phi = kPi / 2 + 2.0 * kPi * k / n;  // pi/2: the +y side, facing the robot
    const Vector3 radial(std::cos(phi), std::sin(phi), 0.0);
    const Vector3 tangent(-std::sin(phi), std::cos(phi), 0.0);
    Isometry3 X = Isometry3::Identity();
    const Vector3 z = (-radial - Vector3::UnitZ()).normalized();  // into the corner
    X.linear().col(0) = tangent;
    X.linear().col(1) = z.cross(tangent);
    X.linear().col(2) = z;
    X.translation() = axis_B + r_tcp * radial + Vector3(0, 0, z_tcp);
    targets.push_back(X);
  }

  CollisionSceneSpec spec;
  ShapeSpec torch;
  torch.kind = ShapeSpec::Kind::kCone;
  torch.radius = 0.020;
  torch.radius_top = 0.006;
  torch.length = 0.160;
  torch.X_FS.translation() = Vector3(0, 0, 0.080);
  torch.source = "torch";
  spec.tool.shapes = {torch};
  spec.tool.X_TC.translation() = Vector3(0, 0, 0.180);
  spec.part = part;
  spec.X_BP = X_BP;
  spec.margin = 0.005;
  const auto scene = CollisionScene::build(ur5(), spec);
  CollisionQuery query(scene);

  PathSolveOptions o;
  o.stage1.free_z_range = kPi;  // round nozzle
  o.stage1.free_z_samples = 8;
  o.stage1.speed = 0.008;  // welding speed
  o.stage1.X_FT = spec.tool.X_TC;
  o.stage1.clearance = &query;
  o.problem.clearance = &query;
  o.problem.clearance_activation = spec.margin + solvers::kClearanceLead;
  const PathSolveResult r = solvers::solve_path(ur5(), targets, o);
  ASSERT_EQ(r.status, PathSolveStatus::kSolved) << r.message;
  ASSERT_EQ(r.q.size(), targets.size());

  // Independent re-check: a fresh query at every output configuration, the closed-form work
  // angle of the reached tool axis, and every motion between waypoints.
  CollisionQuery check(scene);
  double min_tool = std::numeric_limits<double>::infinity();
  double min_link = std::numeric_limits<double>::infinity();
  std::string closest_link;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const CellClearance c = check.query(r.q[k]);
    ASSERT_TRUE(c.ok) << c.message;
    EXPECT_FALSE(c.collision) << "waypoint " << k;
    EXPECT_GE(c.min_margin, -1e-6) << "waypoint " << k << ": " << c.worst.body_a << " vs "
                                   << c.worst.body_b;
    std::vector<ClearanceWitness> w;
    ASSERT_TRUE(check.evaluate(r.q[k], 1.0, w));
    for (const ClearanceWitness& x : w) {
      if (x.body_b != "part" && x.body_a != "part") continue;
      const std::string& other = x.body_a == "part" ? x.body_b : x.body_a;
      if (other == "tool") {
        min_tool = std::min(min_tool, x.distance);
      } else if (x.distance < min_link) {
        min_link = x.distance;
        closest_link = other;
      }
    }
    const Isometry3 X = ur5().forward(r.q[k]) * o.stage1.X_FT;
    EXPECT_LT((X.translation() - targets[k].translation()).norm(), 1e-6) << k;
    // 45 degrees to the plate (the tool axis against the vertical) and to the tube wall.
    const Vector3 z = X.linear().col(2);
    EXPECT_NEAR(std::acos(std::clamp(-z.z(), -1.0, 1.0)), kPi / 4, 1e-6) << k;
  }
  EXPECT_GE(min_tool, spec.margin - 1e-6);
  EXPECT_GE(min_link, spec.margin - 1e-6) << closest_link;
  EXPECT_EQ(expect_segments_clear(check, r.q), static_cast<int>(targets.size()) - 1);
  std::printf("fillet weld, %zu waypoints round the tube: min torch-part %.4f m, min link-part "
              "%.4f m (%s); stage 1 %.2f s, stage 2 %.2f s, %d iterations\n",
              targets.size(), min_tool, min_link, closest_link.c_str(),
              r.statistics.stage1_seconds, r.statistics.stage2_seconds, r.statistics.iterations);
}

}  // namespace
}  // namespace urcam
