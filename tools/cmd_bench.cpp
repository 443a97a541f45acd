#include "cmd_bench.hpp"

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_job.hpp"
#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/job_file.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/solvers/bench.hpp"
#include "urcam/solvers/collision.hpp"

namespace urcam::cli {
namespace {

namespace fs = std::filesystem;

/// Exit code of a regression found against --baseline (as `urcam check`'s findings).
constexpr int kExitRegression = 4;

struct BenchArgs {
  std::vector<std::size_t> waypoints;
  std::vector<std::string> jobs;
  std::vector<std::string> solvers;
  int repeat = 3;
  bool quick = false;
  std::string examples = "examples";
  std::string json, markdown, baseline, update_baseline;
};

std::string read_text(const std::string& file, const char* flag) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw UsageError(std::string(flag) + ": cannot read '" + file + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run_bench(const BenchArgs& a, std::ostream& out) {
  std::vector<std::size_t> waypoints = a.waypoints;
  std::vector<std::string> jobs = a.jobs;
  std::vector<std::string> solvers = a.solvers;
  int repeat = a.repeat;
  // --quick alone: the fixed regression cases (quick_bench_cases), one repeat.
  const bool fixed_quick = a.quick && waypoints.empty() && jobs.empty() && solvers.empty();
  if (a.quick) repeat = 1;
  if (waypoints.empty()) waypoints = {100, 455, 1000};
  if (jobs.empty()) jobs = {"drawing", "tumbler", "glue_bead", "fillet_weld"};
  if (solvers.empty()) solvers = {"ipopt"};
  if (repeat < 1) throw UsageError("--repeat: expected >= 1, got " + std::to_string(repeat));

  std::vector<BenchCase> cases;
  try {
    cases = fixed_quick ? quick_bench_cases(a.examples)
                        : standard_bench_cases(a.examples, jobs, waypoints, solvers);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--jobs: ") + e.what());
  }
  // Smallest first, so that the growth of the peak RSS is attributed to the larger runs.
  std::stable_sort(cases.begin(), cases.end(), [](const BenchCase& x, const BenchCase& y) {
    return x.waypoints < y.waypoints;
  });

  // One robot per model name: loading is not what is measured.
  std::vector<std::pair<std::string, std::shared_ptr<const RobotModel>>> robots;
  const BenchEnvironmentFactory factory = [&robots](const JobConfig& job) {
    BenchEnvironment env;
    const std::string key = job.robot.model + "|" + job.robot.base_link + "|" + job.robot.tip_link +
                            "|" + job.robot.package_root;
    for (const auto& [k, r] : robots) {
      if (k == key) env.robot = r;
    }
    if (!env.robot) {
      env.robot = std::make_shared<const RobotModel>(load_robot_from_flags(
          {job.robot.model, job.robot.base_link, job.robot.tip_link, job.robot.package_root}));
      robots.emplace_back(key, env.robot);
    }
    env.scene = job_scene(job, *env.robot);
    return env;
  };

  BenchOptions options;
  options.repeat = repeat;
  std::vector<BenchRow> rows;
  for (const BenchCase& c : cases) {
    try {
      rows.push_back(run_bench_case(c, factory, options));
    } catch (const JobFileError& e) {
      throw UsageError(e.what());
    }
    std::cerr << "urcam bench: " << c.job << " @ " << c.waypoints << " / " << c.solver << ": "
              << rows.back().status << " (" << format_fixed(rows.back().total_s, 2) << " s)\n";
  }

  out << bench_rows_markdown(rows);
  try {
    if (!a.json.empty()) write_file_atomically(a.json, bench_rows_json(rows, true));
    if (!a.markdown.empty()) write_file_atomically(a.markdown, bench_rows_markdown(rows));
    if (!a.update_baseline.empty()) {
      write_file_atomically(a.update_baseline, bench_rows_json(rows, false));
    }
  } catch (const std::exception& e) {
    throw UsageError(std::string("cannot write output: ") + e.what());
  }
  if (!a.baseline.empty()) {
    std::vector<BenchRow> base;
    try {
      base = parse_bench_rows_json(read_text(a.baseline, "--baseline"));
    } catch (const std::invalid_argument& e) {
      throw UsageError("--baseline " + a.baseline + ": " + e.what());
    }
    const std::vector<std::string> diffs = compare_bench_to_baseline(rows, base);
    if (!diffs.empty()) {
      std::cerr << "urcam bench: " << diffs.size() << " regression(s) against " << a.baseline
                << ":\n";
      for (const std::string& d : diffs) std::cerr << "  " << d << '\n';
      return kExitRegression;
    }
    out << "no regression against " << a.baseline << " (" << base.size() << " cases)\n";
  }
  return kExitOk;
}

}  // namespace

CommandRunner add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Run the example jobs through the whole pipeline and tabulate time and quality");
  cmd->add_option("--waypoints", args->waypoints, "Path waypoint counts (default 100,455,1000)")
      ->delimiter(',');
  cmd->add_option("--jobs", args->jobs,
                  "Example job names (default drawing,tumbler,glue_bead,fillet_weld)")
      ->delimiter(',');
  cmd->add_option("--solver", args->solvers, "planner.solver values (default ipopt)")
      ->delimiter(',');
  cmd->add_option("--repeat", args->repeat, "Runs per case; times are medians (default 3)");
  cmd->add_flag("--quick", args->quick,
                "CI size: 1 repeat; alone, the fixed regression cases (docs/benchmarks.md)");
  cmd->add_option("--examples", args->examples, "Folder of the example jobs (default examples)");
  cmd->add_option("--json", args->json, "Write the rows (with times) as JSON");
  cmd->add_option("--markdown", args->markdown, "Write the table as Markdown");
  cmd->add_option("--baseline", args->baseline,
                  "Compare against this baseline; exit 4 and list the regressions");
  cmd->add_option("--update-baseline", args->update_baseline,
                  "Write the rows (without times) as the new baseline");
  return [args](std::ostream& out) { return run_bench(*args, out); };
}

}  // namespace urcam::cli
