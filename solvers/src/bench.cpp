#include "urcam/solvers/bench.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "urcam/solvers/plan.hpp"

namespace urcam {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double max_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: KiB
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const Json* find_stage(const Json& report, const std::string& name) {
  if (!report.contains("stages")) return nullptr;
  for (const Json& s : report["stages"]) {
    if (s.value("stage", "") == name) return &s;
  }
  return nullptr;
}

double stage_seconds(const Json& report, const std::string& name) {
  const Json* s = find_stage(report, name);
  return s != nullptr ? s->value("seconds", 0.0) : 0.0;
}

double number_or(const Json& j, const char* key, double fallback) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

PlanResult plan_once(const JobConfig& job, const BenchEnvironment& env, bool timings) {
  PlanRequest request;
  request.job = &job;
  request.robot = env.robot.get();
  request.scene = env.scene;
  request.version = "urcam bench";
  PlanReportOptions report;
  report.timings = timings;
  return plan_job(request, report);
}

/// Surface length of a surface job from a cheap probe (no NLP, no retiming, no scene).
double surface_length(const BenchCase& c, const BenchEnvironment& env) {
  const std::vector<std::string> probe = {"planner.solver=none", "planner.retime=none"};
  const JobConfig job = load_job_file(c.file, probe);
  BenchEnvironment bare = env;
  bare.scene = nullptr;
  const PlanResult r = plan_once(job, bare, false);
  const Json report = Json::parse(r.report_json);
  const Json* path = find_stage(report, "path");
  if (path == nullptr || !path->contains("metrics")) return 0.0;
  return number_or((*path)["metrics"], "surface_length_m", 0.0);
}

std::string format_number(double v, int digits) {
  if (std::isnan(v)) return "–";
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

std::string case_name(const BenchRow& r) {
  std::string name = r.job;
  name.append("@").append(std::to_string(r.waypoints)).append("/").append(r.solver);
  return name;
}

}  // namespace

std::vector<BenchCase> standard_bench_cases(const fs::path& examples_dir,
                                            const std::vector<std::string>& jobs,
                                            const std::vector<std::size_t>& waypoints,
                                            const std::vector<std::string>& solvers) {
  std::vector<BenchCase> cases;
  for (const std::string& job : jobs) {
    const fs::path file = examples_dir / job / "job.yaml";
    if (!fs::is_regular_file(file)) {
      throw std::invalid_argument("expected a job name with " + (examples_dir / "NAME").string() +
                                  "/job.yaml, got '" + job + "'");
    }
    for (const std::size_t n : waypoints) {
      for (const std::string& solver : solvers) cases.push_back({job, file, n, solver});
    }
  }
  return cases;
}

std::vector<BenchCase> quick_bench_cases(const fs::path& examples_dir) {
  std::vector<BenchCase> cases;
  const std::vector<std::pair<std::string, std::size_t>> fixed = {
      {"drawing", 455}, {"tumbler", 100}, {"glue_bead", 100}, {"fillet_weld", 40}};
  for (const auto& [job, n] : fixed) {
    std::vector<BenchCase> one = standard_bench_cases(examples_dir, {job}, {n}, {"ipopt"});
    cases.insert(cases.end(), one.begin(), one.end());
  }
  return cases;
}

BenchRow run_bench_case(const BenchCase& c, const BenchEnvironmentFactory& environment,
                        const BenchOptions& options) {
  if (options.repeat < 1) {
    throw std::invalid_argument("expected repeat >= 1, got " + std::to_string(options.repeat));
  }
  if (!environment) throw std::invalid_argument("expected an environment factory, got none");
  BenchRow row;
  row.job = c.job;
  row.solver = c.solver;
  row.waypoints = c.waypoints;

  std::vector<std::string> overrides = {"planner.solver=" + c.solver};
  JobConfig job = load_job_file(c.file, overrides);
  BenchEnvironment env = environment(job);
  if (!env.robot) throw std::invalid_argument("expected a robot from the factory, got none");
  if (c.waypoints > 0) {
    if (job.path.source == "image") {
      overrides.push_back("path.max_waypoints=" + std::to_string(c.waypoints));
    } else if (job.path.source == "surface") {
      const double length = surface_length(c, env);
      if (length > 0.0 && c.waypoints > 1) {
        std::ostringstream s;
        s.imbue(std::locale::classic());
        s.precision(17);
        s << length / static_cast<double>(c.waypoints - 1);
        overrides.push_back("path.step=" + s.str());
      }
    }
    job = load_job_file(c.file, overrides);
  }
  for (const std::string& o : overrides) {
    if (!row.overrides.empty()) row.overrides.append(";");
    row.overrides.append(o);
  }

  std::vector<double> total, path, joint, collisions, retime, script, rss_delta, rss;
  PlanResult last;
  Json report;
  for (int i = 0; i < options.repeat; ++i) {
    const double rss_before = max_rss_mib();
    const auto t0 = std::chrono::steady_clock::now();
    last = plan_once(job, env, true);
    total.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    const double rss_after = max_rss_mib();
    rss_delta.push_back(rss_after - rss_before);
    rss.push_back(rss_after);
    report = Json::parse(last.report_json);
    path.push_back(stage_seconds(report, "path") + stage_seconds(report, "poses"));
    joint.push_back(stage_seconds(report, "joint path"));
    collisions.push_back(stage_seconds(report, "collisions"));
    retime.push_back(stage_seconds(report, "retime"));
    script.push_back(stage_seconds(report, "script") + stage_seconds(report, "check"));
  }
  row.total_s = median(total);
  row.path_s = median(path);
  row.joint_path_s = median(joint);
  row.collisions_s = median(collisions);
  row.retime_s = median(retime);
  row.script_s = median(script);
  row.peak_rss_delta_mib = median(rss_delta);
  row.peak_rss_mib = median(rss);

  row.status = to_string(last.status);
  row.message = last.message;
  if (const Json* s = find_stage(report, "path"); s != nullptr && s->contains("metrics")) {
    row.path_waypoints = static_cast<std::size_t>(number_or((*s)["metrics"], "waypoints", 0.0));
  }
  if (const Json* s = find_stage(report, "poses"); s != nullptr && s->contains("metrics")) {
    row.process_length_m = number_or((*s)["metrics"], "process_length_m", 0.0);
  }
  if (const Json* s = find_stage(report, "joint path"); s != nullptr && s->contains("metrics")) {
    const Json& m = (*s)["metrics"];
    row.iterations = static_cast<int>(number_or(m, "iterations", -1.0));
    row.max_pose_error_m = number_or(m, "max_position_error_m", kNaN);
  } else {
    row.max_pose_error_m = kNaN;
  }
  row.pose_error_bound_m = job.planner.position_tolerance + 1e-6;
  row.min_clearance_m = kNaN;
  if (const Json* s = find_stage(report, "collisions"); s != nullptr && s->contains("metrics")) {
    const Json& m = (*s)["metrics"];
    row.min_clearance_m =
        number_or(m, "min_clearance_minus_margin_m", kNaN) + number_or(m, "margin_m", 0.0);
  }

  row.trajectory_waypoints = last.trajectory.waypoints.size();
  if (row.trajectory_waypoints < 2) row.max_joint_step_rad = kNaN;
  const auto& wps = last.trajectory.waypoints;
  for (std::size_t i = 1; i < wps.size(); ++i) {
    if (!wps[i - 1].q || !wps[i].q) continue;
    const double step = (*wps[i].q - *wps[i - 1].q).cwiseAbs().maxCoeff();
    row.max_joint_step_rad = std::max(row.max_joint_step_rad, step);
    if (step > kBenchFlipStepRad) ++row.joint_flips;
  }
  if (last.ok()) {
    row.duration_s = last.duration;
    row.process_length_m = last.process_length;
  }
  row.lower_bound_s = job.process.speed > 0.0 ? row.process_length_m / job.process.speed : 0.0;
  row.duration_ratio =
      row.duration_s > 0.0 && row.lower_bound_s > 0.0 ? row.duration_s / row.lower_bound_s : 0.0;
  return row;
}

std::string bench_rows_json(const std::vector<BenchRow>& rows, bool timings) {
  Json out;
  out["format"] = "urcam-bench-1";
  out["flip_step_rad"] = kBenchFlipStepRad;
  Json list = Json::array();
  const auto num = [](double v) { return std::isnan(v) ? Json(nullptr) : Json(v); };
  for (const BenchRow& r : rows) {
    Json j;
    j["job"] = r.job;
    j["solver"] = r.solver;
    j["waypoints"] = r.waypoints;
    j["path_waypoints"] = r.path_waypoints;
    j["trajectory_waypoints"] = r.trajectory_waypoints;
    j["overrides"] = r.overrides;
    j["status"] = r.status;
    j["message"] = r.message;
    if (timings) {
      j["total_s"] = r.total_s;
      j["path_s"] = r.path_s;
      j["joint_path_s"] = r.joint_path_s;
      j["collisions_s"] = r.collisions_s;
      j["retime_s"] = r.retime_s;
      j["script_s"] = r.script_s;
      j["peak_rss_delta_mib"] = r.peak_rss_delta_mib;
      j["peak_rss_mib"] = r.peak_rss_mib;
    }
    j["iterations"] = r.iterations;
    j["max_pose_error_m"] = num(r.max_pose_error_m);
    j["pose_error_bound_m"] = r.pose_error_bound_m;
    j["max_joint_step_rad"] = num(r.max_joint_step_rad);
    j["joint_flips"] = r.joint_flips;
    j["duration_s"] = r.duration_s;
    j["process_length_m"] = r.process_length_m;
    j["lower_bound_s"] = r.lower_bound_s;
    j["duration_ratio"] = r.duration_ratio;
    j["min_clearance_m"] = num(r.min_clearance_m);
    list.push_back(std::move(j));
  }
  out["rows"] = std::move(list);
  return out.dump(2) + "\n";
}

std::vector<BenchRow> parse_bench_rows_json(const std::string& text) {
  Json in;
  try {
    in = Json::parse(text);
  } catch (const Json::exception& e) {
    throw std::invalid_argument(std::string("expected bench JSON, got a parse error: ") + e.what());
  }
  if (!in.is_object() || !in.contains("rows") || !in["rows"].is_array()) {
    throw std::invalid_argument("expected a JSON object with a \"rows\" array, got none");
  }
  const auto num = [](const Json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
  };
  std::vector<BenchRow> rows;
  for (const Json& j : in["rows"]) {
    if (!j.is_object() || !j.contains("job") || !j.contains("waypoints")) {
      throw std::invalid_argument("expected rows with \"job\" and \"waypoints\", got " + j.dump());
    }
    BenchRow r;
    r.job = j.value("job", "");
    r.solver = j.value("solver", "ipopt");
    r.waypoints = j.value("waypoints", std::size_t{0});
    r.path_waypoints = j.value("path_waypoints", std::size_t{0});
    r.trajectory_waypoints = j.value("trajectory_waypoints", std::size_t{0});
    r.overrides = j.value("overrides", "");
    r.status = j.value("status", "");
    r.message = j.value("message", "");
    r.iterations = j.value("iterations", -1);
    r.max_pose_error_m = num(j, "max_pose_error_m");
    r.pose_error_bound_m = num(j, "pose_error_bound_m");
    r.max_joint_step_rad = num(j, "max_joint_step_rad");
    r.joint_flips = j.value("joint_flips", 0);
    r.duration_s = num(j, "duration_s");
    r.process_length_m = num(j, "process_length_m");
    r.lower_bound_s = num(j, "lower_bound_s");
    r.duration_ratio = num(j, "duration_ratio");
    r.min_clearance_m = num(j, "min_clearance_m");
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string bench_rows_markdown(const std::vector<BenchRow>& rows) {
  std::string md =
      "| job | solver | waypoints (path / traj.) | status | total s | path s | joint path s | "
      "collisions s | retime s | script s | iter | peak RSS MiB (+delta) | max pose err m | "
      "max joint step rad | flips | duration s | ÷ lower bound | min clearance mm |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const BenchRow& r : rows) {
    std::ostringstream pose_err;
    pose_err.imbue(std::locale::classic());
    pose_err.precision(2);
    pose_err << std::scientific << r.max_pose_error_m;
    md.append("| ").append(r.job).append(" | ").append(r.solver).append(" | ");
    md.append(std::to_string(r.waypoints)).append(" (").append(std::to_string(r.path_waypoints));
    md.append(" / ").append(std::to_string(r.trajectory_waypoints)).append(") | ");
    md.append(r.status).append(" | ").append(format_number(r.total_s, 2)).append(" | ");
    md.append(format_number(r.path_s, 3)).append(" | ");
    md.append(format_number(r.joint_path_s, 2)).append(" | ");
    md.append(format_number(r.collisions_s, 2)).append(" | ");
    md.append(format_number(r.retime_s, 2)).append(" | ");
    md.append(format_number(r.script_s, 3)).append(" | ");
    md.append(r.iterations >= 0 ? std::to_string(r.iterations) : std::string("–")).append(" | ");
    md.append(format_number(r.peak_rss_mib, 0)).append(" (+");
    md.append(format_number(r.peak_rss_delta_mib, 0)).append(") | ");
    md.append(std::isnan(r.max_pose_error_m) ? std::string("–") : pose_err.str()).append(" | ");
    md.append(format_number(r.max_joint_step_rad, 3)).append(" | ");
    md.append(std::to_string(r.joint_flips)).append(" | ");
    md.append(format_number(r.duration_s, 2)).append(" | ");
    md.append(format_number(r.duration_ratio, 2)).append(" | ");
    md.append(format_number(r.min_clearance_m * 1000.0, 2)).append(" |\n");
  }
  return md;
}

std::vector<std::string> compare_bench_to_baseline(const std::vector<BenchRow>& current,
                                                   const std::vector<BenchRow>& baseline,
                                                   const BenchRegressionLimits& limits) {
  std::vector<std::string> diffs;
  const auto fmt = [](double v) {
    std::ostringstream s;
    s.imbue(std::locale::classic());
    s.precision(6);
    s << v;
    return s.str();
  };
  for (const BenchRow& b : baseline) {
    const auto it = std::find_if(current.begin(), current.end(), [&](const BenchRow& r) {
      return r.job == b.job && r.waypoints == b.waypoints && r.solver == b.solver;
    });
    const std::string name = case_name(b);
    if (it == current.end()) {
      diffs.push_back(name + ": missing from the current run");
      continue;
    }
    const BenchRow& c = *it;
    const bool was_ok = b.status == "planned";
    const bool is_ok = c.status == "planned";
    if (was_ok && !is_ok) {
      diffs.push_back(name + ": new failure: status " + c.status +
                      " (baseline planned): " + c.message);
      continue;
    }
    if (!was_ok && c.status != b.status) {
      // A failing case that now plans is an improvement, not a regression; a different failure
      // is worth a look.
      if (!is_ok) {
        diffs.push_back(name + ": status " + c.status + ", baseline " + b.status + ": " +
                        c.message);
      }
      continue;
    }
    if (c.joint_flips > b.joint_flips) {
      diffs.push_back(name + ": joint flips " + std::to_string(c.joint_flips) + " > baseline " +
                      std::to_string(b.joint_flips));
    }
    if (was_ok && c.duration_s > b.duration_s * (1.0 + limits.duration_growth)) {
      diffs.push_back(name + ": duration " + fmt(c.duration_s) + " s > baseline " +
                      fmt(b.duration_s) + " s + " + fmt(100.0 * limits.duration_growth) + " %");
    }
    if (!std::isnan(c.max_pose_error_m)) {
      if (!std::isnan(c.pose_error_bound_m) && c.max_pose_error_m > c.pose_error_bound_m) {
        diffs.push_back(name + ": max pose error " + fmt(c.max_pose_error_m) + " m > bound " +
                        fmt(c.pose_error_bound_m) + " m");
      }
      const double base = std::max(std::isnan(b.max_pose_error_m) ? 0.0 : b.max_pose_error_m,
                                   limits.pose_error_floor_m);
      if (c.max_pose_error_m > limits.pose_error_factor * base) {
        diffs.push_back(name + ": max pose error " + fmt(c.max_pose_error_m) + " m > " +
                        fmt(limits.pose_error_factor) + " x baseline " + fmt(base) + " m");
      }
    }
    if (b.iterations >= 0 && c.iterations >= 0 &&
        static_cast<double>(c.iterations) >
            static_cast<double>(b.iterations) * (1.0 + limits.iteration_growth)) {
      diffs.push_back(name + ": NLP iterations " + std::to_string(c.iterations) + " > baseline " +
                      std::to_string(b.iterations) + " + " + fmt(100.0 * limits.iteration_growth) +
                      " %");
    }
  }
  return diffs;
}

}  // namespace urcam
