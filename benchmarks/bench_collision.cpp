// Collision queries (urcam::solvers collision), the three figures of issue 7 and the rest:
//
// (a) BM_ToolVsPart/TOOL/CLEARANCE_MM: the exact distance of the tool alone (TOOL 0: the 15 x
//     120 mm cylinder, 1: the fillet-weld torch cone:20mm,6mm,160mm, a 32-sided convex prism)
//     to a 100 000-triangle torus, per query (CollisionQuery::pair_distance, no cutoff), the tool
//     pointing down with its end CLEARANCE_MM above the torus (5, 50, 500 mm), 200 poses round
//     the ring. Target: <= 20 us.
// (b) BM_WholeCellQuery/BVH: the whole UR5 cell (7 links as the convex hulls of their meshes,
//     the cylinder tool, a table, the torus) per waypoint with `query` (minimum margin and its
//     pair: what stage 1 and the report ask), BVH 0 OBBRSS, 1 RSS, 2 kIOS; BM_SolverHook:
//     `evaluate` with activation margin 5 mm + 20 mm (stage 2 now asks margin + kClearanceLead)
//     at every NLP point. Waypoints: 200 downward poses 5-25 mm above the torus. Target: <= 100
//     us. *LinkMeshes: the same with the exact link meshes (LinkGeometry::kMesh).
// (c) BM_SolvePath/COLLISIONS: solve_path (stage 1 + Ipopt, exact Hessian) of a 2 400-waypoint
//     Lissajous drawing over a 100 000-triangle wavy plate, the cylinder tool pointing down with
//     its end 10-50 mm above the plate, 5 mm margin; COLLISIONS 0 off, 1 on (the whole UR5 cell,
//     stage 1 rejects colliding candidates, stage 2 keeps the margin; link meshes, the default),
//     2 on with the links as convex hulls, 3 as 1 on one thread (PathProblemOptions::
//     clearance_threads = 1; 1 and 2 use the default 2). Target: on <= 2 x off; the ratio is the
//     quotient of the two medians of Time (wall clock); CPU is the process's (all threads).
// Also: BM_WholeCellQueryPlate (../shared/data/meshes/plate_round_tube_fillet_weld.stl) and
// BM_SegmentCheck (conservative advancement between neighbouring waypoints).
//
// Run (all):
//   build/benchmarks/bench_collision --benchmark_repetitions=9
//   --benchmark_report_aggregates_only=true
// (c) alone takes a few seconds per run: --benchmark_filter=SolvePath --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/robots/robot_loader.hpp"
#include "urcam/solvers/collision.hpp"
#include "urcam/solvers/path_problem.hpp"

namespace {

using namespace urcam;

constexpr double kPi = 3.14159265358979323846;
constexpr double kMargin = 0.005;

/// Torus (R 150 mm, r 40 mm, axis z) with 2·nu·nv triangles, in m.
std::shared_ptr<const TriangleMesh> torus(int nu, int nv) {
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = 2.0 * kPi * i / nu;
      const double w = 2.0 * kPi * j / nv;
      v.emplace_back((0.15 + 0.04 * std::cos(w)) * std::cos(u),
                     (0.15 + 0.04 * std::cos(w)) * std::sin(u), 0.04 * std::sin(w));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return std::make_shared<const TriangleMesh>(build_triangle_mesh(std::move(v), t).mesh);
}

const std::shared_ptr<const TriangleMesh>& torus100k() {
  static const auto part = torus(250, 200);  // 100 000 triangles
  return part;
}

/// Height of the wavy plate's top surface above its base plane (m).
double plate_height(double x, double y) {
  return 0.004 * std::sin(2.0 * kPi * x / 0.1) * std::cos(2.0 * kPi * y / 0.13);
}

/// A 0.36 m x 0.36 m wavy plate 10 mm thick (open at the sides: the top surface and the bottom
/// face), centred at the origin, top surface z = plate_height(x, y): 2 · 224² = 100 352 top
/// triangles + 2 bottom ones.
std::shared_ptr<const TriangleMesh> wavy_plate() {
  const int n = 224;
  const double side = 0.36;
  std::vector<Vector3> v;
  std::vector<Triangle> t;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double x = side * (static_cast<double>(i) / n - 0.5);
      const double y = side * (static_cast<double>(j) / n - 0.5);
      v.emplace_back(x, y, plate_height(x, y));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  const auto b = static_cast<std::uint32_t>(v.size());
  for (double x : {-0.5 * side, 0.5 * side}) {
    for (double y : {-0.5 * side, 0.5 * side}) v.emplace_back(x, y, -0.01);
  }
  t.push_back({b, b + 3, b + 2});
  t.push_back({b, b + 1, b + 3});
  return std::make_shared<const TriangleMesh>(build_triangle_mesh(std::move(v), t).mesh);
}

std::shared_ptr<const TriangleMesh> fillet_plate() {
  const std::filesystem::path p =
      std::filesystem::path(URCAM_SHARED_DATA_DIR) / "meshes/plate_round_tube_fillet_weld.stl";
  if (!std::filesystem::exists(p)) return nullptr;
  MeshLoadResult r = load_stl(p);
  if (!r.ok()) throw std::runtime_error(r.message);
  return std::make_shared<const TriangleMesh>(std::move(r.mesh));
}

const RobotModel& ur5() {
  static const RobotModel m = robots::load_robot("ur5");
  return m;
}

/// The UR5 without collision geometry: the cell is then the tool against the part.
const RobotModel& bare_ur5() {
  static const RobotModel m = [] {
    RobotDescription d;
    d.name = "ur5-bare";
    d.chain = ur5().chain();
    d.limits = ur5().limits();
    return RobotModel(d);
  }();
  return m;
}

enum Tool : int { kCylinder = 0, kTorchCone = 1 };

/// The tool in the flange frame, TCP at its end (flange z = its length).
solvers::ToolSpec tool_spec(int tool) {
  solvers::ToolSpec t;
  solvers::ShapeSpec s;
  if (tool == kTorchCone) {
    s.kind = solvers::ShapeSpec::Kind::kCone;  // cone:20mm,6mm,160mm
    s.radius = 0.02;
    s.radius_top = 0.006;
    s.length = 0.16;
  } else {
    s.kind = solvers::ShapeSpec::Kind::kCylinder;  // cylinder:15mm,120mm
    s.radius = 0.015;
    s.length = 0.12;
  }
  s.X_FS.translation() = Vector3(0, 0, 0.5 * s.length);
  t.shapes = {s};
  t.X_TC.translation() = Vector3(0, 0, s.length);
  return t;
}

/// The IK solution with the highest elbow (elbow up, shoulder in front), or none.
bool elbow_up(const Isometry3& X_BC, const Isometry3& X_TC, JointVector& q) {
  const IkSolutions ik = ur5().inverse_tcp(X_BC, X_TC);
  if (!ik.ok() || ik.count == 0) return false;
  double best_z = -1e9;
  for (int i = 0; i < ik.count; ++i) {
    ChainWorkspace ws;
    ur5().chain().forward(ik.q[i], ws);
    if (ws.X_BL[2].translation().z() > best_z) {
      best_z = ws.X_BL[2].translation().z();
      q = ik.q[i];
    }
  }
  return true;
}

struct Cell {
  std::shared_ptr<const solvers::CollisionScene> scene;
  std::vector<JointVector> waypoints;
  int tool_part = -1;  // index of the pair tool vs part
};

/// The torus's top ring (radius 0.15 m, z = 0) round (0.45, 0.15) in Base; `waypoints` 200
/// downward TCP poses round the ring whose tool end is `clearance(k)` above the torus.
template <typename Clearance>
Cell torus_cell(const RobotModel& robot, int tool, int bvh, bool with_table, Clearance clearance,
                solvers::LinkGeometry links = solvers::LinkGeometry::kHull) {
  Cell c;
  const auto& part = torus100k();
  solvers::CollisionSceneSpec spec;
  spec.tool = tool_spec(tool);
  spec.bvh = static_cast<solvers::BvhKind>(bvh);
  spec.link_geometry = links;
  spec.margin = kMargin;
  const Vector3 centre(0.45, 0.15, 0.0);
  spec.part = part;
  spec.X_BP.translation() = centre - Vector3(0, 0, 0.04);  // top of the tube at z = 0
  if (with_table) spec.table_z = -0.081;
  c.scene = solvers::CollisionScene::build(robot, spec);
  for (int k = 0; k < 200; ++k) {
    const double a = 2.0 * kPi * k / 200;
    Isometry3 X_BC = Isometry3::Identity();
    X_BC.linear() = rotation_from_vector(Vector3(kPi, 0, 0));  // tool pointing down
    X_BC.translation() = centre + Vector3(0.15 * std::cos(a), 0.15 * std::sin(a), clearance(k));
    JointVector q;
    if (elbow_up(X_BC, spec.tool.X_TC, q)) c.waypoints.push_back(q);
  }
  if (c.waypoints.empty()) throw std::runtime_error("no reachable waypoint");
  const auto& bodies = c.scene->bodies();
  for (int p = 0; p < static_cast<int>(c.scene->pairs().size()); ++p) {
    const auto [a, b] = c.scene->pairs()[static_cast<std::size_t>(p)];
    if (bodies[static_cast<std::size_t>(a)].name == "tool" &&
        bodies[static_cast<std::size_t>(b)].name == "part")
      c.tool_part = p;
  }
  return c;
}

void report(benchmark::State& state, const Cell& cell) {
  state.counters["waypoints"] = static_cast<double>(cell.waypoints.size());
  state.SetItemsProcessed(state.iterations());
}

// (a) Arguments: tool (0 cylinder, 1 torch cone), clearance of the tool end (mm).
void BM_ToolVsPart(benchmark::State& state) {
  const int tool = static_cast<int>(state.range(0));
  const double h = 1e-3 * static_cast<double>(state.range(1));
  const Cell cell = torus_cell(bare_ur5(), tool, 0, false, [h](int) { return h; });
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const solvers::PairDistance d = q.pair_distance(cell.waypoints[i], cell.tool_part);
    if (!d.ok || !d.exact) {
      state.SkipWithError("tool vs part: no exact distance");
      break;
    }
    sum += d.witness.distance;
    i = (i + 1) % cell.waypoints.size();
  }
  state.counters["mean_distance_mm"] =
      benchmark::Counter(1e3 * sum, benchmark::Counter::kAvgIterations);
  state.SetLabel(tool == kTorchCone ? "cone:20mm,6mm,160mm" : "cylinder:15mm,120mm");
  report(state, cell);
}

double low_clearance(int k) { return 0.005 + 0.02 * (k % 2); }

// (b) Argument: BVH type (0 OBBRSS, 1 RSS, 2 kIOS). Links: their convex hulls (the default).
void whole_cell_query(benchmark::State& state, solvers::LinkGeometry links) {
  const Cell cell =
      torus_cell(ur5(), kCylinder, static_cast<int>(state.range(0)), true, low_clearance, links);
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double sink = 0.0;
  for (auto _ : state) {
    sink += q.query(cell.waypoints[i]).min_margin;
    i = (i + 1) % cell.waypoints.size();
  }
  benchmark::DoNotOptimize(sink);
  report(state, cell);
}
void BM_WholeCellQuery(benchmark::State& state) {
  whole_cell_query(state, solvers::LinkGeometry::kHull);
}
/// The same with the exact link meshes (LinkGeometry::kMesh).
void BM_WholeCellQueryLinkMeshes(benchmark::State& state) {
  whole_cell_query(state, solvers::LinkGeometry::kMesh);
}

// (b) The stage-2 query: every pair within margin + 20 mm, with gradients.
void solver_hook(benchmark::State& state, solvers::LinkGeometry links) {
  const Cell cell = torus_cell(ur5(), kCylinder, 0, true, low_clearance, links);
  solvers::CollisionQuery q(cell.scene);
  std::vector<ClearanceWitness> out;
  out.reserve(64);
  std::size_t i = 0;
  double witnesses = 0.0;
  for (auto _ : state) {
    out.clear();
    benchmark::DoNotOptimize(q.evaluate(cell.waypoints[i], kMargin + 0.02, out));
    witnesses += static_cast<double>(out.size());
    i = (i + 1) % cell.waypoints.size();
  }
  state.counters["witnesses"] = benchmark::Counter(witnesses, benchmark::Counter::kAvgIterations);
  report(state, cell);
}
void BM_SolverHook(benchmark::State& state) { solver_hook(state, solvers::LinkGeometry::kHull); }
void BM_SolverHookLinkMeshes(benchmark::State& state) {
  solver_hook(state, solvers::LinkGeometry::kMesh);
}

void BM_WholeCellQueryPlate(benchmark::State& state) {
  static const auto part = fillet_plate();
  if (!part) {
    state.SkipWithError("../shared/data/meshes/plate_round_tube_fillet_weld.stl is absent");
    return;
  }
  solvers::CollisionSceneSpec spec;
  spec.tool = tool_spec(kCylinder);
  spec.margin = kMargin;
  const Vector3 centre(0.45, 0.15, 0.0);
  const Vector3 lo = part->bbox_min();
  const Vector3 hi = part->bbox_max();
  spec.part = part;
  spec.X_BP.translation() =
      centre - Vector3(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), hi.z());
  spec.table_z = -(hi.z() - lo.z()) - 0.001;
  Cell cell;
  cell.scene = solvers::CollisionScene::build(ur5(), spec);
  const double radius = 0.4 * std::min(hi.x() - lo.x(), hi.y() - lo.y());
  for (int k = 0; k < 200; ++k) {
    const double a = 2.0 * kPi * k / 200;
    Isometry3 X_BC = Isometry3::Identity();
    X_BC.linear() = rotation_from_vector(Vector3(kPi, 0, 0));
    X_BC.translation() = centre + Vector3(radius * std::cos(a), radius * std::sin(a),
                                          low_clearance(k));
    JointVector qk;
    if (elbow_up(X_BC, spec.tool.X_TC, qk)) cell.waypoints.push_back(qk);
  }
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double sink = 0.0;
  for (auto _ : state) {
    sink += q.query(cell.waypoints[i]).min_margin;
    i = (i + 1) % cell.waypoints.size();
  }
  benchmark::DoNotOptimize(sink);
  report(state, cell);
}

void BM_SegmentCheck(benchmark::State& state) {
  const Cell cell = torus_cell(ur5(), kCylinder, 0, true, low_clearance);
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double evaluations = 0.0;
  for (auto _ : state) {
    const std::size_t j = (i + 1) % cell.waypoints.size();
    evaluations += q.check_segment(cell.waypoints[i], cell.waypoints[j]).evaluations;
    i = j;
  }
  state.counters["pair_evaluations"] =
      benchmark::Counter(evaluations, benchmark::Counter::kAvgIterations);
  report(state, cell);
}

// (c) The 2 400-waypoint drawing over the wavy plate centred at (0.45, 0) in Base.
constexpr int kSolveWaypoints = 2400;
const Vector3 kPlateCentre(0.45, 0.0, 0.0);

std::vector<Isometry3> drawing_over_plate() {
  std::vector<Isometry3> X;
  for (int k = 0; k < kSolveWaypoints; ++k) {
    const double t = 2.0 * kPi * k / kSolveWaypoints;
    const double x = 0.12 * std::sin(3.0 * t);
    const double y = 0.12 * std::sin(4.0 * t);
    // Tool end 10-50 mm above the surface under it.
    const double z = plate_height(x, y) + 0.03 + 0.02 * std::sin(5.0 * t);
    Isometry3 T = Isometry3::Identity();
    T.linear() = rotation_from_vector(Vector3(kPi, 0, 0));
    T.translation() = kPlateCentre + Vector3(x, y, z);
    X.push_back(T);
  }
  return X;
}

// Argument: collisions (0 off, 1 on with the link meshes (the default), 2 on with link hulls,
// 3 as 1 with the clearance rows on one thread instead of the default 2).
void BM_SolvePath(benchmark::State& state) {
  const bool collisions = state.range(0) != 0;
  static const auto part = wavy_plate();
  const solvers::ToolSpec tool = tool_spec(kCylinder);
  solvers::CollisionSceneSpec spec;
  spec.link_geometry =
      state.range(0) == 2 ? solvers::LinkGeometry::kHull : solvers::LinkGeometry::kMesh;
  spec.tool = tool;
  spec.part = part;
  spec.X_BP.translation() = kPlateCentre;
  spec.table_z = -0.0105;
  spec.margin = kMargin;
  const auto scene = solvers::CollisionScene::build(ur5(), spec);
  solvers::CollisionQuery query(scene);
  const std::vector<Isometry3> X = drawing_over_plate();
  solvers::PathSolveOptions o;
  o.stage1.speed = 0.05;
  o.stage1.X_FT = tool.X_TC;
  o.problem.position_tolerance = 1e-4;
  o.problem.tilt_tolerance = kPi / 180.0;
  o.max_iterations = 3000;
  if (collisions) {
    o.stage1.clearance = &query;
    o.problem.clearance = &query;
    o.problem.clearance_activation = kMargin + solvers::kClearanceLead;  // as plan, urcam solve
    if (state.range(0) == 3) o.problem.clearance_threads = 1;
  }
  state.SetLabel(!collisions           ? "collisions off"
                 : state.range(0) == 2 ? "collisions on, link hulls"
                 : state.range(0) == 3 ? "collisions on, link meshes, 1 thread"
                                       : "collisions on, link meshes");
  double stage1 = 0.0;
  double stage2 = 0.0;
  double iterations = 0.0;
  for (auto _ : state) {
    const solvers::PathSolveResult r = solvers::solve_path(ur5(), X, o);
    if (!r.ok()) {
      state.SkipWithError(r.message.c_str());
      break;
    }
    stage1 += r.statistics.stage1_seconds;
    stage2 += r.statistics.stage2_seconds;
    iterations += r.statistics.iterations;
    benchmark::DoNotOptimize(r.q.data());
  }
  using C = benchmark::Counter;
  state.counters["stage1_ms"] = C(1e3 * stage1, C::kAvgIterations);
  state.counters["stage2_ms"] = C(1e3 * stage2, C::kAvgIterations);
  state.counters["iterations"] = C(iterations, C::kAvgIterations);
}

BENCHMARK(BM_ToolVsPart)
    ->ArgsProduct({{kCylinder, kTorchCone}, {5, 50, 500}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WholeCellQuery)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WholeCellQueryLinkMeshes)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolverHook)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolverHookLinkMeshes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WholeCellQueryPlate)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SegmentCheck)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolvePath)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->MeasureProcessCPUTime()  // CPU: both threads of the clearance rows
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
