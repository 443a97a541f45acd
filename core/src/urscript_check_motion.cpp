#include "urscript_check_motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "urcam/core/pose.hpp"

namespace urcam::urscript {
namespace {

constexpr std::array<const char*, kNumJoints> kJointNames = {"base",    "shoulder", "elbow",
                                                             "wrist 1", "wrist 2",  "wrist 3"};

std::string joint_label(int i) {
  return "joint " + std::to_string(i + 1) + " (" + kJointNames[static_cast<std::size_t>(i)] + ")";
}

/// Slack for comparisons of numbers the script prints with 6 decimals: a limit counts as
/// exceeded only beyond this relative margin, so a value printed as exactly the limit passes.
constexpr double kRelativeSlack = 1e-9;

bool exceeds(double value, double limit) { return value > limit * (1.0 + kRelativeSlack); }

bool blendable(ScriptMotionType t) {
  return t == ScriptMotionType::kMoveL || t == ScriptMotionType::kMoveJ ||
         t == ScriptMotionType::kMoveP || t == ScriptMotionType::kMoveC;
}

bool tool_space(ScriptMotionType t) {
  return t == ScriptMotionType::kMoveL || t == ScriptMotionType::kMoveP ||
         t == ScriptMotionType::kMoveC;
}

/// Collapses findings that a loop repeats at the same source position into one, with a count.
class Repeats {
 public:
  explicit Repeats(Diagnostics& diag) : diag_(diag) {}
  Repeats(const Repeats&) = delete;
  Repeats& operator=(const Repeats&) = delete;
  ~Repeats() {
    for (const Entry& e : entries_) {
      std::string message = e.message;
      if (e.count > 1) message += " (" + std::to_string(e.count) + " times at this line)";
      diag_.add(e.line, e.column, e.severity, e.code, std::move(message));
    }
  }

  void add(int line, int column, ScriptSeverity severity, const std::string& code,
           std::string message) {
    const auto key = std::make_tuple(line, column, code);
    if (auto it = index_.find(key); it != index_.end()) {
      ++entries_[it->second].count;
      return;
    }
    index_.emplace(key, entries_.size());
    entries_.push_back({line, column, severity, code, std::move(message), 1});
  }
  void error(const ScriptMotion& m, const std::string& code, std::string message) {
    add(m.line, m.column, ScriptSeverity::kError, code, std::move(message));
  }
  void warning(const ScriptMotion& m, const std::string& code, std::string message) {
    add(m.line, m.column, ScriptSeverity::kWarning, code, std::move(message));
  }

 private:
  struct Entry {
    int line;
    int column;
    ScriptSeverity severity;
    std::string code;
    std::string message;
    int count;
  };
  Diagnostics& diag_;
  std::vector<Entry> entries_;
  std::map<std::tuple<int, int, std::string>, std::size_t> index_;
};

std::string m_s(double v) { return format_number(v) + " m/s"; }
std::string rad_s(double v) { return format_number(v, 4) + " rad/s"; }

void check_arguments(const ScriptMotion& m, Repeats& out) {
  const std::string fn = std::string(to_string(m.type)) + "()";
  const auto negative = [&](double x, const char* name) {
    if (x < 0) out.error(m, "arguments", fn + ": " + name + " = " + format_number(x) + " < 0");
  };
  negative(m.a, "a");
  negative(m.v, "v");
  negative(m.t, "t");
  negative(m.r, "r");
  const bool moves = blendable(m.type);
  if (moves && m.t == 0.0 && (m.v == 0.0 || m.a == 0.0)) {
    out.error(m, "arguments",
              fn + ": " + (m.v == 0.0 ? "v" : "a") + " = 0 and no time t: the move never ends");
  }
  if (m.type == ScriptMotionType::kServoJ) {
    if (!(m.t > 0.0)) out.error(m, "servoj-parameter", "servoj(): t must be > 0");
    if (m.lookahead_time < kServojMinLookahead || m.lookahead_time > kServojMaxLookahead) {
      out.error(m, "servoj-parameter",
                "servoj(): lookahead_time " + format_number(m.lookahead_time) +
                    " s is outside [0.03, 0.2] s");
    }
    if (m.gain < kServojMinGain || m.gain > kServojMaxGain) {
      out.error(m, "servoj-parameter",
                "servoj(): gain " + format_number(m.gain) + " is outside [100, 2000]");
    }
  }
  if ((m.type == ScriptMotionType::kSpeedJ || m.type == ScriptMotionType::kSpeedL ||
       m.type == ScriptMotionType::kStopJ || m.type == ScriptMotionType::kStopL) &&
      !(m.a > 0.0)) {
    out.error(m, "arguments", fn + ": a must be > 0");
  }
}

void check_tool_speed(const ScriptMotion& m, const std::optional<Isometry3>& from,
                      const ScriptCheckOptions& options, Repeats& out) {
  const std::string fn = std::string(to_string(m.type)) + "()";
  if (m.t == 0.0 && exceeds(m.v, options.max_tool_speed)) {
    out.error(m, "speed-limit",
              fn + ": tool speed v = " + m_s(m.v) + " exceeds the cap of " +
                  m_s(options.max_tool_speed) +
                  " (tool speed limit of UR's default safety configuration)");
  }
  if (m.t == 0.0 && exceeds(m.a, options.max_tool_acceleration)) {
    out.warning(m, "acceleration-limit",
                fn + ": tool acceleration a = " + format_number(m.a) +
                    " m/s^2 is above the recommended " +
                    format_number(options.max_tool_acceleration) + " m/s^2");
  }
  if (m.t > 0.0 && from && m.X_BT) {
    const double d = (m.X_BT->translation() - from->translation()).norm();
    if (exceeds(d / m.t, options.max_tool_speed)) {
      out.error(m, "speed-limit",
                fn + ": " + format_number(d) + " m in t = " + format_number(m.t) +
                    " s is a tool speed of at least " + m_s(d / m.t) + ", over the cap of " +
                    m_s(options.max_tool_speed));
    }
  }
}

void check_joint_move(const ScriptMotion& m, const std::optional<JointVector>& from,
                      const JointLimits& limits, Repeats& out) {
  const std::string fn = std::string(to_string(m.type)) + "()";
  if (from && m.q) {
    const JointVector dq = (*m.q - *from).cwiseAbs();
    const double lead = dq.maxCoeff();
    if (lead <= 0.0) return;
    for (int i = 0; i < kNumJoints; ++i) {
      const double share = dq[i] / lead;
      if (m.t == 0.0 && exceeds(m.v * share, limits.velocity[i])) {
        out.error(m, "speed-limit",
                  fn + ": v = " + rad_s(m.v) + " moves " + joint_label(i) + " at " +
                      rad_s(m.v * share) + ", over its limit of " + rad_s(limits.velocity[i]));
        return;
      }
      if (m.t == 0.0 && exceeds(m.a * share, limits.acceleration[i])) {
        out.error(m, "acceleration-limit",
                  fn + ": a = " + format_number(m.a, 4) + " rad/s^2 accelerates " + joint_label(i) +
                      " at " + format_number(m.a * share, 4) + " rad/s^2, over its limit of " +
                      format_number(limits.acceleration[i], 4) + " rad/s^2");
        return;
      }
      if (m.t > 0.0 && exceeds(dq[i] / m.t, limits.velocity[i])) {
        out.error(m, "speed-limit",
                  fn + ": " + joint_label(i) + " turns " + format_number(dq[i], 4) +
                      " rad in t = " + format_number(m.t) + " s, at least " + rad_s(dq[i] / m.t) +
                      ", over its limit of " + rad_s(limits.velocity[i]));
        return;
      }
    }
    return;
  }
  // Without the start of the move, the leading joint is unknown: only a v or a that no joint can
  // reach is an error; one that some joint cannot reach is a warning.
  if (m.t != 0.0) return;
  const auto check = [&](double value, const JointVector& limit, const char* what, const char* unit,
                         const char* code) {
    if (exceeds(value, limit.maxCoeff())) {
      out.error(m, code,
                fn + ": " + what + " = " + format_number(value, 4) + " " + unit +
                    " is over every joint's limit (at most " + format_number(limit.maxCoeff(), 4) +
                    " " + unit + ")");
    } else if (exceeds(value, limit.minCoeff())) {
      int i = 0;
      limit.minCoeff(&i);
      out.warning(m, code,
                  fn + ": " + what + " = " + format_number(value, 4) + " " + unit +
                      " is over the limit of " + joint_label(i) + " (" +
                      format_number(limit[i], 4) + " " + unit + ") if that joint leads");
    }
  };
  check(m.v, limits.velocity, "v", "rad/s", "speed-limit");
  check(m.a, limits.acceleration, "a", "rad/s^2", "acceleration-limit");
}

/// Joint accelerations of servoj streams. A stream interpolated linearly between waypoints has
/// piecewise-constant velocity, so step-to-step differences would be infinite accelerations at
/// every waypoint even for a perfectly timed trajectory. Instead the stream is split into runs of
/// constant velocity (the segments between waypoints) and the acceleration between runs i and
/// i+1 is (v_{i+1} - v_i) / ((T_i + T_{i+1}) / 2): exact for a trajectory with piecewise-constant
/// acceleration sampled at its waypoints. The stream starts and ends at rest (the approach move
/// stops; after the last set-point the robot stops).
void check_servo_streams(const std::vector<ScriptMotion>& motions,
                         const std::optional<JointVector>& start_joints, const JointLimits& limits,
                         Repeats& out) {
  struct Run {
    JointVector v;
    double duration;
    const ScriptMotion* first;
  };
  const auto streamable = [](const ScriptMotion& m) {
    return m.type == ScriptMotionType::kServoJ && m.q && m.t > 0.0;
  };
  std::size_t i = 0;
  while (i < motions.size()) {
    if (!streamable(motions[i])) {
      ++i;
      continue;
    }
    // Plain value + flag rather than an optional: GCC 12 warns about optional<JointVector> here.
    const std::optional<JointVector>& before = i == 0 ? start_joints : motions[i - 1].q;
    bool has_q = before.has_value();
    JointVector q = has_q ? *before : JointVector::Zero();
    // Without the joints before the stream its first velocity is unknown: do not assume rest.
    const bool from_rest = has_q && (i == 0 || motions[i - 1].type != ScriptMotionType::kServoJ);
    std::vector<Run> runs;
    runs.push_back({JointVector::Zero(), 0.0, &motions[i]});
    double tolerance = 0.0;
    for (; i < motions.size() && streamable(motions[i]); ++i) {
      const ScriptMotion& m = motions[i];
      if (!has_q) {
        q = *m.q;
        has_q = true;
        continue;
      }
      const JointVector v = (*m.q - q) / m.t;
      q = *m.q;
      // 6-decimal set-points: velocities of one run may differ by 2e-6 rad / t.
      tolerance = 2e-6 / m.t;
      if ((v - runs.back().v).cwiseAbs().maxCoeff() <= tolerance && runs.size() > 1) {
        runs.back().duration += m.t;
      } else if (runs.size() == 1 && !from_rest) {
        runs.back() = {v, m.t, &m};  // the stream continues one whose velocity is unknown
      } else {
        runs.push_back({v, m.t, &m});
      }
    }
    runs.push_back({JointVector::Zero(), 0.0, &motions[i - 1]});
    for (std::size_t r = 1; r < runs.size(); ++r) {
      const double span = 0.5 * (runs[r - 1].duration + runs[r].duration);
      if (span <= 0.0) continue;
      for (int k = 0; k < kNumJoints; ++k) {
        const double a = std::fabs(runs[r].v[k] - runs[r - 1].v[k]) / span;
        if (a > limits.acceleration[k] * (1.0 + 1e-6) + tolerance / span) {
          out.error(*runs[r].first, "acceleration-limit",
                    "servoj(): the stream changes the speed of " + joint_label(k) + " by " +
                        rad_s(std::fabs(runs[r].v[k] - runs[r - 1].v[k])) + " here, " +
                        format_number(a, 4) + " rad/s^2 over its segments, above its limit of " +
                        format_number(limits.acceleration[k], 4) + " rad/s^2");
          break;
        }
      }
    }
  }
}

}  // namespace

void check_motions(const ScriptReplay& replay, const ScriptCheckOptions& options,
                   Diagnostics& diag) {
  Repeats out(diag);
  std::optional<JointLimits> limits = options.joint_limits;
  if (!limits && options.robot != nullptr) limits = options.robot->limits();

  // State before each motion: where the TCP and the joints are (when known).
  std::optional<Isometry3> pose = options.start_tcp_pose;
  std::optional<JointVector> q = options.start_joints;
  bool warned_fk = false;
  const std::vector<ScriptMotion>& motions = replay.motions;

  for (std::size_t i = 0; i < motions.size(); ++i) {
    const ScriptMotion& m = motions[i];
    const std::string fn = std::string(to_string(m.type)) + "()";
    check_arguments(m, out);

    // Blends: r_prev + r <= |P_prev P| for consecutive blended targets (UR: "if the blend region
    // of this move overlaps with the blend radius of previous or following waypoints, this move
    // will be skipped"). The start of the program is a waypoint with r = 0.
    if (blendable(m.type)) {
      const ScriptMotion* prev = i > 0 ? &motions[i - 1] : nullptr;
      const bool prev_blendable = prev != nullptr && blendable(prev->type);
      const double r_prev = prev_blendable ? prev->r : 0.0;
      // Pointers, not optional copies: GCC 12 warns about optional<Isometry3> copies here.
      const std::optional<Isometry3>* from_slot = prev_blendable    ? &prev->X_BT
                                                  : prev == nullptr ? &options.start_tcp_pose
                                                                    : nullptr;
      const Isometry3* from =
          from_slot != nullptr && from_slot->has_value() ? &**from_slot : nullptr;
      if ((m.r > 0.0 || r_prev > 0.0) && (prev_blendable || prev == nullptr)) {
        if (from != nullptr && m.X_BT) {
          const double d = (m.X_BT->translation() - from->translation()).norm();
          if (m.r + r_prev > d + 1e-12) {
            const std::string where =
                prev_blendable ? "the previous target (line " + std::to_string(prev->line) + ")"
                               : "the start pose";
            out.error(m, "blend-overlap",
                      "blend radius " + format_number(m.r) + " m" +
                          (prev_blendable ? " + " + format_number(r_prev) + " m of " + where
                                          : std::string()) +
                          " exceeds the " + format_number(d) + " m from " +
                          (prev_blendable ? "that target" : where) +
                          ": overlapping blends, the controller skips the move");
          }
        } else if (!warned_fk && ((prev_blendable && prev->q && !prev->X_BT) || (m.q && !m.X_BT))) {
          warned_fk = true;
          out.warning(m, "blend-overlap",
                      "blend radii of joint targets are not checked: no robot model for their "
                      "TCP positions");
        }
      }
      if (m.r > 0.0 && i + 1 == motions.size() && replay.complete) {
        out.warning(m, "blend-overlap",
                    "blend radius " + format_number(m.r) +
                        " m at the last motion of the program: there is nothing to blend into");
      }
    }

    // Speeds and accelerations.
    if (tool_space(m.type)) check_tool_speed(m, pose, options, out);
    if (m.type == ScriptMotionType::kMoveJ && limits) check_joint_move(m, q, *limits, out);
    if (m.type == ScriptMotionType::kServoJ && limits && m.q && m.t > 0.0) {
      if ((m.a != 0.0 || m.v != 0.0) && (exceeds(m.v, limits->velocity.maxCoeff()) ||
                                         exceeds(m.a, limits->acceleration.maxCoeff()))) {
        out.warning(m, "speed-limit",
                    "servoj(): v/a over the joint limits (the controller ignores them)");
      }
      if (q) {
        const JointVector velocity = (*m.q - *q) / m.t;
        // The set-points are printed with 6 decimals: allow 1e-6 rad of rounding per step.
        const double rounding = 1e-6 / m.t;
        for (int k = 0; k < kNumJoints; ++k) {
          if (std::fabs(velocity[k]) > limits->velocity[k] * (1.0 + kRelativeSlack) + rounding) {
            out.error(m, "speed-limit",
                      "servoj(): this step moves " + joint_label(k) + " at " +
                          rad_s(std::fabs(velocity[k])) + ", over its limit of " +
                          rad_s(limits->velocity[k]));
            break;
          }
        }
      }
    }
    if (m.type == ScriptMotionType::kSpeedJ && limits && m.q) {
      for (int k = 0; k < kNumJoints; ++k) {
        if (exceeds(std::fabs((*m.q)[k]), limits->velocity[k])) {
          out.error(m, "speed-limit",
                    "speedj(): " + joint_label(k) + " speed " + rad_s(std::fabs((*m.q)[k])) +
                        " is over its limit of " + rad_s(limits->velocity[k]));
          break;
        }
      }
      if (exceeds(m.a, limits->acceleration.maxCoeff())) {
        out.error(m, "acceleration-limit",
                  "speedj(): a = " + format_number(m.a, 4) +
                      " rad/s^2 is over every joint's "
                      "acceleration limit");
      }
    }

    // State after the motion.
    const bool stops_knowledge =
        m.type == ScriptMotionType::kSpeedJ || m.type == ScriptMotionType::kSpeedL ||
        m.type == ScriptMotionType::kStopJ || m.type == ScriptMotionType::kStopL;
    pose = stops_knowledge ? std::nullopt : m.X_BT;
    q = stops_knowledge ? std::nullopt : m.q;
  }

  if (limits) check_servo_streams(motions, options.start_joints, *limits, out);

  // Outputs inside blends: "statements after a blended waypoint run when the robot enters the
  // blend", so the output switches up to r before the target.
  for (const ScriptIoEvent& io : replay.io) {
    if (io.motions_before == 0) continue;
    const ScriptMotion& m = motions[io.motions_before - 1];
    if (blendable(m.type) && m.r > 0.0) {
      out.add(io.line, io.column, ScriptSeverity::kWarning, "io-blend",
              io.function + "() follows a blended target (line " + std::to_string(m.line) +
                  ", r = " + format_number(m.r) +
                  " m): it switches when the robot enters the blend, before the target");
    }
  }
}

// ------------------------------------------------------------------------------ --against

namespace {

bool is_target(ScriptMotionType t) { return blendable(t) || t == ScriptMotionType::kServoJ; }

struct Matcher {
  Matcher(const ScriptReplay& r, const Trajectory& t, const ScriptCheckOptions& o)
      : replay(r), trajectory(t), options(o) {}

  const ScriptReplay& replay;
  const Trajectory& trajectory;
  const ScriptCheckOptions& options;
  std::vector<const ScriptMotion*> targets;
  std::optional<Isometry3> relative;  // S * X_0^-1 for relative programs
  std::size_t next = 0;               // next target to match
  std::size_t pass = 0;
  std::string failure;
  bool missing = false;  // the failure is a waypoint without a target
  int failure_line = 0;
  int failure_column = 0;

  std::string waypoint_name(std::size_t k) const {
    return "waypoint " + std::to_string(k + 1) + " (CSV data row " + std::to_string(k + 1) +
           (pass > 0 ? ", pass " + std::to_string(pass + 1) : "") + ")";
  }

  bool fail_at(const ScriptMotion* m, std::string message) {
    failure = std::move(message);
    failure_line = m != nullptr ? m->line : 0;
    failure_column = m != nullptr ? m->column : 0;
    return false;
  }

  std::optional<Isometry3> expected_pose(const Waypoint& w) const {
    std::optional<Isometry3> X;
    if (w.pose_BT) {
      X = w.X_BT();
    } else if (w.q && options.robot != nullptr) {
      X = options.robot->forward(*w.q) * replay.tcp.value_or(Isometry3::Identity());
    }
    if (X && relative) X = *relative * *X;
    return X;
  }

  /// Compares one target with waypoint k: its pose or joints, and its time.
  bool compare(const ScriptMotion& m, std::size_t k) {
    return compare_target(m, k) && compare_time(m, k);
  }

  /// A movej/movel with a time t= must take the waypoint's segment time t_k - t_k-1 of the
  /// trajectory (its `t` column, e.g. from `urcam retime`), to the 6 decimals the writer prints. A
  /// move without t= (the script ignores the times) or a waypoint without a previous time is not
  /// compared. The first waypoint of a pass has no segment in the trajectory.
  bool compare_time(const ScriptMotion& m, std::size_t k) {
    constexpr double kTimeTolerance = 1e-6;  // s: 6 printed decimals round by <= 5e-7
    // servoj's t is its set-point period (streams are matched by their clock instead).
    const bool timed_move =
        m.type == ScriptMotionType::kMoveJ || m.type == ScriptMotionType::kMoveL;
    if (!timed_move || !(m.t > 0.0) || k == 0) return true;
    const Waypoint& w = trajectory.waypoints[k];
    const Waypoint& prev = trajectory.waypoints[k - 1];
    if (!w.t || !prev.t) return true;
    const double expected = *w.t - *prev.t;
    if (std::fabs(m.t - expected) <= kTimeTolerance) return true;
    return fail_at(&m, std::string(to_string(m.type)) + " time t = " + format_number(m.t, 6) +
                           " s differs from the segment time of " + waypoint_name(k) + ": " +
                           format_number(expected, 6) + " s (t column " +
                           format_number(*prev.t, 6) + " -> " + format_number(*w.t, 6) +
                           " s, tolerance 1e-6 s)");
  }

  /// Compares one target's pose or joints with waypoint k.
  bool compare_target(const ScriptMotion& m, std::size_t k) {
    const Waypoint& w = trajectory.waypoints[k];
    const std::string what = std::string(to_string(m.type)) + " target";
    if (m.q && w.q) {
      const JointVector d = (*m.q - *w.q).cwiseAbs();
      int i = 0;
      const double worst = d.maxCoeff(&i);
      if (worst > options.angle_tolerance) {
        return fail_at(&m, what + " differs from " + waypoint_name(k) + ": " + joint_label(i) +
                               " by " + format_number(worst, 9) + " rad (tolerance " +
                               format_number(options.angle_tolerance, 9) + " rad)");
      }
      return true;
    }
    const std::optional<Isometry3> expected = expected_pose(w);
    if (!m.X_BT || !expected) {
      return fail_at(&m, what + " cannot be compared with " + waypoint_name(k) +
                             (m.X_BT ? ": the waypoint has no pose and no robot model was given"
                                     : ": its pose is not known (joint target without a robot "
                                       "model, or a value the replay cannot compute)"));
    }
    const double dp = (m.X_BT->translation() - expected->translation()).norm();
    const double dr = rotation_angle_between(m.X_BT->linear(), expected->linear());
    if (dp > options.position_tolerance || dr > options.angle_tolerance) {
      return fail_at(&m, what + " differs from " + waypoint_name(k) + " by " +
                             format_number(dp, 9) + " m and " + format_number(dr, 9) +
                             " rad (tolerance " + format_number(options.position_tolerance, 9) +
                             " m, " + format_number(options.angle_tolerance, 9) + " rad)" +
                             (relative ? " after moving the trajectory to the start pose" : ""));
    }
    return true;
  }

  /// Matches the servoj rows first..last (inclusive, all with t and joints) with the stream at
  /// `next`. The stream starts where the robot stands at waypoint `first`: the target at `next`
  /// (urcam's writer: the movej that approaches the stream) has its joints, and the stream clock
  /// is that waypoint's t. Every servoj set-point advances the clock by its own t; waypoint k must
  /// be the set-point nearest to t_k, within half its period (the writer rounds each waypoint to
  /// the period grid and interpolates linearly in between).
  bool match_stream(std::size_t first, std::size_t last) {
    const std::vector<Waypoint>& w = trajectory.waypoints;
    if (next >= targets.size()) {
      missing = true;
      return fail_at(last_target(), "the script has no target for " + waypoint_name(first));
    }
    if (!compare(*targets[next], first)) return false;
    double clock = *w[first].t;
    ++next;
    for (std::size_t k = first + 1; k <= last; ++k) {
      const double t_k = *w[k].t;
      while (true) {
        if (next >= targets.size() || targets[next]->type != ScriptMotionType::kServoJ) {
          missing = next >= targets.size();
          return fail_at(next < targets.size() ? targets[next] : last_target(),
                         "the servoj stream ends before " + waypoint_name(k) +
                             " at t = " + format_number(t_k) + " s");
        }
        const ScriptMotion& m = *targets[next];
        const double at = clock + m.t;
        const double half = 0.5 * m.t + 1e-9;
        clock = at;
        ++next;
        if (at < t_k - half) continue;  // interpolated set-point before waypoint k
        if (at > t_k + half) {
          return fail_at(&m, "the servoj stream has no set-point within half a period of t = " +
                                 format_number(t_k) + " s for " + waypoint_name(k) +
                                 " (this one is at " + format_number(at) + " s)");
        }
        if (compare(m, k)) break;
        // At exactly half a period from t_k the next set-point is as near: try it too.
        const bool tie = next < targets.size() &&
                         targets[next]->type == ScriptMotionType::kServoJ &&
                         std::fabs(at + targets[next]->t - t_k) <= 0.5 * targets[next]->t + 1e-9;
        if (!tie) return false;
      }
    }
    return true;
  }

  /// True when the script streams here (a servoj set-point next, or after the approach move):
  /// servoj rows written with another move command (a forced move type) match one to one.
  [[nodiscard]] bool stream_follows() const {
    const auto servo = [&](std::size_t i) {
      return i < targets.size() && targets[i]->type == ScriptMotionType::kServoJ;
    };
    return servo(next) || servo(next + 1);
  }

  const ScriptMotion* last_target() const { return targets.empty() ? nullptr : targets.back(); }

  /// One pass over waypoints first..n-1.
  bool match_pass(std::size_t first) {
    const std::vector<Waypoint>& w = trajectory.waypoints;
    for (std::size_t k = first; k < w.size(); ++k) {
      if (w[k].move == MoveType::kServoJ && w[k].t && w[k].q && stream_follows()) {
        std::size_t last = k;
        while (last + 1 < w.size() && w[last + 1].move == MoveType::kServoJ && w[last + 1].t &&
               w[last + 1].q) {
          ++last;
        }
        if (!match_stream(k, last)) return false;
        k = last;
        continue;
      }
      if (next >= targets.size()) {
        missing = true;
        return fail_at(last_target(), "the script has no target for " + waypoint_name(k) +
                                          ": it moves to " + std::to_string(targets.size()) +
                                          " targets in all");
      }
      if (!compare(*targets[next], k)) return false;
      ++next;
    }
    return true;
  }
};

}  // namespace

ScriptAgainstResult compare_with_trajectory(const ScriptReplay& replay,
                                            const Trajectory& trajectory,
                                            const ScriptCheckOptions& options, Diagnostics& diag) {
  ScriptAgainstResult result;
  result.waypoints = trajectory.waypoints.size();
  if (trajectory.waypoints.empty()) {
    diag.error(0, 0, "against", "the trajectory has no waypoints");
    return result;
  }
  if (!replay.complete) {
    diag.error(0, 0, "against",
               "the replay stopped early (see the errors above): nothing compared with the "
               "trajectory");
    return result;
  }
  Matcher m(replay, trajectory, options);
  for (const ScriptMotion& motion : replay.motions) {
    if (is_target(motion.type)) m.targets.push_back(&motion);
  }
  if (replay.reads_start_pose) {
    if (!options.start_tcp_pose) {
      diag.error(0, 0, "against",
                 "the program moves relative to the robot's start pose (it reads "
                 "get_actual_tcp_pose()): give the start pose to compare it with the trajectory");
      return result;
    }
    // The program maps waypoint k to S * X_0^-1 * X_k (the paper's pose_trans chain).
    const Waypoint& w0 = trajectory.waypoints.front();
    std::optional<Isometry3> X0;
    if (w0.pose_BT) {
      X0 = w0.X_BT();
    } else if (w0.q && options.robot != nullptr) {
      X0 = options.robot->forward(*w0.q) * replay.tcp.value_or(Isometry3::Identity());
    }
    if (!X0) {
      diag.error(0, 0, "against",
                 "waypoint 1 has no pose: a relative program cannot be compared with it");
      return result;
    }
    m.relative = *options.start_tcp_pose * X0->inverse();
  }
  result.compared = true;

  // Which waypoint the program starts with: a relative program stands at waypoint 1 when it
  // starts (its start pose) and moves to waypoints 2..n (the paper's p1..pn), unless its target
  // count says it moves to all n waypoints per pass.
  const std::size_t n = trajectory.waypoints.size();
  const std::size_t count = m.targets.size();
  std::size_t first = 0;
  if (replay.reads_start_pose && n >= 2 && !(count % n == 0 && count % (n - 1) != 0)) {
    first = 1;
  }
  result.first_waypoint = first;

  bool ok = true;
  while (true) {
    const std::size_t before = m.next;
    if (!m.match_pass(first)) {
      ok = false;
      if (m.pass > 0 && (m.next == before || m.missing)) {
        // The extra motions do not start another pass: report them as extra.
        m.failure = "the script moves to " + std::to_string(count - before) +
                    " more targets than the trajectory has waypoints (" + std::to_string(m.pass) +
                    (m.pass == 1 ? " pass" : " passes") + " matched); the first extra one is here";
        m.failure_line = m.targets[before]->line;
        m.failure_column = m.targets[before]->column;
      }
      break;
    }
    ++m.pass;
    if (m.next >= count) break;
  }
  result.passes = m.pass;
  result.targets = m.next;
  if (!ok) {
    diag.error(m.failure_line, m.failure_column, "against", m.failure);
    return result;
  }
  result.matched = true;
  return result;
}

}  // namespace urcam::urscript
