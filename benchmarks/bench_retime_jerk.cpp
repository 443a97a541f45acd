// Jerk-limited retiming (urcam::solvers retime_with_jerk) of the shared TOPP-RA anchor path
// (../shared/data/retime) at N = 100, 1000, 2400, 10000 grid intervals, vmax 3.15 rad/s, amax
// 15 rad/s^2, jmax 100 rad/s^3 (as tests/retime_jerk_test): the whole call (warm start, Ipopt,
// check and scaling). Counters: trajectory duration (s), Ipopt iterations, constraint rows.
// Run: build/benchmarks/bench_retime_jerk --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "urcam/core/retime.hpp"
#include "urcam/solvers/retime_jerk.hpp"

namespace {

#ifndef URCAM_SHARED_DATA_DIR
#define URCAM_SHARED_DATA_DIR ""
#endif

/// The anchor path's waypoints (empty when the shared data is absent).
urcam::Trajectory anchor_path() {
  urcam::Trajectory t;
  std::ifstream in(std::filesystem::path(URCAM_SHARED_DATA_DIR) / "retime" /
                   "toppra_path_waypoints.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');  // s
    urcam::JointVector q;
    for (int j = 0; j < urcam::kNumJoints; ++j) {
      std::getline(ss, cell, ',');
      q[j] = std::stod(cell);
    }
    urcam::Waypoint w;
    w.move = urcam::MoveType::kMoveJ;
    w.q = q;
    t.waypoints.push_back(w);
  }
  return t;
}

void BM_RetimeJerkAnchor(benchmark::State& state) {
  const urcam::Trajectory path = anchor_path();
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
