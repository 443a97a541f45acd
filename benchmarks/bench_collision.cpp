// Collision queries (urcam::solvers collision): the whole UR5 cell (7 link meshes, a cylinder
// tool, a table and a part) per waypoint, the tool alone against the part, the solver hook with
// a 50 mm activation distance, and the segment check between consecutive waypoints, for each
// FCL bounding-volume type (0 OBBRSS, 1 RSS, 2 kIOS). Parts: a 100 000-triangle torus built in
// memory, and ../shared/data/meshes/plate_round_tube_fillet_weld.stl when present. The waypoints
// are a circle of downward TCP poses 5–25 mm above the part, solved by the analytic IK.
// Issue 7's targets: tool vs 100 000-triangle part ≤ 20 µs, whole arm + tool vs part ≤ 100 µs.
// Run:
//   build/benchmarks/bench_collision --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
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

namespace {

using namespace urcam;

constexpr double kPi = 3.14159265358979323846;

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

std::shared_ptr<const TriangleMesh> plate() {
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

struct Cell {
  std::shared_ptr<const solvers::CollisionScene> scene;
  std::vector<JointVector> waypoints;
};

/// Part top at z_top, centred at (cx, cy) in Base; the TCP (tool end, 120 mm) circles above it.
Cell make_cell(const RobotModel& robot, std::shared_ptr<const TriangleMesh> part, int bvh,
               bool with_table) {
  Cell c;
  solvers::CollisionSceneSpec spec;
  solvers::ShapeSpec tool;
  tool.kind = solvers::ShapeSpec::Kind::kCylinder;
  tool.radius = 0.015;
  tool.length = 0.12;
  tool.X_FS.translation() = Vector3(0, 0, 0.06);
  spec.tool.shapes = {tool};
  spec.tool.X_TC.translation() = Vector3(0, 0, 0.12);
  spec.bvh = static_cast<solvers::BvhKind>(bvh);
  const Vector3 centre(0.45, 0.15, 0.0);
  const Vector3 lo = part->bbox_min();
  const Vector3 hi = part->bbox_max();
  spec.part = part;
  spec.X_BP.translation() =
      centre - Vector3(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), hi.z());
  if (with_table) spec.table_z = -(hi.z() - lo.z()) - 0.001;
  c.scene = solvers::CollisionScene::build(robot, spec);
  const double radius = 0.4 * std::min(hi.x() - lo.x(), hi.y() - lo.y());
  for (int k = 0; k < 200; ++k) {
    const double a = 2.0 * kPi * k / 200;
    Isometry3 X_BC = Isometry3::Identity();
    X_BC.linear() = rotation_from_vector(Vector3(kPi, 0, 0));  // tool pointing down
    X_BC.translation() =
        centre + Vector3(radius * std::cos(a), radius * std::sin(a), 0.005 + 0.02 * (k % 2));
    const IkSolutions ik = ur5().inverse_tcp(X_BC, spec.tool.X_TC);
    if (!ik.ok() || ik.count == 0) continue;
    // Elbow up, shoulder in front: the solution with the highest elbow.
    int best = 0;
    double best_z = -1e9;
    for (int i = 0; i < ik.count; ++i) {
      ChainWorkspace ws;
      ur5().chain().forward(ik.q[i], ws);
      if (ws.X_BL[2].translation().z() > best_z) {
        best_z = ws.X_BL[2].translation().z();
        best = i;
      }
    }
    c.waypoints.push_back(ik.q[best]);
  }
  if (c.waypoints.empty()) throw std::runtime_error("no reachable waypoint");
  return c;
}

void report(benchmark::State& state, const Cell& cell, std::size_t triangles) {
  state.counters["part_triangles"] = static_cast<double>(triangles);
  state.counters["waypoints"] = static_cast<double>(cell.waypoints.size());
  state.SetItemsProcessed(state.iterations());
}

void BM_WholeCellQuery(benchmark::State& state) {
  static const auto part = torus(250, 200);  // 100 000 triangles
  const Cell cell = make_cell(ur5(), part, static_cast<int>(state.range(0)), true);
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double sink = 0.0;
  for (auto _ : state) {
    sink += q.query(cell.waypoints[i]).min_margin;
    i = (i + 1) % cell.waypoints.size();
  }
  benchmark::DoNotOptimize(sink);
  report(state, cell, part->triangles().size());
}

void BM_ToolVsPart(benchmark::State& state) {
  static const auto part = torus(250, 200);
  const Cell cell = make_cell(bare_ur5(), part, static_cast<int>(state.range(0)), false);
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double sink = 0.0;
  for (auto _ : state) {
    sink += q.query(cell.waypoints[i]).min_margin;
    i = (i + 1) % cell.waypoints.size();
  }
  benchmark::DoNotOptimize(sink);
  report(state, cell, part->triangles().size());
}

void BM_SolverHookActivation50mm(benchmark::State& state) {
  static const auto part = torus(250, 200);
  const Cell cell = make_cell(ur5(), part, static_cast<int>(state.range(0)), true);
  solvers::CollisionQuery q(cell.scene);
  std::vector<ClearanceWitness> out;
  out.reserve(64);
  std::size_t i = 0;
  for (auto _ : state) {
    out.clear();
    benchmark::DoNotOptimize(q.evaluate(cell.waypoints[i], 0.05, out));
    i = (i + 1) % cell.waypoints.size();
  }
  report(state, cell, part->triangles().size());
}

void BM_WholeCellQueryPlate(benchmark::State& state) {
  static const auto part = plate();
  if (!part) {
    state.SkipWithError("../shared/data/meshes/plate_round_tube_fillet_weld.stl is absent");
    return;
  }
  const Cell cell = make_cell(ur5(), part, static_cast<int>(state.range(0)), true);
  solvers::CollisionQuery q(cell.scene);
  std::size_t i = 0;
  double sink = 0.0;
  for (auto _ : state) {
    sink += q.query(cell.waypoints[i]).min_margin;
    i = (i + 1) % cell.waypoints.size();
  }
  benchmark::DoNotOptimize(sink);
  report(state, cell, part->triangles().size());
}

void BM_SegmentCheck(benchmark::State& state) {
  static const auto part = torus(250, 200);
  const Cell cell = make_cell(ur5(), part, static_cast<int>(state.range(0)), true);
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
  report(state, cell, part->triangles().size());
}

BENCHMARK(BM_WholeCellQuery)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ToolVsPart)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolverHookActivation50mm)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WholeCellQueryPlate)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SegmentCheck)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
