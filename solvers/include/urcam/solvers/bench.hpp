#pragma once
/// @file
/// Batch benchmarks of the whole pipeline (`urcam bench`, docs/benchmarks.md): the example job
/// files run through `plan_job` at several waypoint counts and solvers, one `BenchRow` of stage
/// times and solve-quality metrics per case, and the comparison of such rows against a stored
/// baseline (tests/regression/baseline.json).
///
/// The caller loads the robot and builds the collision scene (URDF and tool-spec parsing live
/// outside urcam::solvers) through `BenchEnvironmentFactory`. Never prints.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "urcam/core/job_file.hpp"
#include "urcam/core/robot_model.hpp"

namespace urcam {

namespace solvers {
class CollisionScene;
}  // namespace solvers

/// Threshold of a joint flip: a step of any joint larger than this between two consecutive
/// waypoints of the final trajectory (rad).
inline constexpr double kBenchFlipStepRad = 0.5;

/// One case: an example job file, the waypoint count it should approximate, the solver.
struct BenchCase {
  std::string job;               ///< short name ("drawing", "fillet_weld")
  std::filesystem::path file;    ///< the job file
  std::size_t waypoints = 0;     ///< requested path waypoints (0: the job file's own)
  std::string solver = "ipopt";  ///< planner.solver value
};

/// The robot and scene of a job, made by the caller.
struct BenchEnvironment {
  std::shared_ptr<const RobotModel> robot;
  std::shared_ptr<const solvers::CollisionScene> scene;  ///< null: no collision checks
};

/// Builds the environment of a loaded job; throws (any std::exception) on bad input.
using BenchEnvironmentFactory = std::function<BenchEnvironment(const JobConfig& job)>;

/// Options of `run_bench_case`.
struct BenchOptions {
  /// Runs per case (>= 1, default 3): times and memory are medians over them; the quality
  /// metrics are those of the last run (plan_job is deterministic).
  int repeat = 3;
};

/// Metrics of one case. Times in s, lengths in m, angles in rad. NaN: not available (stage not
/// run, no collision scene).
struct BenchRow {
  std::string job;
  std::string solver;
  std::size_t waypoints = 0;             ///< requested count
  std::size_t path_waypoints = 0;        ///< waypoints of the path stage (what was achieved)
  std::size_t trajectory_waypoints = 0;  ///< waypoints of the final trajectory (with approach)
  std::string overrides;                 ///< the --set overrides used, "k=v;k=v"
  std::string status;                    ///< to_string(PlanStatus)
  std::string message;                   ///< plan_job's message
  // Medians over the repeats.
  double total_s = 0.0;       ///< wall time of plan_job
  double path_s = 0.0;        ///< "path" + "poses" stages
  double joint_path_s = 0.0;  ///< "joint path" stage (branch choice + NLP)
  double collisions_s = 0.0;  ///< "collisions" stage (0 without a scene)
  double retime_s = 0.0;      ///< "retime" stage
  double script_s = 0.0;      ///< "script" + "check" stages
  /// Peak resident memory added by the run: getrusage(RUSAGE_SELF) ru_maxrss after the run
  /// minus before it (MiB). It is the growth of the process's high-water mark, so a run that
  /// needs less than an earlier one shows 0; run cases in increasing size (as `urcam bench`
  /// does) for meaningful figures.
  double peak_rss_delta_mib = 0.0;
  double peak_rss_mib = 0.0;  ///< ru_maxrss after the run (MiB)
  // Quality (deterministic).
  int iterations = -1;              ///< NLP iterations of the joint-path stage (-1: none)
  double max_pose_error_m = 0.0;    ///< joint path max_position_error_m
  double pose_error_bound_m = 0.0;  ///< planner.position_tolerance + 1e-6 m (numerical floor)
  double max_joint_step_rad = 0.0;  ///< max over consecutive waypoints and joints of |dq|; NaN when
                                    ///< no trajectory (not planned)
  int joint_flips = 0;              ///< consecutive waypoint pairs with any |dq| > 0.5 rad
  double duration_s = 0.0;          ///< trajectory duration (0 when not retimed / failed)
  double process_length_m = 0.0;
  double lower_bound_s = 0.0;    ///< process_length / process.speed
  double duration_ratio = 0.0;   ///< duration / lower bound (0 when either is 0)
  double min_clearance_m = 0.0;  ///< NaN without collisions: smallest distance over the path
};

/// The standard cases: for each job name (a folder of `examples_dir` with job.yaml), each
/// waypoint count and each solver. Throws std::invalid_argument naming an unknown job.
[[nodiscard]] std::vector<BenchCase> standard_bench_cases(const std::filesystem::path& examples_dir,
                                                          const std::vector<std::string>& jobs,
                                                          const std::vector<std::size_t>& waypoints,
                                                          const std::vector<std::string>& solvers);

/// The fixed cases of `--quick` and the regression baseline (tests/regression/baseline.json):
/// drawing at 455 waypoints (the paper's count), tumbler and glue_bead at 100, fillet_weld (with
/// collisions) at 40; about 20 s on a 2-core VM.
[[nodiscard]] std::vector<BenchCase> quick_bench_cases(const std::filesystem::path& examples_dir);

/// Runs one case `options.repeat` times. The drawing (image) job sets path.max_waypoints; a
/// surface job sets path.step = surface length / (waypoints - 1), the length from a probe run
/// without solver and retiming. Throws std::invalid_argument for repeat < 1; a bad job file or
/// environment throws JobFileError / the factory's exception.
[[nodiscard]] BenchRow run_bench_case(const BenchCase& bench_case,
                                      const BenchEnvironmentFactory& environment,
                                      const BenchOptions& options = {});

/// Rows as JSON (one object per row under "rows"; deterministic key order). `timings` false
/// leaves out times and memory (for the regression baseline, which is compared without them).
[[nodiscard]] std::string bench_rows_json(const std::vector<BenchRow>& rows, bool timings);
/// Rows as a Markdown table (the one in docs/benchmarks.md).
[[nodiscard]] std::string bench_rows_markdown(const std::vector<BenchRow>& rows);
/// Reads rows written by `bench_rows_json`. Throws std::invalid_argument "expected ..., got ...".
[[nodiscard]] std::vector<BenchRow> parse_bench_rows_json(const std::string& text);

/// Tolerances of `compare_bench_to_baseline` (defaults from issue 6).
struct BenchRegressionLimits {
  double duration_growth = 0.005;     ///< duration may grow by this fraction (0.5 %)
  double pose_error_factor = 10.0;    ///< pose error may reach this × the baseline ...
  double pose_error_floor_m = 1e-12;  ///< ... with the baseline taken at least this (round-off)
  double iteration_growth = 0.5;      ///< iterations may grow by this fraction (50 %)
};

/// Differences that are regressions, one sentence each naming the case ("drawing@455/ipopt:
/// ..."): a case missing or newly failing, more joint flips, duration longer than allowed, pose
/// error above its bound or the factor, iterations above the growth. Timing is not compared.
/// Empty: no regression.
[[nodiscard]] std::vector<std::string> compare_bench_to_baseline(
    const std::vector<BenchRow>& current, const std::vector<BenchRow>& baseline,
    const BenchRegressionLimits& limits = {});

}  // namespace urcam
