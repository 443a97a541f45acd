#include "urcam/solvers/plan.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <coin/IpoptConfig.h>
#include <fcl/config.h>
#include <nlopt.h>
#include <nlohmann/json.hpp>

#include "urcam/core/branch_choice.hpp"
#include "urcam/core/image_path.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/path_poses.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/core/surface_path.hpp"
#include "urcam/core/trajectory_csv.hpp"
#include "urcam/core/urscript_check.hpp"
#include "urcam/core/urscript_writer.hpp"
#include "urcam/solvers/collision.hpp"
#include "urcam/solvers/mesh_query.hpp"
#include "urcam/solvers/path_problem.hpp"
#include "urcam/solvers/retime_jerk.hpp"

namespace urcam {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

/// A stage failed: carries the plan status and the failing waypoint, if any.
struct StageFailure {
  PlanStatus status;
  std::string message;
  std::optional<std::size_t> waypoint;
};

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw StageFailure{PlanStatus::kBadInput, file.string() + ": cannot read", {}};
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class Runner {
 public:
  Runner(const PlanRequest& request, const PlanReportOptions& report)
      : job_(*request.job), robot_(*request.robot), request_(request), report_(report) {
    limits_ = robot_.limits();
    if (job_.robot.joint_speed_limits) limits_.velocity = *job_.robot.joint_speed_limits;
    if (job_.robot.joint_acceleration_limits) {
      limits_.acceleration = *job_.robot.joint_acceleration_limits;
    }
    X_FT_ = pose_from_vector(job_.tool.tcp);
  }

  PlanResult run() {
    PlanResult result;
    try {
      stage("path", [&](json& m) { return path_stage(m, result); });
      stage("poses", [&](json& m) { return poses_stage(m); });
      if (request_.scene) query_ = std::make_unique<solvers::CollisionQuery>(request_.scene);
      stage("joint path", [&](json& m) { return joint_stage(m); });
      if (query_) stage("collisions", [&](json& m) { return collision_stage(m); });
      stage("retime", [&](json& m) { return retime_stage(m, result); });
      stage("script", [&](json& m) { return script_stage(m, result); });
      stage("check", [&](json& m) { return check_stage(m); });
      result.status = PlanStatus::kPlanned;
      result.trajectory_csv = format_trajectory_csv(traj_);
      result.program = program_;
      result.trajectory = traj_;
      result.waypoints = traj_.waypoints.size();
      result.message = "planned " + std::to_string(result.waypoints) + " waypoints";
    } catch (const StageFailure& f) {
      result.status = f.status;
      result.message = current_stage_ + ": " + f.message;
      if (f.waypoint) result.failures.push_back({current_stage_, *f.waypoint, f.message});
      result.previews.clear();
    } catch (const std::exception& e) {
      result.status = PlanStatus::kInternal;
      result.message = current_stage_ + ": internal error: " + e.what();
      result.previews.clear();
    }
    result.stages = stages_;
    result.report_json = report_json(result);
    return result;
  }

 private:
  template <typename F>
  void stage(const std::string& name, F&& body) {
    current_stage_ = name;
    progress(0.0);
    const auto t0 = Clock::now();
    json metrics = json::object();
    std::string status = "ok";
    try {
      status = body(metrics);
    } catch (const StageFailure& f) {
      stages_.push_back({name, to_string(f.status), seconds_since(t0), metrics.dump()});
      throw;
    }
    stages_.push_back({name, status, seconds_since(t0), metrics.dump()});
    progress(1.0);
  }

  void progress(double fraction) const {
    if (request_.progress) request_.progress(current_stage_, fraction);
  }

  // ------------------------------------------------------------------------------ path source
  std::string path_stage(json& m, PlanResult& result) {
    const JobPath& p = job_.path;
    m["source"] = p.source;
    if (p.source == "image") {
      ImagePathOptions o;
      o.width = p.width;
      o.height = p.height;
      if (p.plane == "paper") {
        o.X_BP = paper_image_plane(p.board_y);
      } else if (p.plane == "pose") {
        o.X_BP = pose_from_vector(p.plane_pose);
      }
      o.mode = p.mode == "centerline" ? ImageTraceMode::kCenterline : ImageTraceMode::kOutline;
      o.tolerance = p.tolerance;
      o.max_waypoints = static_cast<std::size_t>(p.max_waypoints);
      o.min_area = p.min_area;
      o.lift = job_.process.approach;
      const std::string bytes = read_bytes(p.image);
      const std::span<const std::uint8_t> data(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                               bytes.size());
      ImagePathResult r = image_path_from_memory(data, p.image.string(), o);
      if (!r.ok()) throw StageFailure{PlanStatus::kBadInput, r.message, {}};
      m["image_px"] = {r.stats.width_px, r.stats.height_px};
      m["contours"] = r.stats.contours;
      m["drawing_waypoints"] = r.stats.waypoints_after;
      m["drawing_length_m"] = r.stats.drawing_length;
      m["max_deviation_m"] = r.stats.max_deviation;
      m["drawing_size_m"] = {r.stats.drawing_width, r.stats.drawing_height};
      result.previews.emplace_back("path-preview.png", image_path_preview_png(data, r));
      traj_ = std::move(r.trajectory);
    } else if (p.source == "csv") {
      try {
        traj_ = read_trajectory_csv(p.csv);
      } catch (const CsvError& e) {
        throw StageFailure{PlanStatus::kBadInput, e.what(), {}};
      }
      for (std::size_t k = 0; k < traj_.waypoints.size(); ++k) {
        if (!traj_.waypoints[k].pose_BT) {
          throw StageFailure{PlanStatus::kBadInput,
                             p.csv.string() + ": waypoint " + std::to_string(k) +
                                 " has no TCP pose (columns 1-6); plan needs a pose on every row",
                             k};
        }
      }
      // A path CSV carries its own joints, if any; the planner chooses them again.
      for (Waypoint& w : traj_.waypoints) w.q.reset();
    } else {
      surface_source(m);
    }
    if (traj_.waypoints.empty()) {
      throw StageFailure{PlanStatus::kBadInput, "the path has no waypoints", {}};
    }
    m["waypoints"] = traj_.waypoints.size();
    return "ok";
  }

  /// Picks on the part → surface path → tool poses, with approach and retract moves.
  void surface_source(json& m) {
    const JobPart& part = job_.part;
    const MeshLoadOptions lo = mesh_load_options(part);
    MeshLoadResult mesh = load_stl(part.mesh, lo);
    if (!mesh.ok()) throw StageFailure{PlanStatus::kBadInput, mesh.message, {}};
    m["mesh_triangles"] = mesh.report.triangles_kept;
    m["mesh_boundary_edges"] = mesh.report.boundary_edges;
    m["mesh_non_manifold_edges"] = mesh.report.non_manifold_edges;
    m["mesh_components"] = mesh.report.components;
    const MeshClosestPointIndex index(mesh.mesh);
    // Picks in the job are in the part frame; 1 mm is what a click on a rendered part or a
    // coordinate copied from CAD is good for.
    constexpr double kPickTolerance = 1e-3;
    const SnapResult snap = snap_picks(index, job_.path.picks, kPickTolerance);
    if (!snap.ok()) {
      throw StageFailure{
          PlanStatus::kBadInput, job_.where("path.picks") + "path.picks: " + snap.message, {}};
    }
    std::vector<SurfacePoint> picks = snap.picks;
    if (job_.path.closed) picks.push_back(picks.front());
    const SurfaceTopology topology(mesh.mesh);
    SurfacePathOptions so;
    const std::string& method = job_.path.method;
    so.method = method == "plane"   ? SurfaceMethod::kPlane
                : method == "seam"  ? SurfaceMethod::kSeam
                : method == "paper" ? SurfaceMethod::kPaper
                                    : SurfaceMethod::kGeodesic;
    // The paper's method steps to the nearest face of a point in space.
    so.project = [&index](const Vector3& p_P) { return index.closest_point(p_P).point; };
    so.step = job_.path.step;
    PathPoseOptions po;
    po.lead_angle = job_.process.lead_angle;
    po.work_angle = job_.process.work_angle;
    po.standoff = job_.process.standoff;
    po.X_BP = pose_from_vector(part.pose);
    SurfaceToolpath tp = plan_surface_toolpath(topology, picks, so, po);
    if (!tp.ok()) throw StageFailure{PlanStatus::kBadInput, tp.path.message, {}};
    m["method"] = job_.path.method;
    m["surface_length_m"] = tp.path.length;
    m["max_normal_change_rad"] = tp.poses.max_normal_change;
    traj_ = std::move(tp.trajectory);
    // Approach before the bead and retract after it, along tool -Z at travel speed.
    if (!traj_.waypoints.empty()) {
      traj_.waypoints.front().process = false;
      auto lifted = [](const Waypoint& w, double d) {
        Waypoint out = w;
        out.pose_BT = pose_to_vector(w.X_BT() * Eigen::Translation3d(0.0, 0.0, -d));
        out.process = false;
        return out;
      };
      if (job_.process.approach > 0.0) {
        traj_.waypoints.insert(traj_.waypoints.begin(),
                               lifted(traj_.waypoints.front(), job_.process.approach));
      }
      if (job_.process.retract > 0.0) {
        const Waypoint last = lifted(traj_.waypoints.back(), job_.process.retract);
        traj_.waypoints.push_back(last);
      }
    }
  }

  // ------------------------------------------------------------------------------ poses
  /// Standoff, process speeds, and Cartesian resampling so that the joint path (and the timed
  /// program) follows straight tool lines between the path's points.
  std::string poses_stage(json& m) {
    const JobProcess& pr = job_.process;
    std::vector<Waypoint> out;
    out.reserve(traj_.waypoints.size());
    const double step = job_.planner.max_step;
    std::size_t inserted = 0;
    for (std::size_t k = 0; k < traj_.waypoints.size(); ++k) {
      Waypoint w = traj_.waypoints[k];
      Isometry3 X = w.X_BT();
      // Surface poses carry their standoff already (along the surface normal).
      if (pr.standoff != 0.0 && job_.path.source != "surface") {
        X = X * Eigen::Translation3d(0.0, 0.0, -pr.standoff);
      }
      w.pose_BT = pose_to_vector(X);
      const bool on = w.process.value_or(false);
      if (!w.speed) w.speed = on ? pr.speed : pr.travel_speed;
      if (!out.empty() && step > 0.0) {
        const Isometry3 A = out.back().X_BT();
        const double length = (X.translation() - A.translation()).norm();
        const auto n = static_cast<std::size_t>(std::ceil(length / step - 1e-9));
        const Eigen::Quaterniond qa(A.linear());
        const Eigen::Quaterniond qb(X.linear());
        for (std::size_t i = 1; i < n; ++i) {
          const double f = static_cast<double>(i) / static_cast<double>(n);
          Isometry3 Xi = Isometry3::Identity();
          Xi.linear() = qa.slerp(f, qb).toRotationMatrix();
          Xi.translation() = (1.0 - f) * A.translation() + f * X.translation();
          Waypoint wi = w;
          wi.pose_BT = pose_to_vector(Xi);
          wi.blend_radius.reset();
          out.push_back(std::move(wi));
          ++inserted;
        }
      }
      out.push_back(std::move(w));
    }
    traj_.waypoints = std::move(out);
    double process_length = 0.0;
    for (std::size_t k = 1; k < traj_.waypoints.size(); ++k) {
      if (!traj_.waypoints[k].process.value_or(false)) continue;
      process_length +=
          (traj_.waypoints[k].X_BT().translation() - traj_.waypoints[k - 1].X_BT().translation())
              .norm();
    }
    process_length_ = process_length;
    m["max_step_m"] = step;
    m["inserted"] = inserted;
    m["waypoints"] = traj_.waypoints.size();
    m["process_length_m"] = process_length;
    m["standoff_m"] = pr.standoff;
    return "ok";
  }

  // ------------------------------------------------------------------------------ joints
  std::string joint_stage(json& m) {
    std::vector<Isometry3> targets;
    targets.reserve(traj_.waypoints.size());
    for (const Waypoint& w : traj_.waypoints) targets.push_back(w.X_BT());
    BranchChoiceOptions o;
    o.free_z_range = job_.planner.free_z;
    o.speed = job_.process.speed;
    o.X_FT = X_FT_;
    o.max_velocity = limits_.velocity;
    o.q_start = job_.robot.home;
    // Travel moves are timed at the travel speed; the branch choice uses the slower process
    // speed everywhere, which only makes its joint-step test stricter.
    solvers::PathSolveOptions so;
    so.stage1 = o;
    so.problem.position_tolerance = job_.planner.position_tolerance;
    so.problem.tilt_tolerance = job_.planner.tilt_tolerance;
    so.problem.free_z_range = job_.planner.free_z;
    so.problem.max_velocity = limits_.velocity;
    so.problem.X_FT = X_FT_;
    so.run_stage2 = job_.planner.solver != "none";
    if (so.run_stage2) so.solver = job_.planner.solver;
    so.max_iterations = static_cast<int>(job_.planner.max_iter);
    if (query_) {
      so.stage1.clearance = query_.get();
      so.problem.clearance = query_.get();
      // Pairs enter the NLP's active set kClearanceLead before they reach their margin.
      so.problem.clearance_activation = job_.planner.collision_margin + solvers::kClearanceLead;
    }
    const solvers::PathSolveResult r = solvers::solve_path(robot_, targets, so);
    m["status"] = solvers::to_string(r.status);
    m["stage2"] = so.run_stage2;
    m["iterations"] = r.statistics.iterations;
    m["stage1_cost"] = r.statistics.stage1_cost;
    m["constraint_violation"] = std::isfinite(r.statistics.constraint_violation)
                                    ? json(r.statistics.constraint_violation)
                                    : json(nullptr);
    if (!r.ok()) {
      const PlanStatus status = r.status == solvers::PathSolveStatus::kInvalidPose
                                    ? PlanStatus::kBadInput
                                    : PlanStatus::kInfeasible;
      throw StageFailure{status,
                         r.message +
                             " (waypoints count from 0 after the poses stage; see the "
                             "report)",
                         r.failed_index};
    }
    // Margins of the solved path, for the report and the trajectory's diagnostics columns.
    double min_wrist = std::numeric_limits<double>::infinity();
    double max_position_error = 0.0;
    double max_tilt = 0.0;
    double min_joint_limit = std::numeric_limits<double>::infinity();
    for (const solvers::WaypointMargins& w : r.margins) {
      min_wrist = std::min(min_wrist, w.wrist);
      max_position_error = std::max(max_position_error, w.position_error);
      max_tilt = std::max(max_tilt, w.tilt);
      min_joint_limit = std::min(min_joint_limit, w.joint_limit);
    }
    m["max_position_error_m"] = max_position_error;
    m["max_tilt_rad"] = max_tilt;
    m["min_wrist_sin_q5"] = min_wrist;
    m["min_joint_limit_margin_rad"] = min_joint_limit;
    traj_.extra_columns = {"pos_err", "tilt", "wrist", "joint_margin"};
    for (std::size_t k = 0; k < traj_.waypoints.size(); ++k) {
      Waypoint& w = traj_.waypoints[k];
      w.q = r.q[k];
      // The pose actually reached (within the tolerances), so that the program and the check
      // agree with the joints.
      w.pose_BT = pose_to_vector(robot_.forward(r.q[k]) * X_FT_);
      const solvers::WaypointMargins& mk = r.margins[k];
      w.extra = {mk.position_error, mk.tilt, mk.wrist, mk.joint_limit};
    }
    m["solver"] = job_.planner.solver;
    if (job_.robot.home) add_home_moves();
    return "ok";
  }

  /// Every waypoint's clearance, then every joint-linear segment between consecutive waypoints
  /// (conservative advancement: a proven bound, not sampling).
  std::string collision_stage(json& m) {
    const std::size_t n = traj_.waypoints.size();
    double min_margin = std::numeric_limits<double>::infinity();
    std::size_t worst_index = 0;
    std::string worst_pair;
    traj_.extra_columns.push_back("clearance");
    for (std::size_t k = 0; k < n; ++k) {
      Waypoint& w = traj_.waypoints[k];
      const solvers::CellClearance c = query_->query(*w.q);
      if (!c.ok)
        throw StageFailure{PlanStatus::kInternal,
                           "waypoint " + std::to_string(k) + ": " + c.message, k};
      w.extra.push_back(c.min_margin);
      if (c.min_margin < min_margin) {
        min_margin = c.min_margin;
        worst_index = k;
        worst_pair = c.worst.body_a + " vs " + c.worst.body_b;
      }
      if (c.min_margin < -1e-6) {
        throw StageFailure{PlanStatus::kInfeasible,
                           "waypoint " + std::to_string(k) + ": " + c.worst.body_a + " vs " +
                               c.worst.body_b + " is " + std::to_string(c.min_margin * 1e3) +
                               " mm inside its margin",
                           k};
      }
      progress(0.5 * static_cast<double>(k + 1) / static_cast<double>(n));
    }
    int uncertain = 0;
    for (std::size_t k = 1; k < n; ++k) {
      const solvers::SegmentClearance c =
          query_->check_segment(*traj_.waypoints[k - 1].q, *traj_.waypoints[k].q);
      if (c.status == solvers::SegmentStatus::kViolation ||
          c.status == solvers::SegmentStatus::kError) {
        throw StageFailure{
            PlanStatus::kInfeasible,
            "segment " + std::to_string(k - 1) + "-" + std::to_string(k) + ": " + c.message, k};
      }
      if (c.status == solvers::SegmentStatus::kUncertain) ++uncertain;
      progress(0.5 + 0.5 * static_cast<double>(k) / static_cast<double>(n));
    }
    m["bodies"] = request_.scene->bodies().size();
    m["pairs"] = request_.scene->pairs().size();
    m["margin_m"] = request_.scene->margin();
    m["min_clearance_minus_margin_m"] = min_margin;
    m["worst_waypoint"] = worst_index;
    m["worst_pair"] = worst_pair;
    m["segments_checked"] = n > 0 ? n - 1 : 0;
    m["segments_uncertain"] = uncertain;
    if (uncertain > 0) {
      throw StageFailure{
          PlanStatus::kInfeasible,
          std::to_string(uncertain) + " segments could not be proven clear (treated as collisions)",
          {}};
    }
    return "ok";
  }

  /// movej from the home configuration to the first waypoint and back at the end.
  void add_home_moves() {
    Waypoint home;
    home.move = MoveType::kMoveJ;
    home.q = *job_.robot.home;
    home.pose_BT = pose_to_vector(robot_.forward(*job_.robot.home) * X_FT_);
    home.process = false;
    traj_.waypoints.insert(traj_.waypoints.begin(), home);
    traj_.waypoints.push_back(home);
    for (Waypoint& w : traj_.waypoints) {
      if (!w.extra.empty() || traj_.extra_columns.empty()) continue;
      w.extra.assign(traj_.extra_columns.size(), std::nan(""));
    }
  }

  // ------------------------------------------------------------------------------ time
  std::string retime_stage(json& m, PlanResult& result) {
    m["mode"] = job_.planner.retime;
    if (job_.planner.retime == "none") return "skipped";
    RetimeOptions o;
    o.max_velocity = limits_.velocity;
    o.max_acceleration = limits_.acceleration;
    o.max_tcp_speed = job_.process.speed;
    // The bead at the process speed; approach, retract, travel and home moves at the travel
    // speed (a segment belongs to the waypoint it leads into).
    o.segment_tcp_speed.resize(traj_.waypoints.size() > 0 ? traj_.waypoints.size() - 1 : 0);
    for (std::size_t k = 0; k < o.segment_tcp_speed.size(); ++k) {
      o.segment_tcp_speed[k] = traj_.waypoints[k + 1].process.value_or(false)
                                   ? job_.process.speed
                                   : job_.process.travel_speed;
    }
    o.robot = &robot_;
    o.tcp = job_.tool.tcp;
    o.knots = KnotSpacing::kChordLength;
    o.grid_intervals = std::max<std::size_t>(2400, 4 * traj_.waypoints.size());
    o.max_jerk = job_.robot.joint_jerk_limits;
    // With jerk limits the time law is the smooth one of the Ipopt jerk stage, warm started
    // from (and bounded by) the reachability pass's.
    solvers::JerkRetimeResult jr;
    if (o.max_jerk) jr = solvers::retime_with_jerk(traj_, o);
    const RetimeResult r = o.max_jerk ? std::move(jr.timing) : retime(traj_, o);
    m["status"] = to_string(r.status);
    if (!r.ok()) {
      throw StageFailure{
          r.status == RetimeStatus::kInvalidInput ? PlanStatus::kBadInput : PlanStatus::kInfeasible,
          r.message,
          {}};
    }
    traj_ = r.trajectory;
    result.duration = r.stats.duration;
    m["duration_s"] = r.stats.duration;
    m["grid_intervals"] = r.stats.grid_intervals;
    m["max_velocity_ratio_1khz"] = r.stats.max_velocity_ratio_1khz;
    m["max_acceleration_ratio_1khz"] = r.stats.max_acceleration_ratio_1khz;
    m["max_tcp_speed_ratio_1khz"] = r.stats.max_tcp_speed_ratio_1khz;
    if (o.max_jerk) {
      m["max_jerk_ratio_1khz"] = r.stats.max_jerk_ratio_1khz;
      json js;
      js["duration_without_jerk_limits_s"] = jr.warm_start_duration;
      js["ipopt_iterations"] = jr.iterations;
      js["ipopt_solves"] = jr.rounds;
      js["control_points"] = jr.control_points;
      js["rows"] = jr.constraint_rows;
      js["profile_scale"] = jr.profile_scale;
      m["jerk_stage"] = std::move(js);
    }
    json shortfalls = json::array();
    for (const SpeedShortfall& s : r.speed_shortfalls) {
      shortfalls.push_back({{"first_waypoint", s.first_waypoint},
                            {"last_waypoint", s.last_waypoint},
                            {"start_time_s", s.start_time},
                            {"end_time_s", s.end_time},
                            {"min_speed_m_s", s.min_speed}});
    }
    m["process_speed_shortfalls"] = std::move(shortfalls);
    return "ok";
  }

  // ------------------------------------------------------------------------------ outputs
  std::string script_stage(json& m, PlanResult& result) {
    const JobOutput& out = job_.output;
    UrScriptOptions o;
    o.layout = out.layout == "paper" ? UrScriptLayout::kPaper : UrScriptLayout::kProgram;
    if (out.frame == "absolute") o.frame = UrScriptFrame::kAbsolute;
    if (out.frame == "relative") o.frame = UrScriptFrame::kRelative;
    if (out.move == "movel") o.move = MoveType::kMoveL;
    if (out.move == "movej") o.move = MoveType::kMoveJ;
    if (out.move == "movep") o.move = MoveType::kMoveP;
    if (out.move == "servoj") o.move = MoveType::kServoJ;
    if (out.blend == "auto") o.blend = BlendMode::kAuto;
    if (out.blend == "fixed") o.blend = BlendMode::kFixed;
    if (out.blend == "none") o.blend = BlendMode::kNone;
    o.blend_radius = out.blend_radius;
    o.blend_tolerance = out.blend_tolerance;
    o.loops = static_cast<int>(out.loops);
    o.name = out.name;
    o.tool_speed = job_.process.travel_speed;
    o.use_times = job_.planner.retime != "none";
    if (!job_.tool.tcp.isZero()) o.tcp = job_.tool.tcp;
    const std::string& io = job_.process.io;
    o.process_output.kind = io == "standard"       ? ProcessOutputKind::kStandard
                            : io == "configurable" ? ProcessOutputKind::kConfigurable
                            : io == "tool"         ? ProcessOutputKind::kTool
                                                   : ProcessOutputKind::kNone;
    o.process_output.index = static_cast<int>(job_.process.io_index);
    try {
      validate_urscript_options(o);
    } catch (const std::invalid_argument& e) {
      throw StageFailure{PlanStatus::kBadInput, std::string("output: ") + e.what(), {}};
    }
    UrScriptResult r = generate_urscript(traj_, o);
    if (!r.ok()) throw StageFailure{PlanStatus::kInternal, r.message, r.waypoint};
    m["lines"] = r.stats.lines;
    m["bytes"] = r.stats.bytes;
    m["moves"] = r.stats.moves;
    m["blends"] = r.stats.blends;
    m["max_corner_deviation_m"] = r.stats.max_corner_deviation;
    m["warnings"] = r.warnings;
    program_ = std::move(r.script);
    result.process_length = process_length_;
    return "ok";
  }

  std::string check_stage(json& m) {
    ScriptCheckOptions o;
    o.robot = &robot_;
    o.joint_limits = limits_;
    o.against = &traj_;
    if (!traj_.waypoints.empty()) {
      const Waypoint& first = traj_.waypoints.front();
      o.start_tcp_pose = first.X_BT();
      if (first.q) o.start_joints = *first.q;
    }
    const ScriptCheckResult r = check_urscript(program_, o);
    m["errors"] = r.error_count();
    m["warnings"] = r.warning_count();
    m["targets_matched"] = r.against.targets;
    m["matched"] = r.against.matched;
    if (!r.ok() || !r.against.matched) {
      std::string first = "the generated program does not pass its replay check";
      for (const ScriptFinding& f : r.findings) {
        if (f.severity != ScriptSeverity::kError) continue;
        first += ": line " + std::to_string(f.line) + ": " + f.message;
        break;
      }
      throw StageFailure{PlanStatus::kInternal, first, {}};
    }
    return "ok";
  }

  std::string report_json(const PlanResult& result) const {
    json j;
    j["urcam"] = request_.version;
    int nlopt_major = 0;
    int nlopt_minor = 0;
    int nlopt_bugfix = 0;
    nlopt_version(&nlopt_major, &nlopt_minor, &nlopt_bugfix);
    j["versions"] = {
        {"urcam", request_.version},
        {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                      "." + std::to_string(EIGEN_MINOR_VERSION)},
        {"ipopt", IPOPT_VERSION},
        {"nlopt", std::to_string(nlopt_major) + "." + std::to_string(nlopt_minor) + "." +
                      std::to_string(nlopt_bugfix)},
        {"fcl", FCL_VERSION}};
    j["job"] = job_.file.filename().string();
    j["status"] = to_string(result.status);
    j["message"] = result.message;
    j["robot"] = robot_.name();
    json stages = json::array();
    for (const PlanStageReport& s : stages_) {
      json e;
      e["stage"] = s.name;
      e["status"] = s.status;
      if (report_.timings) e["seconds"] = s.seconds;
      e["metrics"] = json::parse(s.metrics_json);
      stages.push_back(std::move(e));
    }
    j["stages"] = std::move(stages);
    json failures = json::array();
    for (const PlanFailure& f : result.failures) {
      failures.push_back({{"stage", f.stage}, {"waypoint", f.waypoint}, {"reason", f.reason}});
    }
    j["failures"] = std::move(failures);
    j["summary"] = {{"waypoints", result.waypoints},
                    {"duration_s", result.duration},
                    {"process_length_m", result.process_length}};
    j["configuration"] = job_.effective_yaml;
    return j.dump(2) + "\n";
  }

  const JobConfig& job_;
  const RobotModel& robot_;
  const PlanRequest& request_;
  PlanReportOptions report_;
  JointLimits limits_;
  Isometry3 X_FT_ = Isometry3::Identity();
  Trajectory traj_;
  std::string program_;
  double process_length_ = 0.0;
  std::string current_stage_ = "setup";
  std::unique_ptr<solvers::CollisionQuery> query_;
  std::vector<PlanStageReport> stages_;
};

}  // namespace

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kPlanned:
      return "planned";
    case PlanStatus::kBadInput:
      return "bad input";
    case PlanStatus::kInfeasible:
      return "infeasible";
    case PlanStatus::kInternal:
      return "internal error";
  }
  return "unknown";
}

PlanResult plan_job(const PlanRequest& request, const PlanReportOptions& report) {
  if (request.job == nullptr) throw std::invalid_argument("plan_job: expected a job, got null");
  if (request.robot == nullptr) {
    throw std::invalid_argument("plan_job: expected a robot model, got null");
  }
  return Runner(request, report).run();
}

}  // namespace urcam
