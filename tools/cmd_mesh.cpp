#include "cmd_mesh.hpp"

#include <array>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_parse.hpp"
#include "urcam/core/mesh.hpp"

namespace urcam::cli {
namespace {

using json = nlohmann::ordered_json;

struct MeshArgs {
  std::string part;
  std::string units = "mm";
  std::string up = "z";
  std::string feature_angle = "30deg";
  std::optional<std::string> weld_tolerance;
  std::optional<std::string> outside;
  std::optional<std::string> outside_direction;
  bool json = false;
};

Vector3 parse_point(const char* flag, const std::string& text) {
  static constexpr std::array<Quantity, 3> kKinds{Quantity::kLength, Quantity::kLength,
                                                  Quantity::kLength};
  const std::vector<double> v = parse_list(flag, text, kKinds);
  return {v[0], v[1], v[2]};
}

json vec_json(const Vector3& v) { return json::array({v.x(), v.y(), v.z()}); }

std::string vec_text(const Vector3& v) {
  std::string s = format_fixed(v.x(), 6);
  s.append(", ").append(format_fixed(v.y(), 6)).append(", ").append(format_fixed(v.z(), 6));
  return s;
}

int run_mesh(const MeshArgs& args, std::ostream& out) {
  MeshLoadOptions options;
  options.units = parse_length_unit("--units", args.units);
  options.up = parse_up_axis("--up", args.up);
  options.build.feature_angle =
      parse_scalar("--feature-angle", args.feature_angle, Quantity::kAngle);
  if (!(options.build.feature_angle >= 0.0 && options.build.feature_angle <= 3.14159265358979)) {
    throw UsageError("--feature-angle: expected an angle in [0, 180deg], got '" +
                     args.feature_angle + "'");
  }
  if (args.weld_tolerance) {
    options.build.weld_tolerance =
        parse_scalar("--weld-tolerance", *args.weld_tolerance, Quantity::kNumber);
    if (!(options.build.weld_tolerance >= 0.0)) {
      throw UsageError("--weld-tolerance: expected a number >= 0, got '" + *args.weld_tolerance +
                       "'");
    }
  }
  if (args.outside) options.build.outside_point = parse_point("--outside", *args.outside);
  if (args.outside_direction) {
    const Vector3 d = parse_point("--outside-direction", *args.outside_direction);
    if (!(d.norm() > 0.0)) {
      throw UsageError("--outside-direction: expected a non-zero direction, got '" +
                       *args.outside_direction + "'");
    }
    options.build.outside_direction = d;
  }

  const MeshLoadResult r = load_stl(args.part, options);
  if (!r.ok()) throw UsageError(r.message);
  const TriangleMesh& m = r.mesh;
  const MeshReport& rep = r.report;
  const Vector3 size = m.bbox_max() - m.bbox_min();
  const char* format = r.format == StlFormat::kAscii ? "ascii" : "binary";

  if (args.json) {
    json j;
    j["file"] = args.part;
    j["format"] = format;
    j["triangles_read"] = rep.triangles_read;
    j["triangles"] = rep.triangles_kept;
    j["vertices_read"] = rep.vertices_read;
    j["vertices"] = rep.vertices_welded;
    j["weld_distance_m"] = rep.weld_distance;
    j["degenerate_removed"] = rep.degenerate_removed;
    j["zero_area_removed"] = rep.zero_area_removed;
    j["duplicate_faces_removed"] = rep.duplicate_faces_removed;
    j["bbox_min_m"] = vec_json(m.bbox_min());
    j["bbox_max_m"] = vec_json(m.bbox_max());
    j["size_m"] = vec_json(size);
    j["closed"] = m.closed();
    j["components"] = rep.components;
    j["closed_components"] = rep.closed_components;
    j["boundary_edges"] = rep.boundary_edges;
    j["non_manifold_edges"] = rep.non_manifold_edges;
    j["flipped_triangles"] = rep.flipped_triangles;
    j["orientation_conflicts"] = rep.orientation_conflicts;
    j["vertex_normals"] = rep.vertex_normals;
    j["volume_m3"] = rep.closed_components > 0 ? json(m.volume()) : json(nullptr);
    j["trailing_bytes"] = r.trailing_bytes;
    out << j.dump(2) << '\n';
    return kExitOk;
  }
  out << args.part << ": " << format << " STL\n";
  out << "triangles: " << rep.triangles_read << " read, " << rep.triangles_kept << " kept ("
      << rep.degenerate_removed << " degenerate, " << rep.zero_area_removed << " zero-area, "
      << rep.duplicate_faces_removed << " duplicate faces removed)\n";
  out << "vertices: " << rep.vertices_welded << " after welding " << rep.vertices_read
      << " corners (tolerance " << format_fixed(rep.weld_distance * 1e9, 3) << " nm)\n";
  out << "bounding box (m): min " << vec_text(m.bbox_min()) << ", max " << vec_text(m.bbox_max())
      << ", size " << vec_text(size) << '\n';
  out << "surface: " << (m.closed() ? "closed" : "open") << ", " << rep.components
      << (rep.components == 1 ? " component" : " components") << " (" << rep.closed_components
      << " closed), " << rep.boundary_edges << " boundary edges, " << rep.non_manifold_edges
      << " non-manifold edges\n";
  out << "orientation: " << rep.flipped_triangles << " triangles flipped, "
      << rep.orientation_conflicts << " conflicting edges; " << rep.vertex_normals
      << " vertex normals\n";
  if (rep.closed_components > 0) {
    out << "volume: " << format_fixed(m.volume() * 1e6, 3) << " cm^3 (" << rep.closed_components
        << " closed components)\n";
  }
  if (r.trailing_bytes > 0) out << "note: " << r.trailing_bytes << " trailing bytes ignored\n";
  return kExitOk;
}

}  // namespace

CommandRunner add_mesh_command(CLI::App& app) {
  auto args = std::make_shared<MeshArgs>();
  CLI::App* cmd = app.add_subcommand(
      "mesh-info", "Read an STL part, clean it up and report its size, defects and normals");
  cmd->add_option("part", args->part, "STL file (binary or ASCII, detected by content)")
      ->required();
  cmd->add_option("--units", args->units, "Unit of the file's numbers: mm (default), cm, m, in");
  cmd->add_option("--up", args->up, "The file's up axis: z (default) or y (rotated to z-up)");
  cmd->add_option("--feature-angle", args->feature_angle,
                  "Split vertex normals across edges sharper than this (default 30deg)");
  cmd->add_option("--weld-tolerance", args->weld_tolerance,
                  "Weld vertices closer than this x the bounding-box diagonal (default 1e-9)");
  cmd->add_option("--outside", args->outside,
                  "Point x,y,z (m, part frame) that open sheets' normals face");
  cmd->add_option("--outside-direction", args->outside_direction,
                  "Direction x,y,z that open sheets' normals point along")
      ->excludes("--outside");
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->footer("Exit codes: 0 ok, 2 bad flags or bad file, 1 unexpected failure. See docs/mesh.md.");
  return [args](std::ostream& out) { return run_mesh(*args, out); };
}

}  // namespace urcam::cli
