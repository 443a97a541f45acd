// Stage 1 + stage 2 of the joint-path solver (urcam::solvers solve_path) on the issue-5 sizes
// N = 100, 455, 1000, 1606, 2400, 5000, 10000 and the two standard paths of
// bench_drawing_path.hpp: a drawing on a vertical board in front of a UR5 (flange as TCP) and a
// helix round a cylinder (0.1 m pen), both at 0.05 m/s with 0.1 mm position and 1 deg tilt
// tolerance, free-Z 0, Ipopt with the exact Hessian (plus N = 100 with L-BFGS).
//
// Counters (means over the benchmark's iterations): stage1_ms, stage2_ms, iterations (Ipopt,
// summed over NLP rounds), rounds and step_rows (PathSolveStatistics::nlp_rounds / step_rows),
// peak_MiB (high-water RSS of the process while the case ran, reset before it: see
// reset_peak_rss) and delta_MiB (that peak minus the RSS when the case started).
//
//   build/benchmarks/bench_path_nlp --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bench_drawing_path.hpp"
#include "urcam/solvers/path_problem.hpp"

namespace {

using urcam::bench::kPi;

enum Path : int { kDrawing = 0, kHelix = 1 };

urcam::solvers::PathSolveOptions options(int path, bool exact) {
  urcam::solvers::PathSolveOptions o;
  o.stage1.speed = 0.05;
  if (path == kHelix) o.stage1.X_FT = urcam::bench::helix_tcp();
  o.problem.position_tolerance = 1e-4;
  o.problem.tilt_tolerance = kPi / 180.0;
  o.hessian =
      exact ? urcam::solvers::HessianMode::kExact : urcam::solvers::HessianMode::kLimitedMemory;
  o.max_iterations = 3000;
  return o;
}

// Arguments: path (0 drawing, 1 helix), N, Hessian (1 exact, 0 L-BFGS).
void BM_SolvePath(benchmark::State& state) {
  const int path = static_cast<int>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  const auto X = path == kHelix ? urcam::bench::helix_path(n) : urcam::bench::drawing_path(n);
  const urcam::solvers::PathSolveOptions o = options(path, state.range(2) != 0);
  state.SetLabel(path == kHelix ? "helix" : "drawing");
  urcam::bench::reset_peak_rss();
  const double rss0 = urcam::bench::current_rss_mib();
  double stage1 = 0.0;
  double stage2 = 0.0;
  double iterations = 0.0;
  double rounds = 0.0;
  double step_rows = 0.0;
  for (auto _ : state) {
    const urcam::solvers::PathSolveResult r = urcam::solvers::solve_path(urcam::bench::ur5(), X, o);
    if (!r.ok()) {
      state.SkipWithError(r.message.c_str());
      break;
    }
    stage1 += r.statistics.stage1_seconds;
    stage2 += r.statistics.stage2_seconds;
    iterations += r.statistics.iterations;
    rounds += r.statistics.nlp_rounds;
    step_rows += r.statistics.step_rows;
    benchmark::DoNotOptimize(r.q.data());
  }
  const double peak = urcam::bench::peak_rss_mib();
  using C = benchmark::Counter;
  state.counters["stage1_ms"] = C(1e3 * stage1, C::kAvgIterations);
  state.counters["stage2_ms"] = C(1e3 * stage2, C::kAvgIterations);
  state.counters["iterations"] = C(iterations, C::kAvgIterations);
  // NLP solves (more than 1 when left-out step rows had to be added) and step rows held.
  state.counters["rounds"] = C(rounds, C::kAvgIterations);
  state.counters["step_rows"] = C(step_rows, C::kAvgIterations);
  state.counters["peak_MiB"] = peak;
  state.counters["delta_MiB"] = peak - rss0;
}
BENCHMARK(BM_SolvePath)
    ->ArgsProduct({{kDrawing, kHelix}, {100, 455, 1000, 1606, 2400, 5000, 10000}, {1}})
    ->Args({kDrawing, 100, 0})  // L-BFGS needs ~50x the iterations: larger N take minutes
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
