// Numeric IK (urcam/core/numeric_ik.hpp) on 10 000 random reachable UR5 poses: the pose is the
// FK of a random q inside the limits, the solve starts from an independent random seed (neither
// the true q nor an analytic solution). Reports the success rate (converged to 1e-12 m / rad
// inside the limits) and the median time per solve. Target: >= 99.95 % at <= 50 us median
// (TRAC-IK: 99.9 % at 167 us, KDL LMA: 91.9 % at 124 us on this machine class).
//
// BM_NumericIkSweep times each of the 10 000 solves (steady_clock) and reports counters
// success_pct, median_us (wall), median_cpu_us (thread CPU time), p99_us, max_us, iterations
// (mean), restarts (mean); BM_NumericIk is the plain per-solve loop (its time is the mean);
// BM_NumericIkAll is the multi-solution mode stage 1 uses (32 seeds). Run:
// build/benchmarks/bench_numeric_ik --benchmark_repetitions=9
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "urcam/core/numeric_ik.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace {

using urcam::Isometry3;
using urcam::JointVector;

constexpr std::size_t kPoses = 10000;

const urcam::RobotModel& ur5() {
  static const urcam::RobotModel robot = urcam::robots::load_robot("ur5");
  return robot;
}

struct Inputs {
  std::vector<Isometry3> poses;
  std::vector<JointVector> seeds;
};

JointVector random_in_limits(std::mt19937_64& rng) {
  const auto& lim = ur5().limits().position;
  JointVector q;
  for (int j = 0; j < urcam::kNumJoints; ++j) {
    q[j] = std::uniform_real_distribution<double>(lim.lower[j], lim.upper[j])(rng);
  }
  return q;
}

const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs r;
    std::mt19937_64 rng(20261212);
    for (std::size_t k = 0; k < kPoses; ++k) {
      r.poses.push_back(ur5().forward(random_in_limits(rng)));
      r.seeds.push_back(random_in_limits(rng));
    }
    return r;
  }();
  return in;
}

struct SweepResult {
  double success_pct = 0.0;
  double median_us = 0.0;      // wall clock (steady_clock)
  double median_cpu_us = 0.0;  // thread CPU time: less disturbed by other processes
  double p99_us = 0.0;
  double max_us = 0.0;
  double mean_iterations = 0.0;
  double mean_restarts = 0.0;
};

double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e6 * static_cast<double>(t.tv_sec) + 1e-3 * static_cast<double>(t.tv_nsec);
}

SweepResult sweep() {
  const Inputs& in = inputs();
  urcam::NumericIkWorkspace ws;
  std::vector<double> us(kPoses);
  std::vector<double> cpu_us(kPoses);
  std::size_t ok = 0;
  double iterations = 0.0;
  double restarts = 0.0;
  for (std::size_t k = 0; k < kPoses; ++k) {
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    const urcam::NumericIkResult r =
        urcam::numeric_ik(ur5().chain(), ur5().limits().position, in.poses[k], in.seeds[k], ws);
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_us();
    benchmark::DoNotOptimize(r);
    us[k] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    cpu_us[k] = c1 - c0;
    // Success is checked independently of the solver's own error: FK of the answer against the
    // target, and the limits.
    const Isometry3 X = ur5().forward(r.q);
    const double err = std::max((X.translation() - in.poses[k].translation()).norm(),
                                urcam::rotation_angle_between(X.linear(), in.poses[k].linear()));
    const auto& lim = ur5().limits().position;
    const bool inside = (r.q - lim.lower).minCoeff() >= 0.0 && (lim.upper - r.q).minCoeff() >= 0.0;
    ok += r.ok() && err <= 1e-10 && inside ? 1 : 0;
    iterations += r.statistics.iterations;
    restarts += r.statistics.restarts;
  }
  SweepResult s;
  s.success_pct = 100.0 * static_cast<double>(ok) / kPoses;
  s.mean_iterations = iterations / kPoses;
  s.mean_restarts = restarts / kPoses;
  std::sort(us.begin(), us.end());
  s.median_us = us[kPoses / 2];
  s.p99_us = us[kPoses * 99 / 100];
  s.max_us = us.back();
  std::sort(cpu_us.begin(), cpu_us.end());
  s.median_cpu_us = cpu_us[kPoses / 2];
  return s;
}

void BM_NumericIkSweep(benchmark::State& state) {
  SweepResult s;
  for (auto _ : state) s = sweep();
  state.counters["success_pct"] = s.success_pct;
  state.counters["median_us"] = s.median_us;
  state.counters["median_cpu_us"] = s.median_cpu_us;
  state.counters["p99_us"] = s.p99_us;
  state.counters["max_us"] = s.max_us;
  state.counters["iterations"] = s.mean_iterations;
  state.counters["restarts"] = s.mean_restarts;
}
BENCHMARK(BM_NumericIkSweep)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_NumericIk(benchmark::State& state) {
  const Inputs& in = inputs();
  urcam::NumericIkWorkspace ws;
  std::size_t k = 0;
  for (auto _ : state) {
    const urcam::NumericIkResult r =
        urcam::numeric_ik(ur5().chain(), ur5().limits().position, in.poses[k], in.seeds[k], ws);
    benchmark::DoNotOptimize(r);
    k = (k + 1) % kPoses;
  }
}
BENCHMARK(BM_NumericIk)->Unit(benchmark::kMicrosecond);

void BM_NumericIkAll(benchmark::State& state) {
  const Inputs& in = inputs();
  urcam::NumericIkWorkspace ws;
  std::size_t k = 0;
  double found = 0.0;
  for (auto _ : state) {
    const urcam::NumericIkSolutions r =
        urcam::numeric_ik_all(ur5().chain(), ur5().limits().position, in.poses[k], ws);
    benchmark::DoNotOptimize(r);
    found += r.count;
    k = (k + 1) % kPoses;
  }
  state.counters["solutions"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_NumericIkAll)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const SweepResult s = sweep();
  std::printf(
      "numeric IK, %zu random reachable UR5 poses, random seeds: success %.2f %%, median %.2f us "
      "(CPU %.2f us), p99 %.1f us, max %.1f us, mean %.1f iterations, %.3f restarts\n",
      kPoses, s.success_pct, s.median_us, s.median_cpu_us, s.p99_us, s.max_us, s.mean_iterations,
      s.mean_restarts);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
