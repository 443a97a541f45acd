#include "cmd_view.hpp"

#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/html_report.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory_csv.hpp"

namespace urcam::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct ViewArgs {
  std::string input;
  std::string output;
  RobotFlags robot;
  std::optional<std::string> tcp;
  std::optional<std::string> part;
  std::optional<std::string> part_pose;
  std::string units = "mm";
  std::string up = "z";
  std::optional<std::string> report;
  std::optional<std::string> title;
};

// The trajectory of a plan folder: trajectory.csv, else its only .csv.
fs::path find_trajectory(const fs::path& dir) {
  if (fs::is_regular_file(dir / "trajectory.csv")) return dir / "trajectory.csv";
  std::vector<fs::path> csvs;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".csv") csvs.push_back(e.path());
  }
  if (csvs.size() == 1) return csvs.front();
  std::string m = dir.string();
  m.append(": expected a plan folder with trajectory.csv (or a single .csv), found ");
  m.append(std::to_string(csvs.size())).append(" .csv files and no trajectory.csv");
  throw UsageError(m);
}

// Index of a report entry: "index" or "waypoint" (non-negative integer), or none.
std::optional<std::size_t> entry_index(const json& e) {
  for (const char* key : {"index", "waypoint", "failed_index"}) {
    if (e.contains(key) && e[key].is_number_integer() && e[key].get<long long>() >= 0) {
      return static_cast<std::size_t>(e[key].get<long long>());
    }
  }
  return std::nullopt;
}

std::string entry_reason(const json& e, const std::string& fallback) {
  for (const char* key : {"reason", "message", "what", "status"}) {
    if (e.contains(key) && e[key].is_string() && !e[key].get<std::string>().empty()) {
      return e[key].get<std::string>();
    }
  }
  return fallback;
}

// Problem waypoints from a solver / checker report: `failed_index` + `message` at the top level,
// and every object with an index in the arrays `failures` (urcam plan), `issues`, `infeasible`,
// `collisions`, `findings`, `waypoints` (the array's name is the fallback reason). Layout in
// docs/viewer.md.
std::vector<HtmlReportIssue> read_report_issues(const fs::path& file, std::size_t waypoints,
                                                std::string& robot) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw UsageError("--report: cannot read '" + file.string() + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  json j;
  try {
    j = json::parse(ss.str());
  } catch (const json::parse_error& e) {
    throw UsageError("--report: " + file.string() + ": not JSON: " + e.what());
  }
  std::vector<HtmlReportIssue> issues;
  auto add = [&](std::size_t k, const std::string& reason, const std::string& where) {
    if (k >= waypoints) {
      std::string m = "--report: ";
      m.append(file.string()).append(": ").append(where).append(" names waypoint ");
      m.append(std::to_string(k)).append(", expected an index below the trajectory's ");
      m.append(std::to_string(waypoints)).append(" waypoints (is it the report of this plan?)");
      throw UsageError(m);
    }
    issues.push_back({k, reason});
  };
  if (!j.is_object()) throw UsageError("--report: " + file.string() + ": expected a JSON object");
  if (j.contains("robot") && j["robot"].is_string()) robot = j["robot"].get<std::string>();
  if (j.contains("failed_index") && j["failed_index"].is_number_integer()) {
    const auto k = entry_index(j);
    if (k) add(*k, entry_reason(j, "failed"), "failed_index");
  }
  for (const char* list :
       {"failures", "issues", "infeasible", "collisions", "findings", "waypoints"}) {
    if (!j.contains(list) || !j[list].is_array()) continue;
    std::size_t i = 0;
    for (const json& e : j[list]) {
      if (e.is_object()) {
        const auto k = entry_index(e);
        if (k) add(*k, entry_reason(e, list), std::string(list) + "[" + std::to_string(i) + "]");
      }
      ++i;
    }
  }
  return issues;
}

int run_view(const ViewArgs& args, std::ostream& out) {
  fs::path input = args.input;
  fs::path trajectory_file;
  fs::path output;
  std::optional<fs::path> report_file;
  if (args.report) report_file = *args.report;
  if (fs::is_directory(input)) {
    trajectory_file = find_trajectory(input);
    if (!report_file && fs::is_regular_file(input / "report.json")) {
      report_file = input / "report.json";
    }
    output = args.output.empty() ? input / "report.html" : fs::path(args.output);
  } else {
    trajectory_file = input;
    output =
        args.output.empty() ? fs::path(input).replace_extension(".html") : fs::path(args.output);
  }
  std::error_code ec;
  for (const fs::path& in : {trajectory_file, report_file.value_or(fs::path())}) {
    if (!in.empty() && fs::equivalent(in, output, ec)) {
      throw UsageError("-o: '" + output.string() + "' is an input file; refusing to overwrite it");
    }
  }

  Trajectory trajectory;
  try {
    trajectory = read_trajectory_csv(trajectory_file);
  } catch (const CsvError& e) {
    throw UsageError(e.what());
  }

  HtmlReportOptions options;
  options.source = trajectory_file.filename().string();
  options.title = args.title ? *args.title : "urcam plan: " + options.source;
  if (args.tcp) options.X_FT = pose_from_vector(parse_pose("--tcp", *args.tcp));
  MeshLoadResult part;
  if (args.part) {
    MeshLoadOptions mo;
    mo.units = parse_length_unit("--units", args.units);
    mo.up = parse_up_axis("--up", args.up);
    part = load_stl(*args.part, mo);
    if (!part.ok()) throw UsageError("--part: " + part.message);
    options.part = &part.mesh;
    if (args.part_pose) options.X_BP = pose_from_vector(parse_pose("--part-pose", *args.part_pose));
  } else if (args.part_pose) {
    throw UsageError("--part-pose: expected --part PART.stl with it");
  }
  std::string report_robot;
  if (report_file) {
    options.issues = read_report_issues(*report_file, trajectory.waypoints.size(), report_robot);
  }

  // --robot may be left out when the plan's report names the robot (urcam plan writes it).
  RobotFlags robot = args.robot;
  if (robot.robot.empty()) robot.robot = report_robot;
  if (robot.robot.empty()) {
    throw UsageError("--robot: expected a robot (e.g. ur5 or a URDF); no report names one");
  }
  const RobotModel model = load_robot_from_flags(robot);
  const HtmlReport r = build_html_report(model, trajectory, options);
  switch (r.status) {
    case HtmlReportStatus::kOk:
      break;
    case HtmlReportStatus::kBadTrajectory:
      throw UsageError(trajectory_file.string() + ": " + r.message);
    case HtmlReportStatus::kBadRobotMesh:
    case HtmlReportStatus::kInvalidOptions:
      throw UsageError(r.message);
    case HtmlReportStatus::kAssetsMissing:
      throw std::runtime_error(r.message);
  }
  try {
    write_file_atomically(output, r.html);
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("-o: ").append(e.what()));
  }
  out << "wrote " << output.string() << ": " << r.stats.samples << " waypoints, ";
  if (r.stats.timed) {
    out << format_fixed(*trajectory.waypoints.back().t - *trajectory.waypoints.front().t, 3)
        << " s";
  } else {
    out << "untimed";
  }
  out << ", " << r.stats.issues << " marked waypoint" << (r.stats.issues == 1 ? "" : "s") << ", "
      << r.stats.mesh_triangles << " mesh triangles, "
      << format_fixed(static_cast<double>(r.stats.html_bytes) / 1e6, 2) << " MB\n";
  for (const std::string& note : r.notes) out << "note: " << note << '\n';
  if (r.stats.shapes_skipped > 0) {
    out << "note: " << r.stats.shapes_skipped
        << " collision shapes not drawn (mesh files other than STL)\n";
  }
  return kExitOk;
}

}  // namespace

CommandRunner add_view_command(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Write a self-contained HTML page that shows the robot following a trajectory");
  cmd->add_option("input", args->input,
                  "Plan folder (trajectory.csv [+ report.json]) or trajectory CSV with joints")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "Page to write. Default: OUTDIR/report.html, or TRAJ.html next to TRAJ.csv");
  add_robot_flags(*cmd, args->robot);
  cmd->get_option("--robot")->required(false)->description(
      "Built-in model or URDF path. Default: the robot named in the report (urcam plan)");
  cmd->add_option("--tcp", args->tcp, "TCP in the flange frame x,y,z,rx,ry,rz. Default: flange");
  cmd->add_option("--part", args->part, "Part to draw (STL)");
  cmd->add_option("--part-pose", args->part_pose,
                  "Pose of the part frame in Base x,y,z,rx,ry,rz. Default: identity");
  cmd->add_option("--units", args->units,
                  "Unit of the part file's numbers: mm (default), cm, m, in");
  cmd->add_option("--up", args->up, "The part file's up axis: z (default) or y");
  cmd->add_option("--report", args->report,
                  "Solver/checker report (JSON) whose failed or colliding waypoints are marked. "
                  "Default: OUTDIR/report.json when present");
  cmd->add_option("--title", args->title, "Page title. Default: 'urcam plan: FILE'");
  return [args](std::ostream& out) { return run_view(*args, out); };
}

}  // namespace urcam::cli
