// Stage 1 + stage 2 of the joint-path solver (urcam::solvers solve_path) on a drawing in front
// of a UR5: a Lissajous figure on a vertical board 0.5 m away, pen (tool Z) into the board, at
// 0.05 m/s, with 0.1 mm position and 1 deg tilt tolerance. N = 100 and 1000 waypoints with Ipopt's
// exact Hessian, N = 100 with L-BFGS. Counters: iterations, stage times (s).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bench_drawing_path.hpp"
#include "urcam/solvers/path_problem.hpp"

namespace {

using urcam::bench::drawing_path;
using urcam::bench::kPi;
using urcam::bench::ur5;

// Arguments: N, Hessian (1 exact, 0 L-BFGS).
void BM_SolvePath(benchmark::State& state) {
  const auto X = drawing_path(static_cast<int>(state.range(0)));
  urcam::solvers::PathSolveOptions o;
  o.stage1.speed = 0.05;
  o.problem.position_tolerance = 1e-4;
  o.problem.tilt_tolerance = kPi / 180.0;
  o.hessian = state.range(1) != 0 ? urcam::solvers::HessianMode::kExact
                                  : urcam::solvers::HessianMode::kLimitedMemory;
  o.max_iterations = 3000;
  urcam::solvers::PathSolveStatistics s;
  for (auto _ : state) {
    const urcam::solvers::PathSolveResult r = urcam::solvers::solve_path(ur5(), X, o);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    s = r.statistics;
    benchmark::DoNotOptimize(r.q.data());
  }
  state.counters["iterations"] = s.iterations;
  state.counters["stage1_s"] = s.stage1_seconds;
  state.counters["stage2_s"] = s.stage2_seconds;
}
BENCHMARK(BM_SolvePath)
    ->Args({100, 1})
    ->Args({1000, 1})
    ->Args({100, 0})  // L-BFGS needs ~50x the iterations: N = 1000 would take minutes
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
