// The HTML report: kinematics per sample in C++, written as JSON into a page template with the
// three.js bundle (both compiled in from tools/web at build time, html_report_assets.cpp).
#include "urcam/core/html_report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string_view>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "urcam/core/kinematic_chain.hpp"

namespace urcam {

namespace detail {
// Defined in the generated html_report_assets.cpp (tools/web/embed_assets.cmake).
extern const bool kViewerAssetsAvailable;
extern const std::string_view kViewerTemplate;
extern const std::string_view kViewerBundle;
extern const std::string_view kPickerTemplate;
extern const std::string_view kPickerBundle;
}  // namespace detail

namespace {

constexpr std::string_view kDataMarker = "<!--URCAM_DATA-->";
constexpr std::string_view kScriptMarker = "<!--URCAM_SCRIPT-->";
constexpr int kPosesPerSample = kNumJoints + 2;  // L1..L6, flange, TCP
constexpr int kPositionDigits = 7;               // 0.1 µm
constexpr int kQuaternionDigits = 9;
constexpr int kValueDigits = 9;
constexpr int kMeshDigits = 6;  // 1 µm: far below what a screen shows

// Minimal JSON writer: numbers in fixed notation with trailing zeros trimmed (locale-free,
// deterministic), NaN/Inf as null, strings escaped so that no "</script" can appear.
class JsonWriter {
 public:
  std::string& str() { return out_; }

  void number(double v, int digits) {
    if (!std::isfinite(v)) {
      out_ += "null";
      return;
    }
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, digits);
    std::string_view s(buf, static_cast<std::size_t>(r.ptr - buf));
    if (s.find('.') != std::string_view::npos) {
      while (!s.empty() && s.back() == '0') s.remove_suffix(1);
      if (!s.empty() && s.back() == '.') s.remove_suffix(1);
    }
    if (s == "-0") s = "0";
    out_.append(s);
  }

  void integer(std::size_t v) { out_ += std::to_string(v); }

  void string(std::string_view s) {
    out_ += '"';
    for (const char c : s) {
      switch (c) {
        case '"':
          out_ += "\\\"";
          break;
        case '\\':
          out_ += "\\\\";
          break;
        case '\n':
          out_ += "\\n";
          break;
        case '\r':
          out_ += "\\r";
          break;
        case '\t':
          out_ += "\\t";
          break;
        case '<':
          out_ += "\\u003c";
          break;
        case '>':
          out_ += "\\u003e";
          break;
        case '&':
          out_ += "\\u0026";
          break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
            out_ += buf;
          } else {
            out_ += c;
          }
      }
    }
    out_ += '"';
  }

  void key(std::string_view k) {
    string(k);
    out_ += ':';
  }

  void pose(const Isometry3& X) {
    out_ += '[';
    pose_values(X);
    out_ += ']';
  }

  // px,py,pz,qx,qy,qz,qw without brackets.
  void pose_values(const Isometry3& X) {
    const Eigen::Quaterniond q(X.rotation());
    const double s = q.w() < 0.0 ? -1.0 : 1.0;  // canonical sign: w >= 0
    for (int i = 0; i < 3; ++i) {
      number(X.translation()[i], kPositionDigits);
      out_ += ',';
    }
    number(s * q.x(), kQuaternionDigits);
    out_ += ',';
    number(s * q.y(), kQuaternionDigits);
    out_ += ',';
    number(s * q.z(), kQuaternionDigits);
    out_ += ',';
    number(s * q.w(), kQuaternionDigits);
  }

  template <typename Range>
  void numbers(const Range& values, int digits) {
    out_ += '[';
    bool first = true;
    for (const double v : values) {
      if (!first) out_ += ',';
      first = false;
      number(v, digits);
    }
    out_ += ']';
  }

 private:
  std::string out_;
};

void write_mesh(JsonWriter& w, const std::vector<Vector3>& vertices,
                const std::vector<Triangle>& triangles, const Vector3& scale) {
  w.str() += "{\"positions\":[";
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (i > 0) w.str() += ',';
    for (int c = 0; c < 3; ++c) {
      if (c > 0) w.str() += ',';
      w.number(vertices[i][c] * scale[c], kMeshDigits);
    }
  }
  w.str() += "],\"indices\":[";
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    if (i > 0) w.str() += ',';
    w.integer(triangles[i][0]);
    w.str() += ',';
    w.integer(triangles[i][1]);
    w.str() += ',';
    w.integer(triangles[i][2]);
  }
  w.str() += "]}";
}

bool ends_with_stl(const std::string& file) {
  if (file.size() < 4) return false;
  std::string ext = file.substr(file.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".stl";
}

// Central difference of values over time (one-sided at the ends; 0 across equal times).
template <typename Value>
Value time_derivative(const std::vector<Value>& x, const std::vector<double>& t, std::size_t k,
                      const Value& zero) {
  const std::size_t n = x.size();
  if (n < 2) return zero;
  const std::size_t a = k == 0 ? 0 : k - 1;
  const std::size_t b = k + 1 < n ? k + 1 : n - 1;
  const double dt = t[b] - t[a];
  if (!(dt > 0.0)) return zero;
  return (x[b] - x[a]) / dt;
}

// Puts `data` and `script` into the template's markers. False when a marker is missing.
bool fill_template(std::string_view tpl, std::string_view data, std::string_view script,
                   std::string& html) {
  const std::size_t data_at = tpl.find(kDataMarker);
  const std::size_t script_at = tpl.find(kScriptMarker);
  if (data_at == std::string_view::npos || script_at == std::string_view::npos ||
      script_at < data_at) {
    return false;
  }
  html.clear();
  html.reserve(tpl.size() + data.size() + script.size());
  html.append(tpl.substr(0, data_at));
  html.append(data);
  html.append(tpl.substr(data_at + kDataMarker.size(), script_at - data_at - kDataMarker.size()));
  html.append(script);
  html.append(tpl.substr(script_at + kScriptMarker.size()));
  return true;
}

std::string format_number(double v, int digits) {
  JsonWriter w;
  w.number(v, digits);
  return w.str();
}

}  // namespace

const char* to_string(HtmlReportStatus status) {
  switch (status) {
    case HtmlReportStatus::kOk:
      return "ok";
    case HtmlReportStatus::kBadTrajectory:
      return "bad trajectory";
    case HtmlReportStatus::kBadRobotMesh:
      return "bad robot mesh";
    case HtmlReportStatus::kAssetsMissing:
      return "assets missing";
    case HtmlReportStatus::kInvalidOptions:
      return "invalid options";
  }
  return "unknown";
}

bool html_report_assets_available() { return detail::kViewerAssetsAvailable; }

HtmlReport build_html_report(const RobotModel& model, const Trajectory& trajectory,
                             const HtmlReportOptions& options) {
  HtmlReport report;
  auto fail = [&report](HtmlReportStatus status, std::string message) {
    report.status = status;
    report.message = std::move(message);
    return report;
  };
  const std::vector<Waypoint>& wps = trajectory.waypoints;
  const std::size_t n = wps.size();
  if (!(options.untimed_rate > 0.0) || !std::isfinite(options.untimed_rate)) {
    return fail(HtmlReportStatus::kInvalidOptions,
                "untimed_rate: expected a rate > 0 samples/s, got " +
                    format_number(options.untimed_rate, 6));
  }
  if (!(options.limit_tolerance >= 1.0)) {
    return fail(HtmlReportStatus::kInvalidOptions, "limit_tolerance: expected a factor >= 1, got " +
                                                       format_number(options.limit_tolerance, 6));
  }
  if (n == 0) return fail(HtmlReportStatus::kBadTrajectory, "expected waypoints, got none");
  for (const HtmlReportIssue& issue : options.issues) {
    if (issue.index >= n) {
      return fail(HtmlReportStatus::kInvalidOptions,
                  "issue at waypoint " + std::to_string(issue.index) +
                      ": expected an index below the waypoint count " + std::to_string(n));
    }
  }

  // --- times ---
  std::size_t timed_rows = 0;
  for (const Waypoint& w : wps) timed_rows += w.t.has_value() ? 1 : 0;
  if (timed_rows != 0 && timed_rows != n) {
    for (std::size_t k = 0; k < n; ++k) {
      if (!wps[k].t) {
        return fail(HtmlReportStatus::kBadTrajectory,
                    "waypoint " + std::to_string(k) +
                        " has no t while others have one: expected t on every row or on none");
      }
    }
  }
  const bool timed = timed_rows == n;
  std::vector<double> t(n);
  for (std::size_t k = 0; k < n; ++k) {
    t[k] = timed ? *wps[k].t : static_cast<double>(k) / options.untimed_rate;
    if (timed && k > 0 && t[k] < t[k - 1]) {
      return fail(HtmlReportStatus::kBadTrajectory,
                  "waypoint " + std::to_string(k) + ": t = " + format_number(t[k], 9) +
                      " s is before the previous waypoint's " + format_number(t[k - 1], 9) +
                      " s: expected non-decreasing times");
    }
  }
  if (!timed) {
    report.notes.push_back("no t column: animated at a constant " +
                           format_number(options.untimed_rate, 3) +
                           " waypoints/s and no speeds shown (run urcam retime for a timed plan)");
  }

  // --- joints (rows without joints hold the previous set) ---
  std::map<std::size_t, std::string> issues;  // ordered by index
  auto add_issue = [&issues](std::size_t k, const std::string& reason) {
    std::string& r = issues[k];
    if (r.find(reason) != std::string::npos) return;
    if (!r.empty()) r += "; ";
    r += reason;
  };
  std::size_t first_q = n;
  for (std::size_t k = 0; k < n; ++k) {
    if (wps[k].q) {
      first_q = k;
      break;
    }
  }
  if (first_q == n) {
    return fail(HtmlReportStatus::kBadTrajectory,
                "no waypoint has joints (columns q1..q6): expected a solved trajectory (run "
                "urcam solve first)");
  }
  std::vector<JointVector> q(n);
  JointVector held = *wps[first_q].q;
  for (std::size_t k = 0; k < n; ++k) {
    if (wps[k].q) {
      held = *wps[k].q;
    } else {
      add_issue(k, "no joints (not solved)");
      ++report.stats.filled_joints;
    }
    q[k] = held;
  }

  // --- kinematics per sample ---
  const KinematicChain& chain = model.chain();
  ChainWorkspace ws;
  std::vector<std::array<Isometry3, kPosesPerSample>> poses(n);
  std::vector<Vector3> p_BC(n);
  std::vector<double> sigma_min(n);
  Matrix6 J;
  for (std::size_t k = 0; k < n; ++k) {
    chain.jacobian(q[k], ws, J);  // runs forward(q, ws) first
    for (int i = 0; i < kNumJoints; ++i) poses[k][static_cast<std::size_t>(i)] = ws.X_BL[i];
    poses[k][kNumJoints] = ws.X_BT;
    poses[k][kNumJoints + 1] = ws.X_BT * options.X_FT;
    p_BC[k] = poses[k][kNumJoints + 1].translation();
    const Eigen::JacobiSVD<Matrix6> svd(J);
    sigma_min[k] = svd.singularValues()[kNumJoints - 1];  // sorted in decreasing order
  }
  std::vector<JointVector> dq(n, JointVector::Zero());
  std::vector<double> tcp_speed(n, 0.0);
  if (timed) {
    for (std::size_t k = 0; k < n; ++k) {
      dq[k] = time_derivative<JointVector>(q, t, k, JointVector::Zero());
      tcp_speed[k] = time_derivative<Vector3>(p_BC, t, k, Vector3::Zero()).norm();
    }
  }

  // --- issues: limits, diagnostics columns, options ---
  const JointLimits& lim = model.limits();
  const auto& names = model.joint_names();
  for (std::size_t k = 0; k < n; ++k) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (q[k][j] < lim.position.lower[j] - 1e-9 || q[k][j] > lim.position.upper[j] + 1e-9) {
        add_issue(k, names[static_cast<std::size_t>(j)] + " outside its position limits");
      }
      if (timed && std::abs(dq[k][j]) > lim.velocity[j] * options.limit_tolerance) {
        add_issue(k, names[static_cast<std::size_t>(j)] + " speed " +
                         format_number(std::abs(dq[k][j]), 3) + " rad/s above its limit " +
                         format_number(lim.velocity[j], 3) + " rad/s");
      }
    }
  }
  std::optional<std::size_t> clearance_column;
  for (std::size_t c = 0; c < trajectory.extra_columns.size(); ++c) {
    const std::string& name = trajectory.extra_columns[c];
    if (name == "clearance") clearance_column = c;
    if (std::find(options.issue_columns.begin(), options.issue_columns.end(), name) ==
        options.issue_columns.end()) {
      continue;
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (c < wps[k].extra.size() && std::isfinite(wps[k].extra[c]) && wps[k].extra[c] != 0.0) {
        add_issue(k, name);
      }
    }
  }
  for (const HtmlReportIssue& issue : options.issues) add_issue(issue.index, issue.reason);
  bool has_process = false;
  for (const Waypoint& w : wps) has_process = has_process || w.process.has_value();

  // --- JSON ---
  JsonWriter w;
  std::string& o = w.str();
  o.reserve(n * 600 + 4096);
  o += '{';
  w.key("version");
  o += "1,";
  w.key("title");
  w.string(options.title);
  o += ',';
  w.key("source");
  w.string(options.source);
  o += ',';
  w.key("robot");
  w.string(model.name());
  o += ',';
  w.key("timed");
  o += timed ? "true," : "false,";
  w.key("time_note");
  w.string(timed ? std::string() : report.notes.front());
  o += ',';
  w.key("joint_names");
  o += '[';
  for (int j = 0; j < kNumJoints; ++j) {
    if (j > 0) o += ',';
    w.string(names[static_cast<std::size_t>(j)]);
  }
  o += "],";
  w.key("joint_speed_limits");
  w.numbers(lim.velocity, kValueDigits);
  o += ',';
  w.key("tool");
  o += "{\"X_FT\":";
  w.pose(options.X_FT);
  o += "},";

  // Geometry: shapes grouped by chain frame; meshes shared by (file, scale).
  std::vector<std::string> mesh_json;
  std::map<std::pair<std::string, std::array<double, 3>>, std::size_t> mesh_index;
  std::array<std::string, kNumJoints + 1> frame_names;  // [0] = base (frame -1)
  std::array<std::string, kNumJoints + 1> frame_shapes;
  for (const LinkCollision& link : model.collision()) {
    if (link.frame < -1 || link.frame >= kNumJoints) continue;
    const auto f = static_cast<std::size_t>(link.frame + 1);
    if (!frame_names[f].empty()) frame_names[f] += '+';
    frame_names[f] += link.link;
    for (const CollisionShape& s : link.shapes) {
      JsonWriter sw;
      std::string& so = sw.str();
      so += '{';
      switch (s.kind) {
        case CollisionShape::Kind::kMesh: {
          if (!ends_with_stl(s.mesh_file)) {
            ++report.stats.shapes_skipped;
            continue;
          }
          const auto key = std::make_pair(
              s.mesh_file,
              std::array<double, 3>{s.mesh_scale.x(), s.mesh_scale.y(), s.mesh_scale.z()});
          auto it = mesh_index.find(key);
          if (it == mesh_index.end()) {
            MeshLoadOptions mo;
            mo.units = LengthUnit::kMetre;
            const MeshLoadResult m = load_stl(s.mesh_file, mo);
            if (!m.ok()) {
              return fail(HtmlReportStatus::kBadRobotMesh,
                          "collision mesh of " + link.link + ": " + m.message);
            }
            JsonWriter mw;
            write_mesh(mw, m.mesh.vertices(), m.mesh.triangles(), s.mesh_scale);
            report.stats.mesh_triangles += m.mesh.triangles().size();
            it = mesh_index.emplace(key, mesh_json.size()).first;
            mesh_json.push_back(std::move(mw.str()));
          }
          so += "\"kind\":\"mesh\",\"mesh\":";
          sw.integer(it->second);
          break;
        }
        case CollisionShape::Kind::kBox:
          so += "\"kind\":\"box\",\"size\":";
          sw.numbers(s.box_size, kPositionDigits);
          break;
        case CollisionShape::Kind::kCylinder:
          so += "\"kind\":\"cylinder\",\"radius\":";
          sw.number(s.radius, kPositionDigits);
          so += ",\"length\":";
          sw.number(s.length, kPositionDigits);
          break;
        case CollisionShape::Kind::kSphere:
          so += "\"kind\":\"sphere\",\"radius\":";
          sw.number(s.radius, kPositionDigits);
          break;
      }
      so += ",\"pose\":";
      sw.pose(s.X_FS);
      so += '}';
      if (!frame_shapes[f].empty()) frame_shapes[f] += ',';
      frame_shapes[f] += so;
    }
  }
  std::size_t part_mesh = 0;
  if (options.part != nullptr) {
    JsonWriter mw;
    write_mesh(mw, options.part->vertices(), options.part->triangles(), Vector3::Ones());
    report.stats.mesh_triangles += options.part->triangles().size();
    part_mesh = mesh_json.size();
    mesh_json.push_back(std::move(mw.str()));
  }
  w.key("base_link");
  o += "{\"name\":";
  w.string(frame_names[0]);
  o += ",\"shapes\":[" + frame_shapes[0] + "]},";
  w.key("links");
  o += '[';
  for (int i = 0; i < kNumJoints; ++i) {
    const auto f = static_cast<std::size_t>(i + 1);
    if (i > 0) o += ',';
    o += "{\"name\":";
    w.string(frame_names[f].empty() ? "link " + std::to_string(i + 1) : frame_names[f]);
    o += ",\"shapes\":[";
    o += frame_shapes[f];
    o += "]}";
  }
  o += "],";
  w.key("meshes");
  o += '[';
  for (std::size_t i = 0; i < mesh_json.size(); ++i) {
    if (i > 0) o += ',';
    o += mesh_json[i];
  }
  o += "],";
  w.key("part");
  if (options.part != nullptr) {
    o += "{\"mesh\":";
    w.integer(part_mesh);
    o += ",\"pose\":";
    w.pose(options.X_BP);
    o += '}';
  } else {
    o += "null";
  }
  o += ',';

  w.key("issues");
  o += '[';
  bool first = true;
  for (const auto& [k, reason] : issues) {
    if (!first) o += ',';
    first = false;
    o += "{\"index\":";
    w.integer(k);
    o += ",\"reason\":";
    w.string(reason);
    o += '}';
  }
  o += "],";
  report.stats.issues = issues.size();

  // Samples.
  w.key("samples");
  o += '{';
  w.key("poses_per_sample");
  w.integer(kPosesPerSample);
  o += ',';
  w.key("t");
  w.numbers(t, kValueDigits);
  o += ',';
  w.key("q");
  o += '[';
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) o += ',';
    w.numbers(q[k], kValueDigits);
  }
  o += "],";
  w.key("dq");
  o += '[';
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) o += ',';
    w.numbers(dq[k], kValueDigits);
  }
  o += "],";
  w.key("tcp_speed");
  w.numbers(tcp_speed, kValueDigits);
  o += ',';
  w.key("sigma_min");
  w.numbers(sigma_min, kValueDigits);
  o += ',';
  w.key("poses");
  o += '[';
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t s = 0; s < static_cast<std::size_t>(kPosesPerSample); ++s) {
      if (k > 0 || s > 0) o += ',';
      w.pose_values(poses[k][s]);  // one flat array: the page indexes it
    }
  }
  o += ']';
  std::vector<double> clearance;
  if (clearance_column) {
    clearance.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      clearance[k] = *clearance_column < wps[k].extra.size()
                         ? wps[k].extra[*clearance_column]
                         : std::numeric_limits<double>::quiet_NaN();
    }
    o += ',';
    w.key("clearance");
    w.numbers(clearance, kValueDigits);
  }
  std::vector<double> process;
  if (has_process) {
    process.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      process[k] =
          wps[k].process ? (*wps[k].process ? 1.0 : 0.0) : std::numeric_limits<double>::quiet_NaN();
    }
    o += ',';
    w.key("process");
    w.numbers(process, 0);
  }
  o += "},";

  // Colour fields for the path, the first is the default.
  std::vector<double> index(n);
  for (std::size_t k = 0; k < n; ++k) index[k] = static_cast<double>(k);
  w.key("colour_fields");
  o += '[';
  bool first_field = true;
  auto field = [&](const char* name, const char* label, const std::vector<double>& values,
                   const char* unit, double scale, int digits) {
    if (!first_field) o += ',';
    first_field = false;
    o += "{\"name\":";
    w.string(name);
    o += ",\"label\":";
    w.string(label);
    o += ",\"unit\":";
    w.string(unit);
    o += ",\"scale\":";
    w.number(scale, 6);
    o += ",\"digits\":";
    w.integer(static_cast<std::size_t>(digits));
    o += ",\"values\":";
    w.numbers(values, kValueDigits);
    o += '}';
  };
  if (timed) field("tcp_speed", "TCP speed", tcp_speed, "mm/s", 1000.0, 1);
  if (clearance_column) field("clearance", "clearance", clearance, "mm", 1000.0, 1);
  if (has_process) field("process", "process on/off", process, "(1 = on)", 1.0, 0);
  field("sigma_min", "singularity margin", sigma_min, "", 1.0, 3);
  field("index", "waypoint index", index, "", 1.0, 0);
  o += "]}";

  report.stats.samples = n;
  report.stats.timed = timed;
  report.data_json = std::move(o);

  if (!detail::kViewerAssetsAvailable) {
    return fail(HtmlReportStatus::kAssetsMissing,
                "this urcam was built without the viewer's page (tools/web/node_modules was "
                "missing): run scripts/install-deps.sh (npm ci in tools/web), re-run CMake and "
                "rebuild");
  }
  if (!fill_template(detail::kViewerTemplate, report.data_json, detail::kViewerBundle,
                     report.html)) {
    return fail(HtmlReportStatus::kAssetsMissing,
                "the compiled-in page template has no data/script markers (tools/web/src/"
                "report.html)");
  }
  report.stats.html_bytes = report.html.size();
  return report;
}

HtmlReport build_picker_page(const TriangleMesh& part, const std::string& title) {
  HtmlReport report;
  if (part.triangles().empty()) {
    report.status = HtmlReportStatus::kInvalidOptions;
    report.message = "expected a part with triangles, got an empty mesh";
    return report;
  }
  JsonWriter w;
  w.str() += '{';
  w.key("title");
  w.string(title);
  w.str() += ',';
  w.key("mesh");
  write_mesh(w, part.vertices(), part.triangles(), Vector3::Ones());
  w.str() += '}';
  report.data_json = std::move(w.str());
  report.stats.mesh_triangles = part.triangles().size();
  if (!detail::kViewerAssetsAvailable || !fill_template(detail::kPickerTemplate, report.data_json,
                                                        detail::kPickerBundle, report.html)) {
    report.status = HtmlReportStatus::kAssetsMissing;
    report.message =
        "this urcam was built without the picker's page (tools/web/node_modules was missing): "
        "run scripts/install-deps.sh (npm ci in tools/web), re-run CMake and rebuild";
    return report;
  }
  report.stats.html_bytes = report.html.size();
  return report;
}

}  // namespace urcam
