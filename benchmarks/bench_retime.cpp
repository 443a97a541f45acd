// Retiming of the shared TOPP-RA anchor path (../shared/data/retime) at N = 100, 1000, 2400,
// 10000 grid intervals: the whole urcam::retime call (spline, passes, closed-form check, 1 kHz
// check, waypoint times). (The trajectory durations are printed by
// tests/retime_test.) Run:
// build/benchmarks/bench_retime --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "bench_anchor_path.hpp"
#include "urcam/core/retime.hpp"

namespace {

void BM_RetimeAnchor(benchmark::State& state) {
  const urcam::Trajectory path = urcam::bench::anchor_path();
  if (path.waypoints.empty()) {
    state.SkipWithError("shared retime data not found (../shared/data/retime)");
    return;
  }
  urcam::RetimeOptions o;
  o.max_velocity = urcam::JointVector::Constant(3.15);
  o.max_acceleration = urcam::JointVector::Constant(15.0);
  o.grid_intervals = static_cast<std::size_t>(state.range(0));
  double duration = 0.0;
  for (auto _ : state) {
    const urcam::RetimeResult r = urcam::retime(path, o);
    if (!r.ok()) {
      state.SkipWithError(r.message.c_str());
      return;
    }
    duration = r.stats.duration;
    benchmark::DoNotOptimize(duration);
  }
}
BENCHMARK(BM_RetimeAnchor)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(2400)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
