// Surface paths (urcam::core surface_path) and the closest-point index (urcam::solvers
// mesh_query). The targets: one geodesic between picks 100 mm apart on a
// 100 000-triangle part ≤ 20 ms; load + weld + normals + index for 1 000 000 triangles ≤ 1.5 s
// (bench_mesh measures the load part, BM_IndexBuild the index). Run:
// build/benchmarks/bench_surface --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/path_poses.hpp"
#include "urcam/core/surface_path.hpp"
#include "urcam/solvers/mesh_query.hpp"

namespace {

using urcam::Vector3;

/// A wavy plate 300 mm × 300 mm, z = 5 mm · sin(x / 20 mm) · cos(y / 25 mm), n × n squares.
urcam::TriangleMesh wavy_plate(int n) {
  std::vector<Vector3> v;
  std::vector<urcam::Triangle> t;
  const double size = 0.3;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double x = size * i / n, y = size * j / n;
      v.emplace_back(x, y, 0.005 * std::sin(x / 0.02) * std::cos(y / 0.025));
    }
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  urcam::MeshBuildOptions o;
  o.outside_direction = Vector3::UnitZ();
  return urcam::build_triangle_mesh(std::move(v), t, o).mesh;
}

struct Fixture {
  urcam::TriangleMesh mesh;
  urcam::SurfaceTopology topo;
  urcam::MeshClosestPointIndex index;
  std::vector<urcam::SurfacePoint> picks;
  explicit Fixture(int n) : mesh(wavy_plate(n)), topo(mesh), index(mesh) {
    // 100 mm apart in xy, diagonally across the grid.
    const auto s = urcam::snap_picks(index, {{0.1, 0.1, 0.0}, {0.1707107, 0.1707107, 0.0}}, 0.01);
    if (!s.ok()) throw std::runtime_error(s.message);
    picks = s.picks;
  }
};

const Fixture& plate_100k() {
  static const Fixture f(224);  // 2 · 224² = 100 352 triangles
  return f;
}

void BM_Geodesic100k(benchmark::State& state) {
  const Fixture& f = plate_100k();
  urcam::SurfacePathOptions o;
  double len = 0.0;
  for (auto _ : state) {
    const urcam::SurfacePath p = urcam::find_surface_path(f.topo, f.picks, o);
    len = p.length;
    if (!p.ok() || p.exact.size() < 3) throw std::runtime_error("geodesic failed: " + p.message);
    benchmark::DoNotOptimize(len);
  }
  state.counters["length_mm"] = len * 1e3;
  state.SetLabel(std::to_string(len * 1e3) + " mm");
  state.counters["triangles"] = static_cast<double>(f.mesh.triangles().size());
}
BENCHMARK(BM_Geodesic100k)->Unit(benchmark::kMillisecond);

void BM_Plane100k(benchmark::State& state) {
  const Fixture& f = plate_100k();
  urcam::SurfacePathOptions o;
  o.method = urcam::SurfaceMethod::kPlane;
  for (auto _ : state) {
    const urcam::SurfacePath p = urcam::find_surface_path(f.topo, f.picks, o);
    benchmark::DoNotOptimize(p.length);
  }
}
BENCHMARK(BM_Plane100k)->Unit(benchmark::kMillisecond);

void BM_ToolpathWithPoses100k(benchmark::State& state) {
  const Fixture& f = plate_100k();
  for (auto _ : state) {
    const urcam::SurfaceToolpath tp = urcam::plan_surface_toolpath(f.topo, f.picks);
    benchmark::DoNotOptimize(tp.trajectory.waypoints.size());
  }
}
BENCHMARK(BM_ToolpathWithPoses100k)->Unit(benchmark::kMillisecond);

void BM_ClosestPoint100k(benchmark::State& state) {
  const Fixture& f = plate_100k();
  double x = 0.0;
  for (auto _ : state) {
    x += 1e-6;
    const auto c = f.index.closest_point(Vector3(0.05 + x, 0.12, 0.03));
    benchmark::DoNotOptimize(c.distance);
  }
}
BENCHMARK(BM_ClosestPoint100k)->Unit(benchmark::kMicrosecond);

void BM_TopologyBuild1M(benchmark::State& state) {
  static const urcam::TriangleMesh mesh = wavy_plate(708);  // 1 002 528 triangles
  for (auto _ : state) {
    const urcam::SurfaceTopology topo(mesh);
    benchmark::DoNotOptimize(topo.vertex_angle(0));
  }
}
BENCHMARK(BM_TopologyBuild1M)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_IndexBuild1M(benchmark::State& state) {
  static const urcam::TriangleMesh mesh = wavy_plate(708);
  for (auto _ : state) {
    const urcam::MeshClosestPointIndex index(mesh);
    benchmark::DoNotOptimize(index.triangle_count());
  }
}
BENCHMARK(BM_IndexBuild1M)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
