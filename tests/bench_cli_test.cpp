// urcam bench library: regression rules against a baseline, JSON round trip, and the metrics of
// one real plan checked against the trajectory and the job's own numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "urcam/core/job_file.hpp"
#include "urcam/robots/robot_loader.hpp"
#include "urcam/solvers/bench.hpp"

namespace urcam {
namespace {

BenchRow planned_row() {
  BenchRow r;
  r.job = "drawing";
  r.solver = "ipopt";
  r.waypoints = 455;
  r.status = "planned";
  r.iterations = 10;
  r.max_pose_error_m = 3e-16;
  r.pose_error_bound_m = 1e-6;
  r.max_joint_step_rad = 0.04;
  r.joint_flips = 0;
  r.duration_s = 26.0;
  r.min_clearance_m = std::nan("");
  return r;
}

bool any_contains(const std::vector<std::string>& v, const std::string& what) {
  return std::any_of(v.begin(), v.end(),
                     [&](const std::string& s) { return s.find(what) != std::string::npos; });
}

TEST(BenchBaseline, IdenticalRowsHaveNoRegression) {
  const std::vector<BenchRow> rows = {planned_row()};
  EXPECT_TRUE(compare_bench_to_baseline(rows, rows).empty());
}

TEST(BenchBaseline, EachRuleFires) {
  const std::vector<BenchRow> base = {planned_row()};
  BenchRow c = planned_row();
  c.status = "infeasible";
  EXPECT_TRUE(any_contains(compare_bench_to_baseline({c}, base), "new failure"));

  c = planned_row();
  c.joint_flips = 1;
  EXPECT_TRUE(any_contains(compare_bench_to_baseline({c}, base), "joint flips 1"));

  c = planned_row();
  c.duration_s = 26.0 * 1.004;  // within 0.5 %
  EXPECT_TRUE(compare_bench_to_baseline({c}, base).empty());
  c.duration_s = 26.0 * 1.006;
  EXPECT_TRUE(any_contains(compare_bench_to_baseline({c}, base), "duration"));

  c = planned_row();
  c.max_pose_error_m = 5e-12;  // 10 x the floored baseline (1e-12) is 1e-11: fine
  EXPECT_TRUE(compare_bench_to_baseline({c}, base).empty());
  c.max_pose_error_m = 2e-11;
  EXPECT_TRUE(any_contains(compare_bench_to_baseline({c}, base), "x baseline"));
  c.max_pose_error_m = 2e-6;
  EXPECT_TRUE(any_contains(compare_bench_to_baseline({c}, base), "> bound"));

  c = planned_row();
  c.iterations = 15;  // exactly +50 %: allowed
  EXPECT_TRUE(compare_bench_to_baseline({c}, base).empty());
  c.iterations = 16;
  EXPECT_TRUE(any_contains(compare_bench_to_baseline({c}, base), "iterations 16"));

  EXPECT_TRUE(any_contains(compare_bench_to_baseline({}, base), "missing"));

  // A baseline failure that now plans is an improvement.
  BenchRow failed = planned_row();
  failed.status = "infeasible";
  EXPECT_TRUE(compare_bench_to_baseline({planned_row()}, {failed}).empty());
}

TEST(BenchBaseline, JsonRoundTripKeepsTheComparedFields) {
  BenchRow r = planned_row();
  r.min_clearance_m = 0.00988;
  const std::vector<BenchRow> back = parse_bench_rows_json(bench_rows_json({r}, false));
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].job, "drawing");
  EXPECT_EQ(back[0].waypoints, 455U);
  EXPECT_EQ(back[0].status, "planned");
  EXPECT_EQ(back[0].iterations, 10);
  EXPECT_DOUBLE_EQ(back[0].duration_s, 26.0);
  EXPECT_DOUBLE_EQ(back[0].max_pose_error_m, 3e-16);
  EXPECT_DOUBLE_EQ(back[0].min_clearance_m, 0.00988);
  EXPECT_TRUE(compare_bench_to_baseline(back, {r}).empty());
  EXPECT_THROW((void)parse_bench_rows_json("{\"rows\": 3}"), std::invalid_argument);
  EXPECT_THROW((void)parse_bench_rows_json("not json"), std::invalid_argument);
}

TEST(BenchCase, TumblerMetricsMatchTheJob) {
  const std::filesystem::path examples = std::filesystem::path(URCAM_SOURCE_DIR) / "examples";
  const std::vector<BenchCase> cases = standard_bench_cases(examples, {"tumbler"}, {60}, {"ipopt"});
  ASSERT_EQ(cases.size(), 1U);
  const auto robot = std::make_shared<const RobotModel>(robots::load_robot("ur5"));
  BenchOptions options;
  options.repeat = 1;
  const BenchRow r = run_bench_case(
      cases[0],
      [&](const JobConfig&) {
        return BenchEnvironment{robot, nullptr};
      },
      options);
  ASSERT_EQ(r.status, "planned") << r.message;
  // path.step = arc length / 59 gives 60 path waypoints, up to the path stage's rounding.
  EXPECT_NEAR(static_cast<double>(r.path_waypoints), 60.0, 3.0);
  EXPECT_NE(r.overrides.find("path.step="), std::string::npos);
  // The tumbler arc: 60 deg of a 40 mm radius circle, at 30 mm/s (examples/tumbler/job.yaml).
  const double arc = 40e-3 * M_PI / 3.0;
  EXPECT_NEAR(r.process_length_m, arc, 2e-3);
  EXPECT_NEAR(r.lower_bound_s, r.process_length_m / 0.03, 1e-12);
  EXPECT_GT(r.duration_s, r.lower_bound_s);
  EXPECT_NEAR(r.duration_ratio, r.duration_s / r.lower_bound_s, 1e-12);
  EXPECT_EQ(r.joint_flips, 0);
  EXPECT_GT(r.max_joint_step_rad, 0.0);
  EXPECT_LT(r.max_joint_step_rad, kBenchFlipStepRad);
  EXPECT_GE(r.iterations, 1);
  EXPECT_LE(r.max_pose_error_m, r.pose_error_bound_m);
  EXPECT_TRUE(std::isnan(r.min_clearance_m));  // no scene
  EXPECT_GT(r.total_s, 0.0);
  EXPECT_GE(r.total_s, r.joint_path_s);
  EXPECT_THROW((void)standard_bench_cases(examples, {"no_such_job"}, {10}, {"ipopt"}),
               std::invalid_argument);
  options.repeat = 0;
  EXPECT_THROW((void)run_bench_case(
                   cases[0],
                   [&](const JobConfig&) {
                     return BenchEnvironment{robot, nullptr};
                   },
                   options),
               std::invalid_argument);
}

}  // namespace
}  // namespace urcam
