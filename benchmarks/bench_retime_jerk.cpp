// Jerk-limited retiming (urcam::solvers retime_with_jerk) of the shared TOPP-RA anchor path
// (../shared/data/retime) at N = 100, 1000, 2400, 10000 grid intervals, vmax 3.15 rad/s, amax
// 15 rad/s^2, jmax 100 rad/s^3 (as tests/retime_jerk_test): the whole call (warm start, Ipopt,
// check and scaling). BM_RetimeJerkAnchorControlPoints: N = 2400 with M = 20 (the default), 32,
// 64, 128 control points of the profile. Counters: trajectory duration (s), Ipopt iterations
// (all rounds), rows solved with, rounds, control points.
// Run: build/benchmarks/bench_retime_jerk --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <utility>

#include "bench_anchor_path.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/solvers/retime_jerk.hpp"

namespace {

void run_anchor(benchmark::State& state, std::size_t grid, int control_points) {
  const urcam::Trajectory path = urcam::bench::anchor_path();
  if (path.waypoints.empty()) {
    state.SkipWithError("shared retime data not found (../shared/data/retime)");
    return;
  }
  urcam::RetimeOptions o;
  o.max_velocity = urcam::JointVector::Constant(3.15);
  o.max_acceleration = urcam::JointVector::Constant(15.0);
  o.max_jerk = urcam::JointVector::Constant(100.0);
  o.grid_intervals = grid;
  urcam::solvers::JerkRetimeOptions jo;
  jo.control_points = control_points;
  urcam::solvers::JerkRetimeResult last;
  for (auto _ : state) {
    urcam::solvers::JerkRetimeResult r = urcam::solvers::retime_with_jerk(path, o, jo);
    if (!r.ok()) {
      state.SkipWithError(r.timing.message.c_str());
      return;
    }
    last = std::move(r);
    // (DoNotOptimize on the double read back garbage here, 6.95e-310, with this toolchain.)
    benchmark::ClobberMemory();
  }
  state.counters["duration_s"] = last.timing.stats.duration;
  state.counters["iterations"] = last.iterations;
  state.counters["rows"] = last.constraint_rows;
  state.counters["rounds"] = last.rounds;
  state.counters["M"] = last.control_points;
}

void BM_RetimeJerkAnchor(benchmark::State& state) {
  run_anchor(state, static_cast<std::size_t>(state.range(0)), 0);
}

void BM_RetimeJerkAnchorControlPoints(benchmark::State& state) {
  run_anchor(state, 2400, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_RetimeJerkAnchor)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(2400)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RetimeJerkAnchorControlPoints)
    ->Arg(20)
    ->Arg(32)
    ->Arg(64)
    ->Arg(128)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
