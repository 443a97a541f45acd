// Stage 1 of the joint-path solver (urcam::core choose_branches) on a drawing in front of a UR5:
// a Lissajous figure on a vertical board 0.5 m away, pen (tool Z) into the board, at 0.05 m/s.
// N = 455, 2400, 10000 waypoints; free-Z 0 (oriented tool) and free-Z pi with 8 samples (pen).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "urcam/core/branch_choice.hpp"
#include "bench_drawing_path.hpp"

namespace {

using urcam::bench::drawing_path;
using urcam::bench::kPi;
using urcam::bench::ur5;

// Arguments: N, free-Z samples (0 = free-Z off).
void BM_ChooseBranches(benchmark::State& state) {
  const auto X = drawing_path(static_cast<int>(state.range(0)));
  urcam::BranchChoiceOptions o;
  o.speed = 0.05;
  if (state.range(1) > 0) {
    o.free_z_range = kPi;
    o.free_z_samples = static_cast<int>(state.range(1));
  }
  double candidates = 0.0;
  for (auto _ : state) {
    const urcam::BranchChoiceResult r = urcam::choose_branches(ur5(), X, o);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    candidates = static_cast<double>(r.candidate_counts.front());
    benchmark::DoNotOptimize(r.q.data());
  }
  state.counters["candidates"] = candidates;
}
BENCHMARK(BM_ChooseBranches)
    ->ArgsProduct({{455, 2400, 10000}, {0, 8}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
