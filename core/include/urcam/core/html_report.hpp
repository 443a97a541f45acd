#pragma once
/// @file
/// The HTML report of a plan (`urcam view`): one self-contained page that shows the robot
/// following a trajectory in 3D (three.js, inlined), the path coloured by TCP speed, clearance or
/// process on/off, plots of joint angles, joint speeds (with limits) and TCP speed linked to a
/// time slider, and the infeasible / colliding waypoints in red. See docs/viewer.md.
///
/// All kinematics is done here, in C++: every sample carries the poses of the six link frames,
/// the flange and the TCP in the Base frame B (forward kinematics of the model), so the page has no
/// FK or IK of its own. The page is assembled from a template and a JavaScript bundle compiled into
/// the library at build time (tools/web, see `html_report_assets_available`); it loads nothing
/// from the network when opened. Deterministic: the same inputs give the same bytes. Nothing here
/// prints.

#include <cstddef>
#include <string>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// A waypoint to mark in red and list (infeasible, colliding, limit exceeded, ...).
struct HtmlReportIssue {
  std::size_t index = 0;  ///< waypoint index (0-based, as in the CSV's data rows)
  std::string reason;     ///< short text shown next to it, e.g. "collision: forearm_link vs part"
};

/// What goes into the report besides the robot and the trajectory. Defaults give a page of the
/// bare robot and path.
struct HtmlReportOptions {
  /// Page title (shown in the header and the browser tab).
  std::string title = "urcam plan";
  /// Where the trajectory came from (shown in the header), e.g. the CSV's file name.
  std::string source;
  /// Pose of the TCP in the flange (chain tip) frame; default identity (TCP = flange). Every
  /// sample's TCP pose is X_BT(q) · X_FT.
  Isometry3 X_FT = Isometry3::Identity();
  /// Part to draw (vertices in m in the part frame P), or null for none. Not owned; must outlive
  /// the call.
  const TriangleMesh* part = nullptr;
  /// Pose of the part frame P in Base.
  Isometry3 X_BP = Isometry3::Identity();
  /// Waypoints to mark, e.g. from a solver report. Merged with those found in the trajectory's
  /// diagnostics columns and the limit checks (one entry per index, reasons joined by "; ").
  std::vector<HtmlReportIssue> issues;
  /// Extra columns whose non-zero, non-NaN value marks a waypoint as a problem (the column name is
  /// the reason). Default: collision, colliding, in_collision, infeasible, unreachable.
  std::vector<std::string> issue_columns = {"collision", "colliding", "in_collision", "infeasible",
                                            "unreachable"};
  /// Animation rate (samples per second, > 0) used when the trajectory has no `t` column; the
  /// page then says that it is untimed. Default 50.
  double untimed_rate = 50.0;
  /// Mark waypoints whose finite-difference joint speed exceeds the model's limit by more than
  /// this factor (> 1), and waypoints outside the joint position limits. Default 1.000001.
  double limit_tolerance = 1.000001;
};

/// Outcome of `build_html_report`.
enum class HtmlReportStatus {
  kOk,              ///< `html` and `data_json` are filled
  kBadTrajectory,   ///< fewer than 1 waypoint with joints, t on some rows only, t decreasing
  kBadRobotMesh,    ///< a collision mesh of the model could not be read
  kAssetsMissing,   ///< the page's JavaScript was not compiled in; `data_json` is still filled
  kInvalidOptions,  ///< an issue index past the end, untimed_rate ≤ 0, limit_tolerance < 1
};

/// Short name of a status ("ok", "bad trajectory", ...).
[[nodiscard]] const char* to_string(HtmlReportStatus status);

/// Sizes of what was embedded.
struct HtmlReportStats {
  std::size_t samples = 0;         ///< one per waypoint
  bool timed = false;              ///< the trajectory had a `t` column
  std::size_t issues = 0;          ///< marked waypoints
  std::size_t filled_joints = 0;   ///< waypoints without joints that hold the previous pose
  std::size_t mesh_triangles = 0;  ///< triangles of robot and part meshes embedded
  std::size_t shapes_skipped = 0;  ///< collision shapes not drawn (mesh file not STL)
  std::size_t html_bytes = 0;      ///< size of the page
};

/// A generated report.
struct HtmlReport {
  HtmlReportStatus status = HtmlReportStatus::kOk;
  /// Empty when kOk; else what is wrong, naming the waypoint or file.
  std::string message;
  /// The whole page (UTF-8). Empty unless kOk.
  std::string html;
  /// The data embedded in the page (JSON; layout in docs/viewer.md): `samples.t`, `samples.q`,
  /// `samples.poses` (per sample: `poses_per_sample` poses of 7 numbers px py pz qx qy qz qw —
  /// link frames L1..L6 of `ChainWorkspace::X_BL`, then the flange X_BT, then the TCP X_BC),
  /// `samples.dq`, `samples.tcp_speed`, `issues`, `links`, `meshes`, ... Positions are rounded to
  /// 1e-7 m, quaternion components to 1e-9.
  std::string data_json;
  /// Informational notes for the user (e.g. "no t column: animated at 50 samples/s").
  std::vector<std::string> notes;
  HtmlReportStats stats;
  [[nodiscard]] bool ok() const { return status == HtmlReportStatus::kOk; }
};

/// True when the page template and the three.js bundle were compiled in (tools/web/node_modules
/// was there at build time).
[[nodiscard]] bool html_report_assets_available();

/// Builds the report of `trajectory` driven by `model`. Every waypoint becomes one sample; rows
/// without joints hold the previous (or first) joint set and are listed as issues "no joints".
/// Joint speeds and TCP speed are central differences in time (one-sided at the ends, 0 across
/// equal times); without a `t` column the page animates at `untimed_rate` and shows no speeds.
/// Robot collision meshes (STL, metres) are read from the model's `mesh_file`s; other formats are
/// skipped and counted. O(N) in waypoints plus the mesh sizes.
[[nodiscard]] HtmlReport build_html_report(const RobotModel& model, const Trajectory& trajectory,
                                           const HtmlReportOptions& options = {});

/// The page of the surface picker (`urcam pick`): `part` (m, part frame P) embedded as JSON, the
/// three.js bundle inlined. The page calls its own origin's POST /api/path, /api/save and
/// /api/quit (see tools/cmd_pick.cpp and docs/viewer.md). Status kAssetsMissing when the page was
/// not compiled in, kInvalidOptions for an empty mesh; `data_json` holds the embedded data.
[[nodiscard]] HtmlReport build_picker_page(const TriangleMesh& part, const std::string& title);

}  // namespace urcam
