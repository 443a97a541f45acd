#include "cmd_plan.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_job.hpp"
#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/html_report.hpp"
#include "urcam/core/job_file.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/solvers/collision.hpp"
#include "urcam/solvers/plan.hpp"

#ifndef URCAM_VERSION
#define URCAM_VERSION "unknown"
#endif

namespace urcam::cli {
namespace {

namespace fs = std::filesystem;

struct PlanArgs {
  std::string job;
  std::string outdir;
  std::vector<std::string> set;
  std::optional<std::string> speed, solver, max_iter, tolerance, move, frame, blend;
  bool dump_config = false;
  bool quiet = false;
  bool json = false;
  bool timings = false;
  bool print_reference = false;
  bool html = false;
};

/// Progress on stderr: one rewritten line per stage with percent and an ETA from the stage's
/// own rate. Only when stderr is a terminal (logs and tests stay clean).
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO) == 1) {}
  ~ProgressLine() {
    if (enabled_ && shown_) std::cerr << "\r\033[K" << std::flush;
  }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  void update(std::string_view stage, double fraction) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (stage != stage_) {
      stage_ = std::string(stage);
      start_ = now;
    }
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    std::cerr << "\r\033[Kurcam plan: " << stage_ << ' ' << format_fixed(100.0 * fraction, 0)
              << " %";
    if (fraction > 0.05 && fraction < 1.0) {
      std::cerr << ", ETA " << format_fixed(elapsed * (1.0 - fraction) / fraction, 1) << " s";
    }
    std::cerr << std::flush;
    shown_ = true;
  }

 private:
  bool enabled_;
  bool shown_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

/// The common flags are spellings of --set.
std::vector<std::string> overrides(const PlanArgs& a) {
  std::vector<std::string> o = a.set;
  if (a.speed) o.push_back("process.speed=" + *a.speed);
  if (a.solver) o.push_back("planner.solver=" + *a.solver);
  if (a.max_iter) o.push_back("planner.max_iter=" + *a.max_iter);
  if (a.tolerance) o.push_back("planner.position_tolerance=" + *a.tolerance);
  if (a.move) o.push_back("output.move=" + *a.move);
  if (a.frame) o.push_back("output.frame=" + *a.frame);
  if (a.blend) o.push_back("output.blend=" + *a.blend);
  return o;
}

int fail(std::ostream& err, const std::string& message, int code) {
  err << "urcam plan: " << message << '\n';
  return code;
}

int run_plan(const PlanArgs& a, std::ostream& out) {
  if (a.print_reference) {
    out << job_file_reference_markdown();
    return kExitOk;
  }
  if (a.job.empty())
    return fail(std::cerr, "expected a job file (urcam plan JOB.yaml -o OUTDIR)", kPlanExitUsage);
  JobConfig job;
  try {
    job = load_job_file(a.job, overrides(a));
  } catch (const JobFileError& e) {
    return fail(std::cerr, e.what(), kPlanExitBadInput);
  }
  if (a.dump_config) {
    out << job.effective_yaml;
    return kExitOk;
  }
  if (a.outdir.empty()) return fail(std::cerr, "expected -o OUTDIR", kPlanExitUsage);

  // The output folder must be usable before hours of planning go into it.
  const fs::path outdir(a.outdir);
  std::error_code ec;
  fs::create_directories(outdir, ec);
  if (!fs::is_directory(outdir)) {
    return fail(std::cerr,
                "-o: cannot create the output folder '" + a.outdir + "'" +
                    (ec ? ": " + ec.message() : std::string()),
                kPlanExitBadInput);
  }
  if (access(outdir.c_str(), W_OK) != 0) {
    return fail(std::cerr, "-o: the output folder '" + a.outdir + "' is not writable",
                kPlanExitBadInput);
  }

  std::optional<RobotModel> loaded;
  try {
    loaded.emplace(load_robot_from_flags(
        {job.robot.model, job.robot.base_link, job.robot.tip_link, job.robot.package_root}));
  } catch (const std::exception& e) {
    // The loader phrases its messages for the --robot flag; here the key is robot.model.
    std::string why = e.what();
    if (why.starts_with("--robot: ")) why.erase(0, 9);
    return fail(std::cerr, job.where("robot.model") + "robot.model: " + why, kPlanExitBadInput);
  }

  std::shared_ptr<const solvers::CollisionScene> scene;
  try {
    scene = job_scene(job, *loaded);
  } catch (const UsageError& e) {
    return fail(std::cerr, e.what(), kPlanExitBadInput);
  }

  ProgressLine progress(!a.quiet && !a.json);
  PlanRequest request;
  request.job = &job;
  request.robot = &*loaded;
  request.version = std::string("urcam ") + URCAM_VERSION;
  request.scene = scene;
  request.progress = [&progress](std::string_view stage, double f) { progress.update(stage, f); };
  PlanReportOptions report;
  report.timings = a.timings;
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = plan_job(request, report);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The HTML page of the plan (urcam view's page, with the job's TCP, part and failures).
  std::string html;
  if (a.html && r.ok()) {
    HtmlReportOptions ho;
    ho.title = "urcam plan: " + fs::path(a.job).filename().string();
    ho.source = "trajectory.csv";
    ho.X_FT = pose_from_vector(job.tool.tcp);
    MeshLoadResult part;
    if (!job.part.mesh.empty()) {
      const MeshLoadOptions lo = mesh_load_options(job.part);
      part = load_stl(job.part.mesh, lo);
      if (part.ok()) {
        ho.part = &part.mesh;
        ho.X_BP = pose_from_vector(job.part.pose);
      }
    }
    const HtmlReport page = build_html_report(*loaded, r.trajectory, ho);
    if (!page.ok()) {
      return fail(std::cerr, "--html: " + page.message + " (nothing written to OUTDIR)",
                  kPlanExitInternal);
    }
    html = page.html;
  }

  // Everything is in memory: the files appear together at the end, each written atomically,
  // so an interrupted run leaves none (or the previous run's) behind.
  try {
    if (r.ok()) {
      write_file_atomically(outdir / "trajectory.csv", r.trajectory_csv);
      write_file_atomically(outdir / "program.script", r.program);
      for (const auto& [name, bytes] : r.previews) write_file_atomically(outdir / name, bytes);
      if (!html.empty()) write_file_atomically(outdir / "report.html", html);
    }
    write_file_atomically(outdir / "report.json", r.report_json);
  } catch (const std::exception& e) {
    return fail(std::cerr, std::string("-o: ") + e.what(), kPlanExitBadInput);
  }

  if (a.json) {
    nlohmann::ordered_json j;
    j["status"] = to_string(r.status);
    j["message"] = r.message;
    j["outdir"] = a.outdir;
    j["waypoints"] = r.waypoints;
    j["duration_s"] = r.duration;
    j["process_length_m"] = r.process_length;
    j["seconds"] = seconds;
    out << j.dump() << '\n';
  }
  switch (r.status) {
    case PlanStatus::kPlanned:
      if (!a.json && !a.quiet) {
        out << "planned " << a.job << " -> " << a.outdir << ": " << r.waypoints << " waypoints, "
            << format_fixed(r.process_length, 3) << " m with the process on";
        if (r.duration > 0.0) out << ", " << format_fixed(r.duration, 3) << " s of motion";
        out << " (" << format_fixed(seconds, 2) << " s to plan); program.script checked\n";
      }
      return kExitOk;
    case PlanStatus::kBadInput:
      return fail(std::cerr, r.message, kPlanExitBadInput);
    case PlanStatus::kInfeasible:
      return fail(std::cerr, r.message + " (details in " + (outdir / "report.json").string() + ")",
                  kPlanExitInfeasible);
    case PlanStatus::kInternal:
      break;
  }
  return fail(std::cerr, r.message, kPlanExitInternal);
}

}  // namespace

CommandRunner add_plan_command(CLI::App& app) {
  auto a = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand("plan", "Run the whole pipeline from one job file");
  cmd->add_option("job", a->job, "Job file (YAML), see docs/job-file.md");
  cmd->add_option("-o,--output", a->outdir,
                  "Output folder: trajectory.csv, program.script, report.json, previews");
  cmd->add_option("--set", a->set, "Override a key: --set process.speed=\"20 mm/s\" (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--speed", a->speed, "= --set process.speed=V");
  cmd->add_option("--solver", a->solver, "= --set planner.solver=S");
  cmd->add_option("--max-iter", a->max_iter, "= --set planner.max_iter=N");
  cmd->add_option("--tolerance", a->tolerance, "= --set planner.position_tolerance=L");
  cmd->add_option("--move", a->move, "= --set output.move=M");
  cmd->add_option("--frame", a->frame, "= --set output.frame=F");
  cmd->add_option("--blend", a->blend, "= --set output.blend=B");
  cmd->add_flag("--dump-config", a->dump_config,
                "Print the effective configuration (YAML, SI units) and stop");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_flag("--json", a->json, "Print a one-object JSON summary on stdout");
  cmd->add_flag("--timings", a->timings,
                "Put stage wall times into report.json (then it differs from run to run)");
  cmd->add_flag(
      "--html", a->html,
      "Also write OUTDIR/report.html: the offline 3D simulation of the plan (urcam view)");
  cmd->add_flag("--print-reference", a->print_reference,
                "Print the job-file key reference (Markdown) and stop");
  cmd->footer(
      "Exit codes: 0 planned, 1 usage, 2 bad input (file:line:column named), 3 infeasible "
      "(report.json says where and why), 4 internal error. Nothing is written to OUTDIR "
      "unless planning succeeded, except report.json.");
  return [a](std::ostream& out) { return run_plan(*a, out); };
}

}  // namespace urcam::cli
