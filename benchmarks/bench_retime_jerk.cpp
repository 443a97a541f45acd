// Jerk-limited retiming (urcam::solvers retime_with_jerk) of the shared TOPP-RA anchor path
// (../shared/data/retime) at N = 100, 1000, 2400, 10000 grid intervals, vmax 3.15 rad/s, amax
// 15 rad/s^2, jmax 100 rad/s^3 (as tests/retime_jerk_test): the whole call (warm start, Ipopt,
// check and scaling). Counters: trajectory duration (s), Ipopt iterations, constraint rows.
// Run: build/benchmarks/bench_retime_jerk --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "bench_anchor_path.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/solvers/retime_jerk.hpp"

namespace {

void BM_RetimeJerkAnchor(benchmark::State& state) {
  const urcam::Trajectory path = urcam::bench::anchor_path();
  if (path.waypoints.empty()) {
    state.SkipWithError("shared retime data not found (../shared/data/retime)");
    return;
  }
  urcam::RetimeOptions o;
  o.max_velocity = urcam::JointVector::Constant(3.15);
  o.max_acceleration = urcam::JointVector::Constant(15.0);
  o.max_jerk = urcam::JointVector::Constant(100.0);
  o.grid_intervals = static_cast<std::size_t>(state.range(0));
  double duration = 0.0;
  int iterations = 0;
  int rows = 0;
  for (auto _ : state) {
    const urcam::solvers::JerkRetimeResult r = urcam::solvers::retime_with_jerk(path, o);
    if (!r.ok()) {
      state.SkipWithError(r.timing.message.c_str());
      return;
    }
    duration = r.timing.stats.duration;
    iterations = r.iterations;
    rows = r.constraint_rows;
    // (DoNotOptimize on the double read back garbage here, 6.95e-310, with this toolchain.)
    benchmark::ClobberMemory();
  }
  state.counters["duration_s"] = duration;
  state.counters["iterations"] = iterations;
  state.counters["rows"] = rows;
}
BENCHMARK(BM_RetimeJerkAnchor)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(2400)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
