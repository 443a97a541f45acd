#pragma once
/// @file
/// The whole pipeline of `urcam plan`: a validated job (job_file.hpp) and a robot model in, the
/// trajectory, the checked URScript program, previews and a JSON report out — all in memory, so
/// that the caller writes the output folder only when everything succeeded.
///
/// Stages, in order: path source (image, surface picks, or a CSV of TCP poses) → process poses
/// (standoff, approach / retract along tool −Z) → joint path (stage 1 branch choice, then the
/// whole-path NLP unless `planner.solver: none`) → collisions (when a scene is given) → retiming at
/// the process speed (unless `planner.retime: none`) → URScript → `check_urscript` replay against
/// the trajectory.
///
/// It lives in urcam::solvers because it drives the NLP back-ends; it includes no URDF code
/// (the caller loads the robot).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "urcam/core/job_file.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/trajectory.hpp"

namespace urcam {

namespace solvers {
class CollisionScene;
}  // namespace solvers

/// Called as stages progress: the stage name ("path", "joint path", "retime", "script",
/// "check") and the fraction done of that stage in [0, 1]. Must not throw.
using PlanProgress = std::function<void(std::string_view stage, double fraction)>;

/// Everything `plan_job` needs.
struct PlanRequest {
  /// The validated job (see load_job_file).
  const JobConfig* job = nullptr;
  /// The robot the job names, loaded by the caller (robot.model etc.). Must outlive the call.
  const RobotModel* robot = nullptr;
  /// Progress callback; empty: none.
  PlanProgress progress;
  /// Version string written into the report ("urcam 0.3.0").
  std::string version;
  /// The cell for collision checking (robot links, tool, part), built by the caller from the
  /// job's tool.geometry, part and planner.collision_margin; null: no collision checks. With a
  /// scene, stage 1 rejects colliding IK candidates, the NLP keeps the margin at every
  /// waypoint, and the collision stage checks every waypoint and every joint-linear segment
  /// between them (no tunnelling, see docs/collision.md).
  std::shared_ptr<const solvers::CollisionScene> scene;
};

/// Outcome of `plan_job`, mapped to `urcam plan`'s exit codes (0, 2, 3, 4).
enum class PlanStatus : std::uint8_t {
  kPlanned,     ///< every stage succeeded; the program passed the replay check
  kBadInput,    ///< an input file is wrong (image without ink, bad CSV, pick off the part, ...)
  kInfeasible,  ///< valid input without a solution (unreachable waypoint, limits); see message
  kInternal,    ///< a stage failed unexpectedly, or the generated program failed its check
};

/// "planned", "bad input", "infeasible", "internal error".
[[nodiscard]] const char* to_string(PlanStatus status);

/// Figures of one stage, in the report.
struct PlanStageReport {
  std::string name;      ///< "path", "joint path", "retime", "script", "check"
  std::string status;    ///< stage's own status name ("ok", "unreachable", ...)
  double seconds = 0.0;  ///< wall time of the stage
  /// Stage metrics as a JSON object text (deterministic key order), e.g. {"waypoints": 455}.
  std::string metrics_json;
};

/// A waypoint that a stage could not handle.
struct PlanFailure {
  std::string stage;
  std::size_t waypoint = 0;  ///< 0-based index in the trajectory of that stage
  std::string reason;
};

/// Result of `plan_job`.
struct [[nodiscard]] PlanResult {
  PlanStatus status = PlanStatus::kInternal;
  /// "planned ..." summary, or the reason of the failure naming the stage and waypoint.
  std::string message;
  std::vector<PlanStageReport> stages;
  std::vector<PlanFailure> failures;
  /// Outputs (empty unless planned, except `report_json`, which is always filled).
  std::string trajectory_csv;  ///< Table 2 + diagnostics columns
  std::string program;         ///< URScript (checked)
  /// Further previews: file name → bytes, e.g. {"path-preview.png", PNG}.
  std::vector<std::pair<std::string, std::string>> previews;
  /// The report: status, every stage's metrics, failures, effective configuration, versions.
  /// Deterministic except the "seconds" fields, which `report_json_timings` controls.
  std::string report_json;
  /// Final trajectory (timed when retimed).
  Trajectory trajectory;
  /// Summary numbers.
  std::size_t waypoints = 0;
  double duration = 0.0;        ///< s (0 when not retimed)
  double process_length = 0.0;  ///< m with the process on

  [[nodiscard]] bool ok() const { return status == PlanStatus::kPlanned; }
};

/// Options of the report itself.
struct PlanReportOptions {
  /// Write stage wall times into report.json. Default false: the same job gives a
  /// byte-identical report (times go to the summary printed by the CLI instead).
  bool timings = false;
};

/// Runs the pipeline. Never prints and never writes files; throws std::invalid_argument only
/// for misuse (null job or robot). Every stage failure is a status with the stage, the
/// waypoint index and the reason. Deterministic.
[[nodiscard]] PlanResult plan_job(const PlanRequest& request, const PlanReportOptions& report = {});

}  // namespace urcam
