#include "cmd_retime.hpp"

#include <charconv>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/solvers/retime_jerk.hpp"

namespace urcam::cli {
namespace {

namespace fs = std::filesystem;

struct RetimeArgs {
  std::string input;
  std::string output;
  std::optional<std::string> vmax;
  std::optional<std::string> amax;
  std::optional<std::string> jmax;
  std::string grid = "2400";
  RobotFlags robot;
  std::optional<std::string> speed;
  std::optional<std::string> tcp;
  std::optional<std::string> resample;
  std::string knots = "uniform";
};

/// One value for every joint, or six comma-separated values (rad/s or rad/s^2, no units).
JointVector parse_limits(const char* flag, const std::string& text) {
  const bool single = text.find(',') == std::string::npos;
  JointVector v;
  if (single) {
    v.setConstant(parse_scalar(flag, text, Quantity::kNumber));
  } else {
    const Quantity kinds[kNumJoints] = {Quantity::kNumber, Quantity::kNumber, Quantity::kNumber,
                                        Quantity::kNumber, Quantity::kNumber, Quantity::kNumber};
    const std::vector<double> values = parse_list(flag, text, kinds);
    for (int j = 0; j < kNumJoints; ++j) v[j] = values[static_cast<std::size_t>(j)];
  }
  for (int j = 0; j < kNumJoints; ++j) {
    if (!(v[j] > 0.0)) {
      std::string m = flag;
      m.append(": value ").append(std::to_string(single ? 1 : j + 1)).append(" is ");
      m.append(format_fixed(v[j], 6)).append(", expected > 0");
      throw UsageError(m);
    }
  }
  return v;
}

std::size_t parse_grid(const std::string& text) {
  unsigned long long v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || v < 1 || v > 10'000'000ULL) {
    throw UsageError("--grid: expected an integer in [1, 10000000], got '" + text + "'");
  }
  return static_cast<std::size_t>(v);
}

int run_retime(const RetimeArgs& args, std::ostream& out) {
  if (args.output.empty()) throw UsageError("-o: expected an output file name, got ''");
  RetimeOptions o;
  o.grid_intervals = parse_grid(args.grid);
  if (args.knots == "chord") {
    o.knots = KnotSpacing::kChordLength;
  } else if (args.knots != "uniform") {
    throw UsageError("--knots: expected uniform or chord, got '" + args.knots + "'");
  }
  if (args.resample) {
    o.sample_period = parse_scalar("--resample", *args.resample, Quantity::kNumber);
    if (!(o.sample_period > 0.0)) throw UsageError("--resample: expected a period > 0 s");
  }
  std::optional<RobotModel> model;
  const bool need_robot = !args.vmax || !args.amax || args.speed.has_value();
  if (need_robot || !args.robot.robot.empty()) {
    RobotFlags flags = args.robot;
    if (flags.robot.empty()) flags.robot = "ur5";
    model.emplace(load_robot_from_flags(flags));
  }
  o.max_velocity = args.vmax ? parse_limits("--vmax", *args.vmax) : model->limits().velocity;
  o.max_acceleration =
      args.amax ? parse_limits("--amax", *args.amax) : model->limits().acceleration;
  if (args.jmax) o.max_jerk = parse_limits("--jmax", *args.jmax);
  if (args.speed) {
    const double v = parse_speed("--speed", *args.speed);
    if (!(v > 0.0)) throw UsageError("--speed: expected a TCP speed > 0 m/s, got " + *args.speed);
    o.max_tcp_speed = v;
    o.robot = &*model;
    if (args.tcp) o.tcp = parse_pose("--tcp", *args.tcp);
  }

  Trajectory path;
  try {
    path = read_trajectory_csv(args.input);
  } catch (const CsvError& e) {
    throw UsageError(e.what());
  }
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    if (!path.waypoints[k].q) {
      throw UsageError(args.input + ": waypoint " + std::to_string(k + 1) +
                       " has no joints (columns 7-12); retime needs a joint path");
    }
  }
  // Jerk limits go through Ipopt (urcam::solvers), warm started from the reachability pass.
  solvers::JerkRetimeResult jr;
  if (o.max_jerk) jr = solvers::retime_with_jerk(path, o);
  const RetimeResult r = o.max_jerk ? std::move(jr.timing) : retime(path, o);
  if (r.status == RetimeStatus::kInvalidInput) throw UsageError(args.input + ": " + r.message);
  if (r.status == RetimeStatus::kInfeasible) throw Unreachable(args.input + ": " + r.message);

  const Trajectory& result = o.sample_period > 0.0 ? r.samples : r.trajectory;
  try {
    write_file_atomically(args.output, format_trajectory_csv(result));
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("-o: ") + e.what());
  }
  const RetimeStats& s = r.stats;
  out << "wrote " << args.output << ": " << result.waypoints.size() << " rows, duration "
      << format_fixed(s.duration, 6) << " s (grid " << s.grid_intervals << ", "
      << s.tightening_passes << " passes"
      << "); max joint speed " << format_fixed(100.0 * s.max_velocity_ratio_1khz, 4)
      << " %, acceleration " << format_fixed(100.0 * s.max_acceleration_ratio_1khz, 4)
      << " % of the limits at 1 kHz";
  if (o.max_jerk) {
    out << ", jerk " << format_fixed(100.0 * s.max_jerk_ratio_1khz, 4) << " % (Ipopt "
        << jr.iterations << " iterations, " << jr.control_points << " control points)";
  }
  if (o.max_tcp_speed) {
    out << ", TCP speed " << format_fixed(100.0 * s.max_tcp_speed_ratio_1khz, 4) << " %";
  }
  out << ".\n";
  if (o.max_tcp_speed) {
    if (r.speed_shortfalls.empty()) {
      out << "process speed " << format_fixed(1000.0 * *o.max_tcp_speed, 3)
          << " mm/s held on every process segment.\n";
    }
    for (const SpeedShortfall& f : r.speed_shortfalls) {
      out << "process speed not held: waypoints " << f.first_waypoint + 1 << "-"
          << f.last_waypoint + 1 << " (t " << format_fixed(f.start_time, 3) << "-"
          << format_fixed(f.end_time, 3) << " s), lowest TCP speed "
          << format_fixed(1000.0 * f.min_speed, 3) << " mm/s of "
          << format_fixed(1000.0 * *o.max_tcp_speed, 3) << " mm/s\n";
    }
  }
  return kExitOk;
}

}  // namespace

CommandRunner add_retime_command(CLI::App& app) {
  auto args = std::make_shared<RetimeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "retime", "Time a trajectory CSV's joint path within joint speed/acceleration limits");
  cmd->add_option("input", args->input, "Trajectory CSV with joints on every row")->required();
  cmd->add_option("-o,--output", args->output, "Timed CSV to write (atomically)")->required();
  cmd->add_option("--vmax", args->vmax,
                  "Joint speed limit rad/s: one value or v1,..,v6. Default: the robot's URDF");
  cmd->add_option("--amax", args->amax,
                  "Joint acceleration limit rad/s^2: one value or a1,..,a6. Default 15");
  cmd->add_option("--jmax", args->jmax,
                  "Joint jerk limit rad/s^3: one value or j1,..,j6 (solved with Ipopt)");
  cmd->add_option("--grid", args->grid, "Grid intervals N along the path. Default 2400");
  cmd->add_option("--robot", args->robot.robot,
                  "Built-in model or URDF for the default limits and --speed. Default ur5");
  cmd->add_option("--speed", args->speed,
                  "Process speed (e.g. 50mm/s): TCP speed <= it everywhere and equal "
                  "to it on process segments wherever the joint limits allow");
  cmd->add_option("--tcp", args->tcp, "TCP in the flange frame x,y,z,rx,ry,rz, for --speed");
  cmd->add_option("--resample", args->resample,
                  "Write servoj rows every PERIOD s (e.g. 0.002) instead of the input rows");
  cmd->add_option("--knots", args->knots,
                  "Spline knots: uniform (default, one step per waypoint) or chord (joint "
                  "distance)");
  cmd->footer("The limits hold on the whole output, not only at grid points. See docs/retime.md.");
  return [args](std::ostream& out) { return run_retime(*args, out); };
}

}  // namespace urcam::cli
