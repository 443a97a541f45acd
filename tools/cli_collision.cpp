#include "cli_collision.hpp"

#include <algorithm>
#include <utility>

#include "cli_parse.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"

namespace urcam::cli {
namespace {

using solvers::ShapeSpec;

std::shared_ptr<const TriangleMesh> load_mesh(const std::string& flag, const std::string& file,
                                              LengthUnit units) {
  MeshLoadOptions o;
  o.units = units;
  MeshLoadResult r = load_stl(file, o);
  if (!r.ok()) throw UsageError(flag + ": " + r.message);
  return std::make_shared<const TriangleMesh>(std::move(r.mesh));
}

/// "KIND:VALUES" split; throws naming the flag when there is no ':'.
std::pair<std::string, std::string> split_spec(const char* flag, const std::string& text,
                                               const char* expected) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) {
    std::string m = flag;
    m.append(": expected ").append(expected).append(", got '").append(text).append("'");
    throw UsageError(m);
  }
  return {text.substr(0, colon), text.substr(colon + 1)};
}

std::vector<double> lengths(const std::string& label, const std::string& values, std::size_t n) {
  const std::vector<Quantity> kinds(n, Quantity::kLength);
  return parse_list(label, values, kinds);
}

std::size_t count_values(const std::string& values) {
  return 1 + static_cast<std::size_t>(std::count(values.begin(), values.end(), ','));
}

void require_positive(const std::string& label, const char* what, double v) {
  if (!(v > 0.0)) {
    std::string m = label;
    m.append(": expected ").append(what).append(" > 0, got ").append(format_fixed(v, 6));
    throw UsageError(m);
  }
}

}  // namespace

void add_collision_options(CLI::App* cmd, CollisionFlags& f) {
  cmd->add_option("--tool", f.tools,
                  "Tool shape in flange coordinates (repeatable): cylinder:R,L | cone:R1,R2,L | "
                  "capsule:R,L | box:SX,SY,SZ | sphere:R[,Z] | mesh:FILE; from the flange face "
                  "z = 0 along the flange Z axis");
  cmd->add_option("--tool-units", f.tool_units, "Unit of mesh:FILE tool files: m (default)");
  cmd->add_option("--tip-allowance", f.tip_allowance,
                  "Length of the tool near the TCP that may touch the part (default 0)");
  cmd->add_option("--part", f.part, "Part mesh (STL) to keep clear of");
  cmd->add_option("--part-units", f.part_units, "Unit of the part file: mm (default), cm, m, in");
  cmd->add_option("--part-pose", f.part_pose,
                  "Pose of the part in Base: x,y,z,rx,ry,rz (default identity)");
  cmd->add_option("--obstacle", f.obstacles,
                  "Obstacle in Base (repeatable): box:CX,CY,CZ,SX,SY,SZ[,RX,RY,RZ] | mesh:FILE");
  cmd->add_option("--obstacle-units", f.obstacle_units,
                  "Unit of mesh:FILE obstacle files: mm (default), cm, m, in");
  cmd->add_option("--table", f.table, "Table top height z in Base (the half space below it)");
  cmd->add_option("--allow", f.allow, "Body pair never checked, A:B (repeatable)");
  cmd->add_option("--margin", f.margin, "Clearance every checked pair must keep (default 0)");
  cmd->add_option("--self-margin", f.self_margin,
                  "Clearance link-link pairs must keep (default 0; the tool keeps --margin)");
  cmd->add_option("--self-activation", f.self_activation,
                  "Link-link pairs enter the NLP's clearance rows within this distance above "
                  "--self-margin (default 5mm)");
  cmd->add_flag("--no-self-collision", f.no_self_collision,
                "Do not check robot links against each other");
  cmd->add_option("--bvh", f.bvh, "Mesh bounding volumes: obbrss (default), rss, kios");
  cmd->add_option("--link-geometry", f.link_geometry,
                  "Robot links as mesh (default: the collision meshes themselves, exact "
                  "distances) or hull (the convex hull of each link mesh: ~20x faster, "
                  "conservative: distances up to ~40 mm short, which can reject clear poses)");
}

bool collision_requested(const CollisionFlags& f) {
  return !f.tools.empty() || !f.part.empty() || !f.obstacles.empty() || !f.table.empty();
}

ShapeSpec parse_tool_spec(const std::string& text, const std::string& mesh_units) {
  const auto [kind, values] =
      split_spec("--tool", text,
                 "cylinder:R,L, cone:R1,R2,L, capsule:R,L, box:SX,SY,SZ, sphere:R[,Z] or "
                 "mesh:FILE");
  std::string label = "--tool '";
  label.append(text).append("'");
  ShapeSpec s;
  s.source = "--tool " + text;
  if (kind == "mesh") {
    s.kind = ShapeSpec::Kind::kMesh;
    s.mesh = load_mesh("--tool " + values, values, parse_length_unit("--tool-units", mesh_units));
    return s;
  }
  if (kind == "cylinder" || kind == "capsule") {
    const std::vector<double> v = lengths(label, values, 2);
    require_positive(label, "a radius", v[0]);
    require_positive(label, "a length", v[1]);
    s.kind = kind == "cylinder" ? ShapeSpec::Kind::kCylinder : ShapeSpec::Kind::kCapsule;
    s.radius = v[0];
    if (kind == "capsule") {
      if (v[1] < 2.0 * v[0]) {
        throw UsageError(label + ": expected a capsule length L >= 2R, got L = " +
                         format_fixed(v[1], 6) + " m, R = " + format_fixed(v[0], 6) + " m");
      }
      s.length = v[1] - 2.0 * v[0];  // FCL's capsule length excludes the caps
    } else {
      s.length = v[1];
    }
    s.X_FS.translation() = Vector3(0.0, 0.0, 0.5 * v[1]);
    return s;
  }
  if (kind == "cone") {
    const std::vector<double> v = lengths(label, values, 3);
    if (!(v[0] >= 0.0 && v[1] >= 0.0 && std::max(v[0], v[1]) > 0.0)) {
      throw UsageError(label + ": expected radii >= 0, not both 0");
    }
    require_positive(label, "a length", v[2]);
    s.kind = ShapeSpec::Kind::kCone;
    s.radius = v[0];
    s.radius_top = v[1];
    s.length = v[2];
    s.X_FS.translation() = Vector3(0.0, 0.0, 0.5 * v[2]);
    return s;
  }
  if (kind == "box") {
    const std::vector<double> v = lengths(label, values, 3);
    for (double x : v) require_positive(label, "box sizes", x);
    s.kind = ShapeSpec::Kind::kBox;
    s.size = Vector3(v[0], v[1], v[2]);
    s.X_FS.translation() = Vector3(0.0, 0.0, 0.5 * v[2]);
    return s;
  }
  if (kind == "sphere") {
    const std::size_t n = count_values(values) >= 2 ? 2 : 1;
    const std::vector<double> v = lengths(label, values, n);
    require_positive(label, "a radius", v[0]);
    s.kind = ShapeSpec::Kind::kSphere;
    s.radius = v[0];
    s.X_FS.translation() = Vector3(0.0, 0.0, n == 2 ? v[1] : v[0]);
    return s;
  }
  throw UsageError(label + ": unknown shape '" + kind +
                   "'; expected cylinder, cone, capsule, box, sphere or mesh");
}

ShapeSpec parse_obstacle_spec(const std::string& text, const std::string& mesh_units) {
  const auto [kind, values] =
      split_spec("--obstacle", text, "box:CX,CY,CZ,SX,SY,SZ[,RX,RY,RZ] or mesh:FILE");
  std::string label = "--obstacle '";
  label.append(text).append("'");
  ShapeSpec s;
  s.source = "--obstacle " + text;
  if (kind == "mesh") {
    s.kind = ShapeSpec::Kind::kMesh;
    s.mesh = load_mesh("--obstacle " + values, values,
                       parse_length_unit("--obstacle-units", mesh_units));
    return s;
  }
  if (kind == "box") {
    const std::size_t n = count_values(values);
    if (n != 6 && n != 9) {
      throw UsageError(label + ": expected 6 or 9 values (CX,CY,CZ,SX,SY,SZ[,RX,RY,RZ]), got " +
                       std::to_string(n));
    }
    std::vector<Quantity> kinds(n, Quantity::kLength);
    for (std::size_t i = 6; i < n; ++i) kinds[i] = Quantity::kAngle;
    const std::vector<double> v = parse_list(label, values, kinds);
    for (int i = 3; i < 6; ++i)
      require_positive(label, "box sizes", v[static_cast<std::size_t>(i)]);
    s.kind = ShapeSpec::Kind::kBox;
    s.size = Vector3(v[3], v[4], v[5]);
    s.X_FS.translation() = Vector3(v[0], v[1], v[2]);
    if (n == 9) s.X_FS.linear() = rotation_from_vector(Vector3(v[6], v[7], v[8]));
    return s;
  }
  throw UsageError(label + ": unknown shape '" + kind + "'; expected box or mesh");
}

std::shared_ptr<const solvers::CollisionScene> build_collision_scene(const RobotModel& robot,
                                                                     const CollisionFlags& f,
                                                                     const Isometry3& X_TC) {
  solvers::CollisionSceneSpec spec;
  for (const std::string& t : f.tools) spec.tool.shapes.push_back(parse_tool_spec(t, f.tool_units));
  spec.tool.X_TC = X_TC;
  spec.tool.tip_allowance = parse_scalar("--tip-allowance", f.tip_allowance, Quantity::kLength);
  if (spec.tool.tip_allowance < 0.0) {
    throw UsageError("--tip-allowance: expected a length >= 0, got '" + f.tip_allowance + "'");
  }
  spec.margin = parse_scalar("--margin", f.margin, Quantity::kLength);
  if (spec.margin < 0.0)
    throw UsageError("--margin: expected a length >= 0, got '" + f.margin + "'");
  if (!f.part.empty()) {
    spec.part = load_mesh("--part", f.part, parse_length_unit("--part-units", f.part_units));
    if (!f.part_pose.empty()) spec.X_BP = pose_from_vector(parse_pose("--part-pose", f.part_pose));
  } else if (!f.part_pose.empty()) {
    throw UsageError("--part-pose: expected --part as well, got no part");
  }
  if (!f.table.empty()) spec.table_z = parse_scalar("--table", f.table, Quantity::kLength);
  int k = 0;
  for (const std::string& o : f.obstacles) {
    solvers::ObstacleSpec ob;
    ob.name = "obstacle_" + std::to_string(++k);
    ob.shape = parse_obstacle_spec(o, f.obstacle_units);
    spec.obstacles.push_back(std::move(ob));
  }
  for (const std::string& a : f.allow) {
    const std::size_t colon = a.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == a.size()) {
      throw UsageError("--allow: expected A:B (two body names), got '" + a + "'");
    }
    spec.allowed_pairs.emplace_back(a.substr(0, colon), a.substr(colon + 1));
  }
  spec.self_collision = !f.no_self_collision;
  spec.self_margin = parse_scalar("--self-margin", f.self_margin, Quantity::kLength);
  if (spec.self_margin < 0.0) {
    throw UsageError("--self-margin: expected a length >= 0, got '" + f.self_margin + "'");
  }
  spec.self_activation = parse_scalar("--self-activation", f.self_activation, Quantity::kLength);
  if (!(spec.self_activation > 0.0)) {
    throw UsageError("--self-activation: expected a length > 0, got '" + f.self_activation + "'");
  }
  if (f.link_geometry == "hull") {
    spec.link_geometry = solvers::LinkGeometry::kHull;
  } else if (f.link_geometry == "mesh") {
    spec.link_geometry = solvers::LinkGeometry::kMesh;
  } else {
    throw UsageError("--link-geometry: expected hull or mesh, got '" + f.link_geometry + "'");
  }
  if (f.bvh == "obbrss") {
    spec.bvh = solvers::BvhKind::kObbRss;
  } else if (f.bvh == "rss") {
    spec.bvh = solvers::BvhKind::kRss;
  } else if (f.bvh == "kios") {
    spec.bvh = solvers::BvhKind::kKios;
  } else {
    throw UsageError("--bvh: expected obbrss, rss or kios, got '" + f.bvh + "'");
  }
  try {
    return solvers::CollisionScene::build(robot, spec);
  } catch (const solvers::CollisionSceneError& e) {
    const std::string what = e.what();
    if (what.rfind("allowed pair", 0) == 0) throw UsageError("--allow: " + what);
    throw UsageError(what);
  }
}

}  // namespace urcam::cli
