#include "cmd_pick.hpp"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_parse.hpp"
#include "urcam/core/file_io.hpp"
#include "urcam/core/html_report.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/surface_path.hpp"

#if URCAM_HAVE_HTTPLIB
#include <httplib.h>
#endif

namespace urcam::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct PickArgs {
  std::string part;
  std::string units = "mm";
  std::string up = "z";
  std::optional<std::string> part_pose;
  std::string out = ".";
  std::string method = "geodesic";
  std::string step = "2mm";
  int port = 0;
};

/// Largest request body (bytes) and pick count the server accepts.
constexpr std::size_t kMaxBody = 1 << 20;
constexpr std::size_t kMaxPicks = 1000;
/// A pick farther than this from its face (m) is "off the part".
constexpr double kMaxPickDistance = 1e-3;

/// A request the server refuses with 400 and this message.
class BadRequest : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The part and what the requests need, shared read-only by the server threads.
struct Picker {
  TriangleMesh mesh;
  std::unique_ptr<SurfaceTopology> topology;
  SurfacePathOptions options;
  std::string method_name;
  std::string part_file;
  std::string units;
  std::string up;
  Vector6 part_pose = Vector6::Zero();
  fs::path out;
};

/// Validated, snapped picks of a request body {"picks": [{"face": F, "p": [x, y, z]}, ...],
/// "snap": "surface"|"node"}.
std::vector<SurfacePoint> parse_picks(const Picker& picker, const std::string& body) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::parse_error& e) {
    throw BadRequest(std::string("request body is not JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("picks") || !j["picks"].is_array()) {
    throw BadRequest("expected a JSON object with an array 'picks'");
  }
  std::string snap = "surface";
  if (j.contains("snap")) {
    if (!j["snap"].is_string()) throw BadRequest("snap: expected \"surface\" or \"node\"");
    snap = j["snap"].get<std::string>();
    if (snap != "surface" && snap != "node") {
      throw BadRequest("snap: expected \"surface\" or \"node\", got \"" + snap + "\"");
    }
  }
  const json& picks = j["picks"];
  if (picks.size() > kMaxPicks) {
    throw BadRequest("expected at most " + std::to_string(kMaxPicks) + " picks, got " +
                     std::to_string(picks.size()));
  }
  std::vector<SurfacePoint> out;
  const std::size_t faces = picker.mesh.triangles().size();
  for (std::size_t i = 0; i < picks.size(); ++i) {
    const json& e = picks[i];
    const std::string where = "pick " + std::to_string(i + 1);
    if (!e.is_object() || !e.contains("face") || !e["face"].is_number_integer() ||
        !e.contains("p") || !e["p"].is_array() || e["p"].size() != 3) {
      throw BadRequest(where + ": expected {\"face\": integer, \"p\": [x, y, z]}");
    }
    const long long face = e["face"].get<long long>();
    if (face < 0 || static_cast<std::size_t>(face) >= faces) {
      throw BadRequest(where + ": face " + std::to_string(face) + " is not on the part (" +
                       std::to_string(faces) + " faces)");
    }
    Vector3 p;
    for (int c = 0; c < 3; ++c) {
      if (!e["p"][static_cast<std::size_t>(c)].is_number()) {
        throw BadRequest(where + ": p: expected 3 numbers (m, part frame)");
      }
      p[c] = e["p"][static_cast<std::size_t>(c)].get<double>();
      if (!std::isfinite(p[c])) throw BadRequest(where + ": p: expected finite numbers");
    }
    SurfacePoint s = surface_point_in_face(picker.mesh, static_cast<std::uint32_t>(face), p);
    const double off = (surface_position(picker.mesh, s) - p).norm();
    if (off > kMaxPickDistance) {
      throw BadRequest(where + " is off the part: " + format_fixed(off * 1000.0, 3) +
                       " mm from face " + std::to_string(face) + " (at most " +
                       format_fixed(kMaxPickDistance * 1000.0, 3) + " mm)");
    }
    if (snap == "node") {
      const Triangle& t = picker.mesh.triangles()[static_cast<std::size_t>(face)];
      std::uint32_t best = t[0];
      for (const std::uint32_t v : t) {
        if ((picker.mesh.vertices()[v] - p).norm() < (picker.mesh.vertices()[best] - p).norm()) {
          best = v;
        }
      }
      s = surface_point_at_vertex(*picker.topology, best);
    }
    out.push_back(s);
  }
  return out;
}

json point_json(const Vector3& p) { return json::array({p.x(), p.y(), p.z()}); }

json path_response(const Picker& picker, const std::vector<SurfacePoint>& picks) {
  json r;
  r["picks"] = json::array();
  for (const SurfacePoint& s : picks) {
    r["picks"].push_back({{"face", s.face}, {"p", point_json(surface_position(picker.mesh, s))}});
  }
  r["path"] = json::array();
  r["length"] = 0.0;
  r["message"] = "";
  if (picks.size() >= 2) {
    const SurfacePath path = find_surface_path(*picker.topology, picks, picker.options);
    if (!path.ok()) {
      r["message"] = path.message;
    } else {
      for (const SurfacePathPoint& q : path.points) {
        r["path"].push_back(
            json::array({q.p_P.x(), q.p_P.y(), q.p_P.z(), q.n_P.x(), q.n_P.y(), q.n_P.z()}));
      }
      r["length"] = path.length;
    }
  }
  return r;
}

// picks.csv (part frame, m) and a job-file snippet (docs/job-file.md) in the output folder.
std::vector<std::string> save_picks(const Picker& picker, const std::vector<SurfacePoint>& picks) {
  if (picks.size() < 2)
    throw BadRequest("expected at least 2 picks to save, got " + std::to_string(picks.size()));
  std::string csv = "index,x,y,z,face\n";
  std::string list;
  for (std::size_t i = 0; i < picks.size(); ++i) {
    const Vector3 p = surface_position(picker.mesh, picks[i]);
    csv.append(std::to_string(i)).append(",");
    csv.append(format_fixed(p.x(), 9)).append(",").append(format_fixed(p.y(), 9)).append(",");
    csv.append(format_fixed(p.z(), 9)).append(",").append(std::to_string(picks[i].face));
    csv.append("\n");
    list.append(i == 0 ? "" : ", ").append("[").append(format_fixed(p.x(), 9)).append(", ");
    list.append(format_fixed(p.y(), 9)).append(", ").append(format_fixed(p.z(), 9)).append("]");
  }
  std::string yaml =
      "# urcam pick: paste into a job file (docs/job-file.md); picks in m, part frame\n";
  yaml.append("part:\n  mesh: ").append(json(picker.part_file).dump()).append("\n");
  yaml.append("  units: ").append(picker.units).append("\n  up: ").append(picker.up);
  yaml.append("\n  pose: [");
  for (int c = 0; c < 6; ++c) {
    yaml.append(c == 0 ? "" : ", ").append(format_fixed(picker.part_pose[c], 9));
  }
  yaml.append("]\npath:\n  source: surface\n  method: ").append(picker.method_name);
  yaml.append("\n  step: ").append(format_fixed(picker.options.step, 9));
  yaml.append("\n  picks: [").append(list).append("]\n");
  const fs::path csv_file = picker.out / "picks.csv";
  const fs::path yaml_file = picker.out / "job-snippet.yaml";
  write_file_atomically(csv_file, csv);
  write_file_atomically(yaml_file, yaml);
  return {csv_file.string(), yaml_file.string()};
}

int run_pick(const PickArgs& args, std::ostream& out) {
  auto picker = std::make_shared<Picker>();
  MeshLoadOptions mo;
  mo.units = parse_length_unit("--units", args.units);
  mo.up = parse_up_axis("--up", args.up);
  MeshLoadResult loaded = load_stl(args.part, mo);
  if (!loaded.ok()) throw UsageError(loaded.message);
  picker->mesh = std::move(loaded.mesh);
  picker->topology = std::make_unique<SurfaceTopology>(picker->mesh);
  picker->part_file = args.part;
  picker->units = args.units;
  picker->up = args.up;
  if (args.part_pose) picker->part_pose = parse_pose("--part-pose", *args.part_pose);
  if (args.method == "geodesic") {
    picker->options.method = SurfaceMethod::kGeodesic;
  } else if (args.method == "plane") {
    picker->options.method = SurfaceMethod::kPlane;
  } else {
    throw UsageError("--method: expected geodesic or plane, got '" + args.method + "'");
  }
  picker->method_name = args.method;
  picker->options.step = parse_scalar("--step", args.step, Quantity::kLength);
  if (!(picker->options.step > 0.0)) {
    throw UsageError("--step: expected a length > 0, got '" + args.step + "'");
  }
  if (!fs::is_directory(args.out)) {
    throw UsageError("--out: '" + args.out + "' is not a folder");
  }
  picker->out = args.out;
  if (args.port < 0 || args.port > 65535) {
    throw UsageError("--port: expected 0..65535, got " + std::to_string(args.port));
  }
  const HtmlReport page =
      build_picker_page(picker->mesh, "urcam pick: " + fs::path(args.part).filename().string());
  if (page.status == HtmlReportStatus::kAssetsMissing) throw std::runtime_error(page.message);
  if (!page.ok()) throw UsageError(page.message);

#if URCAM_HAVE_HTTPLIB
  httplib::Server server;
  server.set_payload_max_length(kMaxBody);
  std::mutex mutex;  // the surface-path code is read-only, but one request at a time is plenty
  const std::string html = page.html;
  server.Get("/", [&html](const httplib::Request&, httplib::Response& res) {
    res.set_content(html, "text/html; charset=utf-8");
  });
  auto handle = [&](const httplib::Request& req, httplib::Response& res, auto&& fn) {
    try {
      const std::lock_guard<std::mutex> lock(mutex);
      res.set_content(fn(req).dump(), "application/json");
    } catch (const BadRequest& e) {
      res.status = 400;
      res.set_content(json{{"error", e.what()}}.dump(), "application/json");
    } catch (const std::exception& e) {
      res.status = 500;
      res.set_content(json{{"error", std::string("internal error: ") + e.what()}}.dump(),
                      "application/json");
    }
  };
  server.Post("/api/path", [&](const httplib::Request& req, httplib::Response& res) {
    handle(req, res, [&](const httplib::Request& r) {
      return path_response(*picker, parse_picks(*picker, r.body));
    });
  });
  server.Post("/api/save", [&](const httplib::Request& req, httplib::Response& res) {
    handle(req, res, [&](const httplib::Request& r) {
      return json{{"files", save_picks(*picker, parse_picks(*picker, r.body))}};
    });
  });
  server.Post("/api/quit", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content("{\"ok\":true}", "application/json");
    server.stop();
  });
  int port = args.port;
  if (port == 0) {
    port = server.bind_to_any_port("127.0.0.1");
  } else if (!server.bind_to_port("127.0.0.1", port)) {
    port = -1;
  }
  if (port < 0) {
    throw UsageError("--port: cannot listen on 127.0.0.1:" + std::to_string(args.port));
  }
  out << "urcam pick: " << picker->mesh.triangles().size()
      << " triangles; open http://127.0.0.1:" << port
      << "/ (Quit in the page stops the server); saves go to " << picker->out.string() << std::endl;
  if (!server.listen_after_bind())
    throw std::runtime_error("the HTTP server stopped with an error");
  out << "urcam pick: stopped\n";
  return kExitOk;
#else
  (void)out;
  throw std::runtime_error(
      "this urcam was built without cpp-httplib: install libcpp-httplib-dev "
      "(scripts/install-deps.sh), re-run CMake and rebuild");
#endif
}

}  // namespace

CommandRunner add_pick_command(CLI::App& app) {
  auto args = std::make_shared<PickArgs>();
  CLI::App* cmd = app.add_subcommand(
      "pick", "Pick a surface path on a part in the browser (local server on 127.0.0.1)");
  cmd->add_option("part", args->part, "Part mesh (STL)")->required();
  cmd->add_option("--units", args->units, "Unit of the file's numbers: mm (default), cm, m, in");
  cmd->add_option("--up", args->up, "The file's up axis: z (default) or y");
  cmd->add_option("--part-pose", args->part_pose,
                  "Pose of the part in Base x,y,z,rx,ry,rz, written to the job snippet");
  cmd->add_option("--out", args->out, "Folder for picks.csv and job-snippet.yaml. Default: .");
  cmd->add_option("--method", args->method, "Surface path method: geodesic (default) or plane");
  cmd->add_option("--step", args->step, "Path point spacing. Default: 2mm");
  cmd->add_option("--port", args->port, "TCP port on 127.0.0.1; 0 (default): any free port");
  return [args](std::ostream& out) { return run_pick(*args, out); };
}

}  // namespace urcam::cli
