#pragma once
/// @file
/// The job file of `urcam plan`: one YAML file that describes a whole job (robot, tool, part,
/// path source, process, planner, output). Every key, its kind, unit, range, default and effect
/// is in one table (`job_file_keys()`), from which validation, "did you mean" suggestions,
/// `--set` overrides, `--dump-config` and docs/job-file.md all follow.
///
/// Values: lengths and angles accept units ("200 mm", "10 deg", see units.hpp); bare numbers are
/// SI (m, rad, m/s, s). Poses are [x, y, z, rx, ry, rz] (rotation vector). Relative file paths
/// are relative to the job file's folder.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// A problem in a job file (or in a `--set` override), with its place. `what()` is
/// "FILE:LINE:COLUMN: message" (LINE and COLUMN count from 1), or "--set KEY=VALUE: message".
class JobFileError : public std::runtime_error {
 public:
  JobFileError(const std::string& where, int line, int column, const std::string& message);
  [[nodiscard]] int line() const { return line_; }      ///< 1-based; 0 for `--set`
  [[nodiscard]] int column() const { return column_; }  ///< 1-based; 0 for `--set`

 private:
  int line_;
  int column_;
};

/// Kind of a job-file value.
enum class JobValueKind : std::uint8_t {
  kLength,      ///< m; "mm", "cm", "in" accepted
  kAngle,       ///< rad; "deg" accepted
  kSpeed,       ///< m/s; "mm/s", "m/min", ... accepted
  kNumber,      ///< plain number
  kInteger,     ///< whole number
  kBool,        ///< true / false
  kString,      ///< free text
  kPath,        ///< file path, relative to the job file's folder
  kEnum,        ///< one of `JobKey::choices`
  kPose,        ///< [x, y, z, rx, ry, rz]: 3 lengths, then a rotation vector (angles)
  kJoints,      ///< [q1 .. q6] angles
  kJointRates,  ///< [w1 .. w6] joint speeds (rad/s, "deg/s") or accelerations (rad/s^2, "deg/s^2")
  kPoints,      ///< list of [x, y, z] lengths
  kSize,        ///< [width, height] lengths
};

/// Name of a kind as used in messages and docs: "length", "angle", "pose", ...
[[nodiscard]] const char* to_string(JobValueKind kind);

/// One documented key of the job file.
struct JobKey {
  std::string_view key;            ///< dotted path, e.g. "process.speed"
  JobValueKind kind;               ///< what the value is
  std::string_view default_value;  ///< YAML text of the default; empty: unset (optional/required)
  std::string_view choices;        ///< kEnum: "a|b|c"; kJointRates: "speed" or "acceleration"
  double min;                      ///< smallest allowed SI value (numbers, lists: each element)
  double max;                      ///< largest allowed SI value
  bool min_exclusive;              ///< true: value must be > min
  std::string_view doc;            ///< effect, one or two sentences
};

/// The table of every key, in documentation order. O(1).
[[nodiscard]] std::span<const JobKey> job_file_keys();

/// Robot section.
struct JobRobot {
  std::string model = "ur5";  ///< built-in name or URDF path (resolved against the job folder)
  std::string base_link;      ///< empty: loader default
  std::string tip_link;       ///< empty: loader default
  std::string package_root;   ///< empty: loader default
  std::optional<JointVector> joint_speed_limits;         ///< rad/s; unset: the model's
  std::optional<JointVector> joint_acceleration_limits;  ///< rad/s^2; unset: the model's
  std::optional<JointVector> joint_jerk_limits;          ///< rad/s^3; unset: no jerk limit
  std::optional<JointVector> home;  ///< rad; a movej there before and after the job
};

/// Tool section.
struct JobTool {
  Vector6 tcp = Vector6::Zero();  ///< X_FT as x,y,z,rx,ry,rz (m, rad)
  std::string geometry;           ///< collision geometry spec ("cylinder:R,L", ...); empty: none
  double tip_allowance = 0.0;     ///< m near the TCP allowed to touch the part
};

/// Part section.
struct JobPart {
  std::filesystem::path mesh;      ///< STL file; empty: no part
  std::string units = "mm";        ///< mesh file units: mm, cm, m, in
  std::string up = "z";            ///< mesh up axis: z, y
  Vector6 pose = Vector6::Zero();  ///< X_B(part) as x,y,z,rx,ry,rz (m, rad)
};

/// Path section.
struct JobPath {
  std::string source;                    ///< image, surface or csv
  std::filesystem::path image;           ///< source image
  std::filesystem::path csv;             ///< source csv: Table 2 path
  double width = 0.2;                    ///< image: drawing area (m)
  double height = 0.2;                   ///< image: drawing area (m)
  std::string plane = "table";           ///< image: table, paper or pose
  Vector6 plane_pose = Vector6::Zero();  ///< image: plane when plane == "pose"
  double board_y = -0.3;                 ///< image, plane paper: Base Y of the board (m)
  std::string mode = "outline";          ///< image: outline or centerline
  double tolerance = 0.2e-3;             ///< image: simplification tolerance (m)
  std::int64_t max_waypoints = 0;        ///< image: waypoint budget; 0 = none
  double min_area = 0.0;                 ///< image: smallest ink blob kept (m^2)
  std::vector<Vector3> picks;            ///< surface: picked points in the part frame (m)
  std::string method = "geodesic";       ///< surface: geodesic or plane
  double step = 0.002;                   ///< surface: waypoint spacing (m)
  bool closed = false;                   ///< surface: return to the first pick
};

/// Process section.
struct JobProcess {
  double speed = 0.05;         ///< TCP speed along the bead / stroke (m/s)
  double lead_angle = 0.0;     ///< rad, tilt about the tool Y axis (push > 0)
  double work_angle = 0.0;     ///< rad, tilt about the path direction
  double standoff = 0.0;       ///< m along the tool axis away from the surface
  double approach = 0.01;      ///< m along tool -Z before each bead
  double retract = 0.01;       ///< m along tool -Z after each bead
  double travel_speed = 0.25;  ///< m/s for approach, retract and travel moves
  std::string io = "none";     ///< process output: none, standard, configurable, tool
  std::int64_t io_index = 0;   ///< output number
};

/// Planner section.
struct JobPlanner {
  double position_tolerance = 0.0;   ///< m
  double tilt_tolerance = 0.0;       ///< rad
  double free_z = 0.0;               ///< rad, half-range of rotation about the tool axis
  std::string solver = "ipopt";      ///< ipopt, nlopt-slsqp, none (stage 1 only)
  std::int64_t max_iter = 200;       ///< solver iterations
  std::string retime = "two-stage";  ///< none, two-stage
  double collision_margin = 0.005;   ///< m
  double max_step = 0.002;           ///< m, Cartesian subdivision before the joint stage
};

/// Output section.
struct JobOutput {
  std::string layout = "program";  ///< program or paper
  std::string frame = "auto";      ///< auto, absolute, relative
  std::string move = "auto";       ///< auto, movel, movej, movep, servoj
  std::string blend = "auto";      ///< auto, fixed, none
  double blend_radius = 0.0;       ///< m (blend fixed)
  double blend_tolerance = 0.001;  ///< m (blend auto)
  std::int64_t loops = 1;
  std::string name = "urcam_program";
};

/// A validated job.
struct JobConfig {
  std::filesystem::path file;  ///< the job file as given
  JobRobot robot;
  JobTool tool;
  JobPart part;
  JobPath path;
  JobProcess process;
  JobPlanner planner;
  JobOutput output;
  /// The effective configuration (job file + overrides, defaults filled in) as YAML, keys in
  /// table order, SI numbers — itself a valid job file (paths made absolute-free: as written).
  std::string effective_yaml;
  /// Where each key given in the file or by `--set` was written, for messages of later stages:
  /// "job.yaml:12:9" or "--set key=value". Keys left at their default are absent.
  std::vector<std::pair<std::string, std::string>> origins;

  /// The place of `key` for a message ("job.yaml:12:9: "), or the job file name when the key
  /// was not given ("job.yaml: ").
  [[nodiscard]] std::string where(std::string_view key) const;
};

/// Reads and validates `file`, then applies `overrides` ("key.path=value", value in YAML
/// syntax, e.g. "process.speed=20 mm/s" or "tool.tcp=[0,0,150mm,0,0,0]") in order. Throws
/// JobFileError naming file:line:column for unknown keys (with a "did you mean" suggestion),
/// wrong types, out-of-range values, missing required keys and missing input files; throws
/// JobFileError with line 0 when the file cannot be read.
[[nodiscard]] JobConfig load_job_file(const std::filesystem::path& file,
                                      std::span<const std::string> overrides = {});

/// Same from text; `file` names it in messages and anchors relative paths.
[[nodiscard]] JobConfig parse_job_file(std::string_view text, const std::filesystem::path& file,
                                       std::span<const std::string> overrides = {});

/// How the part's mesh file is read: `units` and `up` of the part section (validated values).
[[nodiscard]] MeshLoadOptions mesh_load_options(const JobPart& part);

/// The key table as Markdown (one table per section), the reference part of docs/job-file.md.
[[nodiscard]] std::string job_file_reference_markdown();

}  // namespace urcam
