#include "commands.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_parse.hpp"
#include "cli_robot.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/ur_kinematics.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace urcam::cli {
namespace {

using json = nlohmann::ordered_json;

template <typename Vec>
json to_json_array(const Vec& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

json matrix_to_json(const Isometry3& X) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) {
    json row = json::array();
    for (int c = 0; c < 4; ++c) row.push_back(X.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

/// X_FT from --tcp; the flange itself when the flag is absent (an empty value is an error).
Isometry3 parse_tcp(const std::optional<std::string>& text) {
  if (!text) return Isometry3::Identity();
  return pose_from_vector(parse_pose("--tcp", *text));
}

// ---------------------------------------------------------------------------------------- fk

struct FkArgs {
  RobotFlags robot;
  std::string joints;
  std::optional<std::string> tcp;
  bool json = false;
};

int run_fk(const FkArgs& args, std::ostream& out) {
  const JointVector q = parse_joints("--joints", args.joints);
  const Isometry3 X_FT = parse_tcp(args.tcp);
  const RobotModel model = load_robot_from_flags(args.robot);

  const Isometry3 X_BF = model.forward(q);
  const Isometry3 X_BT = X_BF * X_FT;
  if (!X_BT.matrix().allFinite()) throw std::runtime_error("forward kinematics is not finite");
  if (!args.json) {
    out << format_urscript_pose(X_BT) << '\n';
    return kExitOk;
  }
  json j;
  j["robot"] = model.name();
  j["source"] = model.source();
  j["base_link"] = model.base_link();
  j["tip_link"] = model.tip_link();
  j["joints"] = to_json_array(q);
  j["tcp"] = to_json_array(pose_to_vector(X_FT));
  j["flange"] = to_json_array(pose_to_vector(X_BF));
  j["pose"] = to_json_array(pose_to_vector(X_BT));
  j["pose_text"] = format_urscript_pose(X_BT);
  j["matrix"] = matrix_to_json(X_BT);
  out << j.dump(2) << '\n';
  return kExitOk;
}

// ---------------------------------------------------------------------------------------- ik

struct IkArgs {
  RobotFlags robot;
  std::string pose;
  std::optional<std::string> tcp;
  std::optional<std::string> near;
  bool all_turns = false;
  bool json = false;
};

/// One printed solution.
struct IkRow {
  JointVector q;
  std::uint8_t singularity = kIkRegular;
  int branch = 0;         ///< index of the analytic solution it came from
  double distance = 0.0;  ///< |q - near| (rad), 0 without --near
};

std::string singularity_comment(std::uint8_t flags) {
  std::string s;
  const auto add = [&](std::uint8_t bit, const char* name) {
    if ((flags & bit) == 0) return;
    s += s.empty() ? "# " : ", ";
    s += name;
    s += " singular";
  };
  add(kIkWrist, "wrist");
  add(kIkShoulder, "shoulder");
  add(kIkElbow, "elbow");
  return s;
}

int run_ik(const IkArgs& args, std::ostream& out) {
  const Isometry3 X_BT = pose_from_vector(parse_pose("--pose", args.pose));
  const Isometry3 X_FT = parse_tcp(args.tcp);
  std::optional<JointVector> near;
  if (args.near) near = parse_joints("--near", *args.near);
  const RobotModel model = load_robot_from_flags(args.robot);

  // A chain that is not a UR geometry gets its solutions from the numeric IK (RobotModel::inverse
  // says which in `method`): a search that may miss a branch the closed form would give.
  IkOptions options;
  options.hint = near;
  const Isometry3 X_BF = X_BT * X_FT.inverse();
  const IkSolutions solutions = model.inverse(X_BF, options);
  if (solutions.status == IkStatus::kInvalidPose) {
    throw UsageError(std::string("--pose: not a valid pose: ") + solutions.reason);
  }

  std::string unreachable;
  std::vector<IkRow> rows;
  if (!solutions.ok()) {
    unreachable = *solutions.reason != '\0' ? solutions.reason : to_string(solutions.status);
  } else {
    const JointPositionLimits& limits = model.limits().position;
    const JointVector reference = near.value_or(JointVector::Zero());
    std::vector<JointVector> variants;
    for (int i = 0; i < solutions.count; ++i) {
      const auto k = static_cast<std::size_t>(i);
      variants.clear();
      if (args.all_turns) {
        expand_into_limits(solutions.q[k], limits, variants);
      } else if (auto q = nearest_in_limits(solutions.q[k], reference, limits)) {
        variants.push_back(*q);
      }
      for (const JointVector& q : variants) {
        rows.push_back({q, solutions.singularity[k], i, near ? (q - *near).norm() : 0.0});
      }
    }
    if (near) {
      std::stable_sort(rows.begin(), rows.end(),
                       [](const IkRow& a, const IkRow& b) { return a.distance < b.distance; });
    }
    if (rows.empty()) unreachable = "no solution lies within the joint limits";
  }

  if (args.json) {
    json j;
    j["robot"] = model.name();
    j["source"] = model.source();
    j["pose"] = to_json_array(pose_to_vector(X_BT));
    j["tcp"] = to_json_array(pose_to_vector(X_FT));
    j["flange"] = to_json_array(pose_to_vector(X_BF));
    j["near"] = near ? to_json_array(*near) : json(nullptr);
    j["all_turns"] = args.all_turns;
    j["method"] = model.has_analytic_ik() ? "analytic" : "numeric";
    j["status"] = unreachable.empty() ? "ok" : "unreachable";
    if (!unreachable.empty()) j["reason"] = unreachable;
    json list = json::array();
    for (const IkRow& row : rows) {
      json s;
      s["joints"] = to_json_array(row.q);
      s["branch"] = row.branch;
      s["wrist_singular"] = (row.singularity & kIkWrist) != 0;
      s["shoulder_singular"] = (row.singularity & kIkShoulder) != 0;
      s["elbow_singular"] = (row.singularity & kIkElbow) != 0;
      if (near) s["distance"] = row.distance;
      list.push_back(s);
    }
    j["solutions"] = list;
    out << j.dump(2) << '\n';
  } else {
    for (const IkRow& row : rows) {
      out << format_urscript_joints(row.q);
      const std::string comment = singularity_comment(row.singularity);
      if (!comment.empty()) out << "  " << comment;
      out << '\n';
    }
  }
  if (!unreachable.empty()) throw Unreachable("pose unreachable: " + unreachable);
  return kExitOk;
}

// ------------------------------------------------------------------------------------ robots

struct RobotsArgs {
  bool json = false;
};

std::string pad(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

int run_robots(const RobotsArgs& args, std::ostream& out) {
  robots::LoadOptions options;
  options.require_collision_meshes = false;  // only the kinematics are listed
  json list = json::array();
  if (!args.json) {
    out << "# standard DH (m), alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]\n";
    out << pad("model", 8);
    for (const char* h : {"d1", "a2", "a3", "d4", "d5", "d6"}) out << pad(h, 11);
    out << "exact\n";
  }
  for (const std::string& name : robots::builtin_robot_names()) {
    RobotModel model = [&] {
      try {
        return robots::load_robot(name, options);
      } catch (const robots::RobotLoadError& e) {
        throw std::runtime_error(std::string("built-in model cannot be loaded: ") + e.what());
      }
    }();
    const UrGeometryFit& fit = model.ur_geometry();
    const std::array<double, 6> dh = {fit.dh.d1, fit.dh.a2, fit.dh.a3,
                                      fit.dh.d4, fit.dh.d5, fit.dh.d6};
    if (args.json) {
      json m;
      m["name"] = name;
      m["exact"] = fit.exact;
      m["dh"] = {{"d1", dh[0]}, {"a2", dh[1]}, {"a3", dh[2]},
                 {"d4", dh[3]}, {"d5", dh[4]}, {"d6", dh[5]}};
      m["joint_names"] = model.joint_names();
      m["position_lower"] = to_json_array(model.limits().position.lower);
      m["position_upper"] = to_json_array(model.limits().position.upper);
      m["velocity"] = to_json_array(model.limits().velocity);
      m["acceleration"] = to_json_array(model.limits().acceleration);
      list.push_back(m);
    } else {
      out << pad(name, 8);
      for (double v : dh) out << pad(format_fixed(v, 6), 11);
      out << (fit.exact ? "yes" : "no") << '\n';
    }
  }
  if (args.json) out << json{{"robots", list}}.dump(2) << '\n';
  return kExitOk;
}

}  // namespace

CommandRunner add_fk_command(CLI::App& app) {
  auto args = std::make_shared<FkArgs>();
  CLI::App* cmd = app.add_subcommand("fk", "Forward kinematics: TCP pose in the Base frame");
  add_robot_flags(*cmd, args->robot);
  cmd->add_option("--joints", args->joints,
                  "Joint positions q1,...,q6 (rad; suffix deg accepted, e.g. -90deg)")
      ->required();
  cmd->add_option("--tcp", args->tcp,
                  "TCP in the flange frame x,y,z,rx,ry,rz (URScript pose; m and rad, suffixes "
                  "mm/cm/in/deg accepted). Default: the flange");
  cmd->add_flag("--json", args->json, "Print a JSON object instead of p[...]");
  cmd->footer("Prints the TCP pose as p[x, y, z, rx, ry, rz] (m, rotation vector in rad).");
  return [args](std::ostream& out) { return run_fk(*args, out); };
}

CommandRunner add_ik_command(CLI::App& app) {
  auto args = std::make_shared<IkArgs>();
  CLI::App* cmd =
      app.add_subcommand("ik", "Inverse kinematics: every joint solution of a TCP pose");
  add_robot_flags(*cmd, args->robot);
  cmd->add_option("--pose", args->pose,
                  "TCP pose in the Base frame x,y,z,rx,ry,rz (URScript pose; m and rad, "
                  "suffixes mm/cm/in/deg accepted)")
      ->required();
  cmd->add_option("--tcp", args->tcp,
                  "TCP in the flange frame x,y,z,rx,ry,rz. Default: the flange");
  cmd->add_option("--near", args->near,
                  "Joint configuration q1,...,q6: sort solutions by distance to it, map each "
                  "nearest to it, and take q6 from it at wrist singularities");
  cmd->add_flag("--all-turns", args->all_turns,
                "Print every +-2pi variant of each solution inside the joint limits");
  cmd->add_flag("--json", args->json, "Print a JSON object instead of one [q1, ..., q6] per line");
  cmd->footer(
      "Prints one solution per line as [q1, ..., q6] (rad). Exit code 3 when the pose is "
      "unreachable.");
  return [args](std::ostream& out) { return run_ik(*args, out); };
}

CommandRunner add_robots_command(CLI::App& app) {
  auto args = std::make_shared<RobotsArgs>();
  CLI::App* cmd = app.add_subcommand("robots", "List the built-in robot models and their DH");
  cmd->add_flag("--json", args->json, "Print a JSON object");
  return [args](std::ostream& out) { return run_robots(*args, out); };
}

}  // namespace urcam::cli
