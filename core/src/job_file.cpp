#include "urcam/core/job_file.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "urcam/core/units.hpp"

namespace urcam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 6.283185307179586;

using K = JobValueKind;

// The one table. Sections (robot, tool, ...) are the first component; there are no deeper
// levels, which keeps --set and messages simple.
constexpr std::array<JobKey, 56> kKeys = {{
    // robot
    {"robot.model", K::kString, "ur5", "", 0, 0, false,
     "Built-in model (ur3, ur5, ur10, ur3e, ur5e, ur10e, ur16e, ur20, ur30) or a 6R URDF file "
     "(relative to the job file)."},
    {"robot.base_link", K::kString, "", "", 0, 0, false,
     "URDF link of the Base frame; empty: \"base\"."},
    {"robot.tip_link", K::kString, "", "", 0, 0, false,
     "URDF link of the flange; empty: \"tool0\"."},
    {"robot.package_root", K::kPath, "", "", 0, 0, false,
     "Folder that package:// mesh paths are relative to; empty: the URDF folder's parent."},
    {"robot.joint_speed_limits", K::kJointRates, "", "speed", 0, 2 * kTwoPi, true,
     "Joint speed limits [w1..w6] (rad/s, deg/s accepted) used by the solver and the retiming; "
     "unset: the model's."},
    {"robot.joint_acceleration_limits", K::kJointRates, "", "acceleration", 0, 1000, true,
     "Joint acceleration limits [a1..a6] (rad/s^2, deg/s^2 accepted); unset: the model's "
     "(15 rad/s^2)."},
    {"robot.joint_jerk_limits", K::kJointRates, "", "jerk", 0, 1e6, true,
     "Joint jerk limits [j1..j6] (rad/s^3, deg/s^3 accepted); unset: none. Set, the retiming "
     "keeps the joint jerks within them as well (a smooth time law solved with Ipopt, "
     "docs/retime.md)."},
    {"robot.home", K::kJoints, "", "", -kTwoPi, kTwoPi, false,
     "Home configuration [q1..q6]: the program moves there (movej) before and after the job; "
     "unset: no home moves."},
    // tool
    {"tool.tcp", K::kPose, "[0, 0, 0, 0, 0, 0]", "", -2, 2, false,
     "TCP in the flange frame [x, y, z, rx, ry, rz] (e.g. [0, 0, 150 mm, 0, 0, 0] for a 150 mm "
     "pen); written to the program with set_tcp."},
    {"tool.geometry", K::kString, "", "", 0, 0, false,
     "Collision geometry in the flange frame: cylinder:R,L, cone:R1,R2,L, capsule:R,L, "
     "box:SX,SY,SZ or mesh:FILE (relative to the job file, mm). Set: the job is planned with "
     "collision checks (robot links, tool, part); empty: no checks."},
    {"tool.tip_allowance", K::kLength, "0", "", 0, 1, false,
     "Length of tool near the TCP that may touch the part (pen, contact nozzle)."},
    // part
    {"part.mesh", K::kPath, "", "", 0, 0, false,
     "Part mesh (STL, binary or ASCII); required for path source surface."},
    {"part.units", K::kEnum, "mm", "mm|cm|m|in", 0, 0, false, "Units of the mesh file."},
    {"part.up", K::kEnum, "z", "z|y", 0, 0, false,
     "Up axis of the mesh file (y: rotated so that +Y becomes +Z)."},
    {"part.pose", K::kPose, "[0, 0, 0, 0, 0, 0]", "", -1e6, 1e6, false,
     "Pose of the part frame in Base [x, y, z, rx, ry, rz]."},
    // path
    {"path.source", K::kEnum, "", "image|surface|csv", 0, 0, false,
     "Where the path comes from (required): an image, picks on the part's surface, or a Table 2 "
     "CSV of TCP poses."},
    {"path.image", K::kPath, "", "", 0, 0, false, "Image file (PNG, JPEG, BMP) for source image."},
    {"path.csv", K::kPath, "", "", 0, 0, false, "Table 2 CSV of TCP poses for source csv."},
    {"path.width", K::kLength, "0.2", "", 0, 10, true,
     "Image: width of the drawing area; the drawing is scaled to fit, aspect kept."},
    {"path.height", K::kLength, "0.2", "", 0, 10, true, "Image: height of the drawing area."},
    {"path.plane", K::kEnum, "table", "table|paper|pose", 0, 0, false,
     "Image: work plane. table: horizontal, 450 mm in front of the base, 100 mm up; paper: the "
     "seed paper's vertical board (Table 1) at Base Y = path.board_y; pose: path.plane_pose."},
    {"path.plane_pose", K::kPose, "[0, 0, 0, 0, 0, 0]", "", -1e6, 1e6, false,
     "Image, plane pose: the plane frame in Base; the drawing lies in its XY plane, +Z towards "
     "the robot."},
    {"path.board_y", K::kLength, "-0.3", "", -10, 10, false,
     "Image, plane paper: Base Y of the vertical board."},
    {"path.mode", K::kEnum, "outline", "outline|centerline", 0, 0, false,
     "Image: trace the outlines of ink regions, or their centerlines (line drawings)."},
    {"path.tolerance", K::kLength, "0.2 mm", "", 0, 0.1, false,
     "Image: simplification tolerance (no dropped pixel farther than this from the path)."},
    {"path.max_waypoints", K::kInteger, "0", "", 0, 1e9, false,
     "Image: largest number of drawing waypoints (the tolerance grows to meet it); 0: none."},
    {"path.min_area", K::kNumber, "0", "", 0, 1, false,
     "Image: ink blobs smaller than this area of the drawing (m^2) are removed."},
    {"path.picks", K::kPoints, "", "", -1e6, 1e6, false,
     "Surface: picked points [[x, y, z], ...] in the part frame, at least two, on the part."},
    {"path.method", K::kEnum, "geodesic", "geodesic|plane|seam|paper", 0, 0, false,
     "Surface: geodesic (shortest path on the surface), plane (surface cut by the plane through "
     "both picks containing their mean normal), seam (along a concave edge or the contact of two "
     "bodies, tool Z bisecting the faces; picks within 2 mm of it) or paper (the seed paper's "
     "node bisection, a baseline)."},
    {"path.step", K::kLength, "2 mm", "", 0, 1, true, "Surface: waypoint spacing."},
    {"path.closed", K::kBool, "false", "", 0, 0, false,
     "Surface: close the path back to the first pick."},
    // process
    {"process.speed", K::kSpeed, "50 mm/s", "", 0, 5, true,
     "TCP speed along the path (bead, stroke)."},
    {"process.lead_angle", K::kAngle, "0", "", -1.5, 1.5, false,
     "Tool tilt in the travel direction (push > 0, drag < 0)."},
    {"process.work_angle", K::kAngle, "0", "", -1.5, 1.5, false,
     "Tool tilt sideways, about the travel direction."},
    {"process.standoff", K::kLength, "0", "", -0.1, 1, false,
     "Distance of the TCP from the surface along the tool axis."},
    {"process.approach", K::kLength, "10 mm", "", 0, 1, false,
     "Approach distance along tool -Z before each path (0: none)."},
    {"process.retract", K::kLength, "10 mm", "", 0, 1, false,
     "Retract distance along tool -Z after each path (0: none)."},
    {"process.travel_speed", K::kSpeed, "250 mm/s", "", 0, 5, true,
     "TCP speed of approach, retract and travel moves."},
    {"process.io", K::kEnum, "none", "none|standard|configurable|tool", 0, 0, false,
     "Digital output switched on along each path (pen, dispenser, arc)."},
    {"process.io_index", K::kInteger, "0", "", 0, 7, false,
     "Output number: 0..7 (standard, configurable), 0..1 (tool)."},
    // planner
    {"planner.position_tolerance", K::kLength, "0", "", 0, 0.01, false,
     "Allowed TCP position error per waypoint."},
    {"planner.tilt_tolerance", K::kAngle, "0", "", 0, 0.5, false,
     "Allowed angle between the tool axis and the target axis."},
    {"planner.free_z", K::kAngle, "0", "", 0, 3.141592653589793, false,
     "Allowed rotation about the tool axis either way (pi: a round nozzle, free)."},
    {"planner.solver", K::kEnum, "ipopt", "ipopt|nlopt-slsqp|none", 0, 0, false,
     "Whole-path NLP back-end; none: stage 1 (branch choice) only."},
    {"planner.max_iter", K::kInteger, "200", "", 1, 100000, false, "Solver iteration limit."},
    {"planner.retime", K::kEnum, "two-stage", "none|two-stage", 0, 0, false,
     "two-stage: time-optimal retiming under the joint limits at the process speed; none: "
     "move speeds only."},
    {"planner.max_step", K::kLength, "2 mm", "", 0, 1, false,
     "Path segments longer than this are subdivided (positions linear, rotations slerp) before "
     "the joint stage, so the joint path and the timed program follow straight tool lines; 0: "
     "no subdivision."},
    {"planner.collision_margin", K::kLength, "5 mm", "", 0, 1, false,
     "Clearance kept between robot, tool, part and obstacles."},
    // output
    {"output.layout", K::kEnum, "program", "program|paper", 0, 0, false,
     "program: one self-contained def; paper: the seed paper's Fig. 23 layout."},
    {"output.frame", K::kEnum, "auto", "auto|absolute|relative", 0, 0, false,
     "Target frame; auto: the layout's default (program: absolute, paper: relative)."},
    {"output.move", K::kEnum, "auto", "auto|movel|movej|movep|servoj", 0, 0, false,
     "Move command for every waypoint; auto: each waypoint's own."},
    {"output.blend", K::kEnum, "auto", "auto|fixed|none", 0, 0, false,
     "Blend radii: auto (within output.blend_tolerance), fixed (output.blend_radius), none."},
    {"output.blend_radius", K::kLength, "0", "", 0, 1, false, "Radius of blend fixed."},
    {"output.blend_tolerance", K::kLength, "1 mm", "", 1e-6, 0.1, false,
     "Largest corner deviation of blend auto."},
    {"output.loops", K::kInteger, "1", "", 1, 1000000, false, "How often the program runs."},
    {"output.name", K::kString, "urcam_program", "", 0, 0, false,
     "Name of the program's top-level def."},
}};

std::span<const JobKey> all_keys() { return kKeys; }

const JobKey* find_key(std::string_view name) {
  for (const JobKey& k : all_keys()) {
    if (k.key == name) return &k;
  }
  return nullptr;
}

bool is_section(std::string_view name) {
  return std::any_of(all_keys().begin(), all_keys().end(), [&](const JobKey& k) {
    return k.key.size() > name.size() && k.key.starts_with(name) && k.key[name.size()] == '.';
  });
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// The closest candidate if it is close enough to be a typo, else empty.
std::string closest(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  return best_d <= limit ? best : std::string();
}

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t p = s.find(sep, start);
    out.emplace_back(s.substr(start, p == std::string_view::npos ? s.npos : p - start));
    if (p == std::string_view::npos) break;
    start = p + 1;
  }
  return out;
}

std::string format_number(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  if (s == "-0") s = "0";
  return s;
}

/// Where a value came from, for messages.
struct Origin {
  std::string where;  // file name or "--set KEY=VALUE"
  int line = 0;       // 1-based, 0 for --set
  int column = 0;
};

[[noreturn]] void fail(const Origin& o, const std::string& message) {
  throw JobFileError(o.where, o.line, o.column, message);
}

Origin origin_of(const YAML::Node& node, const Origin& base) {
  if (base.line == 0) return base;  // --set: the override names the place
  const YAML::Mark m = node.Mark();
  if (m.is_null()) return base;
  return {base.where, m.line + 1, m.column + 1};
}

/// A converted value. Which member is meaningful depends on the key's kind.
struct Value {
  bool set = false;
  double number = 0.0;
  std::int64_t integer = 0;
  bool flag = false;
  std::string text;
  std::vector<double> list;  // poses, joints, sizes, points (flattened xyz)
  Origin origin;
  std::string as_yaml;  // for the effective configuration
};

Quantity quantity_of(const JobKey& key) {
  switch (key.kind) {
    case K::kLength:
    case K::kSize:
    case K::kPoints:
      return Quantity::kLength;
    case K::kAngle:
    case K::kJoints:
      return Quantity::kAngle;
    case K::kSpeed:
      return Quantity::kSpeed;
    case K::kJointRates:
      if (key.choices == "speed") return Quantity::kAngularSpeed;
      return key.choices == "jerk" ? Quantity::kAngularJerk : Quantity::kAngularAcceleration;
    default:
      return Quantity::kNumber;
  }
}

std::string range_text(const JobKey& key) {
  std::string s = key.min_exclusive ? "> " : ">= ";
  s.append(format_number(key.min)).append(" and <= ").append(format_number(key.max));
  return s;
}

double scalar(const YAML::Node& node, const JobKey& key, Quantity q, const Origin& base,
              const std::string& what) {
  const Origin o = origin_of(node, base);
  if (!node.IsScalar()) fail(o, what + ": expected " + to_string(key.kind) + ", got a list or map");
  const std::string text = node.Scalar();
  double v = 0.0;
  try {
    v = parse_quantity(text, q);
  } catch (const std::invalid_argument& e) {
    fail(o, what + ": '" + text + "' " + e.what());
  }
  const bool low = key.min_exclusive ? !(v > key.min) : !(v >= key.min);
  if (low || !(v <= key.max)) {
    fail(o, what + ": " + format_number(v) + " is out of range (expected " + range_text(key) + ")");
  }
  return v;
}

void list_of(const YAML::Node& node, const JobKey& key, const Origin& base, std::size_t n,
             std::span<const Quantity> kinds, std::vector<double>& out, const std::string& what) {
  const Origin o = origin_of(node, base);
  if (!node.IsSequence() || node.size() != n) {
    const std::string got = node.IsSequence() ? std::to_string(node.size()) + " values"
                                              : std::string(node.IsMap() ? "a map" : "a scalar");
    fail(o, what + ": expected " + to_string(key.kind) + " (a list of " + std::to_string(n) +
                " values), got " + got);
  }
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(scalar(node[i], key, kinds[i], base, what + " value " + std::to_string(i + 1)));
  }
}

std::string list_yaml(const std::vector<double>& v, std::size_t begin, std::size_t end) {
  std::string s = "[";
  for (std::size_t i = begin; i < end; ++i) {
    if (i > begin) s.append(", ");
    s.append(format_number(v[i]));
  }
  return s.append("]");
}

Value convert(const YAML::Node& node, const JobKey& key, const Origin& base) {
  Value v;
  v.set = true;
  v.origin = origin_of(node, base);
  const std::string what(key.key);
  if (node.IsNull())
    fail(v.origin, what + ": expected " + std::string(to_string(key.kind)) + ", got nothing");
  switch (key.kind) {
    case K::kLength:
    case K::kAngle:
    case K::kSpeed:
    case K::kNumber:
      v.number = scalar(node, key, quantity_of(key), base, what);
      v.as_yaml = format_number(v.number);
      break;
    case K::kInteger: {
      const double d = scalar(node, key, Quantity::kNumber, base, what);
      if (d != std::floor(d))
        fail(v.origin, what + ": expected a whole number, got '" + node.Scalar() + "'");
      v.integer = static_cast<std::int64_t>(d);
      v.as_yaml = std::to_string(v.integer);
      break;
    }
    case K::kBool: {
      if (!node.IsScalar()) fail(v.origin, what + ": expected true or false");
      const std::string s = node.Scalar();
      if (s == "true" || s == "yes" || s == "on") {
        v.flag = true;
      } else if (s == "false" || s == "no" || s == "off") {
        v.flag = false;
      } else {
        fail(v.origin, what + ": expected true or false, got '" + s + "'");
      }
      v.as_yaml = v.flag ? "true" : "false";
      break;
    }
    case K::kString:
    case K::kPath:
    case K::kEnum: {
      if (!node.IsScalar())
        fail(v.origin,
             what + ": expected " + std::string(to_string(key.kind)) + ", got a list or map");
      v.text = node.Scalar();
      if (key.kind == K::kEnum) {
        const std::vector<std::string> choices = split(key.choices, '|');
        if (std::find(choices.begin(), choices.end(), v.text) == choices.end()) {
          std::string msg = what + ": expected one of ";
          for (std::size_t i = 0; i < choices.size(); ++i) {
            msg.append(i == 0 ? "" : ", ").append(choices[i]);
          }
          msg.append(", got '").append(v.text).append("'");
          const std::string guess = closest(v.text, choices);
          if (!guess.empty()) msg.append(" (did you mean '").append(guess).append("'?)");
          fail(v.origin, msg);
        }
      }
      YAML::Emitter e;
      e << YAML::DoubleQuoted << v.text;
      v.as_yaml = e.c_str();
      break;
    }
    case K::kPose: {
      static constexpr std::array<Quantity, 6> kKinds = {Quantity::kLength, Quantity::kLength,
                                                         Quantity::kLength, Quantity::kAngle,
                                                         Quantity::kAngle,  Quantity::kAngle};
      JobKey bounded = key;
      list_of(node, bounded, base, 6, kKinds, v.list, what);
      v.as_yaml = list_yaml(v.list, 0, 6);
      break;
    }
    case K::kJoints:
    case K::kJointRates: {
      const Quantity q = quantity_of(key);
      const std::array<Quantity, 6> kinds = {q, q, q, q, q, q};
      list_of(node, key, base, 6, kinds, v.list, what);
      v.as_yaml = list_yaml(v.list, 0, 6);
      break;
    }
    case K::kSize: {
      const std::array<Quantity, 2> kinds = {Quantity::kLength, Quantity::kLength};
      list_of(node, key, base, 2, kinds, v.list, what);
      v.as_yaml = list_yaml(v.list, 0, 2);
      break;
    }
    case K::kPoints: {
      if (!node.IsSequence()) fail(v.origin, what + ": expected a list of [x, y, z] points");
      static constexpr std::array<Quantity, 3> kKinds = {Quantity::kLength, Quantity::kLength,
                                                         Quantity::kLength};
      v.as_yaml = "[";
      for (std::size_t i = 0; i < node.size(); ++i) {
        list_of(node[i], key, base, 3, kKinds, v.list, what + " point " + std::to_string(i + 1));
        v.as_yaml.append(i == 0 ? "" : ", ").append(list_yaml(v.list, 3 * i, 3 * i + 3));
      }
      v.as_yaml.append("]");
      break;
    }
  }
  return v;
}

std::string unknown_key_message(const std::string& full) {
  std::string msg = "unknown key '" + full + "'";
  std::vector<std::string> names;
  for (const JobKey& k : all_keys()) names.emplace_back(k.key);
  // A misspelt section ("proces.speed") or leaf ("process.sped") both come out close in full.
  std::string guess = closest(full, names);
  if (guess.empty()) {
    const std::size_t dot = full.rfind('.');
    const std::string leaf = dot == std::string::npos ? full : full.substr(dot + 1);
    std::vector<std::string> leaves;
    for (const JobKey& k : all_keys()) {
      const std::string_view n = k.key;
      if (n.substr(n.find('.') + 1) == leaf) leaves.emplace_back(n);
    }
    if (leaves.size() == 1) guess = leaves.front();
  }
  if (!guess.empty()) msg.append(" (did you mean '").append(guess).append("'?)");
  return msg;
}

void collect(const YAML::Node& map, const std::string& prefix, const Origin& base,
             std::map<std::string, std::pair<YAML::Node, Origin>>& out) {
  for (const auto& item : map) {
    const Origin o = origin_of(item.first, base);
    if (!item.first.IsScalar()) fail(o, "expected a key name, got a list or map");
    const std::string full =
        prefix.empty() ? item.first.Scalar() : prefix + "." + item.first.Scalar();
    if (find_key(full) != nullptr) {
      if (out.count(full) != 0) fail(o, "key '" + full + "' given twice");
      out[full] = {item.second, base};
      continue;
    }
    if (prefix.empty() && is_section(full)) {
      if (item.second.IsNull()) continue;  // an empty section: all defaults
      if (!item.second.IsMap()) {
        fail(origin_of(item.second, base), "section '" + full + "': expected a mapping of keys");
      }
      collect(item.second, full, base, out);
      continue;
    }
    if (prefix.empty()) {
      std::vector<std::string> sections;
      for (const JobKey& k : all_keys()) {
        std::string sec(k.key.substr(0, k.key.find('.')));
        if (std::find(sections.begin(), sections.end(), sec) == sections.end()) {
          sections.push_back(std::move(sec));
        }
      }
      std::string msg = "unknown section '" + full + "'";
      const std::string guess = closest(full, sections);
      if (!guess.empty()) msg.append(" (did you mean '").append(guess).append("'?)");
      fail(o, msg);
    }
    fail(o, unknown_key_message(full));
  }
}

std::filesystem::path resolve(const std::filesystem::path& job_dir, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : job_dir / path;
}

void require_file(const Value& v, const std::filesystem::path& path, std::string_view key) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    fail(v.origin, std::string(key) + ": file '" + path.string() + "' not found");
  }
}

Vector6 to_vector6(const Value& v) {
  Vector6 out;
  for (int i = 0; i < 6; ++i) out[i] = v.list[static_cast<std::size_t>(i)];
  return out;
}

JointVector to_joints(const Value& v) {
  JointVector out;
  for (int i = 0; i < kNumJoints; ++i) out[i] = v.list[static_cast<std::size_t>(i)];
  return out;
}

}  // namespace

JobFileError::JobFileError(const std::string& where, int line, int column,
                           const std::string& message)
    : std::runtime_error(line > 0 ? where + ":" + std::to_string(line) + ":" +
                                        std::to_string(column) + ": " + message
                                  : where + ": " + message),
      line_(line),
      column_(column) {}

const char* to_string(JobValueKind kind) {
  switch (kind) {
    case K::kLength:
      return "a length";
    case K::kAngle:
      return "an angle";
    case K::kSpeed:
      return "a speed";
    case K::kNumber:
      return "a number";
    case K::kInteger:
      return "a whole number";
    case K::kBool:
      return "true or false";
    case K::kString:
      return "a text";
    case K::kPath:
      return "a file path";
    case K::kEnum:
      return "one of the choices";
    case K::kPose:
      return "a pose [x, y, z, rx, ry, rz]";
    case K::kJoints:
      return "six joint angles";
    case K::kJointRates:
      return "six joint rates";
    case K::kPoints:
      return "a list of [x, y, z] points";
    case K::kSize:
      return "a size [width, height]";
  }
  return "a value";
}

std::span<const JobKey> job_file_keys() { return all_keys(); }

std::string JobConfig::where(std::string_view key) const {
  for (const auto& [k, place] : origins) {
    if (k == key) return place + ": ";
  }
  return file.string() + ": ";
}

JobConfig parse_job_file(std::string_view text, const std::filesystem::path& file,
                         std::span<const std::string> overrides) {
  const std::string where = file.string();
  const Origin file_origin{where, 1, 1};
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    fail({where, e.mark.line + 1, e.mark.column + 1}, "not valid YAML: " + e.msg);
  }
  std::map<std::string, std::pair<YAML::Node, Origin>> given;
  if (root.IsDefined() && !root.IsNull()) {
    if (!root.IsMap()) fail(origin_of(root, file_origin), "expected a mapping of sections");
    collect(root, "", file_origin, given);
  }
  for (const std::string& o : overrides) {
    const Origin origin{"--set " + o, 0, 0};
    const std::size_t eq = o.find('=');
    if (eq == std::string::npos) fail(origin, "expected KEY=VALUE");
    const std::string key = o.substr(0, eq);
    if (find_key(key) == nullptr) fail(origin, unknown_key_message(key));
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      fail(origin, "value is not valid YAML: " + e.msg);
    }
    given[key] = {value, origin};
  }

  std::map<std::string, Value> values;
  for (const JobKey& key : all_keys()) {
    const auto it = given.find(std::string(key.key));
    if (it != given.end()) {
      values[std::string(key.key)] = convert(it->second.first, key, it->second.second);
    } else if (!key.default_value.empty()) {
      Value v = convert(YAML::Load(std::string(key.default_value)), key,
                        Origin{"default of " + std::string(key.key), 0, 0});
      v.set = false;
      values[std::string(key.key)] = std::move(v);
    } else {
      Value v;
      v.origin = file_origin;
      values[std::string(key.key)] = std::move(v);
    }
  }

  const std::filesystem::path job_dir = file.parent_path();
  const auto& val = [&](const char* k) -> const Value& { return values.at(k); };
  JobConfig c;
  c.file = file;

  // robot
  c.robot.model = val("robot.model").text;
  const bool model_is_file =
      c.robot.model.find('/') != std::string::npos || c.robot.model.ends_with(".urdf");
  if (model_is_file) {
    const std::filesystem::path p = resolve(job_dir, c.robot.model);
    require_file(val("robot.model"), p, "robot.model");
    c.robot.model = p.string();
  }
  c.robot.base_link = val("robot.base_link").text;
  c.robot.tip_link = val("robot.tip_link").text;
  if (val("robot.package_root").set) {
    c.robot.package_root = resolve(job_dir, val("robot.package_root").text).string();
  }
  if (val("robot.joint_speed_limits").set) {
    c.robot.joint_speed_limits = to_joints(val("robot.joint_speed_limits"));
  }
  if (val("robot.joint_acceleration_limits").set) {
    c.robot.joint_acceleration_limits = to_joints(val("robot.joint_acceleration_limits"));
  }
  if (val("robot.joint_jerk_limits").set) {
    c.robot.joint_jerk_limits = to_joints(val("robot.joint_jerk_limits"));
  }
  if (val("robot.home").set) c.robot.home = to_joints(val("robot.home"));

  // tool
  c.tool.tcp = to_vector6(val("tool.tcp"));
  c.tool.geometry = val("tool.geometry").text;
  c.tool.tip_allowance = val("tool.tip_allowance").number;

  // part
  if (val("part.mesh").set) {
    c.part.mesh = resolve(job_dir, val("part.mesh").text);
    require_file(val("part.mesh"), c.part.mesh, "part.mesh");
  }
  c.part.units = val("part.units").text;
  c.part.up = val("part.up").text;
  c.part.pose = to_vector6(val("part.pose"));

  // path
  const Value& source = val("path.source");
  if (!source.set) fail(file_origin, "missing key 'path.source' (expected image, surface or csv)");
  c.path.source = source.text;
  if (c.path.source == "image") {
    if (!val("path.image").set) fail(source.origin, "path.source image needs path.image");
    c.path.image = resolve(job_dir, val("path.image").text);
    require_file(val("path.image"), c.path.image, "path.image");
  } else if (c.path.source == "csv") {
    if (!val("path.csv").set) fail(source.origin, "path.source csv needs path.csv");
    c.path.csv = resolve(job_dir, val("path.csv").text);
    require_file(val("path.csv"), c.path.csv, "path.csv");
  } else {
    if (c.part.mesh.empty()) fail(source.origin, "path.source surface needs part.mesh");
    const Value& picks = val("path.picks");
    if (!picks.set || picks.list.size() < 6) {
      fail(picks.set ? picks.origin : source.origin,
           "path.source surface needs path.picks with at least two points");
    }
    for (std::size_t i = 0; i + 2 < picks.list.size(); i += 3) {
      c.path.picks.emplace_back(picks.list[i], picks.list[i + 1], picks.list[i + 2]);
    }
  }
  c.path.width = val("path.width").number;
  c.path.height = val("path.height").number;
  c.path.plane = val("path.plane").text;
  c.path.plane_pose = to_vector6(val("path.plane_pose"));
  c.path.board_y = val("path.board_y").number;
  c.path.mode = val("path.mode").text;
  c.path.tolerance = val("path.tolerance").number;
  c.path.max_waypoints = val("path.max_waypoints").integer;
  c.path.min_area = val("path.min_area").number;
  c.path.method = val("path.method").text;
  c.path.step = val("path.step").number;
  c.path.closed = val("path.closed").flag;

  // process
  c.process.speed = val("process.speed").number;
  c.process.lead_angle = val("process.lead_angle").number;
  c.process.work_angle = val("process.work_angle").number;
  c.process.standoff = val("process.standoff").number;
  c.process.approach = val("process.approach").number;
  c.process.retract = val("process.retract").number;
  c.process.travel_speed = val("process.travel_speed").number;
  c.process.io = val("process.io").text;
  c.process.io_index = val("process.io_index").integer;
  if (c.process.io == "tool" && c.process.io_index > 1) {
    fail(val("process.io_index").origin,
         "process.io_index: expected 0 or 1 for a tool output, got " +
             std::to_string(c.process.io_index));
  }

  // planner
  c.planner.position_tolerance = val("planner.position_tolerance").number;
  c.planner.tilt_tolerance = val("planner.tilt_tolerance").number;
  c.planner.free_z = val("planner.free_z").number;
  c.planner.solver = val("planner.solver").text;
  c.planner.max_iter = val("planner.max_iter").integer;
  c.planner.retime = val("planner.retime").text;
  c.planner.collision_margin = val("planner.collision_margin").number;
  c.planner.max_step = val("planner.max_step").number;

  // output
  c.output.layout = val("output.layout").text;
  c.output.frame = val("output.frame").text;
  c.output.move = val("output.move").text;
  c.output.blend = val("output.blend").text;
  c.output.blend_radius = val("output.blend_radius").number;
  c.output.blend_tolerance = val("output.blend_tolerance").number;
  c.output.loops = val("output.loops").integer;
  c.output.name = val("output.name").text;

  // The effective configuration: every key that has a value, in table order, SI numbers.
  std::string yaml = "# effective configuration of " + where + " (SI units: m, rad, m/s)\n";
  std::string section;
  for (const JobKey& key : all_keys()) {
    const Value& v = values.at(std::string(key.key));
    if (!v.set && key.default_value.empty()) continue;
    const std::string_view k = key.key;
    const std::string sec(k.substr(0, k.find('.')));
    if (sec != section) {
      yaml.append(sec).append(":\n");
      section = sec;
    }
    yaml.append("  ").append(k.substr(k.find('.') + 1)).append(": ").append(v.as_yaml).append("\n");
  }
  c.effective_yaml = std::move(yaml);
  for (const JobKey& key : all_keys()) {
    const Value& v = values.at(std::string(key.key));
    if (!v.set) continue;
    const Origin& o = v.origin;
    c.origins.emplace_back(std::string(key.key), o.line > 0
                                                     ? o.where + ":" + std::to_string(o.line) +
                                                           ":" + std::to_string(o.column)
                                                     : o.where);
  }
  return c;
}

JobConfig load_job_file(const std::filesystem::path& file, std::span<const std::string> overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw JobFileError(file.string(), 0, 0, "cannot read the job file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_job_file(text.str(), file, overrides);
}

MeshLoadOptions mesh_load_options(const JobPart& part) {
  MeshLoadOptions o;
  o.units = length_unit_from_name(part.units).value_or(LengthUnit::kMillimetre);
  o.up = up_axis_from_name(part.up).value_or(UpAxis::kZ);
  return o;
}

std::string job_file_reference_markdown() {
  std::string md;
  std::string section;
  for (const JobKey& key : all_keys()) {
    const std::string_view k = key.key;
    const std::string sec(k.substr(0, k.find('.')));
    if (sec != section) {
      md.append(section.empty() ? "" : "\n").append("### ").append(sec).append("\n\n");
      md.append("| key | kind | default | range / choices | effect |\n");
      md.append("|---|---|---|---|---|\n");
      section = sec;
    }
    std::string range;
    if (key.kind == K::kEnum) {
      range = std::string(key.choices);
      std::replace(range.begin(), range.end(), '|', ',');
    } else if (key.min != 0 || key.max != 0) {
      range = range_text(key);
    }
    md.append("| `").append(k).append("` | ").append(to_string(key.kind)).append(" | ");
    if (key.default_value.empty()) {
      md.append("—");
    } else {
      md.append("`").append(key.default_value).append("`");
    }
    md.append(" | ").append(range).append(" | ").append(key.doc).append(" |\n");
  }
  return md;
}

}  // namespace urcam
