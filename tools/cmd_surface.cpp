#include "cmd_surface.hpp"

#include <array>
#include <cstdint>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_parse.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/path_poses.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/surface_path.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/solvers/mesh_query.hpp"

namespace urcam::cli {
namespace {

struct SurfaceArgs {
  std::string part;
  std::vector<std::string> picks;
  std::vector<std::int64_t> pick_nodes;
  std::optional<std::string> picks_file;
  std::string output;
  std::string units = "mm";
  std::string up = "z";
  std::string feature_angle = "30deg";
  std::optional<std::string> part_pose;
  std::string method = "geodesic";
  std::string step = "2mm";
  std::string lead_angle = "0";
  std::string work_angle = "0";
  std::string standoff = "0";
  std::string pick_tolerance = "1mm";
  std::string seam_tolerance = "2mm";
};

constexpr std::array<Quantity, 3> kPointKinds{Quantity::kLength, Quantity::kLength,
                                              Quantity::kLength};

Vector3 parse_point(const std::string& flag, const std::string& text) {
  const std::vector<double> v = parse_list(flag, text, kPointKinds);
  return {v[0], v[1], v[2]};
}

std::vector<Vector3> read_picks_file(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw UsageError(file + ": cannot read the picks file");
  std::vector<Vector3> picks;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    // A header row (x,y,z) is allowed as the first non-empty line.
    if (picks.empty() && (line[first] == 'x' || line[first] == 'X')) continue;
    std::string where = file;
    where.append(":").append(std::to_string(number));
    picks.push_back(parse_point(where, line));
  }
  return picks;
}

SurfaceMethod parse_method(const std::string& text) {
  if (text == "geodesic") return SurfaceMethod::kGeodesic;
  if (text == "plane") return SurfaceMethod::kPlane;
  if (text == "paper") return SurfaceMethod::kPaper;
  if (text == "seam") return SurfaceMethod::kSeam;
  throw UsageError("--method: expected geodesic, plane, paper or seam, got '" + text + "'");
}

int run_surface(const SurfaceArgs& a, std::ostream& out) {
  const int sources =
      (a.picks.empty() ? 0 : 1) + (a.pick_nodes.empty() ? 0 : 1) + (a.picks_file ? 1 : 0);
  if (sources != 1) {
    throw UsageError("expected picks from exactly one of --pick, --pick-node, --picks, got " +
                     std::to_string(sources));
  }
  MeshLoadOptions lo;
  lo.units = parse_length_unit("--units", a.units);
  lo.up = parse_up_axis("--up", a.up);
  lo.build.feature_angle = parse_scalar("--feature-angle", a.feature_angle, Quantity::kAngle);
  if (!(lo.build.feature_angle >= 0.0 && lo.build.feature_angle <= std::numbers::pi)) {
    throw UsageError("--feature-angle: expected an angle in [0, 180deg], got '" + a.feature_angle +
                     "'");
  }
  SurfacePathOptions po;
  po.method = parse_method(a.method);
  po.step = parse_scalar("--step", a.step, Quantity::kLength);
  if (!(po.step > 0.0)) throw UsageError("--step: expected a length > 0, got '" + a.step + "'");
  PathPoseOptions pp;
  pp.lead_angle = parse_scalar("--lead-angle", a.lead_angle, Quantity::kAngle);
  pp.work_angle = parse_scalar("--work-angle", a.work_angle, Quantity::kAngle);
  for (const auto& [flag, v, text] : {std::tuple{"--lead-angle", pp.lead_angle, a.lead_angle},
                                      std::tuple{"--work-angle", pp.work_angle, a.work_angle}}) {
    if (!(std::abs(v) < 0.5 * std::numbers::pi)) {
      throw UsageError(std::string(flag) + ": expected an angle in (-90deg, 90deg), got '" + text +
                       "'");
    }
  }
  pp.standoff = parse_scalar("--standoff", a.standoff, Quantity::kLength);
  if (a.part_pose) pp.X_BP = pose_from_vector(parse_pose("--part-pose", *a.part_pose));
  po.seam_tolerance = parse_scalar("--seam-tolerance", a.seam_tolerance, Quantity::kLength);
  if (!(po.seam_tolerance >= 0.0)) {
    throw UsageError("--seam-tolerance: expected a length >= 0, got '" + a.seam_tolerance + "'");
  }
  const double tolerance = parse_scalar("--pick-tolerance", a.pick_tolerance, Quantity::kLength);
  if (!(tolerance >= 0.0)) {
    throw UsageError("--pick-tolerance: expected a length >= 0, got '" + a.pick_tolerance + "'");
  }

  std::vector<Vector3> points;
  for (std::size_t i = 0; i < a.picks.size(); ++i) {
    points.push_back(parse_point("--pick " + std::to_string(i + 1), a.picks[i]));
  }
  if (a.picks_file) points = read_picks_file(*a.picks_file);
  const std::size_t count = a.pick_nodes.empty() ? points.size() : a.pick_nodes.size();
  if (count < 2) {
    throw UsageError("expected at least 2 picks, got " + std::to_string(count));
  }

  const MeshLoadResult loaded = load_stl(a.part, lo);
  if (!loaded.ok()) throw UsageError(loaded.message);
  const TriangleMesh& mesh = loaded.mesh;
  const SurfaceTopology topology(mesh);
  const MeshClosestPointIndex index(mesh);

  std::vector<SurfacePoint> picks;
  if (!a.pick_nodes.empty()) {
    for (std::size_t i = 0; i < a.pick_nodes.size(); ++i) {
      const std::int64_t id = a.pick_nodes[i];
      if (id < 0 || static_cast<std::uint64_t>(id) >= mesh.vertices().size()) {
        throw UsageError("--pick-node " + std::to_string(i + 1) + ": expected a node id in 0.." +
                         std::to_string(mesh.vertices().size() - 1) +
                         " (mesh-info counts them), got " + std::to_string(id));
      }
      picks.push_back(surface_point_at_vertex(topology, static_cast<std::uint32_t>(id)));
    }
  } else {
    const SnapResult snap = snap_picks(index, points, tolerance);
    if (!snap.ok()) throw UsageError(a.part + ": " + snap.message);
    picks = snap.picks;
  }
  po.project = [&index](const Vector3& p) { return index.closest_point(p).point; };

  const SurfaceToolpath tp = plan_surface_toolpath(topology, picks, po, pp);
  if (tp.path.status == SurfacePathStatus::kSeamPickOff) {
    throw UsageError(a.part + ": " + to_string(po.method) + ": " + tp.path.message);
  }
  if (!tp.ok()) throw Unreachable(a.part + ": " + to_string(po.method) + ": " + tp.path.message);
  write_file_atomically(a.output, format_trajectory_csv(tp.trajectory));

  const MeshReport& rep = loaded.report;
  out << a.part << ": " << rep.triangles_kept << " triangles, " << rep.vertices_welded
      << " nodes; defects: " << rep.boundary_edges << " boundary edges, " << rep.non_manifold_edges
      << " non-manifold edges, " << rep.components
      << (rep.components == 1 ? " component" : " components") << ", " << rep.degenerate_removed
      << " degenerate + " << rep.zero_area_removed << " zero-area + " << rep.duplicate_faces_removed
      << " duplicate faces removed\n";
  out << "method: " << to_string(po.method) << ", " << picks.size() << " picks, step "
      << format_fixed(po.step * 1e3, 3) << " mm\n";
  if (po.method == SurfaceMethod::kSeam) {
    out << "seam: " << tp.path.stats.seam_edges << " seam edges ("
        << tp.path.stats.seam_contact_edges << " contact edges between components), picks moved "
        << "onto the seam by up to " << format_fixed(tp.path.stats.max_seam_snap * 1e3, 3)
        << " mm\n";
  }
  out << "length: " << format_fixed(tp.path.length * 1e3, 3) << " mm (segments";
  for (double s : tp.path.segment_lengths) out << ' ' << format_fixed(s * 1e3, 3);
  out << " mm)\n";
  out << "waypoints: " << tp.trajectory.waypoints.size() << " (" << tp.path.exact.size()
      << " exact path points, " << tp.path.stats.feature_crossings << " feature-edge crossings)\n";
  out << "largest normal change: "
      << format_fixed(tp.poses.max_normal_change * 180.0 / std::numbers::pi, 3)
      << " deg (waypoints "
      << (tp.poses.max_normal_change_index == 0 ? 0 : tp.poses.max_normal_change_index - 1)
      << " -> " << tp.poses.max_normal_change_index << ")\n";
  if (tp.poses.reversed_frames > 0) {
    out << "note: " << tp.poses.reversed_frames
        << " frames keep X against the travel direction (cusps; no 180 deg flips)\n";
  }
  if (tp.path.stats.fallback_segments > 0 || tp.path.stats.pass_cap_hits > 0) {
    out << "note: " << tp.path.stats.fallback_segments
        << " segments left as edge paths (non-manifold), " << tp.path.stats.pass_cap_hits
        << " segments not fully straightened\n";
  }
  out << "wrote " << a.output << '\n';
  return kExitOk;
}

}  // namespace

CommandRunner add_surface_command(CLI::App& app) {
  auto args = std::make_shared<SurfaceArgs>();
  CLI::App* cmd = app.add_subcommand(
      "surface", "A path on an STL part between picked points, with tool poses (Table 2 CSV)");
  cmd->add_option("part", args->part, "STL file (binary or ASCII)")->required();
  cmd->add_option("--pick", args->picks,
                  "Point x,y,z on the part (part frame, m; units allowed: 10mm,...); repeat");
  cmd->add_option("--pick-node", args->pick_nodes,
                  "Mesh node id (after welding, as the paper's node picks); repeat");
  cmd->add_option("--picks", args->picks_file,
                  "CSV file of picks, one x,y,z per line ('#' comments, optional x,y,z header)");
  cmd->add_option("-o,--output", args->output, "Output trajectory CSV (Table 2)")->required();
  cmd->add_option("--units", args->units, "Unit of the STL's numbers: mm (default), cm, m, in");
  cmd->add_option("--up", args->up, "The file's up axis: z (default) or y");
  cmd->add_option("--feature-angle", args->feature_angle,
                  "Normals switch across edges sharper than this (default 30deg)");
  cmd->add_option("--part-pose", args->part_pose,
                  "Pose of the part in the robot base x,y,z,rx,ry,rz (default identity)");
  cmd->add_option("--method", args->method,
                  "geodesic (default: shortest on the surface), plane (section through the "
                  "picks), paper (the seed paper's node bisection) or seam (follow concave "
                  "feature edges, e.g. an inner corner or a tube's foot on a plate; tool Z "
                  "bisects the two faces)");
  cmd->add_option("--step", args->step, "Waypoint spacing along the path (default 2mm)");
  cmd->add_option("--lead-angle", args->lead_angle,
                  "Tool tilt about its Y axis, push (+) / drag (-) (default 0)");
  cmd->add_option("--work-angle", args->work_angle, "Tool tilt about its X axis (default 0)");
  cmd->add_option("--standoff", args->standoff,
                  "TCP offset away from the surface along the normal (default 0)");
  cmd->add_option("--pick-tolerance", args->pick_tolerance,
                  "Largest distance of a pick from the part (default 1mm)");
  cmd->add_option("--seam-tolerance", args->seam_tolerance,
                  "--method seam: largest distance of a pick from a concave feature edge "
                  "(default 2mm)");
  cmd->footer(
      "Exit codes: 0 ok, 2 bad flags, file or pick, 3 picks not joined, 1 unexpected failure. "
      "See docs/surface.md.");
  return [args](std::ostream& out) { return run_surface(*args, out); };
}

}  // namespace urcam::cli
