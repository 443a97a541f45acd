#include "cmd_solve.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_collision.hpp"
#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "urcam/core/branch_choice.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/solvers/collision.hpp"
#include "urcam/solvers/coupled_timing.hpp"
#include "urcam/solvers/path_problem.hpp"
#include "urcam/solvers/solve.hpp"

namespace urcam::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

constexpr double kPi = 3.14159265358979323846;

struct SolveArgs {
  std::string input;
  std::string output;
  RobotFlags robot;
  std::optional<std::string> tcp;
  std::string free_z = "0";
  std::string free_z_samples = "8";
  std::string speed = "0.05";
  std::string slack = "1";
  std::optional<std::string> start;
  std::optional<std::string> report;
  std::string solver = "ipopt";
  std::string position_tol = "0";
  std::string tilt_tol = "0";
  int max_iter = 200;
  int threads = 2;  ///< --threads: clearance evaluation threads
  std::string hessian = "exact";
  std::optional<std::string> weight_step;         ///< --weight-step W or w1,..,w6
  std::optional<std::string> weight_accel;        ///< --weight-accel W or w1,..,w6
  std::optional<std::string> weight_singularity;  ///< --weight-singularity W or wrist,elbow,shoulder
  std::optional<std::string> weight_orientation;  ///< --weight-orientation W or tilt,rotation
  bool allow_partial = false;
  std::string retime = "none";  ///< none | two-stage | coupled
  CollisionFlags collision;     ///< --tool, --part, --margin, ...: a collision-aware solve
};

/// Diagnostics columns written into TRAJ.csv, one per WaypointMargins field.
const std::vector<std::string> kDiagnosticColumns = {
    "pos_err",       "tilt",         "z_rot",          "sin_q5",     "sin_q3",
    "shoulder_dist", "limit_margin", "manipulability", "speed_ratio"};

int parse_samples(const std::string& text) {
  int v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || v < 1 || v > 360) {
    std::string m = "--free-z-samples: expected an integer in [1, 360], got '";
    m.append(text).append("'");
    throw UsageError(m);
  }
  return v;
}

BranchChoiceOptions parse_stage1(const SolveArgs& args) {
  BranchChoiceOptions o;
  const double free_z = parse_scalar("--free-z", args.free_z, Quantity::kAngle);
  // 180deg converts to pi up to rounding; accept it as the full circle.
  if (!(free_z >= 0.0 && free_z <= kPi + 1e-12)) {
    std::string m = "--free-z: expected an angle in [0, 180deg], got '";
    m.append(args.free_z).append("'");
    throw UsageError(m);
  }
  o.free_z_range = std::min(free_z, kPi);
  o.free_z_samples = parse_samples(args.free_z_samples);
  o.speed = parse_speed("--speed", args.speed);
  if (!(o.speed > 0.0)) {
    std::string m = "--speed: expected a process speed > 0 m/s, got '";
    m.append(args.speed).append("'");
    throw UsageError(m);
  }
  o.speed_slack = parse_scalar("--slack", args.slack, Quantity::kNumber);
  if (!(o.speed_slack >= 1.0)) {
    std::string m = "--slack: expected a factor >= 1, got '";
    m.append(args.slack).append("'");
    throw UsageError(m);
  }
  if (args.tcp) o.X_FT = pose_from_vector(parse_pose("--tcp", *args.tcp));
  if (args.start) o.q_start = parse_joints("--start", *args.start);
  return o;
}

/// An objective-weight flag: one value for every component, or `count` comma-separated values;
/// each finite and >= 0.
std::vector<double> parse_weights(const char* flag, const std::string& text, std::size_t count) {
  std::vector<double> v;
  if (text.find(',') == std::string::npos) {
    v.assign(count, parse_scalar(flag, text, Quantity::kNumber));
  } else {
    const std::vector<Quantity> kinds(count, Quantity::kNumber);
    v = parse_list(flag, text, kinds);
  }
  for (const double w : v) {
    if (!(w >= 0.0) || !std::isfinite(w)) {
      std::string m = flag;
      m.append(": expected one weight or ").append(std::to_string(count));
      m.append(" comma-separated weights, each finite and >= 0, got '").append(text).append("'");
      throw UsageError(m);
    }
  }
  return v;
}

/// --weight-* flags into the NLP's objective weights (docs/solve.md, "Objective").
void parse_objective_weights(const SolveArgs& args, solvers::PathObjectiveWeights& w) {
  if (args.weight_step) {
    const std::vector<double> v = parse_weights("--weight-step", *args.weight_step, 6);
    w.first_difference = Eigen::Map<const JointVector>(v.data());
  }
  if (args.weight_accel) {
    const std::vector<double> v = parse_weights("--weight-accel", *args.weight_accel, 6);
    w.second_difference = Eigen::Map<const JointVector>(v.data());
  }
  if (args.weight_singularity) {
    const std::vector<double> v =
        parse_weights("--weight-singularity", *args.weight_singularity, 3);
    w.wrist = v[0];
    w.elbow = v[1];
    w.shoulder = v[2];
  }
  if (args.weight_orientation) {
    const std::vector<double> v =
        parse_weights("--weight-orientation", *args.weight_orientation, 2);
    w.tilt = v[0];
    w.rotation = v[1];
  }
}

solvers::PathSolveOptions parse_options(const SolveArgs& args) {
  solvers::PathSolveOptions o;
  o.stage1 = parse_stage1(args);
  if (args.solver == "none") {
    o.run_stage2 = false;
  } else if (args.solver == "ipopt" || args.solver == "nlopt-slsqp" ||
             args.solver == "nlopt-auglag") {
    o.solver = args.solver;
  } else {
    std::string m = "--solver: expected ipopt, nlopt-slsqp, nlopt-auglag or none, got '";
    m.append(args.solver).append("'");
    throw UsageError(m);
  }
  o.problem.position_tolerance =
      parse_scalar("--position-tol", args.position_tol, Quantity::kLength);
  if (!(o.problem.position_tolerance >= 0.0) || !std::isfinite(o.problem.position_tolerance)) {
    std::string m = "--position-tol: expected a length >= 0, got '";
    m.append(args.position_tol).append("'");
    throw UsageError(m);
  }
  o.problem.tilt_tolerance = parse_scalar("--tilt-tol", args.tilt_tol, Quantity::kAngle);
  if (!(o.problem.tilt_tolerance >= 0.0 && o.problem.tilt_tolerance < kPi / 2)) {
    std::string m = "--tilt-tol: expected an angle in [0, 90deg), got '";
    m.append(args.tilt_tol).append("'");
    throw UsageError(m);
  }
  if (args.max_iter < 1) {
    std::string m = "--max-iter: expected an integer >= 1, got '";
    m.append(std::to_string(args.max_iter)).append("'");
    throw UsageError(m);
  }
  o.max_iterations = args.max_iter;
  if (args.threads < 1 || args.threads > 64) {
    std::string m = "--threads: expected an integer in [1, 64], got '";
    m.append(std::to_string(args.threads)).append("'");
    throw UsageError(m);
  }
  o.problem.clearance_threads = args.threads;
  if (args.hessian == "exact") {
    o.hessian = solvers::HessianMode::kExact;
  } else if (args.hessian == "lbfgs") {
    o.hessian = solvers::HessianMode::kLimitedMemory;
  } else {
    std::string m = "--hessian: expected exact or lbfgs, got '";
    m.append(args.hessian).append("'");
    throw UsageError(m);
  }
  parse_objective_weights(args, o.problem.weights);
  o.allow_partial = args.allow_partial;
  if (args.retime != "none" && args.retime != "two-stage" && args.retime != "coupled") {
    std::string m = "--retime: expected none, two-stage or coupled, got '";
    m.append(args.retime).append("'");
    throw UsageError(m);
  }
  if (args.retime == "coupled" && (o.solver != "ipopt" || !o.run_stage2)) {
    throw UsageError(
        "--retime coupled: expected --solver ipopt (the coupled NLP is Ipopt's), got '" +
        args.solver + "'");
  }
  if (args.retime == "coupled" && args.allow_partial) {
    throw UsageError(
        "--retime coupled: expected no --allow-partial (the coupled NLP times the "
        "whole path), got both");
  }
  return o;
}

/// The value of diagnostics column `c` (kDiagnosticColumns order) of a waypoint.
double diagnostic(const solvers::WaypointMargins& m, std::size_t c) {
  const double v[] = {m.position_error, m.tilt,        m.z_rotation,     m.wrist,      m.elbow,
                      m.shoulder,       m.joint_limit, m.manipulability, m.speed_ratio};
  return v[c];
}

/// The retiming of `--retime`: the model's joint limits, the TCP at --speed, the same grid and
/// knots as `urcam plan`.
RetimeOptions timing_options(const RobotModel& model, const solvers::PathSolveOptions& o,
                             std::size_t waypoints) {
  RetimeOptions r;
  r.max_velocity = o.stage1.max_velocity.value_or(model.limits().velocity);
  r.max_acceleration = model.limits().acceleration;
  r.max_tcp_speed = o.stage1.speed;
  r.robot = &model;
  r.tcp = pose_to_vector(o.stage1.X_FT);
  r.knots = KnotSpacing::kChordLength;
  r.grid_intervals = std::max<std::size_t>(2400, 4 * waypoints);
  return r;
}

json retime_report(const RetimeResult& r) {
  return {{"status", to_string(r.status)},
          {"message", r.message},
          {"duration_s", r.stats.duration},
          {"max_velocity_ratio_1khz", r.stats.max_velocity_ratio_1khz},
          {"max_acceleration_ratio_1khz", r.stats.max_acceleration_ratio_1khz},
          {"max_tcp_speed_ratio_1khz", r.stats.max_tcp_speed_ratio_1khz},
          {"process_speed_shortfalls", r.speed_shortfalls.size()}};
}

json coupled_report(const solvers::CoupledTimingResult& c) {
  const solvers::CoupledTimingStatistics& s = c.statistics;
  json j = {{"status", solvers::to_string(c.status)},
            {"message", c.message},
            {"nlp_duration_s", c.nlp_duration},
            {"iterations", s.iterations},
            {"solver_status", s.solver_status},
            {"variables", s.variables},
            {"constraints", s.constraints},
            {"max_fd_velocity_ratio", s.max_velocity_ratio},
            {"max_fd_acceleration_ratio", s.max_acceleration_ratio},
            {"time_s",
             {{"warm_start", s.warm_start_seconds},
              {"nlp", s.nlp_seconds},
              {"retime", s.retime_seconds}}}};
  j["two_stage"] =
      c.two_stage_timing.stats.waypoints > 0 ? retime_report(c.two_stage_timing) : json(nullptr);
  j["output"] = c.timing.stats.waypoints > 0 ? retime_report(c.timing) : json(nullptr);
  return j;
}

json report_json(const SolveArgs& args, const solvers::PathSolveOptions& o,
                 const solvers::PathSolveResult& r, std::size_t waypoints) {
  json j;
  j["status"] = solvers::to_string(r.status);
  j["message"] = r.message;
  j["failed_index"] = r.failed_index ? json(*r.failed_index) : json(nullptr);
  j["partial"] = r.partial;
  j["input"] = args.input;
  j["waypoints"] = waypoints;
  j["written_waypoints"] = r.q.size();
  j["stage"] = o.run_stage2 ? "branch choice (stage 1) + whole-path NLP (stage 2)"
                            : "branch choice (stage 1) only (--solver none)";
  j["solver"] = o.run_stage2 ? json(o.solver) : json(nullptr);
  j["hessian"] = o.hessian == solvers::HessianMode::kLimitedMemory ? "lbfgs" : "exact";
  j["options"] = {{"free_z_range", o.stage1.free_z_range},
                  {"free_z_samples", o.stage1.free_z_samples},
                  {"speed", o.stage1.speed},
                  {"speed_slack", o.stage1.speed_slack},
                  {"min_step_time", o.stage1.min_step_time},
                  {"angular_speed", o.stage1.angular_speed},
                  {"position_tolerance", o.problem.position_tolerance},
                  {"tilt_tolerance", o.problem.tilt_tolerance},
                  {"max_iterations", o.max_iterations},
                  {"clearance_threads", o.problem.clearance_threads},
                  {"tolerance", o.tolerance},
                  {"constraint_tolerance", o.constraint_tolerance}};
  const solvers::PathObjectiveWeights& w = o.problem.weights;
  j["options"]["weights"] = {
      {"step", std::vector<double>(w.first_difference.data(), w.first_difference.data() + 6)},
      {"accel", std::vector<double>(w.second_difference.data(), w.second_difference.data() + 6)},
      {"wrist", w.wrist},
      {"elbow", w.elbow},
      {"shoulder", w.shoulder},
      {"tilt", w.tilt},
      {"rotation", w.rotation}};
  const solvers::PathSolveStatistics& s = r.statistics;
  j["time_s"] = {
      {"stage1", s.stage1_seconds}, {"stage2", s.stage2_seconds}, {"total", s.total_seconds}};
  j["iterations"] = s.iterations;
  j["nlp_rounds"] = s.nlp_rounds;
  j["step_rows"] = s.step_rows;
  j["solver_status"] = s.solver_status;
  j["solver_message"] = s.solver_message;
  j["objective"] = std::isfinite(s.objective) ? json(s.objective) : json(nullptr);
  j["constraint_violation"] =
      std::isfinite(s.constraint_violation) ? json(s.constraint_violation) : json(nullptr);
  j["problem"] = {{"variables", s.variables},
                  {"constraints", s.constraints},
                  {"jacobian_nonzeros", s.jacobian_nonzeros},
                  {"hessian_nonzeros", s.hessian_nonzeros}};
  j["relaxed_targets"] = s.relaxed_targets;
  j["stage1_cost"] = s.stage1_cost;
  j["candidate_counts"] = r.stage1_candidate_counts;
  j["free_z"] = r.stage1_free_z;
  json margins = json::object();
  for (std::size_t c = 0; c < kDiagnosticColumns.size(); ++c) {
    std::vector<double> v;
    v.reserve(r.margins.size());
    for (const solvers::WaypointMargins& m : r.margins) v.push_back(diagnostic(m, c));
    margins[kDiagnosticColumns[c]] = v;
  }
  j["margins"] = margins;
  return j;
}

void write_report(const SolveArgs& args, const json& j) {
  if (!args.report) return;
  try {
    write_file_atomically(*args.report, j.dump(2).append("\n"));
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("--report: ").append(e.what()));
  }
}

int run_solve(const SolveArgs& args, std::ostream& out) {
  if (args.output.empty()) throw UsageError("-o: expected an output file name, got ''");
  std::error_code ec;
  if (fs::equivalent(args.input, args.output, ec)) {
    std::string m = "-o: '";
    m.append(args.output).append("' is the input file; refusing to overwrite it");
    throw UsageError(m);
  }
  solvers::PathSolveOptions o = parse_options(args);
  const RobotModel model = load_robot_from_flags(args.robot);
  // With cell flags, stage 1 drops colliding candidates and the NLP keeps the margin.
  std::unique_ptr<solvers::CollisionQuery> query;
  if (collision_requested(args.collision)) {
    const auto scene = build_collision_scene(model, args.collision, o.stage1.X_FT);
    query = std::make_unique<solvers::CollisionQuery>(scene);
    o.stage1.clearance = query.get();
    o.problem.clearance = query.get();
    // Pairs enter the NLP's active set kClearanceLead before they reach their margin.
    o.problem.clearance_activation = scene->margin() + solvers::kClearanceLead;
  }

  Trajectory path;
  try {
    path = read_trajectory_csv(args.input);
  } catch (const CsvError& e) {
    throw UsageError(e.what());
  }
  std::vector<Isometry3> targets;
  targets.reserve(path.waypoints.size());
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    if (!path.waypoints[k].pose_BT) {
      std::string m = args.input;
      m.append(": waypoint ").append(std::to_string(k)).append(" (data row ");
      m.append(std::to_string(k + 1))
          .append(") has no pose (columns 1-6); solve needs a pose on every row");
      throw UsageError(m);
    }
    targets.push_back(path.waypoints[k].X_BT());
  }

  solvers::PathSolveResult r;
  std::optional<RetimeResult> timed;  // the t column with --retime two-stage | coupled
  json timing_report = nullptr;
  if (args.retime == "coupled") {
    solvers::CoupledTimingOptions co;
    co.retime = timing_options(model, o, targets.size());
    solvers::CoupledTimingResult c = solvers::solve_path_coupled(model, targets, o, co);
    timing_report = coupled_report(c);
    r = std::move(c.warm_start);
    if (c.ok()) {
      r.q = std::move(c.q);
      r.margins = std::move(c.margins);
      timed = std::move(c.timing);
    } else if (r.ok()) {
      r.status = c.status;
      r.message = c.message;
      r.failed_index = c.failed_index;
      r.q.clear();
    }
  } else {
    r = solvers::solve_path(model, targets, o);
    if (args.retime == "two-stage" && r.ok()) {
      timed = retime(solvers::joint_trajectory(r.q, targets),
                     timing_options(model, o, targets.size()));
      timing_report = retime_report(*timed);
      if (!timed->ok()) {
        r.status = solvers::PathSolveStatus::kSolverFailure;
        r.message = "retiming: " + timed->message;
        r.q.clear();
      }
    }
  }
  json report = report_json(args, o, r, targets.size());
  report["retime"] = {{"mode", args.retime}, {"result", timing_report}};
  write_report(args, report);
  std::string failure;
  if (!r.ok()) {
    failure = args.input;
    failure.append(": ").append(r.message);
    if (r.failed_index) {
      failure.append(" (waypoints count from 0; CSV data row ");
      failure.append(std::to_string(*r.failed_index + 1)).append(")");
    }
    if (r.status == solvers::PathSolveStatus::kInvalidPose) throw UsageError(failure);
    if (!r.partial || r.q.empty()) throw Unreachable(failure);
  }

  // Output rows: the input rows with joints and diagnostics; the pose columns keep the input
  // pose when the solved joints reach it (1e-9), else they hold the pose reached (free-Z turned
  // it, or a tolerance was used), so FK of every written row reproduces its pose.
  path.waypoints.resize(r.q.size());
  std::vector<std::size_t> column(kDiagnosticColumns.size());
  for (std::size_t c = 0; c < kDiagnosticColumns.size(); ++c) {
    const auto it =
        std::find(path.extra_columns.begin(), path.extra_columns.end(), kDiagnosticColumns[c]);
    column[c] = static_cast<std::size_t>(it - path.extra_columns.begin());
    if (it == path.extra_columns.end()) path.extra_columns.push_back(kDiagnosticColumns[c]);
  }
  int moved = 0;
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    Waypoint& w = path.waypoints[k];
    w.q = r.q[k];
    if (timed) w.t = timed->trajectory.waypoints[k].t;
    const Isometry3 X = model.forward(r.q[k]) * o.stage1.X_FT;
    if ((X.translation() - targets[k].translation()).norm() > 1e-9 ||
        rotation_angle_between(X.linear(), targets[k].linear()) > 1e-9) {
      w.pose_BT = pose_to_vector(X);
      ++moved;
    }
    w.extra.resize(path.extra_columns.size(), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t c = 0; c < kDiagnosticColumns.size(); ++c) {
      w.extra[column[c]] = diagnostic(r.margins[k], c);
    }
  }
  if (query) {
    // Clearance minus margin per waypoint (m), the closest pair of the whole cell.
    const auto it = std::find(path.extra_columns.begin(), path.extra_columns.end(), "clearance");
    const auto c = static_cast<std::size_t>(it - path.extra_columns.begin());
    if (it == path.extra_columns.end()) path.extra_columns.push_back("clearance");
    for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
      Waypoint& w = path.waypoints[k];
      w.extra.resize(path.extra_columns.size(), std::numeric_limits<double>::quiet_NaN());
      w.extra[c] = query->min_margin(*w.q, nullptr);
    }
  }
  try {
    write_file_atomically(args.output, format_trajectory_csv(path));
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("-o: ").append(e.what()));
  }
  const solvers::PathSolveStatistics& s = r.statistics;
  if (!failure.empty()) {
    std::string m = failure;
    m.append("; --allow-partial: wrote the feasible prefix, waypoints 0..");
    m.append(std::to_string(r.q.size() - 1)).append(" of ");
    m.append(std::to_string(targets.size())).append(", to ").append(args.output);
    throw Unreachable(m);
  }
  double worst_pos = 0.0;
  double worst_tilt = 0.0;
  double worst_ratio = 0.0;
  double min_wrist = 1.0;
  for (const solvers::WaypointMargins& m : r.margins) {
    worst_pos = std::max(worst_pos, m.position_error);
    worst_tilt = std::max(worst_tilt, m.tilt);
    worst_ratio = std::max(worst_ratio, m.speed_ratio);
    min_wrist = std::min(min_wrist, m.wrist);
  }
  out << "wrote " << args.output << ": " << path.waypoints.size() << " waypoints";
  if (o.run_stage2) {
    out << ", " << o.solver << " " << s.iterations << " iterations";
  } else {
    out << ", stage 1 only";
  }
  out << ", largest position error " << format_fixed(worst_pos * 1000.0, 6) << " mm, tilt "
      << format_fixed(worst_tilt * 180.0 / kPi, 4) << " deg, largest joint step "
      << format_fixed(100.0 * worst_ratio, 2) << " % of the speed limit at "
      << format_fixed(o.stage1.speed, 6) << " m/s, min |sin q5| " << format_fixed(min_wrist, 4);
  if (moved > 0) out << ", " << moved << " poses written as reached";
  if (timed) {
    out << ", " << args.retime << " timing " << format_fixed(timed->stats.duration, 3) << " s";
  }
  out << ", " << format_fixed(s.stage1_seconds, 3) << " + " << format_fixed(s.stage2_seconds, 3)
      << " s.\n";
  return kExitOk;
}

}  // namespace

CommandRunner add_solve_command(CLI::App& app) {
  auto args = std::make_shared<SolveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "solve", "Choose the joints of a CSV of TCP poses for the whole path at once");
  cmd->add_option("input", args->input, "Trajectory CSV (Table 2) with a TCP pose on every row")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "CSV to write (atomically): the same rows with the joint columns filled")
      ->required();
  add_robot_flags(*cmd, args->robot);
  add_collision_options(cmd, args->collision);
  cmd->add_option("--tcp", args->tcp, "TCP in the flange frame x,y,z,rx,ry,rz. Default: flange");
  cmd->add_option("--free-z", args->free_z,
                  "Allowed tool rotation about its own Z, +-ANGLE in [0, 180deg]: 0 (default) "
                  "for an oriented tool, 180deg for a round nozzle or pen. When used, the pose "
                  "columns of the output hold the rotated pose actually solved");
  cmd->add_option("--free-z-samples", args->free_z_samples,
                  "Samples of the free-Z range, 1..360. Default 8");
  cmd->add_option("--speed", args->speed,
                  "Process (TCP) speed that times each step, e.g. 50mm/s. Default 0.05 m/s");
  cmd->add_option("--slack", args->slack,
                  "Factor >= 1 on the joint step a speed limit allows. Default 1");
  cmd->add_option("--start", args->start,
                  "Joints q1,..,q6 the robot starts from: picks the branch and turns nearest it");
  cmd->add_option("--solver", args->solver,
                  "Stage 2 back-end: ipopt (default), nlopt-slsqp (small paths), nlopt-auglag, "
                  "or none (stage 1 only: exact IK joints, no smoothing)");
  cmd->add_option("--position-tol", args->position_tol,
                  "Allowed TCP position error, e.g. 0.1mm. Default 0 (exact)");
  cmd->add_option("--tilt-tol", args->tilt_tol,
                  "Allowed tool-axis tilt from the target Z, e.g. 1deg, < 90deg. Default 0");
  cmd->add_option("--max-iter", args->max_iter,
                  "Stage 2 iteration limit (NLopt: evaluations). Default 200");
  cmd->add_option("--threads", args->threads,
                  "Threads measuring the clearance rows (collision-aware solves), 1-64. "
                  "Default 2");
  cmd->add_option("--hessian", args->hessian,
                  "exact (default: analytic Hessian of the Lagrangian) or lbfgs");
  cmd->add_option("--weight-step", args->weight_step,
                  "Stage 2 weight of the squared joint step (q[k+1]-q[k])^2, 1/rad^2, >= 0: one "
                  "value or w1,..,w6 per joint. Default 1");
  cmd->add_option("--weight-accel", args->weight_accel,
                  "Stage 2 weight of the squared second difference (q[k-1]-2q[k]+q[k+1])^2 "
                  "(smoothness), 1/rad^2, >= 0: one value or w1,..,w6. Default 10");
  cmd->add_option("--weight-singularity", args->weight_singularity,
                  "Stage 2 weight of the singularity terms (dimensionless, >= 0; each term "
                  "equals its weight at the singularity): one value or wrist,elbow,shoulder. "
                  "Default 1e-4");
  cmd->add_option("--weight-orientation", args->weight_orientation,
                  "Stage 2 pull towards the target orientation, w (1 - cos angle) "
                  "(dimensionless, >= 0): one value or tilt,rotation. Default 1e-4");
  cmd->add_option("--retime", args->retime,
                  "Timing of the t column: none (default: joints only; time them with urcam "
                  "retime), two-stage (solve, then time-optimal retiming at --speed under the "
                  "model's joint speed and acceleration limits), or coupled (the step times are "
                  "variables of the same NLP, so --position-tol / --tilt-tol / --free-z can buy "
                  "speed; then the same retiming proves the limits). See docs/retime.md");
  cmd->add_flag("--allow-partial", args->allow_partial,
                "On failure write the feasible prefix (still exit 3, says so)");
  cmd->add_option("--report", args->report,
                  "JSON report: status, message, per-stage times, iterations, per-waypoint "
                  "margins, candidate counts and free-Z used");
  cmd->footer(
      "Stage 1 picks a consistent IK branch for the whole path (no flips, no wind-up past the "
      "joint limits, no step beyond the joint speed limits at --speed); stage 2, one nonlinear "
      "program over the whole path (Ipopt by default), smooths it, keeps away from singularities "
      "and uses --position-tol / --tilt-tol / --free-z. TRAJ.csv gets the joints and diagnostics "
      "columns. Exit 3 names the first failing waypoint and why. See docs/solve.md.");
  return [args](std::ostream& out) { return run_solve(*args, out); };
}

}  // namespace urcam::cli
