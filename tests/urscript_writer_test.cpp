// Tests of the URScript writer (urcam/core/urscript_writer.hpp): the seed paper's Figure 23
// reproduced statement by statement, the controller's text rules on every generated script, the
// blend rules as a property over random polylines, joint and servo streams, input statuses,
// option validation, determinism and the size of long programs.
//
// The scripts are read back by small parsers written here (independent of the writer): numbers
// are compared as values, geometry is recomputed from the printed literals.

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "urcam/core/pose.hpp"
#include "urcam/core/retime.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/core/urscript_check.hpp"
#include "urcam/core/urscript_writer.hpp"

namespace urcam {
namespace {

constexpr double kPi = std::numbers::pi;

// ------------------------------------------------------------------------------- text helpers

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream in(text);
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(' ') - b + 1);
}

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

struct Token {
  bool number = false;
  std::string text;
  double value = 0.0;
};

/// Identifiers, unsigned numbers (as values) and single-character punctuation; '-' is always a
/// token of its own, spaces separate only. Two-character operators stay two tokens, which is the
/// same on both sides of a comparison.
std::vector<Token> tokenize(std::string_view s) {
  std::vector<Token> out;
  std::size_t i = 0;
  const auto ident = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || (c >= '0' && c <= '9');
  };
  while (i < s.size()) {
    const char c = s[i];
    if (c == ' ') {
      ++i;
    } else if (c >= '0' && c <= '9') {
      Token t;
      t.number = true;
      const auto [ptr, ec] = std::from_chars(s.data() + i, s.data() + s.size(), t.value);
      EXPECT_EQ(ec, std::errc()) << s;
      const std::size_t len = static_cast<std::size_t>(ptr - (s.data() + i));
      t.text = std::string(s.substr(i, len));
      i += len;
      out.push_back(t);
    } else if (ident(c)) {
      std::size_t j = i;
      while (j < s.size() && ident(s[j])) ++j;
      out.push_back({false, std::string(s.substr(i, j - i)), 0.0});
      i = j;
    } else {
      out.push_back({false, std::string(1, c), 0.0});
      ++i;
    }
  }
  return out;
}

/// Non-empty statements (trimmed lines) of a script, comments dropped.
std::vector<std::string> statements(const std::string& text) {
  std::vector<std::string> out;
  for (const std::string& line : split_lines(text)) {
    const std::string t = trim(line);
    if (!t.empty() && t[0] != '#') out.push_back(t);
  }
  return out;
}

/// Every number literal in `s` in order, with its sign; identifiers (p0, urcam_movel, qa[0] is
/// an index though) are skipped. Index brackets after an identifier are skipped too.
std::vector<double> numbers_in(std::string_view s) {
  std::vector<double> out;
  std::size_t i = 0;
  const auto ident = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || (c >= '0' && c <= '9');
  };
  while (i < s.size()) {
    const char c = s[i];
    if (ident(c) && !(c >= '0' && c <= '9')) {
      while (i < s.size() && ident(s[i])) ++i;
      // p[...] is a pose literal; anything else followed by [ is indexing: skip its index.
      if (i < s.size() && s[i] == '[' &&
          !(i >= 1 && s[i - 1] == 'p' && (i < 2 || !ident(s[i - 2])))) {
        while (i < s.size() && s[i] != ']') ++i;
      }
      continue;
    }
    if ((c >= '0' && c <= '9') ||
        (c == '-' && i + 1 < s.size() && s[i + 1] >= '0' && s[i + 1] <= '9')) {
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(s.data() + i, s.data() + s.size(), v);
      EXPECT_EQ(ec, std::errc()) << s;
      out.push_back(v);
      i = static_cast<std::size_t>(ptr - s.data());
      continue;
    }
    ++i;
  }
  return out;
}

/// The value of the named argument `name=` in a call line, NaN if absent.
double named_arg(const std::string& line, const std::string& name) {
  const auto pos = line.find(", " + name + "=");
  if (pos == std::string::npos) return std::nan("");
  const std::size_t b = pos + name.size() + 3;
  double v = 0.0;
  std::from_chars(line.data() + b, line.data() + line.size(), v);
  return v;
}

/// The controller's text rules and the writer's subset (see docs/urscript.md): ASCII, LF, no tab,
/// no trailing space, def/end in column 1 at top level, two spaces per block level, no exponent,
/// NaN or Inf literal.
void expect_script_format(const std::string& text, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  for (char c : text) {
    ASSERT_TRUE(c == '\n' || (c >= 0x20 && c < 0x7f)) << "byte " << static_cast<int>(c);
  }
  static const std::regex exponent(R"((^|[^A-Za-z_0-9])[0-9]+(\.[0-9]*)?[eE][-+]?[0-9])");
  static const std::regex nonfinite(R"((^|[^A-Za-z_0-9])(nan|NaN|inf|Inf)([^A-Za-z_0-9]|$))");
  static const std::regex negative_zero(R"(-0\.0+([^0-9]|$))");
  int depth = 0;
  int top_level_defs = 0;
  const std::vector<std::string> lines = split_lines(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    SCOPED_TRACE("line " + std::to_string(i + 1) + ": " + line);
    if (line.empty()) continue;
    EXPECT_NE(line.back(), ' ');
    EXPECT_FALSE(std::regex_search(line, exponent));
    EXPECT_FALSE(std::regex_search(line, nonfinite));
    EXPECT_FALSE(std::regex_search(line, negative_zero));
    const std::size_t indent = line.find_first_not_of(' ');
    const std::string body = line.substr(indent);
    const bool closes = body == "end";
    const bool reopens = starts_with(body, "elif ") || body == "else:";
    const int expected_depth = (closes || reopens) ? depth - 1 : depth;
    EXPECT_EQ(indent, static_cast<std::size_t>(2 * std::max(0, expected_depth)));
    if (expected_depth == 0) {
      EXPECT_TRUE(starts_with(body, "def ") || closes) << "top-level line";
      if (starts_with(body, "def ")) ++top_level_defs;
    }
    if (closes) --depth;
    if (!closes && !reopens && body.back() == ':' && body[0] != '#') ++depth;
    ASSERT_GE(depth, 0);
  }
  EXPECT_EQ(depth, 0) << "every block closed";
  EXPECT_GE(top_level_defs, 1);
}

/// urcam's own checker (urscript_check.hpp) accepts every part of `result` without errors and,
/// for an unsplit program, replays the trajectory target by target (relative programs start at
/// waypoint 0's pose, so their targets are the CSV poses). servoj streams are checked without
/// the comparison: their interpolated set-points lie between the waypoints.
void expect_checker_accepts(const UrScriptResult& result, const Trajectory& trajectory,
                            const std::string& what) {
  SCOPED_TRACE("checker: " + what);
  ASSERT_TRUE(result.ok()) << result.message;
  for (const UrScriptPart& part : result.parts) {
    ScriptCheckOptions options;
    if (trajectory.waypoints.front().pose_BT) {
      options.start_tcp_pose = pose_from_vector(*trajectory.waypoints.front().pose_BT);
    }
    // Every single-part script is replayed against its trajectory, servoj streams included
    // (the checker finds each waypoint at its set-point).
    if (result.parts.size() == 1) options.against = &trajectory;
    const ScriptCheckResult check = check_urscript(part.text, options);
    std::string findings;
    for (const ScriptFinding& f : check.findings) {
      findings += std::to_string(f.line) + ":" + std::to_string(f.column) + " " + f.code + " " +
                  f.message + "\n";
    }
    EXPECT_TRUE(check.ok()) << findings;
    EXPECT_TRUE(check.replay.complete) << findings;
    if (options.against != nullptr) {
      EXPECT_TRUE(check.against.matched) << findings;
    }
  }
}

// ------------------------------------------------------------------------------- replay helper

/// One move of a program-layout script as read back from its literals.
struct Move {
  std::string function;        ///< movel / movep / movej / servoj
  std::vector<double> target;  ///< 6 numbers (pose or joints) as printed
  double a = 0.0, v = 0.0, t = 0.0, r = 0.0;
  long steps = 0;  ///< servoj: set-points from the previous target to this one
};
struct IoEvent {
  std::size_t moves_before = 0;
  bool value = false;
  std::string function;
  int index = 0;
};
struct Replay {
  std::vector<Move> moves;
  std::vector<IoEvent> io;
  bool relative = false;
  std::vector<double> reference;  ///< relative: p0
};

std::vector<std::vector<double>> groups(const std::vector<double>& v, std::size_t size) {
  EXPECT_EQ(v.size() % size, 0u);
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i + size <= v.size(); i += size) {
    out.emplace_back(v.begin() + static_cast<long>(i), v.begin() + static_cast<long>(i + size));
  }
  return out;
}

/// Reads the statements of main() of a program-layout script (one loop pass).
Replay replay_program(const std::string& text) {
  Replay rp;
  std::vector<std::vector<double>> targets, params, qs;
  std::vector<double> steps;
  bool in_main = false;
  for (const std::string& s : statements(text)) {
    if (s == "def main():") in_main = true;
    if (starts_with(s, "set_") && s.find("digital_out(") != std::string::npos) {
      const std::vector<double> num = numbers_in(s);
      rp.io.push_back({rp.moves.size(), s.find("True") != std::string::npos,
                       s.substr(0, s.find('(')), num.empty() ? -1 : static_cast<int>(num[0])});
    }
    if (!in_main) continue;
    if (starts_with(s, "p0 = p[")) {
      rp.relative = true;
      rp.reference = numbers_in(s.substr(4));
    } else if (starts_with(s, "targets = [")) {
      targets = groups(numbers_in(s), 6);
    } else if (starts_with(s, "params = [")) {
      params.clear();
      const std::vector<double> num = numbers_in(s);
      const std::size_t per = num.size() / std::max<std::size_t>(1, targets.size());
      params = groups(num, per);
    } else if (starts_with(s, "qs = [")) {
      qs = groups(numbers_in(s), 6);
    } else if (starts_with(s, "steps = [")) {
      steps = numbers_in(s);
    } else if (starts_with(s, "urcam_servoj(")) {
      EXPECT_EQ(steps.size(), qs.size());
      for (std::size_t k = 1; k < qs.size(); ++k) {
        Move m;
        m.function = "servoj";
        m.target = qs[k];
        m.steps = std::lround(steps[k]);
        rp.moves.push_back(m);
      }
    } else if (starts_with(s, "urcam_move")) {
      const std::string fn = s.substr(6, 5);
      const std::vector<double> num = numbers_in(s);
      EXPECT_EQ(static_cast<std::size_t>(num.back()), targets.size()) << s;
      for (std::size_t k = 0; k < targets.size(); ++k) {
        Move m;
        m.function = fn;
        m.target = targets[k];
        const std::vector<double>& p = params.at(k);
        m.a = p.at(0);
        m.v = p.at(1);
        if (fn == "movep") {
          m.r = p.at(2);
        } else {
          m.t = p.at(2);
          m.r = p.at(3);
        }
        rp.moves.push_back(m);
      }
    } else if (starts_with(s, "movej([")) {
      Move m;
      m.function = "movej";
      std::vector<double> num = numbers_in(s.substr(0, s.find(']') + 1));
      m.target = num;
      m.a = named_arg(s, "a");
      m.v = named_arg(s, "v");
      rp.moves.push_back(m);
    }
  }
  return rp;
}

Vector3 position(const Move& m) { return Vector3(m.target[0], m.target[1], m.target[2]); }

// ------------------------------------------------------------------------------- trajectories

Waypoint pose_waypoint(double x, double y, double z, double rx, double ry, double rz) {
  Waypoint w;
  w.move = MoveType::kMoveL;
  Vector6 p;
  p << x, y, z, rx, ry, rz;
  w.pose_BT = p;
  return w;
}

/// The five poses of the seed paper's Figure 23.
Trajectory figure23() {
  Trajectory t;
  t.waypoints = {pose_waypoint(0, -0.3, 0.5, 0, 3.14, 0), pose_waypoint(0.2, -0.3, 0.5, 0, 3.14, 0),
                 pose_waypoint(0.2, -0.3, 0.3, 0, 3.14, 0), pose_waypoint(0, -0.3, 0.3, 0, 3.14, 0),
                 pose_waypoint(0, -0.3, 0.5, 0, 3.14, 0)};
  return t;
}

/// A random polyline: steps of 0.2 mm .. 40 mm, with straight runs, sharp corners and
/// reversals; process flags switching now and then.
Trajectory random_polyline(std::mt19937_64& rng, int n, bool with_process) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Trajectory t;
  Vector3 p(0.4, -0.2, 0.2);
  Vector3 dir(1, 0, 0);
  bool process = false;
  for (int k = 0; k < n; ++k) {
    Waypoint w = pose_waypoint(p.x(), p.y(), p.z(), 0.01 * uni(rng), 3.1 + 0.04 * uni(rng), 0.0);
    if (with_process) {
      if (uni(rng) < 0.12) process = !process;
      w.process = process;
    }
    t.waypoints.push_back(w);
    const double kind = uni(rng);
    if (kind < 0.3) {
      // straight on
    } else if (kind < 0.9) {
      dir = (dir + Vector3(uni(rng) - 0.5, uni(rng) - 0.5, 0.3 * (uni(rng) - 0.5)) * 1.5)
                .normalized();
    } else {
      dir = -dir;  // reversal
    }
    const double step = uni(rng) < 0.2 ? 0.0002 + 0.001 * uni(rng) : 0.001 + 0.04 * uni(rng);
    p += step * dir;
  }
  return t;
}

/// A 3D drawing path of n waypoints ~2 mm apart with realistic 6-decimal numbers (a spiral over
/// a gently curved surface, tool tilted a little): the kind of job whose size is documented.
Trajectory drawing_path(int n) {
  Trajectory t;
  for (int k = 0; k < n; ++k) {
    const double s = 0.002 * k;
    const double radius = 0.02 + 0.00002 * k;
    const double phi = s / radius;
    const double x = 0.412345 + radius * std::cos(phi);
    const double y = -0.212345 + radius * std::sin(phi);
    const double z = 0.112345 + 0.01 * std::sin(3.0 * x) * std::cos(2.0 * y);
    Waypoint w =
        pose_waypoint(x, y, z, 0.012345 * std::sin(phi), 3.123456, -0.012345 * std::cos(phi));
    w.speed = 0.05;
    t.waypoints.push_back(w);
  }
  return t;
}

// ------------------------------------------------------------------------------------- tests

TEST(UrScriptWriter, PaperLayoutReproducesFigure23) {
  std::ifstream in(std::string(URCAM_TEST_DATA_DIR) + "/paper_fig23.script");
  ASSERT_TRUE(in) << "tests/data/paper_fig23.script";
  std::stringstream figure;
  figure << in.rdbuf();

  UrScriptOptions options;
  options.layout = UrScriptLayout::kPaper;  // relative frame, no blends: the paper's defaults
  const UrScriptResult result = generate_urscript(figure23(), options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "paper layout");
  expect_checker_accepts(result, figure23(), "paper layout");

  const std::vector<std::string> expected = statements(figure.str());
  const std::vector<std::string> actual = statements(result.script);
  ASSERT_EQ(actual.size(), expected.size()) << result.script;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const std::vector<Token> e = tokenize(expected[i]);
    const std::vector<Token> a = tokenize(actual[i]);
    ASSERT_EQ(a.size(), e.size()) << "statement " << i + 1 << "\n  figure: " << expected[i]
                                  << "\n  urcam:  " << actual[i];
    for (std::size_t j = 0; j < e.size(); ++j) {
      ASSERT_EQ(a[j].number, e[j].number) << expected[i] << " | " << actual[i];
      if (e[j].number) {
        EXPECT_EQ(a[j].value, e[j].value) << expected[i] << " | " << actual[i];
      } else {
        EXPECT_EQ(a[j].text, e[j].text) << expected[i] << " | " << actual[i];
      }
    }
  }
  // The statement order of Figure 23 holds also with blank lines where the figure has them.
  EXPECT_NE(result.script.find("\n\ndef main():\n"), std::string::npos);
  EXPECT_EQ(result.stats.literal_targets, 5u);
  EXPECT_EQ(result.stats.moves, 4u);
}

TEST(UrScriptWriter, PaperLayoutAbsoluteFrameMovesToEveryPose) {
  UrScriptOptions options;
  options.layout = UrScriptLayout::kPaper;
  options.frame = UrScriptFrame::kAbsolute;
  options.loops = 3;
  const UrScriptResult result = generate_urscript(figure23(), options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "paper absolute");
  expect_checker_accepts(result, figure23(), "paper absolute");
  EXPECT_EQ(result.script.find("pose_inv"), std::string::npos);
  EXPECT_NE(result.script.find("global program_counter = 3\n"), std::string::npos);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NE(result.script.find("    movel(p" + std::to_string(k) + ")\n"), std::string::npos)
        << result.script;
  }
}

TEST(UrScriptWriter, ProgramLayoutIsOneSendableDef) {
  UrScriptOptions options;
  options.name = "weld_job_7";
  options.tcp = (Vector6() << 0, 0, 0.15, 0, 0, 0).finished();
  const UrScriptResult result = generate_urscript(figure23(), options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "program layout");
  expect_checker_accepts(result, figure23(), "program layout");
  const std::vector<std::string> lines = split_lines(result.script);
  EXPECT_EQ(lines.front(), "def weld_job_7():");
  EXPECT_EQ(lines.back(), "end");
  int column_one = 0;
  for (const std::string& l : lines) column_one += !l.empty() && l[0] != ' ';
  EXPECT_EQ(column_one, 2) << "only the def and its end in column 1";
  EXPECT_EQ(lines[lines.size() - 3], "  initialization()");
  EXPECT_EQ(lines[lines.size() - 2], "  main()");
  EXPECT_NE(result.script.find("  def initialization():\n    global program_counter = 1\n"
                               "    set_tcp(p[0.000000, 0.000000, 0.150000, 0.000000, 0.000000, "
                               "0.000000])\n"),
            std::string::npos)
      << result.script;

  // Absolute frame by default: the targets as they are, in order, waypoint 0 included.
  const Replay rp = replay_program(result.script);
  EXPECT_FALSE(rp.relative);
  ASSERT_EQ(rp.moves.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    const Vector6 p = *figure23().waypoints[k].pose_BT;
    for (int i = 0; i < 6; ++i) EXPECT_EQ(rp.moves[k].target[static_cast<std::size_t>(i)], p[i]);
    EXPECT_EQ(rp.moves[k].a, 1.2);
    EXPECT_EQ(rp.moves[k].v, 0.25);
  }
  // Auto blends at the three 90-degree corners: r = 1 mm / sin(45 deg), floored to 1 um.
  EXPECT_EQ(rp.moves[0].r, 0.0);
  EXPECT_EQ(rp.moves[4].r, 0.0);
  for (std::size_t k = 1; k < 4; ++k) EXPECT_EQ(rp.moves[k].r, 0.001414) << k;
  EXPECT_EQ(result.stats.blends, 3u);
  EXPECT_EQ(result.stats.blends_reduced_total(), 0u);
  EXPECT_NEAR(result.stats.max_corner_deviation, 0.001414 * std::sin(kPi / 4), 1e-12);
}

TEST(UrScriptWriter, ProgramLayoutRelativeFrameFollowsThePaper) {
  UrScriptOptions options;
  options.frame = UrScriptFrame::kRelative;
  options.blend = BlendMode::kNone;
  const UrScriptResult result = generate_urscript(figure23(), options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "program relative");
  expect_checker_accepts(result, figure23(), "program relative");
  const std::string& s = result.script;
  const auto at = [&](const std::string& needle) { return s.find(needle); };
  ASSERT_NE(
      at("    p0 = p[0.00000000, -0.30000000, 0.50000000, 0.00000000, 3.14000000, 0.00000000]\n"),
      std::string::npos);
  EXPECT_LT(at("p0 = p["), at("first_trajectory_pose = pose_inv(p0)"));
  EXPECT_LT(at("first_trajectory_pose = pose_inv(p0)"),
            at("starting_pose_tcp = get_actual_tcp_pose()"));
  EXPECT_LT(at("starting_pose_tcp = get_actual_tcp_pose()"),
            at("trajectory_frame = pose_trans(starting_pose_tcp, first_trajectory_pose)"));
  EXPECT_NE(at("movel(pose_trans(trajectory_frame, targets[i]), "), std::string::npos);
  const Replay rp = replay_program(s);
  EXPECT_TRUE(rp.relative);
  ASSERT_EQ(rp.moves.size(), 4u) << "waypoint 0 is where the robot starts";
  EXPECT_EQ(rp.moves[0].target[0], 0.2);
  EXPECT_EQ(result.stats.literal_targets, 5u);
}

TEST(UrScriptWriter, NumbersNeverUseExponentsOrNegativeZero) {
  Trajectory t;
  t.waypoints = {pose_waypoint(1e-9, -1e-9, 1e6, -1e6, 2.5e-7, -4e-7),
                 pose_waypoint(1e6, 123456.789012345, -0.0, 1e-300, 0.0000005, -0.0000005),
                 pose_waypoint(0.1, 0.2, 0.3, 0, 0, 0)};
  t.waypoints[1].speed = 2e-6;
  t.waypoints[1].acceleration = 2.5;
  for (UrScriptLayout layout : {UrScriptLayout::kProgram, UrScriptLayout::kPaper}) {
    UrScriptOptions options;
    options.layout = layout;
    const UrScriptResult result = generate_urscript(t, options);
    ASSERT_TRUE(result.ok()) << result.message;
    expect_script_format(result.script, "extreme numbers");
    expect_checker_accepts(result, t, "extreme numbers");
    // Relative-frame pose literals carry 8 decimals (two literals compose each target).
    const bool rel = layout == UrScriptLayout::kPaper;
    EXPECT_NE(result.script.find(rel ? "p[0.00000000, 0.00000000, 1000000.00000000, "
                                       "-1000000.00000000, 0.00000025, -0.00000040]"
                                     : "p[0.000000, 0.000000, 1000000.000000, -1000000.000000, "
                                       "0.000000, 0.000000]"),
              std::string::npos)
        << result.script;
    EXPECT_NE(result.script.find(rel ? "p[1000000.00000000, 123456.78901235"
                                     : "p[1000000.000000, 123456.789012, 0.000000, 0.000000, "
                                       "0.000000, 0.000000]"),
              std::string::npos)
        << result.script;
  }
  // A value beyond 1e9 would need an exponent or 30 digits: refused as input.
  t.waypoints[2].pose_BT->x() = 2e9;
  const UrScriptResult big = generate_urscript(t);
  EXPECT_EQ(big.status, UrScriptStatus::kInvalidInput);
  EXPECT_EQ(big.waypoint, 2u);
  EXPECT_EQ(big.message, "waypoint 2: pose x exceeds 1e9 in magnitude");
  // A speed that would print as 0 (a move that never ends) or a unit mistake is refused too.
  t.waypoints[2].pose_BT->x() = 0.1;
  t.waypoints[1].speed = 1e-9;
  EXPECT_EQ(generate_urscript(t).message,
            "waypoint 1: v = 1e-09 m/s is outside [0.000001, 5] for movel");
  t.waypoints[1].speed = 100.0;  // mm/s typed as m/s
  EXPECT_EQ(generate_urscript(t).message,
            "waypoint 1: v = 100 m/s is outside [0.000001, 5] for movel");
  t.waypoints[1].speed = 0.1;
  t.waypoints[1].acceleration = 1e6;
  EXPECT_EQ(generate_urscript(t).message,
            "waypoint 1: a = 1e+06 m/s^2 is outside [0.000001, 50] for movel");
}

/// Property test of the blend rule on random polylines (fixed seed): with the radii as printed
/// and the positions as printed, every segment satisfies r_i + r_{i+1} <= |P_i P_{i+1}|, the
/// endpoints and switch points have r = 0, the auto deviation bound is within the tolerance, and
/// the reductions are counted with their reasons.
TEST(UrScriptWriter, BlendRadiiAreProvenValidOnRandomPolylines) {
  std::mt19937_64 rng(20240917);
  std::size_t total_blends = 0;
  std::size_t total_segment_reductions = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const bool with_process = trial % 2 == 0;
    const Trajectory traj = random_polyline(rng, 20 + trial * 3, with_process);
    const std::size_t n = traj.waypoints.size();
    const bool fixed = trial % 3 == 2;
    UrScriptOptions options;
    options.process_output = {ProcessOutputKind::kStandard, 3};
    options.blend = fixed ? BlendMode::kFixed : BlendMode::kAuto;
    options.blend_radius = 0.004;
    options.blend_tolerance = trial % 4 == 0 ? 0.0002 : 0.001;
    SCOPED_TRACE("trial " + std::to_string(trial) + (fixed ? " fixed" : " auto"));
    const UrScriptResult result = generate_urscript(traj, options);
    ASSERT_TRUE(result.ok()) << result.message;
    expect_script_format(result.script, "random polyline");
    expect_checker_accepts(result, traj, "random polyline");
    const Replay rp = replay_program(result.script);
    ASSERT_EQ(rp.moves.size(), n);

    std::vector<Vector3> P;
    std::vector<double> r;
    for (const Move& m : rp.moves) {
      P.push_back(position(m));
      r.push_back(m.r);
    }
    for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(r[k], result.blend_radius[k]) << k;
    EXPECT_EQ(r.front(), 0.0);
    EXPECT_EQ(r.back(), 0.0);
    for (std::size_t k = 0; k + 1 < n; ++k) {
      EXPECT_LE(r[k] + r[k + 1], (P[k + 1] - P[k]).norm()) << "segment " << k;
    }
    std::size_t switches = 0;
    std::array<std::size_t, kNumBlendLimits> expected{};
    for (std::size_t k = 0; k < n; ++k) {
      const bool interior = k > 0 && k + 1 < n;
      const bool switch_point =
          with_process && k + 1 < n && *traj.waypoints[k].process != *traj.waypoints[k + 1].process;
      if (switch_point) {
        EXPECT_EQ(r[k], 0.0) << "switch point " << k;
        if (interior) ++switches;
      }
      if (r[k] > 0.0) ++total_blends;
      if (!interior) continue;
      const Vector3 u_in = (P[k] - P[k - 1]).normalized();
      const Vector3 u_out = (P[k + 1] - P[k]).normalized();
      const double sin_half = (u_out - u_in).norm() / 2.0;
      if (!fixed) {
        EXPECT_LE(r[k] * sin_half, options.blend_tolerance * (1 + 1e-9)) << k;
      }
      if (fixed && !switch_point && r[k] < 0.004) {
        ++expected[3];  // segment length
        EXPECT_EQ(result.blend_limit[k], BlendLimit::kSegmentLength) << k << " r " << r[k];
      }
    }
    if (fixed) {
      expected[static_cast<std::size_t>(BlendLimit::kEndpoint)] = 2;
      expected[static_cast<std::size_t>(BlendLimit::kProcessSwitch)] = switches;
      for (std::size_t i = 0; i < kNumBlendLimits; ++i) {
        EXPECT_EQ(result.stats.blends_reduced[i], expected[i]) << to_string(BlendLimit(i));
      }
    } else {
      // Auto: endpoints are not reductions; switch points that would have blended are.
      EXPECT_EQ(result.stats.blends_reduced[static_cast<std::size_t>(BlendLimit::kEndpoint)], 0u);
      EXPECT_LE(result.stats.blends_reduced[static_cast<std::size_t>(BlendLimit::kProcessSwitch)],
                switches);
    }
    total_segment_reductions +=
        result.stats.blends_reduced[static_cast<std::size_t>(BlendLimit::kSegmentLength)];
    // Each counted reduction has its reason in blend_limit.
    std::size_t listed = 0;
    for (BlendLimit l : result.blend_limit) listed += l != BlendLimit::kNone;
    EXPECT_EQ(listed, result.stats.blends_reduced_total());
  }
  // The random paths exercise both outcomes.
  EXPECT_GT(total_blends, 500u);
  EXPECT_GT(total_segment_reductions, 50u);
}

TEST(UrScriptWriter, ProcessOutputSwitchesAtStandstill) {
  Trajectory t;
  const int flags[] = {0, 0, 1, 1, 1, 0, 0};
  for (int k = 0; k < 7; ++k) {
    Waypoint w = pose_waypoint(0.3 + 0.02 * k, -0.2 + 0.01 * (k % 2), 0.2, 0, kPi, 0);
    w.process = flags[k] == 1;
    t.waypoints.push_back(w);
  }
  UrScriptOptions options;
  options.process_output = {ProcessOutputKind::kConfigurable, 5};
  const UrScriptResult result = generate_urscript(t, options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "process io");
  expect_checker_accepts(result, t, "process io");
  const Replay rp = replay_program(result.script);
  // initialization: off; loop start: state of waypoint 0 (off); on before the move to waypoint
  // 2, off before the move to 5; off after the loop.
  ASSERT_EQ(rp.io.size(), 5u) << result.script;
  EXPECT_EQ(rp.io[0].moves_before, 0u);
  EXPECT_FALSE(rp.io[0].value);
  EXPECT_EQ(rp.io[1].moves_before, 0u);
  EXPECT_FALSE(rp.io[1].value);
  EXPECT_EQ(rp.io[2].moves_before, 2u);
  EXPECT_TRUE(rp.io[2].value);
  EXPECT_EQ(rp.io[3].moves_before, 5u);
  EXPECT_FALSE(rp.io[3].value);
  EXPECT_EQ(rp.io[4].moves_before, 7u);
  EXPECT_FALSE(rp.io[4].value);
  for (const IoEvent& e : rp.io) {
    EXPECT_EQ(e.function, "set_configurable_digital_out");
    EXPECT_EQ(e.index, 5);
  }
  // The move after which each switch runs stops at its target (r = 0).
  EXPECT_EQ(rp.moves[1].r, 0.0);
  EXPECT_EQ(rp.moves[4].r, 0.0);
  EXPECT_GT(rp.moves[2].r, 0.0);
  EXPECT_EQ(result.blend_limit[1], BlendLimit::kProcessSwitch);
  EXPECT_EQ(result.blend_limit[4], BlendLimit::kProcessSwitch);

  // Tool output; and without an output configured, only a warning (r = 0 stays).
  options.process_output = {ProcessOutputKind::kTool, 1};
  const UrScriptResult tool = generate_urscript(t, options);
  EXPECT_NE(tool.script.find("set_tool_digital_out(1, True)"), std::string::npos);
  options.process_output = {};
  const UrScriptResult none = generate_urscript(t, options);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none.script.find("digital_out"), std::string::npos);
  ASSERT_EQ(none.warnings.size(), 1u);
  EXPECT_NE(none.warnings[0].find("no process output is configured"), std::string::npos);
  EXPECT_EQ(none.blend_radius[1], 0.0);
}

TEST(UrScriptWriter, FixedRadiusIsClampedAndReported) {
  // 10 mm segments: a requested 8 mm radius is cut to 4.5 mm everywhere inside.
  Trajectory t;
  for (int k = 0; k < 6; ++k)
    t.waypoints.push_back(pose_waypoint(0.3 + 0.01 * k, 0.01 * (k % 2), 0.2, 0, kPi, 0));
  UrScriptOptions options;
  options.blend = BlendMode::kFixed;
  options.blend_radius = 0.008;
  const UrScriptResult result = generate_urscript(t, options);
  ASSERT_TRUE(result.ok());
  const double seg = std::hypot(0.01, 0.01);
  for (std::size_t k = 1; k < 5; ++k) {
    EXPECT_EQ(result.blend_radius[k], std::floor(0.45 * seg * 1e6) / 1e6) << k;
    EXPECT_EQ(result.blend_limit[k], BlendLimit::kSegmentLength);
  }
  EXPECT_EQ(result.stats.blends_reduced[static_cast<std::size_t>(BlendLimit::kSegmentLength)], 4u);
  EXPECT_EQ(result.stats.blends_reduced[static_cast<std::size_t>(BlendLimit::kEndpoint)], 2u);
  EXPECT_EQ(result.stats.blends_reduced_total(), 6u);

  // A per-waypoint r from the CSV wins over the mode, and is clamped the same way.
  t.waypoints[2].blend_radius = 0.001;
  t.waypoints[3].blend_radius = 0.5;
  options.blend = BlendMode::kAuto;
  const UrScriptResult csv = generate_urscript(t, options);
  EXPECT_EQ(csv.blend_radius[2], 0.001);
  EXPECT_EQ(csv.blend_limit[2], BlendLimit::kNone);
  EXPECT_EQ(csv.blend_radius[3], std::floor(0.45 * seg * 1e6) / 1e6);
  EXPECT_EQ(csv.blend_limit[3], BlendLimit::kSegmentLength);
  // kNone stops everywhere, CSV values included.
  options.blend = BlendMode::kNone;
  const UrScriptResult none = generate_urscript(t, options);
  for (double r : none.blend_radius) EXPECT_EQ(r, 0.0);
  EXPECT_EQ(none.stats.blends_reduced_total(), 0u);
}

TEST(UrScriptWriter, MovejUsesTheJointColumns) {
  Trajectory t;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-3.0, 3.0);
  for (int k = 0; k < 14; ++k) {
    Waypoint w = pose_waypoint(0.3 + 0.05 * k, 0.05 * (k % 3), 0.3, 0, kPi, 0);
    w.move = MoveType::kMoveJ;
    JointVector q;
    for (int i = 0; i < 6; ++i) q[i] = uni(rng);
    w.q = q;
    if (k == 4) w.speed = 0.5;  // rad/s for movej
    if (k == 5) w.acceleration = 2.0;
    t.waypoints.push_back(w);
  }
  const UrScriptResult result = generate_urscript(t);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "movej");
  expect_checker_accepts(result, t, "movej");
  EXPECT_NE(result.script.find("    movej(targets[i], a=params[i][0]"), std::string::npos);
  const Replay rp = replay_program(result.script);
  ASSERT_EQ(rp.moves.size(), 14u);
  for (std::size_t k = 0; k < 14; ++k) {
    EXPECT_EQ(rp.moves[k].function, "movej");
    const JointVector& q = *t.waypoints[k].q;
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(rp.moves[k].target[static_cast<std::size_t>(i)], q[i], 5e-7) << k;
    }
    EXPECT_EQ(rp.moves[k].v, k == 4 ? 0.5 : 1.05);
    EXPECT_EQ(rp.moves[k].a, k == 5 ? 2.0 : 1.4);
  }
  // Two chunks: 10 + 4 targets.
  EXPECT_NE(result.script.find("urcam_movej(targets, params, 10)"), std::string::npos);
  EXPECT_NE(result.script.find("urcam_movej(targets, params, 4)"), std::string::npos);
  // Blends from the TCP positions (poses known).
  EXPECT_GT(result.stats.blends, 0u);

  // Without poses the radius is 0, and it says so.
  Trajectory joints_only = t;
  for (Waypoint& w : joints_only.waypoints) w.pose_BT.reset();
  const UrScriptResult no_pose = generate_urscript(joints_only);
  ASSERT_TRUE(no_pose.ok()) << no_pose.message;
  EXPECT_EQ(no_pose.stats.blends, 0u);
  EXPECT_EQ(no_pose.stats.blends_reduced[static_cast<std::size_t>(BlendLimit::kNoPosition)], 12u);

  // movej without joints is bad input, named by index.
  Trajectory missing = t;
  missing.waypoints[6].q.reset();
  const UrScriptResult bad = generate_urscript(missing);
  EXPECT_EQ(bad.status, UrScriptStatus::kInvalidInput);
  EXPECT_EQ(bad.waypoint, 6u);
  EXPECT_EQ(bad.message, "waypoint 6: movej needs joints, got none");
  EXPECT_TRUE(bad.script.empty());

  // Forcing movel on the same rows drops the rad/s speeds (other unit) with a warning.
  UrScriptOptions movel;
  movel.move = MoveType::kMoveL;
  const UrScriptResult forced = generate_urscript(t, movel);
  ASSERT_TRUE(forced.ok());
  const Replay frp = replay_program(forced.script);
  EXPECT_EQ(frp.moves[4].v, 0.25);
  ASSERT_EQ(forced.warnings.size(), 1u);
  EXPECT_NE(forced.warnings[0].find("2 waypoint(s)"), std::string::npos) << forced.warnings[0];
}

TEST(UrScriptWriter, ServojStreamsTimedSetPoints) {
  Trajectory t;
  const double times[] = {0.0, 0.5, 1.2, 1.2131, 2.0};
  for (int k = 0; k < 5; ++k) {
    Waypoint w;
    w.move = MoveType::kServoJ;
    w.q = JointVector::Constant(0.1 * k);
    w.t = times[k];
    t.waypoints.push_back(w);
  }
  for (double period : {kServoPeriodESeries, kServoPeriodCb3, 0.003}) {
    UrScriptOptions options;
    options.servo_period = period;
    options.servo_lookahead_time = 0.05;
    options.servo_gain = 500;
    const UrScriptResult result = generate_urscript(t, options);
    ASSERT_TRUE(result.ok()) << result.message;
    expect_script_format(result.script, "servoj");
    expect_checker_accepts(result, t, "servoj");
    // Set-points = duration / period, rounded; each waypoint at round((t_k - t_0) / period).
    EXPECT_EQ(result.stats.servo_setpoints, static_cast<std::size_t>(std::lround(2.0 / period)));
    const Replay rp = replay_program(result.script);
    ASSERT_EQ(rp.moves.size(), 5u);  // the movej to the start, then 4 servo segments
    EXPECT_EQ(rp.moves[0].function, "movej");
    EXPECT_EQ(rp.moves[0].v, 1.05);
    long cumulative = 0;
    for (std::size_t k = 1; k < 5; ++k) {
      EXPECT_EQ(rp.moves[k].function, "servoj");
      cumulative += rp.moves[k].steps;
      EXPECT_EQ(cumulative, std::lround(times[k] / period)) << k << " period " << period;
      EXPECT_NEAR(rp.moves[k].target[0], 0.1 * static_cast<double>(k), 1e-12);
    }
    const std::string p = std::to_string(period).substr(0, 5);
    EXPECT_NE(result.script.find("], 0, 0, " +
                                 (period == 0.002   ? std::string("0.002")
                                  : period == 0.008 ? std::string("0.008")
                                                    : std::string("0.003")) +
                                 ", 0.05, 500)\n"),
              std::string::npos)
        << result.script;
    // The interpolation is linear in joint space, s = j / m from the previous waypoint.
    EXPECT_NE(result.script.find("s = (1.0 * j) / m\n"), std::string::npos);
    EXPECT_NE(result.script.find("qa[5] + (qb[5] - qa[5]) * s]"), std::string::npos);
  }

  // Two stream waypoints closer than one period: refused, naming the second.
  {
    Trajectory close = t;
    close.waypoints[3].t = 1.2031;
    UrScriptOptions options;
    options.servo_period = kServoPeriodCb3;
    const UrScriptResult r = generate_urscript(close, options);
    EXPECT_EQ(r.status, UrScriptStatus::kInvalidInput);
    EXPECT_NE(r.message.find("waypoint 3"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("less than one servo period"), std::string::npos) << r.message;
  }

  // Missing time / joints, non-increasing time: statuses with the index.
  Trajectory no_t = t;
  no_t.waypoints[3].t.reset();
  UrScriptResult r = generate_urscript(no_t);
  EXPECT_EQ(r.status, UrScriptStatus::kInvalidInput);
  EXPECT_EQ(r.message, "waypoint 3: servoj needs a time t, got none");
  Trajectory no_q = t;
  no_q.waypoints[2].q.reset();
  r = generate_urscript(no_q);
  EXPECT_EQ(r.message, "waypoint 2: servoj needs joints, got none");
  Trajectory back = t;
  back.waypoints[4].t = 1.2131;
  r = generate_urscript(back);
  EXPECT_EQ(r.waypoint, 4u);
  EXPECT_EQ(r.message, "waypoint 4: t = 1.2131 s is not after waypoint 3's t = 1.2131 s");
  // servoj cannot be relative nor in the paper layout.
  UrScriptOptions rel;
  rel.frame = UrScriptFrame::kRelative;
  Trajectory posed = t;
  for (Waypoint& w : posed.waypoints) w.pose_BT = Vector6::Zero();
  r = generate_urscript(posed, rel);
  EXPECT_EQ(r.message, "waypoint 0: servoj needs the absolute frame, got relative");
  rel.move = MoveType::kServoJ;
  EXPECT_THROW((void)generate_urscript(posed, rel), std::invalid_argument);
}

TEST(UrScriptWriter, MixedMovesAreChunkedByTypeAndStopBeforeAStream) {
  // movej approach, a movep bead with the process on, movel retract, a servoj stream, movel.
  Trajectory t;
  for (int k = 0; k < 30; ++k) {
    Waypoint w = pose_waypoint(0.3 + 0.01 * k, 0.004 * (k % 3), 0.2, 0, kPi, 0);
    w.move = k < 2    ? MoveType::kMoveJ
             : k < 14 ? MoveType::kMoveP
             : k < 18 ? MoveType::kMoveL
             : k < 26 ? MoveType::kServoJ
                      : MoveType::kMoveL;
    w.q = JointVector::Constant(0.01 * k);
    w.t = 0.2 * k;
    w.process = k >= 3 && k < 13;
    t.waypoints.push_back(w);
  }
  UrScriptOptions options;
  options.process_output = {ProcessOutputKind::kTool, 0};
  const UrScriptResult result = generate_urscript(t, options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_script_format(result.script, "mixed");
  expect_checker_accepts(result, t, "mixed");
  const Replay rp = replay_program(result.script);
  // 2 movej + 12 movep + 4 movel + (approach + 7 servo segments) + 4 movel.
  ASSERT_EQ(rp.moves.size(), 30u);
  EXPECT_EQ(rp.moves[0].function, "movej");
  EXPECT_EQ(rp.moves[2].function, "movep");
  EXPECT_EQ(rp.moves[14].function, "movel");
  EXPECT_EQ(rp.moves[18].function, "movej");  // to the stream's start
  EXPECT_EQ(rp.moves[19].function, "servoj");
  EXPECT_EQ(rp.moves[26].function, "movel");
  for (const char* helper :
       {"def urcam_movej(", "def urcam_movep(", "def urcam_movel(", "def urcam_servoj("}) {
    EXPECT_NE(result.script.find(helper), std::string::npos) << helper;
  }
  EXPECT_EQ(result.blend_radius[17], 0.0);  // the robot stops before the stream
  EXPECT_EQ(result.blend_radius[2], 0.0);   // process switches after waypoint 2 ...
  EXPECT_EQ(result.blend_radius[12], 0.0);  // ... and after 12
  EXPECT_GT(result.blend_radius[7], 0.0);
  EXPECT_EQ(result.stats.servo_setpoints, static_cast<std::size_t>(std::lround(7 * 0.2 / 0.002)));
  ASSERT_EQ(rp.io.size(), 5u);  // init off, loop start off, on before 3, off before 13, end off
  EXPECT_EQ(rp.io[2].moves_before, 3u);
  EXPECT_EQ(rp.io[3].moves_before, 13u);
}

TEST(UrScriptWriter, BadWaypointDataIsReportedByIndex) {
  const double nan = std::nan("");
  struct Case {
    const char* what;
    void (*spoil)(Waypoint&);
    const char* message;
  };
  const Case cases[] = {
      {"pose NaN", [](Waypoint& w) { (*w.pose_BT)[1] = std::nan(""); }, "pose y is NaN"},
      {"pose Inf", [](Waypoint& w) { (*w.pose_BT)[5] = INFINITY; }, "pose rz is infinite"},
      {"joint NaN",
       [](Waypoint& w) {
         w.q = JointVector::Zero();
         (*w.q)[2] = std::nan("");
       },
       "joint q3 is NaN"},
      {"t NaN", [](Waypoint& w) { w.t = std::nan(""); }, "t is NaN"},
      {"v zero", [](Waypoint& w) { w.speed = 0.0; }, "v is 0, expected > 0"},
      {"a negative", [](Waypoint& w) { w.acceleration = -1.0; }, "a is -1, expected > 0"},
      {"r negative", [](Waypoint& w) { w.blend_radius = -0.001; }, "r is -0.001, expected >= 0"},
      {"no pose", [](Waypoint& w) { w.pose_BT.reset(); }, "movel needs a pose, got none"},
  };
  (void)nan;
  for (const Case& c : cases) {
    Trajectory t = figure23();
    c.spoil(t.waypoints[3]);
    const UrScriptResult r = generate_urscript(t);
    EXPECT_EQ(r.status, UrScriptStatus::kInvalidInput) << c.what;
    EXPECT_EQ(r.waypoint, 3u) << c.what;
    EXPECT_EQ(r.message, std::string("waypoint 3: ") + c.message) << c.what;
    EXPECT_TRUE(r.script.empty());
    EXPECT_TRUE(r.parts.empty());
  }
  // Extra (diagnostics) columns may hold NaN: they mean "empty" and are not written.
  Trajectory extra = figure23();
  extra.extra_columns = {"pos_err"};
  for (Waypoint& w : extra.waypoints) w.extra = {nan};
  EXPECT_TRUE(generate_urscript(extra).ok());

  EXPECT_EQ(generate_urscript(Trajectory{}).message, "the trajectory has no waypoints");
  Trajectory rel = figure23();
  rel.waypoints[0].pose_BT.reset();
  rel.waypoints[0].move = MoveType::kMoveJ;
  rel.waypoints[0].q = JointVector::Zero();
  UrScriptOptions paper;
  paper.layout = UrScriptLayout::kPaper;
  const UrScriptResult r = generate_urscript(rel, paper);
  EXPECT_EQ(r.message, "waypoint 0: movej in the relative frame needs a pose, got none");
}

TEST(UrScriptWriter, ProgramNamesAreValidated) {
  for (const char* good : {"urcam_program", "job1", "_x", "Weld_Bead_2", "mainline"}) {
    EXPECT_NO_THROW(validate_urscript_name(good)) << good;
  }
  const std::pair<std::string, std::string> bad[] = {
      {"", "name: expected an identifier, got ''"},
      {"1abc", "name: expected an identifier, got '1abc'"},
      {"a-b", "name: expected an identifier, got 'a-b'"},
      {"a b", "name: expected an identifier, got 'a b'"},
      {"job():\n  popup(\"x\")\nend\ndef y",
       "name: expected an identifier, got "
       "'job():?  popup(\"x\")?end?def y'"},
      {"caf\xc3\xa9", "name: expected an identifier, got 'caf?\?'"},
      {"while", "name: expected an identifier, got 'while' (a URScript keyword)"},
      {"True", "name: expected an identifier, got 'True' (a URScript keyword)"},
      {"END", "name: expected an identifier, got 'END' (a URScript keyword)"},
      {"movel", "name: expected an identifier, got 'movel' (a UR function name)"},
      {"set_flag", "name: expected an identifier, got 'set_flag' (a UR function name)"},
      {"main",
       "name: expected an identifier, got 'main' (a name the generated script uses "
       "itself)"},
      {"p12",
       "name: expected an identifier, got 'p12' (a name the generated script uses "
       "itself)"},
      {std::string(65, 'a'), "name: expected an identifier, got '" + std::string(65, 'a') +
                                 "' (longer than 64 characters)"},
  };
  for (const auto& [name, message] : bad) {
    UrScriptOptions options;
    options.name = name;
    try {
      (void)generate_urscript(figure23(), options);
      ADD_FAILURE() << "accepted '" << name << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
  EXPECT_TRUE(is_urscript_function_name("pose_trans"));
  EXPECT_TRUE(is_urscript_function_name("floor"));  // the list's "fl" ligature written out
  EXPECT_FALSE(is_urscript_function_name("urcam_movel"));
}

TEST(UrScriptWriter, InvalidOptionsThrow) {
  const auto expect_throw = [](void (*set)(UrScriptOptions&), const char* prefix) {
    UrScriptOptions o;
    set(o);
    try {
      validate_urscript_options(o);
      ADD_FAILURE() << prefix;
    } catch (const std::invalid_argument& e) {
      EXPECT_TRUE(starts_with(e.what(), prefix)) << e.what();
      EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
    }
  };
  expect_throw([](UrScriptOptions& o) { o.tool_speed = 0.0; }, "tool_speed: ");
  expect_throw([](UrScriptOptions& o) { o.tool_speed = 250.0; }, "tool_speed: ");
  expect_throw([](UrScriptOptions& o) { o.tool_acceleration = std::nan(""); },
               "tool_acceleration: ");
  expect_throw([](UrScriptOptions& o) { o.joint_speed = 7.0; }, "joint_speed: ");
  expect_throw([](UrScriptOptions& o) { o.joint_acceleration = -1.0; }, "joint_acceleration: ");
  expect_throw([](UrScriptOptions& o) { o.loops = 0; }, "loops: ");
  expect_throw([](UrScriptOptions& o) { o.blend_radius = 2.0; }, "blend_radius: ");
  expect_throw([](UrScriptOptions& o) { o.blend_tolerance = 0.0; }, "blend_tolerance: ");
  expect_throw([](UrScriptOptions& o) { o.tcp = Vector6::Constant(std::nan("")); }, "tcp: ");
  expect_throw([](UrScriptOptions& o) { o.tcp = (Vector6() << 0, 0, 0, 7, 0, 0).finished(); },
               "tcp: ");
  expect_throw(
      [](UrScriptOptions& o) {
        o.process_output = {ProcessOutputKind::kStandard, 8};
      },
      "process_output: ");
  expect_throw(
      [](UrScriptOptions& o) {
        o.process_output = {ProcessOutputKind::kTool, 2};
      },
      "process_output: ");
  expect_throw([](UrScriptOptions& o) { o.servo_period = 0.001; }, "servo_period: ");
  expect_throw([](UrScriptOptions& o) { o.servo_lookahead_time = 0.01; }, "servo_lookahead_time: ");
  expect_throw([](UrScriptOptions& o) { o.servo_gain = 50; }, "servo_gain: ");
  expect_throw([](UrScriptOptions& o) { o.max_targets_per_part = 5; }, "max_targets_per_part: ");
  expect_throw(
      [](UrScriptOptions& o) {
        o.layout = UrScriptLayout::kPaper;
        o.move = MoveType::kServoJ;
      },
      "move: ");
  UrScriptOptions ok;
  ok.process_output = {ProcessOutputKind::kTool, 1};
  ok.servo_period = kServoPeriodCb3;
  EXPECT_NO_THROW(validate_urscript_options(ok));
}

TEST(UrScriptWriter, OutputIsDeterministic) {
  std::mt19937_64 rng(99);
  Trajectory t = random_polyline(rng, 500, true);
  for (std::size_t k = 0; k < t.waypoints.size(); k += 7) t.waypoints[k].speed = 0.01 * (1 + k % 5);
  UrScriptOptions options;
  options.process_output = {ProcessOutputKind::kStandard, 0};
  options.tcp = (Vector6() << 0.001, -0.002, 0.2, 0.1, -0.2, 0.3).finished();
  const UrScriptResult a = generate_urscript(t, options);
  const UrScriptResult b = generate_urscript(Trajectory(t), UrScriptOptions(options));
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a.script, b.script);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.blend_radius, b.blend_radius);
  options.layout = UrScriptLayout::kPaper;
  EXPECT_EQ(generate_urscript(t, options).script, generate_urscript(t, options).script);
}

TEST(UrScriptWriter, TimesBecomeMoveDurations) {
  Trajectory t = figure23();
  for (std::size_t k = 0; k < 5; ++k) t.waypoints[k].t = 0.8 * static_cast<double>(k);
  UrScriptOptions options;
  options.blend = BlendMode::kNone;
  const Replay rp = replay_program(generate_urscript(t, options).script);
  ASSERT_EQ(rp.moves.size(), 5u);
  EXPECT_EQ(rp.moves[0].t, 0.0) << "the move to the start comes from anywhere";
  for (std::size_t k = 1; k < 5; ++k) EXPECT_EQ(rp.moves[k].t, 0.8) << k;
  options.use_times = false;
  for (const Move& m : replay_program(generate_urscript(t, options).script).moves) {
    EXPECT_EQ(m.t, 0.0);
  }
  // movep has no time argument.
  options.use_times = true;
  options.move = MoveType::kMoveP;
  const UrScriptResult p = generate_urscript(t, options);
  EXPECT_NE(p.script.find("movep(targets[i], a=params[i][0], v=params[i][1], r=params[i][2])"),
            std::string::npos);
  EXPECT_EQ(replay_program(p.script).moves[2].r, 0.0);
}

/// A 5-waypoint movej path retimed by urcam::retime (1 rad/s, 2 rad/s^2).
RetimeResult retimed_joint_path(double sample_period) {
  Trajectory path;
  for (int k = 0; k < 5; ++k) {
    Waypoint w;
    w.move = MoveType::kMoveJ;
    JointVector q;
    q << 0.2 * k, -1.57 + 0.05 * k, 1.57 - 0.04 * k, -1.57, -1.57, 0.1 * k;
    w.q = q;
    path.waypoints.push_back(w);
  }
  RetimeOptions o;
  o.max_velocity = JointVector::Constant(1.0);
  o.max_acceleration = JointVector::Constant(2.0);
  o.grid_intervals = 1000;
  o.sample_period = sample_period;
  return retime(path, o);
}

TEST(UrScriptWriter, RetimedSegmentTimesReachTheScriptAndAreChecked) {
  const RetimeResult r = retimed_joint_path(0.0);
  ASSERT_TRUE(r.ok()) << r.message;
  UrScriptOptions options;
  options.blend = BlendMode::kNone;
  options.joint_speed = 0.5;  // the untimed move to the start, within the 1 rad/s limit
  options.joint_acceleration = 1.0;
  const UrScriptResult script = generate_urscript(r.trajectory, options);
  ASSERT_TRUE(script.ok()) << script.message;
  // Every movej after the first carries its segment time t_k - t_k-1 (6 decimals).
  const Replay rp = replay_program(script.script);
  ASSERT_EQ(rp.moves.size(), 5u);
  for (std::size_t k = 1; k < 5; ++k) {
    const double dt = *r.trajectory.waypoints[k].t - *r.trajectory.waypoints[k - 1].t;
    EXPECT_NEAR(rp.moves[k].t, dt, 5e-7) << k;
  }
  // `urcam check --against` matches the times ...
  ScriptCheckOptions check;
  check.against = &r.trajectory;
  check.joint_limits = JointLimits{};
  check.joint_limits->velocity = JointVector::Constant(1.0);
  check.joint_limits->acceleration = JointVector::Constant(2.0);
  ScriptCheckResult c = check_urscript(script.script, check);
  std::string findings;
  for (const ScriptFinding& f : c.findings) findings += f.code + " " + f.message + "\n";
  EXPECT_TRUE(c.ok()) << findings;
  EXPECT_TRUE(c.against.matched) << findings;
  // ... and finds a trajectory whose segment time differs from the script's.
  Trajectory changed = r.trajectory;
  for (std::size_t k = 3; k < 5; ++k) *changed.waypoints[k].t += 0.01;
  check.against = &changed;
  c = check_urscript(script.script, check);
  EXPECT_FALSE(c.against.matched);
  bool found = false;
  for (const ScriptFinding& f : c.findings) {
    found = found ||
            (f.code == "against" && f.message.find("time t = ") != std::string::npos &&
             f.message.find("differs from the segment time of waypoint 4") != std::string::npos);
  }
  EXPECT_TRUE(found);
}

TEST(UrScriptWriter, RetimedServoStreamHoldsTheLimitsInTheChecker) {
  // The retimed trajectory resampled at the CB3 period (8 ms) as a servoj stream: the checker's
  // stream acceleration test (velocity changes between segments) passes within the limits the
  // retimer used, and fails under limits 20 % lower.
  const RetimeResult r = retimed_joint_path(0.008);
  ASSERT_TRUE(r.ok()) << r.message;
  UrScriptOptions options;
  options.servo_period = 0.008;
  options.joint_speed = 0.5;
  options.joint_acceleration = 1.0;
  const UrScriptResult script = generate_urscript(r.samples, options);
  ASSERT_TRUE(script.ok()) << script.message;
  ScriptCheckOptions check;
  check.against = &r.samples;
  check.joint_limits = JointLimits{};
  check.joint_limits->velocity = JointVector::Constant(1.0);
  check.joint_limits->acceleration = JointVector::Constant(2.0);
  ScriptCheckResult c = check_urscript(script.script, check);
  std::string findings;
  for (const ScriptFinding& f : c.findings) findings += f.code + " " + f.message + "\n";
  EXPECT_TRUE(c.ok()) << findings;
  EXPECT_TRUE(c.against.matched) << findings;
  check.joint_limits->acceleration = JointVector::Constant(1.6);
  c = check_urscript(script.script, check);
  EXPECT_FALSE(c.ok());
}

TEST(UrScriptWriter, RelativeLoopsOnOpenPathsStopAtTheRestart) {
  Trajectory t = figure23();
  t.waypoints.pop_back();  // open: ends at p3, not back at p0
  UrScriptOptions options;
  options.frame = UrScriptFrame::kRelative;
  options.loops = 2;
  const UrScriptResult result = generate_urscript(t, options);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result.blend_radius[1], 0.0);
  EXPECT_EQ(result.blend_limit[1], BlendLimit::kLoopRestart);
  EXPECT_GT(result.blend_radius[2], 0.0);
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("not closed"), std::string::npos);
  // Closed (Figure 23): waypoint 1 may blend.
  EXPECT_GT(generate_urscript(figure23(), options).blend_radius[1], 0.0);
}

TEST(UrScriptWriter, LongJobsStayCompactAndCanBeSplit) {
  std::cout << "\n| waypoints | lines | bytes | bytes/waypoint | longest line | literal targets |\n"
               "|---:|---:|---:|---:|---:|---:|\n";
  for (int n : {455, 1606, 2400, 10000}) {
    const Trajectory t = drawing_path(n);
    const UrScriptResult result = generate_urscript(t);
    ASSERT_TRUE(result.ok()) << result.message;
    expect_script_format(result.script, std::to_string(n) + " waypoints");
    expect_checker_accepts(result, t, std::to_string(n) + " waypoints");
    const UrScriptStats& s = result.stats;
    std::cout << "| " << n << " | " << s.lines << " | " << s.bytes << " | "
              << s.bytes / static_cast<std::size_t>(n) << " | " << s.longest_line << " | "
              << s.literal_targets << " |\n";
    EXPECT_EQ(s.waypoints, static_cast<std::size_t>(n));
    EXPECT_EQ(s.literal_targets, static_cast<std::size_t>(n));
    EXPECT_EQ(s.bytes, result.script.size());
    EXPECT_EQ(s.lines, static_cast<std::size_t>(
                           std::count(result.script.begin(), result.script.end(), '\n')));
    EXPECT_LT(s.longest_line, 1000u);
    EXPECT_LT(s.lines, static_cast<std::size_t>(n) * 3 / kUrScriptChunkSize + 40);
    EXPECT_LT(s.bytes, static_cast<std::size_t>(n) * 110);
    const bool large = static_cast<std::size_t>(n) > kUrScriptLargeProgramTargets;
    EXPECT_EQ(result.warnings.size(), large ? 1u : 0u);
    EXPECT_EQ(replay_program(result.script).moves.size(), static_cast<std::size_t>(n));
  }

  // Split into programs of at most 2000 waypoints sharing their boundary waypoints.
  const Trajectory t = drawing_path(10000);
  UrScriptOptions options;
  options.max_targets_per_part = 2000;
  const UrScriptResult split = generate_urscript(t, options);
  ASSERT_TRUE(split.ok()) << split.message;
  ASSERT_EQ(split.parts.size(), 6u);  // 9999 segments / 1999 per part
  EXPECT_EQ(split.script, split.parts[0].text);
  EXPECT_TRUE(split.warnings.empty());
  std::size_t moves = 0;
  for (std::size_t p = 0; p < split.parts.size(); ++p) {
    const UrScriptPart& part = split.parts[p];
    expect_script_format(part.text, "part " + std::to_string(p + 1));
    EXPECT_EQ(part.first_waypoint, p * 1999);
    EXPECT_EQ(part.last_waypoint, std::min<std::size_t>(9999, (p + 1) * 1999));
    EXPECT_LE(part.literal_targets, 2000u);
    const Replay rp = replay_program(part.text);
    ASSERT_EQ(rp.moves.size(), part.last_waypoint - part.first_waypoint + 1);
    EXPECT_EQ(rp.moves.back().r, 0.0);
    EXPECT_NEAR(rp.moves.front().target[0], (*t.waypoints[part.first_waypoint].pose_BT)[0], 5e-7);
    moves += rp.moves.size();
    if (p + 1 < split.parts.size()) {
      EXPECT_EQ(split.blend_limit[part.last_waypoint], BlendLimit::kPartBoundary);
    }
  }
  EXPECT_EQ(moves, 10000u + 5u);
  expect_checker_accepts(split, t, "split");
  // Loops cannot span programs.
  options.loops = 2;
  const UrScriptResult looped = generate_urscript(t, options);
  EXPECT_EQ(looped.status, UrScriptStatus::kInvalidInput);
  EXPECT_FALSE(looped.waypoint.has_value());
  EXPECT_NE(looped.message.find("cannot be split"), std::string::npos);
}

}  // namespace
}  // namespace urcam
