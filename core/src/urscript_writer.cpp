#include "urcam/core/urscript_writer.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include "urcam/core/urscript_check.hpp"

namespace urcam {
namespace {

/// Largest magnitude of any number written to a script. Keeps every fixed-point literal short
/// (no exponent form is ever needed) and far inside the controller's 32-bit float range.
constexpr double kMaxMagnitude = 1e9;
/// Each blend radius is at most this fraction of both adjacent segments, so that on every segment
/// r_i + r_{i+1} <= 0.9 |P_i P_{i+1}|: the overlap rule holds with a 10 % margin, which also
/// absorbs the 6-decimal rounding of the printed numbers.
constexpr double kSegmentFraction = 0.45;
/// Longest accepted program name (the controller shows it in its log; UR does not document a
/// limit, 64 is far above anything a user types).
constexpr std::size_t kMaxNameLength = 64;
/// UR's defaults of the move functions (URScript manual), omitted in the paper layout.
constexpr double kUrToolAcceleration = 1.2;
constexpr double kUrToolSpeed = 0.25;
constexpr double kUrJointAcceleration = 1.4;
constexpr double kUrJointSpeed = 1.05;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Ranges of speeds and accelerations, of the options and of the CSV values alike. The upper
/// ends are generous and only catch unit mistakes (mm/s typed as m/s, deg/s as rad/s): 5 m/s is
/// far above any UR tool speed (urcam check's default cap is 1.5 m/s), 2 pi rad/s the fastest UR
/// joint (360 deg/s), 40 rad/s^2 the joint acceleration UR's own driver script uses for speedj;
/// 50 m/s^2 is far above any process move. The robot's real limits are the checker's business.
constexpr double kMaxToolSpeed = 5.0;
constexpr double kMaxToolAcceleration = 50.0;
constexpr double kMaxJointSpeed = 2.0 * std::numbers::pi;
constexpr double kMaxJointAcceleration = 40.0;
/// Smallest speed / acceleration: one unit of the 6th decimal, below which it prints as 0.
constexpr double kMinRate = 1e-6;

/// URScript keywords and reserved words (plus Python-like words UR reserves), sorted. Rejecting
/// a few words too many is harmless; accepting a keyword as a name would break the program. Lower
/// case: compare case-insensitively.
constexpr std::array<std::string_view, 46> kUrScriptKeywords = {
    "and",     "as",    "assert", "break",          "class",  "continue", "def",           "del",
    "elif",    "else",  "end",    "enter_critical", "except", "exec",     "exit_critical", "false",
    "finally", "for",   "from",   "global",         "halt",   "if",       "import",        "in",
    "is",      "join",  "kill",   "lambda",         "local",  "none",     "not",           "or",
    "pass",    "print", "raise",  "return",         "run",    "sec",      "struct",        "thread",
    "true",    "try",   "while",  "with",           "xor",    "yield",
};

// ------------------------------------------------------------------------------ number format

/// Decimals of every number but relative-frame pose literals: 1 um / 1 urad, the resolution of the
/// controller's 32-bit floats.
constexpr int kDecimals = 6;
/// Decimals of pose literals in the relative frame. There a target is composed of two literals
/// (pose_inv(p0) and pk), whose 6-decimal roundings add up to ~2 um / 2 urad, over the 1e-6
/// that `urcam check --against` allows; 8 decimals keep the composed target within 2e-8.
constexpr int kRelativeDecimals = 8;

/// `value` fixed-point with `decimals` decimals ('.' whatever the locale, never an exponent); a
/// value that rounds to zero is printed unsigned. Callers guarantee |value| <= kMaxMagnitude.
void append_fixed(std::string& out, double value, int decimals = kDecimals) {
  char buffer[64];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed, decimals);
  if (ec != std::errc()) throw std::logic_error("urscript_writer: number out of range");
  std::string_view text(buffer, static_cast<std::size_t>(end - buffer));
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string_view::npos) {
    text.remove_prefix(1);
  }
  out += text;
}

/// As append_fixed, without trailing zeros ("1.2", "0.25", "0", "0.001414"): speeds, times and
/// radii are short that way, and the value is the same.
void append_short(std::string& out, double value) {
  std::string s;
  append_fixed(s, value);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  out += s;
}

std::string short_text(double value) {
  std::string s;
  append_short(s, value);
  return s;
}

/// The double the 6-decimal text of `value` stands for: geometry is computed from the numbers as
/// the controller (and `urcam check`) will read them.
double as_printed(double value) {
  std::string s;
  append_fixed(s, value);
  double v = 0.0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

/// `r` rounded down to a multiple of 1e-6 m, so the printed radius never exceeds the proven bound.
double floor_micro(double r) {
  if (!(r > 0.0)) return 0.0;
  if (r >= kMaxMagnitude) return kMaxMagnitude;
  // r * 1e6 may round either way: correct the multiple so that it is the largest k with
  // k / 1e6 <= r (0.004 stays 0.004, 0.0039999999 becomes 0.003999).
  double k = std::floor(r * 1e6);
  if ((k + 1.0) / 1e6 <= r) k += 1.0;
  if (k / 1e6 > r) k -= 1.0;
  return k / 1e6;
}

/// `value` for a message (not for a script): the shortest text that reads back as the same
/// double, so 1e-9 is not shown as "0".
std::string message_number(double value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

template <typename Vec>
void append_list(std::string& out, const char* prefix, const Vec& v, int decimals = kDecimals) {
  out += prefix;
  out += '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i > 0) out += ", ";
    append_fixed(out, v[i], decimals);
  }
  out += ']';
}

// ------------------------------------------------------------------------------- script text

/// Accumulates lines with two spaces per indentation level and counts them.
class ScriptText {
 public:
  void line(std::string_view s) {
    if (!s.empty()) {
      text_.append(2 * static_cast<std::size_t>(depth_), ' ');
      text_ += s;
    }
    text_ += '\n';
  }
  void blank() { text_ += '\n'; }
  void open(std::string_view s) {
    line(s);
    ++depth_;
  }
  void close() {
    --depth_;
    line("end");
  }
  [[nodiscard]] std::string take() { return std::move(text_); }

 private:
  std::string text_;
  int depth_ = 0;
};

// ------------------------------------------------------------------------------------ checks

[[noreturn]] void bad_option(const std::string& field, const std::string& expected,
                             const std::string& got) {
  throw std::invalid_argument(field + ": expected " + expected + ", got " + got);
}

void check_range(const char* field, double value, double lo, double hi, bool lo_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) && value <= hi;
  if (!ok) {
    bad_option(field,
               std::string("a value in ") + (lo_open ? "(" : "[") + short_text(lo) + ", " +
                   short_text(hi) + "]",
               std::isfinite(value) ? short_text(std::clamp(value, -kMaxMagnitude, kMaxMagnitude))
                                    : std::string(std::isnan(value) ? "NaN" : "Inf"));
  }
}

bool is_identifier(std::string_view s) {
  if (s.empty()) return false;
  const auto alpha = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
  };
  if (!alpha(s.front())) return false;
  return std::all_of(s.begin(), s.end(),
                     [&](char c) { return alpha(c) || (c >= '0' && c <= '9'); });
}

/// `s` for an error message: printable ASCII kept, anything else as '?', at most 80 characters.
std::string printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 80)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (s.size() > 80) out += "...";
  return out;
}

/// Names the generated programs use themselves (functions, variables): a program called like
/// one of them would be shadowed or would shadow it.
bool is_reserved_by_writer(std::string_view s) {
  static constexpr std::string_view kNames[] = {"initialization",
                                                "main",
                                                "program_counter",
                                                "counter",
                                                "first_trajectory_pose",
                                                "starting_pose_tcp",
                                                "trajectory_frame",
                                                "targets",
                                                "params",
                                                "qs",
                                                "steps",
                                                "qa",
                                                "qb",
                                                "urcam_movel",
                                                "urcam_movep",
                                                "urcam_movej",
                                                "urcam_servoj",
                                                "i",
                                                "j",
                                                "k",
                                                "m",
                                                "n",
                                                "s"};
  if (std::find(std::begin(kNames), std::end(kNames), s) != std::end(kNames)) return true;
  // pK / qK: the paper layout's target variables.
  return s.size() > 1 && (s[0] == 'p' || s[0] == 'q') &&
         std::all_of(s.begin() + 1, s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

// ------------------------------------------------------------------------------- trajectory

bool is_linear(MoveType m) { return m == MoveType::kMoveL || m == MoveType::kMoveP; }

/// Everything the writer decided about one waypoint.
struct Target {
  MoveType move = MoveType::kMoveL;
  bool has_position = false;
  Vector3 position = Vector3::Zero();  ///< as printed (m)
  double a = 0.0;                      ///< acceleration of the move command
  double v = 0.0;                      ///< speed of the move command
  double t_move = 0.0;                 ///< duration from the previous waypoint (s), 0: none
  bool process = false;
  double request = 0.0;  ///< requested blend radius (m), kInf: unbounded (auto, straight)
  double r = 0.0;        ///< final blend radius (m), as printed
  BlendLimit limit = BlendLimit::kNone;
  double sin_half_turn = 0.0;  ///< sin(theta / 2) at this waypoint, 0 if unknown or straight
};

struct Resolved {
  UrScriptFrame frame = UrScriptFrame::kAbsolute;
  BlendMode blend = BlendMode::kAuto;
  bool has_process_column = false;
  bool emit_io = false;
  bool closed = false;  ///< first and last waypoint have the same printed pose
};

UrScriptResult invalid(std::size_t k, const std::string& reason) {
  UrScriptResult r;
  r.status = UrScriptStatus::kInvalidInput;
  r.waypoint = k;
  r.message = "waypoint " + std::to_string(k) + ": " + reason;
  return r;
}

UrScriptResult invalid(const std::string& reason) {
  UrScriptResult r;
  r.status = UrScriptStatus::kInvalidInput;
  r.message = reason;
  return r;
}

/// Empty when `v` is a finite number within kMaxMagnitude, else why not.
std::string number_problem(double v) {
  if (std::isnan(v)) return "is NaN";
  if (!std::isfinite(v)) return "is infinite";
  if (std::abs(v) > kMaxMagnitude) return "exceeds 1e9 in magnitude";
  return {};
}

/// First problem of the waypoint's numbers ("x is NaN", ...), empty if none.
std::string waypoint_number_problem(const Waypoint& w) {
  static constexpr const char* kPoseNames[] = {"x", "y", "z", "rx", "ry", "rz"};
  if (w.pose_BT) {
    for (int i = 0; i < 6; ++i) {
      const std::string p = number_problem((*w.pose_BT)[i]);
      if (!p.empty()) return std::string("pose ") + kPoseNames[i] + " " + p;
    }
  }
  if (w.q) {
    for (int i = 0; i < kNumJoints; ++i) {
      const std::string p = number_problem((*w.q)[i]);
      if (!p.empty()) return "joint q" + std::to_string(i + 1) + " " + p;
    }
  }
  const auto check = [](const std::optional<double>& v, const char* name, bool positive,
                        bool non_negative) -> std::string {
    if (!v) return {};
    std::string p = number_problem(*v);
    if (p.empty() && positive && !(*v > 0.0)) p = "is " + message_number(*v) + ", expected > 0";
    if (p.empty() && non_negative && *v < 0.0) {
      p = "is " + message_number(*v) + ", expected >= 0";
    }
    return p.empty() ? p : std::string(name) + " " + p;
  };
  for (std::string p :
       {check(w.t, "t", false, false), check(w.speed, "v", true, false),
        check(w.acceleration, "a", true, false), check(w.blend_radius, "r", false, true)}) {
    if (!p.empty()) return p;
  }
  return {};
}

// ------------------------------------------------------------------------------------ blends

/// Computes every waypoint's radius (see the header and docs/urscript.md for the rules):
///
///  * overlap: r_k <= 0.45 min(L_{k-1}, L_k), so r_k + r_{k+1} <= 0.9 L_k on every segment;
///  * corner deviation: a blend that starts r before the corner P and ends r after it mixes the
///    two segment motions, so it stays in the triangle A P B with A = P - r u_in,
///    B = P + r u_out. The curve joins A to B and therefore crosses the median P M
///    (M = (A + B) / 2), so it passes P within |P M| = r |u_out - u_in| / 2 = r sin(theta / 2)
///    (theta = turning angle); every point of the triangle is within (r / 2) sin(theta) <=
///    r sin(theta / 2) of the two segments. kAuto requests r = tolerance / sin(theta / 2);
///  * r = 0 where the robot must stop (ends, process switches, servo streams, part boundaries,
///    the loop restart of an open relative path) and where a position is unknown.
void compute_blends(std::vector<Target>& targets, const std::vector<Waypoint>& waypoints,
                    const UrScriptOptions& options, const Resolved& resolved,
                    const std::vector<std::size_t>& boundaries) {
  const std::size_t n = targets.size();
  const auto segment = [&](std::size_t a, std::size_t b) {
    return (targets[b].position - targets[a].position).norm();
  };
  for (std::size_t k = 0; k < n; ++k) {
    Target& t = targets[k];
    const bool servo_here =
        t.move == MoveType::kServoJ || (k + 1 < n && targets[k + 1].move == MoveType::kServoJ);
    const bool known = t.has_position && k > 0 && k + 1 < n && targets[k - 1].has_position &&
                       targets[k + 1].has_position;
    double l_in = 0.0;
    double l_out = 0.0;
    if (known) {
      l_in = segment(k - 1, k);
      l_out = segment(k, k + 1);
      if (l_in > 0.0 && l_out > 0.0) {
        const Vector3 u_in = (t.position - targets[k - 1].position) / l_in;
        const Vector3 u_out = (targets[k + 1].position - t.position) / l_out;
        t.sin_half_turn = std::min(1.0, (u_out - u_in).norm() / 2.0);
      }
    }

    // The request (kNone ignores the CSV values: it is the explicit "stop everywhere").
    if (resolved.blend == BlendMode::kNone) {
      t.request = 0.0;
    } else if (waypoints[k].blend_radius) {
      t.request = *waypoints[k].blend_radius;
    } else if (resolved.blend == BlendMode::kFixed) {
      t.request = options.blend_radius;
    } else {
      t.request = t.sin_half_turn > 0.0 ? options.blend_tolerance / t.sin_half_turn : kInf;
    }

    // Where the robot must stop, in order of precedence.
    BlendLimit forced = BlendLimit::kNone;
    if (k == 0 || k + 1 == n) {
      forced = BlendLimit::kEndpoint;
    } else if (std::find(boundaries.begin(), boundaries.end(), k) != boundaries.end()) {
      forced = BlendLimit::kPartBoundary;
    } else if (servo_here) {
      forced = BlendLimit::kServo;
    } else if (resolved.has_process_column && t.process != targets[k + 1].process) {
      forced = BlendLimit::kProcessSwitch;
    } else if (resolved.frame == UrScriptFrame::kRelative && options.loops > 1 &&
               !resolved.closed && k == 1) {
      forced = BlendLimit::kLoopRestart;
    } else if (!known) {
      forced = BlendLimit::kNoPosition;
    }

    double r = 0.0;
    if (forced == BlendLimit::kNone) {
      r = floor_micro(std::min(t.request, kSegmentFraction * std::min(l_in, l_out)));
    }
    t.r = r;
    // What counts as a reduction:
    //  * a forced zero where something was requested. An automatic request at an endpoint or a
    //    servoj set-point is not counted (those are never blendable, nothing is lost), but at a
    //    process switch, an unknown position, a loop restart or a part boundary it is: the path
    //    would have blended there;
    //  * otherwise a radius below the printed request; an unbounded automatic request (a straight
    //    waypoint, no deviation whatever the radius) loses nothing when it is capped.
    const bool explicit_request =
        waypoints[k].blend_radius.has_value() || resolved.blend == BlendMode::kFixed;
    bool reduced = false;
    if (forced != BlendLimit::kNone) {
      const bool natural = forced == BlendLimit::kEndpoint || forced == BlendLimit::kServo;
      reduced = t.request > 0.0 && floor_micro(t.request) > 0.0 && (explicit_request || !natural);
    } else {
      reduced = std::isfinite(t.request) && floor_micro(t.request) > r;
    }
    if (reduced) t.limit = forced != BlendLimit::kNone ? forced : BlendLimit::kSegmentLength;
  }
}

// ------------------------------------------------------------------------------- emission

/// One statement group of the replay, in order.
struct Op {
  enum class Kind : std::uint8_t { kSetOutput, kMoves, kServoApproach, kServoChunk };
  Kind kind = Kind::kMoves;
  bool value = false;                ///< kSetOutput
  MoveType move = MoveType::kMoveL;  ///< kMoves
  /// Waypoint indices: kMoves the targets; kServoApproach one; kServoChunk the stream's
  /// waypoints from the one the robot is at (first) to the chunk's last.
  std::vector<std::size_t> idx;
  /// kServoApproach / kServoChunk: the waypoint the stream started at (its time is step 0).
  std::size_t stream_start = 0;
};

/// What every part's writer shares.
struct Job {
  const std::vector<Waypoint>& waypoints;
  const std::vector<Target>& targets;
  const UrScriptOptions& options;
  const Resolved& resolved;

  [[nodiscard]] bool relative() const { return resolved.frame == UrScriptFrame::kRelative; }

  /// True when the move to waypoint k goes to its joints (absolute movej, servoj) rather than to
  /// a pose.
  [[nodiscard]] bool joint_target(std::size_t k) const {
    return targets[k].move == MoveType::kServoJ ||
           (targets[k].move == MoveType::kMoveJ && !relative());
  }

  /// The replay of waypoints [first, last] as statement groups: output switches before the move
  /// to a waypoint whose flag differs, move chunks of at most kUrScriptChunkSize targets of one
  /// move type, servoj streams (approach + chunks of at most kUrScriptChunkSize segments).
  [[nodiscard]] std::vector<Op> plan_ops(std::size_t first, std::size_t last) const {
    std::vector<Op> ops;
    bool state_known = false;
    bool state = false;
    const auto want_output = [&](std::size_t k) {
      if (!resolved.emit_io) return;
      if (state_known && state == targets[k].process) return;
      state_known = true;
      state = targets[k].process;
      ops.push_back({Op::Kind::kSetOutput, state, MoveType::kMoveL, {}, 0});
    };
    std::size_t k = relative() ? first + 1 : first;
    while (k <= last) {
      const MoveType m = targets[k].move;
      if (m == MoveType::kServoJ) {
        want_output(k);
        const std::size_t stream_start = k;
        ops.push_back({Op::Kind::kServoApproach, false, m, {k}, stream_start});
        std::size_t from = k;
        bool open_chunk = false;
        for (++k; k <= last && targets[k].move == MoveType::kServoJ; ++k) {
          const std::size_t before = ops.size();
          want_output(k);  // before the set-points towards k, so it closes the open chunk
          if (ops.size() != before) open_chunk = false;
          if (!open_chunk || ops.back().idx.size() > kUrScriptChunkSize) {
            ops.push_back({Op::Kind::kServoChunk, false, m, {from}, stream_start});
            open_chunk = true;
          }
          ops.back().idx.push_back(k);
          from = k;
        }
        continue;
      }
      want_output(k);
      if (ops.empty() || ops.back().kind != Op::Kind::kMoves || ops.back().move != m ||
          ops.back().idx.size() >= kUrScriptChunkSize) {
        ops.push_back({Op::Kind::kMoves, false, m, {}, 0});
      }
      ops.back().idx.push_back(k);
      ++k;
    }
    return ops;
  }
};

/// Writes one complete program: the waypoints [first, last] of the job.
class PartWriter {
 public:
  PartWriter(const Job& job, std::size_t first, std::size_t last, std::size_t index,
             std::size_t count)
      : job_(job),
        wps_(job.waypoints),
        targets_(job.targets),
        options_(job.options),
        first_(first),
        last_(last),
        index_(index),
        count_(count),
        ops_(job.plan_ops(first, last)) {}

  /// The program text (call once).
  [[nodiscard]] std::string write() {
    if (job_.options.layout == UrScriptLayout::kPaper) {
      write_paper();
    } else {
      write_program();
    }
    return out_.take();
  }

  [[nodiscard]] std::size_t literals() const { return literals_; }
  [[nodiscard]] std::size_t setpoints() const { return setpoints_; }
  [[nodiscard]] std::size_t moves() const { return moves_; }

 private:
  [[nodiscard]] bool relative() const { return job_.relative(); }

  [[nodiscard]] std::string io_line(bool on) const {
    const ProcessOutput& po = options_.process_output;
    const char* function = po.kind == ProcessOutputKind::kStandard ? "set_standard_digital_out"
                           : po.kind == ProcessOutputKind::kConfigurable
                               ? "set_configurable_digital_out"
                               : "set_tool_digital_out";
    return std::string(function) + "(" + std::to_string(po.index) + (on ? ", True)" : ", False)");
  }

  void append_target_literal(std::string& s, std::size_t k) {
    if (job_.joint_target(k)) {
      append_list(s, "", *wps_[k].q);
    } else {
      append_list(s, "p", *wps_[k].pose_BT, relative() ? kRelativeDecimals : kDecimals);
    }
    ++literals_;
  }

  /// Duration argument of the move to waypoint k (0: none). Only when the robot comes to k from
  /// waypoint k - 1 in every loop: not for the first move of an absolute part (it comes from
  /// wherever the robot is), nor for waypoint 1 of a relative loop over an open path.
  [[nodiscard]] double move_time(std::size_t k) const {
    const std::size_t start = relative() ? first_ + 1 : first_;
    const bool from_previous =
        k > start || (relative() && (options_.loops == 1 || job_.resolved.closed));
    return from_previous ? targets_[k].t_move : 0.0;
  }

  void initialization() {
    out_.open("def initialization():");
    out_.line("global program_counter = " + std::to_string(options_.loops));
    if (options_.tcp) {
      std::string s = "set_tcp(";
      append_list(s, "p", *options_.tcp);
      out_.line(s + ")");
    }
    if (job_.resolved.emit_io) out_.line(io_line(false));
    out_.close();
  }

  /// The paper's reference: the robot's start pose stands for the part's first waypoint.
  void relative_setup(bool paper) {
    if (!paper) {
      std::string s = "p0 = ";
      append_target_literal(s, first_);
      out_.line(s);
    }
    out_.line("first_trajectory_pose = pose_inv(p0)");
    out_.line("starting_pose_tcp = get_actual_tcp_pose()");
    if (!paper) {
      out_.line("trajectory_frame = pose_trans(starting_pose_tcp, first_trajectory_pose)");
    }
  }

  // ------------------------------------------------------------------ Figure 23 layout

  void write_paper() {
    initialization();
    out_.blank();
    out_.open("def main():");
    const auto var = [&](std::size_t k) {
      return std::string(job_.joint_target(k) ? "q" : "p") + std::to_string(k);
    };
    // Every waypoint of the part gets its literal, p0 included (the relative frame's reference).
    for (std::size_t k = first_; k <= last_; ++k) {
      std::string s = var(k) + " = ";
      append_target_literal(s, k);
      out_.line(s);
    }
    out_.blank();
    if (relative()) {
      relative_setup(true);
      out_.blank();
    }
    out_.line("counter = 0");
    out_.open("while (counter < program_counter):");
    for (const Op& op : ops_) {
      if (op.kind == Op::Kind::kSetOutput) {
        out_.line(io_line(op.value));
        continue;
      }
      for (std::size_t k : op.idx) {
        const Target& t = targets_[k];
        const bool joint = !is_linear(t.move);
        std::string target = var(k);
        if (relative()) {
          target =
              "pose_trans(starting_pose_tcp, pose_trans(first_trajectory_pose, " + target + "))";
        }
        // Named arguments only where they differ from UR's defaults, as in Figure 23.
        std::string s = std::string(to_string(t.move)) + "(" + target;
        const std::string a = short_text(t.a);
        const std::string v = short_text(t.v);
        if (a != short_text(joint ? kUrJointAcceleration : kUrToolAcceleration)) s += ", a=" + a;
        if (v != short_text(joint ? kUrJointSpeed : kUrToolSpeed)) s += ", v=" + v;
        const double tm = move_time(k);
        if (tm > 0.0 && t.move != MoveType::kMoveP) s += ", t=" + short_text(tm);
        if (t.r > 0.0) s += ", r=" + short_text(t.r);
        out_.line(s + ")");
        ++moves_;
      }
    }
    out_.line("counter = counter + 1");
    out_.close();
    if (job_.resolved.emit_io) out_.line(io_line(false));
    out_.close();
  }

  // ------------------------------------------------------------------ program layout

  void write_program() {
    out_.open("def " + options_.name + "():");
    header_comment();
    initialization();
    helpers();
    out_.open("def main():");
    if (relative()) relative_setup(false);
    out_.line("counter = 0");
    out_.open("while (counter < program_counter):");
    for (const Op& op : ops_) {
      switch (op.kind) {
        case Op::Kind::kSetOutput:
          out_.line(io_line(op.value));
          break;
        case Op::Kind::kMoves:
          move_chunk(op);
          break;
        case Op::Kind::kServoApproach:
          servo_approach(op);
          break;
        case Op::Kind::kServoChunk:
          servo_chunk(op);
          break;
      }
    }
    out_.line("counter = counter + 1");
    out_.close();
    if (job_.resolved.emit_io) out_.line(io_line(false));
    out_.close();
    out_.line("initialization()");
    out_.line("main()");
    out_.close();
  }

  void header_comment() {
    const Resolved& res = job_.resolved;
    std::string s = "# urcam: ";
    if (count_ > 1) {
      s += "part " + std::to_string(index_ + 1) + " of " + std::to_string(count_) + ", waypoints " +
           std::to_string(first_) + ".." + std::to_string(last_) + " of " +
           std::to_string(wps_.size());
    } else {
      s += std::to_string(wps_.size()) + " waypoints";
    }
    s += relative() ? ", relative frame" : ", absolute frame";
    if (res.blend == BlendMode::kAuto) {
      s += ", blend auto (tolerance " + short_text(options_.blend_tolerance) + " m)";
    } else if (res.blend == BlendMode::kFixed) {
      s += ", blend " + short_text(options_.blend_radius) + " m";
    } else {
      s += ", no blend";
    }
    out_.line(s);
  }

  /// One walker per move type used: `urcam_movel([trajectory_frame, ]targets, params, n)` etc.
  void helpers() {
    bool used[4] = {false, false, false, false};
    for (const Op& op : ops_) {
      if (op.kind == Op::Kind::kMoves) used[static_cast<int>(op.move)] = true;
      if (op.kind == Op::Kind::kServoChunk) used[static_cast<int>(MoveType::kServoJ)] = true;
    }
    const std::string frame_param = relative() ? "trajectory_frame, " : "";
    const std::string target_expr =
        relative() ? "pose_trans(trajectory_frame, targets[i])" : "targets[i]";
    for (MoveType m : {MoveType::kMoveL, MoveType::kMoveP, MoveType::kMoveJ}) {
      if (!used[static_cast<int>(m)]) continue;
      const std::string name = to_string(m);
      out_.open("def urcam_" + name + "(" + frame_param + "targets, params, n):");
      out_.line("i = 0");
      out_.open("while (i < n):");
      if (m == MoveType::kMoveP) {
        out_.line(name + "(" + target_expr + ", a=params[i][0], v=params[i][1], r=params[i][2])");
      } else {
        out_.line(name + "(" + target_expr +
                  ", a=params[i][0], v=params[i][1], t=params[i][2], r=params[i][3])");
      }
      out_.line("i = i + 1");
      out_.close();
      out_.close();
    }
    if (used[static_cast<int>(MoveType::kServoJ)]) {
      // Linear interpolation in joint space: steps[k] set-points from qs[k - 1] to qs[k], one
      // per servo period; the last one is qs[k] itself (s = 1). (1.0 * j) keeps the division a
      // float division.
      out_.open("def urcam_servoj(qs, steps, n):");
      out_.line("k = 1");
      out_.open("while (k < n):");
      out_.line("qa = qs[k - 1]");
      out_.line("qb = qs[k]");
      out_.line("m = steps[k]");
      out_.line("j = 1");
      out_.open("while (j <= m):");
      out_.line("s = (1.0 * j) / m");
      std::string q = "servoj([";
      for (int i = 0; i < kNumJoints; ++i) {
        const std::string si = std::to_string(i);
        if (i > 0) q += ", ";
        q += "qa[" + si + "] + (qb[" + si + "] - qa[" + si + "]) * s";
      }
      q += "], 0, 0, " + short_text(options_.servo_period) + ", " +
           short_text(options_.servo_lookahead_time) + ", " + short_text(options_.servo_gain) + ")";
      out_.line(q);
      out_.line("j = j + 1");
      out_.close();
      out_.line("k = k + 1");
      out_.close();
      out_.close();
    }
  }

  void move_chunk(const Op& op) {
    std::string tl = "targets = [";
    std::string pl = "params = [";
    for (std::size_t j = 0; j < op.idx.size(); ++j) {
      const std::size_t k = op.idx[j];
      const Target& t = targets_[k];
      if (j > 0) {
        tl += ", ";
        pl += ", ";
      }
      append_target_literal(tl, k);
      pl += '[';
      append_short(pl, t.a);
      pl += ", ";
      append_short(pl, t.v);
      pl += ", ";
      if (op.move != MoveType::kMoveP) {
        append_short(pl, move_time(k));
        pl += ", ";
      }
      append_short(pl, t.r);
      pl += ']';
    }
    out_.line(tl + "]");
    out_.line(pl + "]");
    out_.line("urcam_" + std::string(to_string(op.move)) + "(" +
              (relative() ? "trajectory_frame, " : "") + "targets, params, " +
              std::to_string(op.idx.size()) + ")");
    moves_ += op.idx.size();
  }

  /// The movej that brings the robot to the start of a servoj stream (r = 0).
  void servo_approach(const Op& op) {
    std::string s = "movej(";
    append_target_literal(s, op.idx[0]);
    s += ", a=" + short_text(options_.joint_acceleration) +
         ", v=" + short_text(options_.joint_speed) + ")";
    out_.line(s);
    ++moves_;
  }

  void servo_chunk(const Op& op) {
    std::string ql = "qs = [";
    std::string sl = "steps = [0";
    // Set-points are counted from the start of the stream so the rounding never accumulates:
    // waypoint k is reached at step round((t_k - t_start) / period).
    const double t_start = *wps_[op.stream_start].t;
    const auto steps_to = [&](std::size_t w) {
      return std::llround((*wps_[w].t - t_start) / options_.servo_period);
    };
    for (std::size_t j = 0; j < op.idx.size(); ++j) {
      const std::size_t k = op.idx[j];
      if (j > 0) ql += ", ";
      append_target_literal(ql, k);
      if (j > 0) {
        const long long m = steps_to(k) - steps_to(op.idx[j - 1]);
        sl += ", " + std::to_string(m);
        setpoints_ += static_cast<std::size_t>(m);
      }
    }
    out_.line(ql + "]");
    out_.line(sl + "]");
    out_.line("urcam_servoj(qs, steps, " + std::to_string(op.idx.size()) + ")");
    moves_ += op.idx.size() - 1;
  }

  const Job& job_;
  const std::vector<Waypoint>& wps_;
  const std::vector<Target>& targets_;
  const UrScriptOptions& options_;
  std::size_t first_;
  std::size_t last_;
  std::size_t index_;
  std::size_t count_;
  std::vector<Op> ops_;
  ScriptText out_;
  std::size_t literals_ = 0;
  std::size_t setpoints_ = 0;
  std::size_t moves_ = 0;
};

}  // namespace

// ------------------------------------------------------------------------------ public API

const char* to_string(BlendLimit limit) {
  switch (limit) {
    case BlendLimit::kNone:
      return "none";
    case BlendLimit::kEndpoint:
      return "endpoint";
    case BlendLimit::kProcessSwitch:
      return "process switch";
    case BlendLimit::kSegmentLength:
      return "segment length";
    case BlendLimit::kNoPosition:
      return "no position";
    case BlendLimit::kServo:
      return "servo";
    case BlendLimit::kLoopRestart:
      return "loop restart";
    case BlendLimit::kPartBoundary:
      return "part boundary";
  }
  return "unknown";
}

const char* to_string(UrScriptStatus status) {
  switch (status) {
    case UrScriptStatus::kOk:
      return "ok";
    case UrScriptStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

std::size_t UrScriptStats::blends_reduced_total() const {
  std::size_t total = 0;
  for (std::size_t c : blends_reduced) total += c;
  return total;
}

bool is_urscript_function_name(std::string_view name) {
  // The checker's function list (core/data/urscript_functions.tsv) is the one source of names.
  return find_urscript_function(name) != nullptr;
}

void validate_urscript_name(std::string_view name) {
  const auto reject = [&](const char* why) {
    std::string message = "name: expected an identifier, got '";
    message += printable(name);
    message += '\'';
    if (why != nullptr) {
      message += " (";
      message += why;
      message += ')';
    }
    throw std::invalid_argument(message);
  };
  if (!is_identifier(name)) reject(nullptr);
  if (name.size() > kMaxNameLength) {
    reject(("longer than " + std::to_string(kMaxNameLength) + " characters").c_str());
  }
  if (std::binary_search(kUrScriptKeywords.begin(), kUrScriptKeywords.end(), lower(name))) {
    reject("a URScript keyword");
  }
  if (is_urscript_function_name(name)) reject("a UR function name");
  if (is_reserved_by_writer(name)) reject("a name the generated script uses itself");
}

void validate_urscript_options(const UrScriptOptions& o) {
  check_range("tool_speed", o.tool_speed, kMinRate, kMaxToolSpeed, false);
  check_range("tool_acceleration", o.tool_acceleration, kMinRate, kMaxToolAcceleration, false);
  check_range("joint_speed", o.joint_speed, kMinRate, kMaxJointSpeed, false);
  check_range("joint_acceleration", o.joint_acceleration, kMinRate, kMaxJointAcceleration, false);
  if (o.loops < 1 || o.loops > 1000000) {
    bad_option("loops", "an integer in [1, 1000000]", std::to_string(o.loops));
  }
  check_range("blend_radius", o.blend_radius, 0.0, 1.0, false);
  check_range("blend_tolerance", o.blend_tolerance, 1e-6, 0.1, false);
  if (o.tcp) {
    for (int i = 0; i < 3; ++i) check_range("tcp", (*o.tcp)[i], -2.0, 2.0, false);
    for (int i = 3; i < 6; ++i)
      check_range("tcp", (*o.tcp)[i], -kMaxMagnitude, kMaxMagnitude, false);
    const double angle = o.tcp->tail<3>().norm();
    if (angle > 2.0 * std::numbers::pi) {
      bad_option("tcp", "a rotation vector of at most 2 pi rad", short_text(angle) + " rad");
    }
  }
  const int idx = o.process_output.index;
  switch (o.process_output.kind) {
    case ProcessOutputKind::kNone:
      break;
    case ProcessOutputKind::kStandard:
    case ProcessOutputKind::kConfigurable:
      if (idx < 0 || idx > 7) {
        bad_option("process_output", "an output index in 0..7", std::to_string(idx));
      }
      break;
    case ProcessOutputKind::kTool:
      if (idx < 0 || idx > 1) {
        bad_option("process_output", "a tool output index in 0..1", std::to_string(idx));
      }
      break;
  }
  check_range("servo_period", o.servo_period, 0.002, 0.1, false);
  check_range("servo_lookahead_time", o.servo_lookahead_time, 0.03, 0.2, false);
  check_range("servo_gain", o.servo_gain, 100.0, 2000.0, false);
  validate_urscript_name(o.name);
  if (o.max_targets_per_part != 0 &&
      (o.max_targets_per_part < 10 || o.max_targets_per_part > 1000000)) {
    bad_option("max_targets_per_part", "0 or a count in [10, 1000000]",
               std::to_string(o.max_targets_per_part));
  }
  const UrScriptFrame frame = o.frame.value_or(
      o.layout == UrScriptLayout::kPaper ? UrScriptFrame::kRelative : UrScriptFrame::kAbsolute);
  if (o.move == MoveType::kServoJ && o.layout == UrScriptLayout::kPaper) {
    bad_option("move", "movel, movep or movej with layout paper", "servoj");
  }
  if (o.move == MoveType::kServoJ && frame == UrScriptFrame::kRelative) {
    bad_option("move", "movel, movep or movej with the relative frame", "servoj");
  }
}

UrScriptResult generate_urscript(const Trajectory& trajectory, const UrScriptOptions& options) {
  validate_urscript_options(options);
  const std::vector<Waypoint>& wps = trajectory.waypoints;
  const std::size_t n = wps.size();
  const bool paper = options.layout == UrScriptLayout::kPaper;

  Resolved res;
  res.frame = options.frame.value_or(paper ? UrScriptFrame::kRelative : UrScriptFrame::kAbsolute);
  res.blend = options.blend.value_or(paper ? BlendMode::kNone : BlendMode::kAuto);
  const bool relative = res.frame == UrScriptFrame::kRelative;

  if (n == 0) return invalid("the trajectory has no waypoints");

  // --- validate and resolve every waypoint
  std::vector<Target> targets(n);
  std::size_t dropped_speeds = 0;
  std::size_t relative_movej = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Waypoint& w = wps[k];
    Target& t = targets[k];
    if (const std::string p = waypoint_number_problem(w); !p.empty()) return invalid(k, p);
    t.move = options.move.value_or(w.move);
    const char* name = to_string(t.move);
    switch (t.move) {
      case MoveType::kMoveL:
      case MoveType::kMoveP:
        if (!w.pose_BT) return invalid(k, std::string(name) + " needs a pose, got none");
        break;
      case MoveType::kMoveJ:
        if (!relative && !w.q) return invalid(k, "movej needs joints, got none");
        if (relative && !w.pose_BT) {
          return invalid(k, "movej in the relative frame needs a pose, got none");
        }
        if (relative) ++relative_movej;
        break;
      case MoveType::kServoJ:
        if (paper) return invalid(k, "servoj needs layout program, got layout paper");
        if (relative) return invalid(k, "servoj needs the absolute frame, got relative");
        if (!w.q) return invalid(k, "servoj needs joints, got none");
        if (!w.t) return invalid(k, "servoj needs a time t, got none");
        break;
    }
    if (k > 0 && w.t && wps[k - 1].t && !(*w.t > *wps[k - 1].t)) {
      return invalid(k, "t = " + message_number(*w.t) + " s is not after waypoint " +
                            std::to_string(k - 1) + "'s t = " + message_number(*wps[k - 1].t) +
                            " s");
    }
    // Two stream waypoints within one servo period would share a set-point: the second would be
    // reached a period late and the one between skipped, a joint jump the robot cannot follow.
    if (t.move == MoveType::kServoJ && k > 0 && targets[k - 1].move == MoveType::kServoJ &&
        *w.t - *wps[k - 1].t < options.servo_period * (1.0 - 1e-9)) {  // k * period rounds
      return invalid(k, "servoj: t = " + message_number(*w.t) +
                            " s is less than one servo period (" +
                            message_number(options.servo_period) + " s) after waypoint " +
                            std::to_string(k - 1) + "; retime the path or use a shorter period");
    }
    if (w.pose_BT) {
      t.has_position = true;
      for (int i = 0; i < 3; ++i) t.position[i] = as_printed((*w.pose_BT)[i]);
    }
    // Speeds: the CSV value when its unit matches the emitted move, else the option.
    const bool linear = is_linear(t.move);
    const bool same_family = is_linear(w.move) == linear;
    if ((w.speed || w.acceleration) && !same_family && t.move != MoveType::kServoJ) {
      ++dropped_speeds;
    }
    t.v = (w.speed && same_family) ? *w.speed : (linear ? options.tool_speed : options.joint_speed);
    t.a = (w.acceleration && same_family)
              ? *w.acceleration
              : (linear ? options.tool_acceleration : options.joint_acceleration);
    if (t.move != MoveType::kServoJ && same_family) {
      // The CSV values obey the options' ranges; below 1e-6 they would print as 0 (a move that
      // never ends).
      const double v_max = linear ? kMaxToolSpeed : kMaxJointSpeed;
      const double a_max = linear ? kMaxToolAcceleration : kMaxJointAcceleration;
      const char* v_unit = linear ? " m/s" : " rad/s";
      const char* a_unit = linear ? " m/s^2" : " rad/s^2";
      if (w.speed && !(*w.speed >= kMinRate && *w.speed <= v_max)) {
        return invalid(k, "v = " + message_number(*w.speed) + v_unit + " is outside [0.000001, " +
                              short_text(v_max) + "] for " + name);
      }
      if (w.acceleration && !(*w.acceleration >= kMinRate && *w.acceleration <= a_max)) {
        return invalid(k, "a = " + message_number(*w.acceleration) + a_unit +
                              " is outside [0.000001, " + short_text(a_max) + "] for " + name);
      }
    }
    if (options.use_times && (t.move == MoveType::kMoveL || t.move == MoveType::kMoveJ) && k > 0 &&
        w.t && wps[k - 1].t) {
      t.t_move = *w.t - *wps[k - 1].t;
    }
    t.process = w.process.value_or(false);
    if (w.process) res.has_process_column = true;
  }
  if (relative && !wps[0].pose_BT) {
    return invalid(0, "the relative frame needs waypoint 0's pose as reference, got none");
  }
  res.emit_io = res.has_process_column && options.process_output.kind != ProcessOutputKind::kNone;
  // Closed: the last waypoint is the first one's pose, as printed (orientation included, because
  // a loop restart from there then repeats the first move exactly).
  if (wps.front().pose_BT && wps.back().pose_BT) {
    res.closed = true;
    for (int i = 0; i < 6; ++i) {
      res.closed = res.closed &&
                   as_printed((*wps.front().pose_BT)[i]) == as_printed((*wps.back().pose_BT)[i]);
    }
  }

  // --- parts
  std::vector<std::pair<std::size_t, std::size_t>> ranges;
  std::vector<std::size_t> boundaries;
  const std::size_t max_part = paper ? 0 : options.max_targets_per_part;
  if (max_part != 0 && n > max_part) {
    if (options.loops > 1) {
      return invalid(std::to_string(n) +
                     " waypoints exceed max_targets_per_part = " + std::to_string(max_part) +
                     ", and a job with loops = " + std::to_string(options.loops) +
                     " cannot be split (a new program stops the running one): use loops = 1 or "
                     "a larger max_targets_per_part");
    }
    for (std::size_t first = 0; first + 1 < n; first += max_part - 1) {
      const std::size_t last = std::min(n - 1, first + max_part - 1);
      ranges.emplace_back(first, last);
      if (last + 1 < n) boundaries.push_back(last);
    }
  } else {
    ranges.emplace_back(0, n - 1);
  }

  compute_blends(targets, wps, options, res, boundaries);

  UrScriptResult result;
  result.stats.waypoints = n;
  result.stats.parts = ranges.size();
  result.blend_radius.reserve(n);
  result.blend_limit.reserve(n);
  for (const Target& t : targets) {
    result.blend_radius.push_back(t.r);
    result.blend_limit.push_back(t.limit);
    if (t.r > 0.0) ++result.stats.blends;
    if (t.limit != BlendLimit::kNone) {
      ++result.stats.blends_reduced[static_cast<std::size_t>(t.limit)];
    }
    result.stats.max_blend_radius = std::max(result.stats.max_blend_radius, t.r);
    result.stats.max_corner_deviation =
        std::max(result.stats.max_corner_deviation, t.r * t.sin_half_turn);
  }

  // --- warnings (fixed order)
  if (dropped_speeds > 0) {
    result.warnings.push_back(std::to_string(dropped_speeds) +
                              " waypoint(s) have v/a values of another move family than the "
                              "forced move " +
                              std::string(to_string(*options.move)) +
                              " (m/s vs rad/s): the option values are used instead");
  }
  if (relative_movej > 0) {
    result.warnings.push_back(std::to_string(relative_movej) +
                              " movej target(s) in the relative frame are poses: the controller "
                              "chooses the IK branch");
  }
  if (res.has_process_column && !res.emit_io) {
    std::size_t switches = 0;
    for (std::size_t k = 0; k + 1 < n; ++k)
      switches += targets[k].process != targets[k + 1].process;
    result.warnings.push_back(
        "the trajectory has process flags but no process output is "
        "configured: no IO is emitted (r = 0 at the " +
        std::to_string(switches) + " switch point(s))");
  }
  if (!res.has_process_column && options.process_output.kind != ProcessOutputKind::kNone) {
    result.warnings.push_back(
        "a process output is configured but the trajectory has no process "
        "flags: no IO is emitted");
  }
  if (relative && options.loops > 1 && !res.closed) {
    result.warnings.push_back(
        "the path is not closed: every loop after the first moves from the "
        "last waypoint straight to waypoint 1 (r = 0 there)");
  }

  const Job job{wps, targets, options, res};
  for (std::size_t p = 0; p < ranges.size(); ++p) {
    const auto [first, last] = ranges[p];
    PartWriter writer(job, first, last, p, ranges.size());
    UrScriptPart part;
    part.first_waypoint = first;
    part.last_waypoint = last;
    part.text = writer.write();
    const std::size_t literals = writer.literals();
    result.stats.servo_setpoints += writer.setpoints();
    result.stats.moves += writer.moves();
    part.literal_targets = literals;
    result.stats.literal_targets += literals;
    result.stats.bytes += part.text.size();
    std::size_t line_start = 0;
    for (std::size_t i = 0; i < part.text.size(); ++i) {
      if (part.text[i] != '\n') continue;
      ++result.stats.lines;
      result.stats.longest_line = std::max(result.stats.longest_line, i - line_start);
      line_start = i + 1;
    }
    if (literals > kUrScriptLargeProgramTargets) {
      result.warnings.push_back(
          (ranges.size() > 1 ? "part " + std::to_string(p + 1) + ": " : std::string()) +
          std::to_string(literals) +
          " literal targets: controllers have been reported to fail "
          "above about " +
          std::to_string(kUrScriptLargeProgramTargets) +
          " targets in one program; consider splitting (max_targets_per_part)");
    }
    result.parts.push_back(std::move(part));
  }
  result.script = result.parts.front().text;
  return result;
}

}  // namespace urcam
