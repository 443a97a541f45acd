#include "cmd_collide.hpp"

#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_collision.hpp"
#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "cmd_check.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/solvers/collision.hpp"

namespace urcam::cli {
namespace {

using json = nlohmann::ordered_json;

struct CollideArgs {
  std::string input;
  RobotFlags robot;
  std::optional<std::string> tcp;
  CollisionFlags cell;
  bool no_segments = false;
  bool json_out = false;
};

json vec_json(const Vector3& v) { return json::array({v.x(), v.y(), v.z()}); }

const char* status_name(solvers::SegmentStatus s) {
  switch (s) {
    case solvers::SegmentStatus::kClear:
      return "clear";
    case solvers::SegmentStatus::kViolation:
      return "violation";
    case solvers::SegmentStatus::kUncertain:
      return "uncertain";
    case solvers::SegmentStatus::kError:
      return "error";
  }
  return "error";
}

std::string pair_name(const ClearanceWitness& w) {
  std::string s = w.body_a;
  s.append(" vs ").append(w.body_b);
  return s;
}

std::string describe_witness(const ClearanceWitness& w) {
  std::string m = pair_name(w);
  m.append(": distance ").append(format_fixed(w.distance, 6)).append(" m");
  if (w.distance < 0.0)
    m.append(" (penetration ").append(format_fixed(-w.distance, 6)).append(" m)");
  m.append(", required ").append(format_fixed(w.required, 6)).append(" m");
  return m;
}

int run_collide(const CollideArgs& args, std::ostream& out) {
  const RobotModel robot = load_robot_from_flags(args.robot);
  Isometry3 X_TC = Isometry3::Identity();
  if (args.tcp) X_TC = pose_from_vector(parse_pose("--tcp", *args.tcp));
  // Without cell flags the arm is still checked against itself.
  const auto scene = build_collision_scene(robot, args.cell, X_TC);

  Trajectory path;
  try {
    path = read_trajectory_csv(args.input);
  } catch (const CsvError& e) {
    throw UsageError(e.what());
  }
  if (path.waypoints.empty()) throw UsageError(args.input + ": expected waypoints, got none");
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    if (!path.waypoints[k].q) {
      throw UsageError(args.input + ": waypoint " + std::to_string(k + 1) +
                       " has no joints (columns 7-12); collide needs a joint path");
    }
  }

  solvers::CollisionQuery query(scene);
  std::vector<std::string> findings;
  json j;
  j["input"] = args.input;
  j["robot"] = robot.name();
  j["margin_m"] = scene->margin();
  json bodies = json::array();
  for (const solvers::BodyInfo& b : scene->bodies()) bodies.push_back(b.name);
  j["bodies"] = bodies;
  j["pairs_checked"] = scene->pairs().size();
  json waypoints = json::array();
  std::string table = "waypoint clearance_m margin_m pair\n";
  double worst = std::numeric_limits<double>::infinity();
  std::string worst_where;
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    const solvers::CellClearance c = query.query(*path.waypoints[k].q);
    if (!c.ok) throw std::runtime_error("waypoint " + std::to_string(k + 1) + ": " + c.message);
    const ClearanceWitness& w = c.worst;
    const bool any_pair = !w.body_a.empty();
    json row;
    row["index"] = k + 1;
    row["clearance_m"] = any_pair ? json(w.distance) : json(nullptr);
    row["margin_m"] = any_pair ? json(c.min_margin) : json(nullptr);
    row["pair"] = any_pair ? json::array({w.body_a, w.body_b}) : json(nullptr);
    row["p_a"] = vec_json(w.p_B_a);
    row["p_b"] = vec_json(w.p_B_b);
    row["collision"] = c.collision;
    row["penetration_m"] = c.penetration_depth;
    waypoints.push_back(row);
    table.append(std::to_string(k + 1)).append(" ");
    if (any_pair) {
      table.append(format_fixed(w.distance, 6)).append(" ").append(format_fixed(c.min_margin, 6));
      table.append(" ").append(pair_name(w)).append("\n");
      if (c.min_margin < worst) {
        worst = c.min_margin;
        worst_where = "waypoint " + std::to_string(k + 1) + ", " + pair_name(w);
      }
      if (c.min_margin < 0.0) {
        findings.push_back("waypoint " + std::to_string(k + 1) + ": " + describe_witness(w));
      }
    } else {
      table.append("- - -\n");
    }
  }
  j["waypoints"] = waypoints;

  json segments = json::array();
  if (!args.no_segments) {
    for (std::size_t k = 0; k + 1 < path.waypoints.size(); ++k) {
      const solvers::SegmentClearance s =
          query.check_segment(*path.waypoints[k].q, *path.waypoints[k + 1].q);
      if (s.status == solvers::SegmentStatus::kError) {
        throw std::runtime_error("segment " + std::to_string(k + 1) + "-" + std::to_string(k + 2) +
                                 ": " + s.message);
      }
      json row;
      row["from"] = k + 1;
      row["to"] = k + 2;
      row["status"] = status_name(s.status);
      row["min_margin_m"] = s.worst.body_a.empty() ? json(nullptr) : json(s.min_margin);
      row["s"] = s.s;
      row["pair"] =
          s.worst.body_a.empty() ? json(nullptr) : json::array({s.worst.body_a, s.worst.body_b});
      row["evaluations"] = s.evaluations;
      segments.push_back(row);
      if (s.status != solvers::SegmentStatus::kClear) {
        std::string m = "segment " + std::to_string(k + 1) + "-" + std::to_string(k + 2);
        m.append(" (s = ").append(format_fixed(s.s, 4)).append("): ");
        if (s.status == solvers::SegmentStatus::kViolation) {
          m.append(describe_witness(s.worst));
        } else {
          m.append("not certified clear: ").append(s.message);
        }
        findings.push_back(m);
      }
    }
  }
  j["segments"] = segments;
  j["findings"] = findings;
  j["ok"] = findings.empty();

  if (args.json_out) {
    out << j.dump(2) << '\n';
  } else {
    out << table;
    for (const std::string& f : findings) out << f << '\n';
    out << path.waypoints.size() << " waypoints";
    if (!args.no_segments) out << ", " << path.waypoints.size() - 1 << " segments";
    out << ", " << scene->pairs().size() << " pairs: ";
    if (worst_where.empty()) {
      out << "nothing to check";
    } else {
      out << "smallest margin " << format_fixed(worst, 6) << " m (" << worst_where << ")";
    }
    out << "; " << findings.size() << (findings.size() == 1 ? " finding" : " findings") << ".\n";
  }
  return findings.empty() ? kExitOk : kExitCheckFailed;
}

}  // namespace

CommandRunner add_collide_command(CLI::App& app) {
  auto args = std::make_shared<CollideArgs>();
  CLI::App* cmd = app.add_subcommand(
      "collide", "Clearance of a joint trajectory against the tool, part, table and obstacles");
  cmd->add_option("input", args->input, "Trajectory CSV with joints on every row")->required();
  add_robot_flags(*cmd, args->robot);
  cmd->add_option("--tcp", args->tcp, "TCP in the flange frame: x,y,z,rx,ry,rz (default 0)");
  add_collision_options(cmd, args->cell);
  cmd->add_flag("--no-segments", args->no_segments,
                "Check the waypoints only, not the motion between them");
  cmd->add_flag("--json", args->json_out, "Print a JSON report instead of the table");
  return [args](std::ostream& out) { return run_collide(*args, out); };
}

}  // namespace urcam::cli
