// Tests of the `urcam` command line: the value/unit parser directly, and the built executable
// run as a child process (path passed in as URCAM_CLI_EXE), checking real numbers, messages and
// exit codes. Nothing depends on the current directory: the binary, the data folder and every
// temporary file are absolute paths.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <locale>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_parse.hpp"
#include "cli_support.hpp"
#include "test_support.hpp"
#include "urcam/core/pose.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using urcam::cli::Quantity;

constexpr double kPi = std::numbers::pi;
constexpr const char* kUr5AtZero =
    "p[-0.817250, -0.191450, -0.005491, 1.570796, 0.000000, 0.000000]";
// A regular UR5 configuration (no joint at 0 or +-pi, away from singularities).
constexpr const char* kQText = "0.3,-1.2,1.4,-1.8,-1.5708,0.6";
const urcam::JointVector kQ =
    (urcam::JointVector() << 0.3, -1.2, 1.4, -1.8, -1.5708, 0.6).finished();

using urcam::test::describe;
using urcam::test::non_empty_lines_of;
using urcam::test::run_urcam;
using urcam::test::RunResult;
using urcam::test::temp_path;

/// The numbers of "p[a, b, ...]" or "[a, b, ...]  # comment" (independent of the code under test).
std::vector<double> numbers_of(const std::string& line) {
  const auto open = line.find('[');
  const auto close = line.find(']');
  std::vector<double> v;
  if (open == std::string::npos || close == std::string::npos) return v;
  std::istringstream in(line.substr(open + 1, close - open - 1));
  in.imbue(std::locale::classic());
  for (std::string item; std::getline(in, item, ',');) v.push_back(std::stod(item));
  return v;
}

urcam::JointVector joints_of(const std::string& line) {
  const std::vector<double> v = numbers_of(line);
  urcam::JointVector q = urcam::JointVector::Constant(std::nan(""));
  for (std::size_t i = 0; i < v.size() && i < 6; ++i) q[static_cast<int>(i)] = v[i];
  return q;
}

/// "a,b,c,..." from the pose printed by `urcam fk` (what a user would paste into `urcam ik`).
std::string pose_arg(const std::string& fk_output) {
  std::string s;
  for (double x : numbers_of(fk_output)) {
    std::ostringstream o;
    o.imbue(std::locale::classic());
    o.precision(17);
    o << x;
    if (!s.empty()) s += ',';
    s += o.str();
  }
  return s;
}

std::string joints_arg(const urcam::JointVector& q) {
  std::string s;
  for (int i = 0; i < 6; ++i) {
    std::ostringstream o;
    o.imbue(std::locale::classic());
    o.precision(17);
    o << q[i];
    if (i > 0) s += ',';
    s += o.str();
  }
  return s;
}

/// Full-precision TCP pose from `urcam fk --json`.
urcam::Vector6 fk_json_pose(const std::vector<std::string>& args) {
  std::vector<std::string> a = {"fk", "--json"};
  a.insert(a.end(), args.begin(), args.end());
  const RunResult r = run_urcam(a);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  urcam::Vector6 p = urcam::Vector6::Constant(std::nan(""));
  if (r.exit_code != 0) return p;
  const json j = json::parse(r.out);
  for (int i = 0; i < 6; ++i) p[i] = j.at("pose").at(static_cast<std::size_t>(i)).get<double>();
  return p;
}

std::string pose_arg(const urcam::Vector6& p) {
  urcam::JointVector q = p;
  return joints_arg(q);
}

bool contains_joints(const std::vector<std::string>& lines, const urcam::JointVector& q,
                     double tol) {
  for (const std::string& l : lines) {
    if ((joints_of(l) - q).cwiseAbs().maxCoeff() < tol) return true;
  }
  return false;
}

// --------------------------------------------------------------------------- value/unit parser

TEST(CliParse, UnitsConvertToSi) {
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity("150mm", Quantity::kLength), 0.15);
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity("15cm", Quantity::kLength), 0.15);
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity("0.15m", Quantity::kLength), 0.15);
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity("0.15", Quantity::kLength), 0.15);
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity("2in", Quantity::kLength), 0.0508);
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity(" 2 IN ", Quantity::kLength), 0.0508);
  EXPECT_EQ(urcam::cli::parse_quantity("-90deg", Quantity::kAngle), -kPi / 2);
  EXPECT_EQ(urcam::cli::parse_quantity("180deg", Quantity::kAngle), kPi);
  EXPECT_DOUBLE_EQ(urcam::cli::parse_quantity("30 Deg", Quantity::kAngle), kPi / 6);
  EXPECT_EQ(urcam::cli::parse_quantity("1.25rad", Quantity::kAngle), 1.25);
  EXPECT_EQ(urcam::cli::parse_quantity("+1e-3", Quantity::kNumber), 1e-3);
  EXPECT_EQ(urcam::cli::parse_quantity("-0", Quantity::kAngle), 0.0);
}

TEST(CliParse, RejectsBadValuesWithReason) {
  const auto reason = [](const char* text, Quantity kind) -> std::string {
    try {
      (void)urcam::cli::parse_quantity(text, kind);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(reason("abc", Quantity::kAngle), "is not a number");
  EXPECT_EQ(reason("", Quantity::kAngle), "is empty");
  EXPECT_EQ(reason("  ", Quantity::kAngle), "is empty");
  EXPECT_EQ(reason("1.2.3", Quantity::kAngle), "is not a number");
  EXPECT_EQ(reason("0x10", Quantity::kLength), "is not a number");
  EXPECT_EQ(reason("+-1", Quantity::kLength), "is not a number");
  EXPECT_EQ(reason("deg", Quantity::kAngle), "is not a number");
  EXPECT_EQ(reason("nan", Quantity::kAngle), "is not finite");
  EXPECT_EQ(reason("-inf", Quantity::kAngle), "is not finite");
  EXPECT_EQ(reason("infinity", Quantity::kLength), "is not finite");
  EXPECT_EQ(reason("1e999", Quantity::kLength), "is out of range");
  EXPECT_EQ(reason("1e300", Quantity::kNumber), "accepted");
  EXPECT_EQ(reason("1e300", Quantity::kAngle), "is out of range (limit +-1e6 rad)");
  EXPECT_EQ(reason("-2e6", Quantity::kLength), "is out of range (limit +-1e6 m)");
  EXPECT_EQ(reason("1e9mm", Quantity::kLength), "accepted");  // 1000 km
  EXPECT_EQ(reason("1e10mm", Quantity::kLength), "is out of range (limit +-1e6 m)");
  EXPECT_EQ(reason("90mm", Quantity::kAngle),
            "has unit 'mm', a length; expected an angle (rad, deg)");
  EXPECT_EQ(reason("1deg", Quantity::kLength),
            "has unit 'deg', an angle; expected a length (m, mm, cm, in)");
  EXPECT_EQ(reason("5furlong", Quantity::kLength),
            "has unknown unit 'furlong'; expected a length (m, mm, cm, in)");
  EXPECT_EQ(reason("5mm", Quantity::kNumber),
            "has unit 'mm', a length; expected a plain number without unit");
}

TEST(CliParse, ListsNameFlagAndPosition) {
  const auto message = [](const char* text) -> std::string {
    try {
      (void)urcam::cli::parse_joints("--joints", text);
    } catch (const urcam::cli::UsageError& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(message("0,0,abc,0,0,0"), "--joints: value 3 'abc' is not a number");
  EXPECT_EQ(message("0,0,0,0,0"), "--joints: expected 6 values, got 5");
  EXPECT_EQ(message(""), "--joints: expected 6 values, got 0");
  EXPECT_EQ(message("0,0,0,0,0,0,"), "--joints: expected 6 values, got 7");
  EXPECT_EQ(message("0,,0,0,0,0"), "--joints: value 2 '' is empty");
  EXPECT_EQ(message("0,0,0,0,0,nan"), "--joints: value 6 'nan' is not finite");
  EXPECT_EQ(message("0, 10mm,0,0,0,0"),
            "--joints: value 2 '10mm' has unit 'mm', a length; expected an angle (rad, deg)");
  EXPECT_EQ(urcam::cli::parse_joints("--joints", "[1, 2, 3, 4, 5, 6]")[5], 6.0);
  const urcam::Vector6 p = urcam::cli::parse_pose("--pose", "p[1, 2, 300mm, 0, 90deg, 0]");
  EXPECT_EQ(p[2], 0.3);
  EXPECT_EQ(p[4], kPi / 2);
  try {
    (void)urcam::cli::parse_scalar("--speed", "fast", Quantity::kLength);
    ADD_FAILURE() << "accepted";
  } catch (const urcam::cli::UsageError& e) {
    EXPECT_STREQ(e.what(), "--speed: 'fast' is not a number");
  }
}

TEST(CliParse, FormatFixedIsPlainAndHasNoNegativeZero) {
  EXPECT_EQ(urcam::cli::format_fixed(1.5, 3), "1.500");
  EXPECT_EQ(urcam::cli::format_fixed(-0.0), "0.000000");
  EXPECT_EQ(urcam::cli::format_fixed(-4e-7), "0.000000");
  EXPECT_EQ(urcam::cli::format_fixed(-6e-7), "-0.000001");
  EXPECT_EQ(urcam::cli::format_fixed(1e-20), "0.000000");
  EXPECT_EQ(urcam::cli::format_fixed(123456789.0, 1), "123456789.0");
}

// ------------------------------------------------------------------------------------------ fk

TEST(CliFk, Ur5AtZeroMatchesFactsSheet) {
  // (a2 + a3, -(d4 + d6), d1 - d5) with rotation vector (pi/2, 0, 0).
  const RunResult r = run_urcam({"fk", "--robot", "ur5", "--joints", "0,0,0,0,0,0"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out, std::string(kUr5AtZero) + "\n");
  EXPECT_EQ(r.err, "");
}

TEST(CliFk, RobotNameIsCaseInsensitiveAndDoesNotDependOnCwd) {
  const RunResult r = run_urcam({"fk", "--robot", "UR5", "--joints", "0,0,0,0,0,0"}, "cd / && ");
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out, std::string(kUr5AtZero) + "\n");
}

TEST(CliFk, UnitSuffixesEqualSiValues) {
  const RunResult deg = run_urcam({"fk", "--robot", "ur5", "--joints", "0,-90deg,90deg,0,0,0"});
  const RunResult rad = run_urcam(
      {"fk", "--robot", "ur5", "--joints", "0,-1.5707963267948966,1.5707963267948966,0,0,0"});
  ASSERT_EQ(deg.exit_code, 0) << describe(deg);
  ASSERT_EQ(rad.exit_code, 0) << describe(rad);
  EXPECT_EQ(deg.out, rad.out);
  for (const char* tcp : {"0,0,150mm,0,0,0", "0,0,15cm,0,0,0", "0,0,0.15m,0,0,0",
                          "0, 0, 0.15, 0, 0, 0rad", "p[0, 0, 0.15, 0, 0, 0]"}) {
    const RunResult r = run_urcam({"fk", "--robot", "ur5", "--joints", kQText, "--tcp", tcp});
    const RunResult si =
        run_urcam({"fk", "--robot", "ur5", "--joints", kQText, "--tcp", "0,0,0.15,0,0,0"});
    ASSERT_EQ(r.exit_code, 0) << tcp << "\n" << describe(r);
    EXPECT_EQ(r.out, si.out) << tcp;
  }
}

TEST(CliFk, NegativeFirstValueIsAValueNotAFlag) {
  const RunResult a = run_urcam({"fk", "--robot", "ur5", "--joints", "-0.5,0,0,0,0,0"});
  const RunResult b = run_urcam({"fk", "--robot", "ur5", "--joints=-0.5,0,0,0,0,0"});
  ASSERT_EQ(a.exit_code, 0) << describe(a);
  ASSERT_EQ(b.exit_code, 0) << describe(b);
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out, std::string(kUr5AtZero) + "\n");
}

TEST(CliFk, TcpMovesPoseAlongFlangeZ) {
  // At q = 0 the flange z axis is -y of Base (rotation vector (pi/2, 0, 0)): y moves by -0.15.
  const RunResult r =
      run_urcam({"fk", "--robot", "ur5", "--joints", "0,0,0,0,0,0", "--tcp", "0,0,150mm,0,0,0"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out, "p[-0.817250, -0.341450, -0.005491, 1.570796, 0.000000, 0.000000]\n");

  // At a general q: TCP position = flange position + 0.15 * (flange z axis), same rotation.
  const urcam::Vector6 flange = fk_json_pose({"--robot", "ur5", "--joints", kQText});
  const urcam::Vector6 tcp =
      fk_json_pose({"--robot", "ur5", "--joints", kQText, "--tcp", "0,0,150mm,0,0,0"});
  const urcam::Isometry3 X_BF = urcam::pose_from_vector(flange);
  const urcam::Isometry3 X_BT = urcam::pose_from_vector(tcp);
  const urcam::Vector3 expected = X_BF.translation() + 0.15 * X_BF.linear().col(2);
  EXPECT_LT((X_BT.translation() - expected).norm(), 1e-12);
  EXPECT_LT(urcam::rotation_angle_between(X_BF.linear(), X_BT.linear()), 1e-12);
}

TEST(CliFk, JsonHasPoseMatrixRobotAndJoints) {
  const RunResult r = run_urcam({"fk", "--robot", "ur5", "--joints", "0,0,0,0,0,0", "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("robot"), "ur5");
  ASSERT_EQ(j.at("joints").size(), 6u);
  ASSERT_EQ(j.at("pose").size(), 6u);
  const std::array<double, 6> expected = {-0.81725, -0.19145, -0.005491, kPi / 2, 0.0, 0.0};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(j["pose"][i].get<double>(), expected[i], 1e-12) << i;
    EXPECT_EQ(j["joints"][i].get<double>(), 0.0);
  }
  const json& m = j.at("matrix");
  ASSERT_EQ(m.size(), 4u);
  EXPECT_NEAR(m[0][3].get<double>(), -0.81725, 1e-12);
  EXPECT_NEAR(m[1][3].get<double>(), -0.19145, 1e-12);
  EXPECT_NEAR(m[2][3].get<double>(), -0.005491, 1e-12);
  EXPECT_NEAR(m[1][2].get<double>(), -1.0, 1e-12);  // Rx(pi/2): flange z = -y of Base
  EXPECT_NEAR(m[2][1].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(m[3][3].get<double>(), 1.0);
  EXPECT_EQ(j.at("pose_text"), kUr5AtZero);
}

TEST(CliFk, OutputIsLocaleIndependentAndDeterministic) {
  const std::vector<std::string> args = {"fk", "--robot", "ur5", "--joints", kQText};
  const RunResult c = run_urcam(args);
  const RunResult de = run_urcam(args, "LC_ALL=de_DE.UTF-8 LANG=de_DE.UTF-8 ");
  const RunResult again = run_urcam(args);
  ASSERT_EQ(c.exit_code, 0) << describe(c);
  EXPECT_EQ(c.out, de.out);
  EXPECT_EQ(c.out, again.out);
  EXPECT_NE(c.out.find('.'), std::string::npos);
}

// ------------------------------------------------------------------------------------------ ik

TEST(CliIk, RoundTripContainsInputJoints) {
  const RunResult fk = run_urcam({"fk", "--robot", "ur5", "--joints", kQText});
  ASSERT_EQ(fk.exit_code, 0) << describe(fk);
  // The 6-decimal pose printed by fk (what users copy) is 1 um / 1 urad off: q comes back to 1e-5.
  const RunResult ik = run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(fk.out)});
  ASSERT_EQ(ik.exit_code, 0) << describe(ik);
  const auto lines = non_empty_lines_of(ik.out);
  EXPECT_GE(lines.size(), 2u);
  EXPECT_LE(lines.size(), 8u);
  EXPECT_TRUE(contains_joints(lines, kQ, 1e-4)) << ik.out;
  // Pasting the p[...] literal itself works too.
  const RunResult literal =
      run_urcam({"ik", "--robot", "ur5", "--pose", fk.out.substr(0, fk.out.size() - 1)});
  EXPECT_EQ(literal.exit_code, 0) << describe(literal);
  EXPECT_EQ(literal.out, ik.out);

  // Full-precision pose: q is reproduced to the printed 6 decimals; every line is principal.
  const urcam::Vector6 pose = fk_json_pose({"--robot", "ur5", "--joints", kQText});
  const RunResult exact = run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose)});
  ASSERT_EQ(exact.exit_code, 0) << describe(exact);
  EXPECT_TRUE(contains_joints(non_empty_lines_of(exact.out), kQ, 1.5e-6)) << exact.out;
  for (const std::string& l : non_empty_lines_of(exact.out)) {
    EXPECT_LE(joints_of(l).cwiseAbs().maxCoeff(), kPi + 1e-6) << l;
    EXPECT_EQ(l.find('#'), std::string::npos) << l;  // regular pose: no singularity comment
  }
}

TEST(CliIk, EverySolutionReachesThePose) {
  const urcam::Vector6 pose = fk_json_pose({"--robot", "ur5", "--joints", kQText});
  const RunResult ik = run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose)});
  ASSERT_EQ(ik.exit_code, 0) << describe(ik);
  const urcam::Isometry3 X = urcam::pose_from_vector(pose);
  for (const std::string& l : non_empty_lines_of(ik.out)) {
    const urcam::Isometry3 back = urcam::pose_from_vector(
        fk_json_pose({"--robot", "ur5", "--joints", joints_arg(joints_of(l))}));
    // The printed joints have 6 decimals: 5e-7 rad per joint moves the TCP by < 5 um.
    EXPECT_LT((back.translation() - X.translation()).norm(), 5e-6) << l;
    EXPECT_LT(urcam::rotation_angle_between(back.linear(), X.linear()), 5e-6) << l;
  }
}

TEST(CliIk, NearSortsByDistanceAndMapsNearest) {
  const urcam::Vector6 pose = fk_json_pose({"--robot", "ur5", "--joints", kQText});
  // A reference one turn away on joint 1 (still inside the +-2pi limits): the nearest solution is
  // q - 2pi on joint 1, listed first.
  urcam::JointVector ref = kQ;
  ref[0] -= 2 * kPi;
  const RunResult ik =
      run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--near", joints_arg(ref)});
  ASSERT_EQ(ik.exit_code, 0) << describe(ik);
  const auto lines = non_empty_lines_of(ik.out);
  ASSERT_FALSE(lines.empty());
  EXPECT_LT((joints_of(lines[0]) - ref).cwiseAbs().maxCoeff(), 1.5e-6) << ik.out;

  const RunResult js = run_urcam(
      {"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--near", joints_arg(ref), "--json"});
  ASSERT_EQ(js.exit_code, 0) << describe(js);
  const json j = json::parse(js.out);
  EXPECT_EQ(j.at("status"), "ok");
  ASSERT_EQ(j.at("solutions").size(), lines.size());
  double last = -1.0;
  for (const json& s : j["solutions"]) {
    const double d = s.at("distance").get<double>();
    EXPECT_GE(d, last);
    last = d;
    urcam::JointVector q;
    for (int i = 0; i < 6; ++i) q[i] = s["joints"][static_cast<std::size_t>(i)].get<double>();
    EXPECT_NEAR((q - ref).norm(), d, 1e-12);
    // Mapped nearest to the reference joint by joint: no other turn of the joint that is inside
    // the UR5 limits (+-2pi, elbow +-pi) is closer.
    for (int i = 0; i < 6; ++i) {
      const double limit = i == 2 ? kPi : 2 * kPi;
      EXPECT_LE(std::abs(q[i]), limit + 1e-9) << i;
      for (double other : {q[i] - 2 * kPi, q[i] + 2 * kPi}) {
        if (std::abs(other) <= limit) {
          EXPECT_LE(std::abs(q[i] - ref[i]), std::abs(other - ref[i]) + 1e-9) << i;
        }
      }
    }
  }
}

TEST(CliIk, AllTurnsListsEveryVariantInsideLimits) {
  const urcam::Vector6 pose = fk_json_pose({"--robot", "ur5", "--joints", kQText});
  const RunResult principal = run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose)});
  const RunResult all =
      run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--all-turns"});
  ASSERT_EQ(all.exit_code, 0) << describe(all);
  const auto p_lines = non_empty_lines_of(principal.out);
  const auto a_lines = non_empty_lines_of(all.out);
  // +-2pi on five joints, +-pi on the elbow: at least 2^5 variants per solution.
  EXPECT_GE(a_lines.size(), 32 * p_lines.size());
  for (const std::string& l : a_lines) {
    const urcam::JointVector q = joints_of(l);
    EXPECT_LE(q.cwiseAbs().maxCoeff(), 2 * kPi + 1e-6) << l;
    EXPECT_LE(std::abs(q[2]), kPi + 1e-6) << l;  // elbow limited to +-pi
  }
  urcam::JointVector turned = kQ;
  turned[0] -= 2 * kPi;
  turned[5] -= 2 * kPi;
  EXPECT_TRUE(contains_joints(a_lines, kQ, 1.5e-6));
  EXPECT_TRUE(contains_joints(a_lines, turned, 1.5e-6));
  EXPECT_EQ(all.out,
            run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--all-turns"}).out);
}

TEST(CliIk, TcpRoundTrip) {
  const std::string tcp = "10mm,-5mm,150mm,0,0,30deg";
  const urcam::Vector6 pose = fk_json_pose({"--robot", "ur5", "--joints", kQText, "--tcp", tcp});
  const RunResult ik = run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--tcp", tcp});
  ASSERT_EQ(ik.exit_code, 0) << describe(ik);
  EXPECT_TRUE(contains_joints(non_empty_lines_of(ik.out), kQ, 1.5e-6)) << ik.out;
  // Without the TCP the same pose is solved for the flange: q is not among the solutions.
  const RunResult flange = run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose)});
  EXPECT_FALSE(contains_joints(non_empty_lines_of(flange.out), kQ, 1e-3)) << flange.out;
}

TEST(CliIk, WristSingularSolutionsAreMarked) {
  urcam::JointVector q = kQ;
  q[4] = 0.0;  // q5 = 0: wrist singular
  const urcam::Vector6 pose = fk_json_pose({"--robot", "ur5", "--joints", joints_arg(q)});
  const RunResult ik =
      run_urcam({"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--near", joints_arg(q)});
  ASSERT_EQ(ik.exit_code, 0) << describe(ik);
  const auto lines = non_empty_lines_of(ik.out);
  ASSERT_FALSE(lines.empty());
  // --near is the hint: q6 is taken from it, so the first solution is q itself.
  EXPECT_LT((joints_of(lines[0]) - q).cwiseAbs().maxCoeff(), 1e-5) << ik.out;
  EXPECT_NE(lines[0].find("# wrist singular"), std::string::npos) << ik.out;

  const RunResult js = run_urcam(
      {"ik", "--robot", "ur5", "--pose", pose_arg(pose), "--near", joints_arg(q), "--json"});
  ASSERT_EQ(js.exit_code, 0) << describe(js);
  const json j = json::parse(js.out);
  ASSERT_FALSE(j.at("solutions").empty());
  EXPECT_TRUE(j["solutions"][0].at("wrist_singular").get<bool>());
  EXPECT_EQ(js.out.find('#'), std::string::npos);  // comments only in human mode
}

TEST(CliIk, UnreachablePoseExitsThree) {
  const RunResult r = run_urcam({"ik", "--robot", "ur5", "--pose", "5,0,0,0,0,0"});
  EXPECT_EQ(r.exit_code, 3) << describe(r);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("urcam ik: pose unreachable"), std::string::npos) << r.err;

  const RunResult js = run_urcam({"ik", "--robot", "ur5", "--pose", "5m,0,0,0,0,0", "--json"});
  EXPECT_EQ(js.exit_code, 3) << describe(js);
  const json j = json::parse(js.out);
  EXPECT_EQ(j.at("status"), "unreachable");
  EXPECT_TRUE(j.at("solutions").empty());
  EXPECT_FALSE(j.at("reason").get<std::string>().empty());
}

// ---------------------------------------------------------------------------------- bad input

struct BadInput {
  std::vector<std::string> args;
  int exit_code;
  std::vector<std::string> message_parts;  ///< each must appear on stderr
};

TEST(CliErrors, BadInputGivesExitCodeAndNamesTheFlag) {
  const std::string q = "0,0,0,0,0,0";
  const std::vector<BadInput> cases = {
      {{"fk", "--robot", "ur5", "--joints", "0,0,abc,0,0,0"},
       2,
       {"urcam fk: --joints: value 3 'abc' is not a number"}},
      {{"fk", "--robot", "ur5", "--joints", "0,0,0,0,0"},
       2,
       {"--joints: expected 6 values, got 5"}},
      {{"fk", "--robot", "ur5", "--joints", "0,0,0,0,0,0,0"},
       2,
       {"--joints: expected 6 values, got 7"}},
      {{"fk", "--robot", "ur5", "--joints", "0,nan,0,0,0,0"},
       2,
       {"--joints: value 2 'nan' is not finite"}},
      {{"fk", "--robot", "ur5", "--joints", "0,0,inf,0,0,0"},
       2,
       {"--joints: value 3 'inf' is not finite"}},
      {{"fk", "--robot", "ur5", "--joints", "0,0,0,0,0,1e999"},
       2,
       {"--joints: value 6 '1e999' is out of range"}},
      {{"fk", "--robot", "ur5", "--joints", "0,10mm,0,0,0,0"}, 2, {"--joints: value 2 '10mm'"}},
      {{"fk", "--robot", "ur5", "--joints", q, "--tcp", "0,0,0,1e300,0,0"},
       2,
       {"--tcp: value 4 '1e300' is out of range"}},
      {{"ik", "--robot", "ur5", "--pose", "1e300,0,0,0,0,0"},
       2,
       {"--pose: value 1 '1e300' is out of range"}},
      {{"fk", "--robot", "ur5", "--package-root", "/nonexistent/dir", "--joints", q},
       2,
       {"--package-root: '/nonexistent/dir' is not a directory"}},
      {{"fk", "--robot", "ur5", "--joints", q, "--tcp", "0,0,15furlong,0,0,0"},
       2,
       {"--tcp: value 3 '15furlong' has unknown unit 'furlong'"}},
      {{"fk", "--robot", "ur5", "--joints", q, "--tcp", "0,0,0.1"},
       2,
       {"--tcp: expected 6 values, got 3"}},
      {{"ik", "--robot", "ur5", "--pose", "0.3,0.2,0.1"}, 2, {"--pose: expected 6 values, got 3"}},
      {{"ik", "--robot", "ur5", "--pose", "0.3,0.2,0.1,0,-inf,0"},
       2,
       {"--pose: value 5 '-inf' is not finite"}},
      {{"ik", "--robot", "ur5", "--pose", "0.3,0.2,0.1,0,0,0", "--near", "0,0,x,0,0,0"},
       2,
       {"--near: value 3 'x' is not a number"}},
      {{"ik", "--robot", "ur5", "--pose", "0.3,0.2,0.1,0,0,0", "--tcp", "0,0,0,0,0,1mm"},
       2,
       {"--tcp: value 6 '1mm' has unit 'mm', a length; expected an angle"}},
      {{"fk", "--robot", "ur7", "--joints", q},
       2,
       {"--robot: unknown robot 'ur7'", "ur3", "ur5", "ur10e", "ur30"}},
      {{"fk", "--robot", "/nonexistent/dir/robot.urdf", "--joints", q},
       2,
       {"--robot", "/nonexistent/dir/robot.urdf"}},
      {{"fk", "--robot", "ur5", "--base-link", "no_such_link", "--joints", q},
       2,
       {"--robot", "no_such_link"}},
      {{"fk", "--robot", "ur5"}, 2, {"--joints"}},
      {{"fk", "--joints", q}, 2, {"--robot"}},
      {{"ik", "--robot", "ur5"}, 2, {"--pose"}},
      {{"fk", "--robot", "ur5", "--joints", q, "--frobnicate"}, 2, {"--frobnicate"}},
      {{"fk", "--robot", "ur5", "--joints", "0,", "0,0,0,0,0"}, 2, {}},
      {{"bogus"}, 2, {"bogus"}},
      {{}, 2, {}},
  };
  for (const BadInput& c : cases) {
    const RunResult r = run_urcam(c.args);
    std::string cmd;
    for (const auto& a : c.args) cmd += a + " ";
    EXPECT_EQ(r.exit_code, c.exit_code) << cmd << "\n" << describe(r);
    EXPECT_FALSE(r.err.empty()) << cmd;
    EXPECT_EQ(r.out, "") << cmd;
    for (const std::string& part : c.message_parts) {
      EXPECT_NE(r.err.find(part), std::string::npos)
          << cmd << "\nmissing: " << part << "\nstderr: " << r.err;
    }
  }
}

TEST(CliErrors, MalformedUrdfShowsLoaderMessage) {
  const fs::path file = temp_path("broken.urdf");
  {
    std::ofstream out(file);
    out << "<robot name=\"broken\"><link name=\"base\"><joint></robot";
  }
  const RunResult r = run_urcam({"fk", "--robot", file.string(), "--joints", "0,0,0,0,0,0"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("urcam fk: --robot: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(file.filename().string()), std::string::npos) << r.err;
  std::error_code ec;
  fs::remove(file, ec);
}

// A valid 6R chain that is not a UR geometry (all axes parallel): FK works, IK is numeric.
TEST(CliErrors, NonUrGeometryGetsNumericIk) {
  const fs::path file = temp_path("planar6r.urdf");
  {
    std::ofstream out(file);
    out << "<?xml version=\"1.0\"?>\n<robot name=\"planar6r\">\n  <link name=\"base\"/>\n";
    const char* parent = "base";
    const std::array<const char*, 7> links = {"base", "l1", "l2", "l3", "l4", "l5", "tool0"};
    for (int i = 1; i <= 6; ++i) {
      out << "  <link name=\"" << links[static_cast<std::size_t>(i)] << "\"/>\n"
          << "  <joint name=\"j" << i << "\" type=\"revolute\">\n"
          << "    <parent link=\"" << parent << "\"/><child link=\""
          << links[static_cast<std::size_t>(i)] << "\"/>\n"
          << "    <origin xyz=\"0.1 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>\n"
          << "    <limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/>\n  </joint>\n";
      parent = links[static_cast<std::size_t>(i)];
    }
    out << "</robot>\n";
  }
  const RunResult fk = run_urcam({"fk", "--robot", file.string(), "--joints", "0,0,0,0,0,0"});
  ASSERT_EQ(fk.exit_code, 0) << describe(fk);
  EXPECT_EQ(fk.out, "p[0.600000, 0.000000, 0.000000, 0.000000, 0.000000, 0.000000]\n");
  // No closed form: the numeric IK answers. In the chain's plane (x, y, rotation about z) the
  // pose of FK(0.3, -0.2, 0.4, 0.1, -0.5, 0.2) is reached; 10 cm above the plane it is not.
  const RunResult fk2 =
      run_urcam({"fk", "--robot", file.string(), "--joints", "0.3,-0.2,0.4,0.1,-0.5,0.2"});
  ASSERT_EQ(fk2.exit_code, 0) << describe(fk2);
  std::string pose = fk2.out.substr(2, fk2.out.find(']') - 2);  // "p[x, y, ...]" -> "x, y, ..."
  pose.erase(std::remove(pose.begin(), pose.end(), ' '), pose.end());
  const RunResult ik = run_urcam({"ik", "--robot", file.string(), "--pose", pose, "--json"});
  ASSERT_EQ(ik.exit_code, 0) << describe(ik);
  const nlohmann::json j = nlohmann::json::parse(ik.out);
  EXPECT_EQ(j["method"], "numeric");
  ASSERT_FALSE(j["solutions"].empty());
  for (const auto& sol : j["solutions"]) {
    std::string q;
    for (const auto& v : sol["joints"]) {
      if (!q.empty()) q.append(",");
      q.append(v.dump());  // full precision
    }
    const RunResult back = run_urcam({"fk", "--robot", file.string(), "--joints", q});
    EXPECT_EQ(back.out, fk2.out) << q;
  }
  std::string above = pose;
  {
    // z is the third value: 0 for this planar chain.
    std::size_t c1 = above.find(',');
    std::size_t c2 = above.find(',', c1 + 1);
    std::size_t c3 = above.find(',', c2 + 1);
    above.replace(c2 + 1, c3 - c2 - 1, "0.1");
  }
  const RunResult off = run_urcam({"ik", "--robot", file.string(), "--pose", above});
  EXPECT_EQ(off.exit_code, 3) << describe(off);
  EXPECT_NE(off.err.find("numeric IK"), std::string::npos) << off.err;
  std::error_code ec;
  fs::remove(file, ec);
}

// ------------------------------------------------------------------------------- misc commands

TEST(CliMisc, VersionAndHelp) {
  const RunResult v = run_urcam({"--version"});
  EXPECT_EQ(v.exit_code, 0) << describe(v);
  EXPECT_EQ(v.out.rfind("urcam ", 0), 0u) << v.out;
  EXPECT_EQ(v.out, std::string("urcam ") + URCAM_PROJECT_VERSION + "\n");
  for (const char* cmd : {"fk", "ik"}) {
    const RunResult h = run_urcam({cmd, "--help"});
    EXPECT_EQ(h.exit_code, 0) << describe(h);
    EXPECT_NE(h.out.find("--robot"), std::string::npos) << h.out;
    EXPECT_NE(h.out.find("--tcp"), std::string::npos) << h.out;
  }
}

TEST(CliMisc, RobotsListsBuiltinModelsWithDh) {
  const RunResult r = run_urcam({"robots"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = non_empty_lines_of(r.out);
  for (const auto& entry : urcam::test::kFactsTable) {
    const urcam::UrDhParameters& dh = entry.dh;
    std::string row = entry.name;
    row.append(8 - row.size(), ' ');
    for (double v : {dh.d1, dh.a2, dh.a3, dh.d4, dh.d5, dh.d6}) {
      std::string cell = urcam::cli::format_fixed(v, 6);
      cell.append(11 - cell.size(), ' ');
      row += cell;
    }
    row += "yes";
    EXPECT_NE(std::find(lines.begin(), lines.end(), row), lines.end())
        << "missing row: " << row << "\n"
        << r.out;
  }
  const RunResult js = run_urcam({"robots", "--json"});
  ASSERT_EQ(js.exit_code, 0) << describe(js);
  const json j = json::parse(js.out);
  ASSERT_EQ(j.at("robots").size(), std::size(urcam::test::kFactsTable));
  for (const json& m : j["robots"]) {
    if (m.at("name") != "ur5") continue;
    EXPECT_NEAR(m.at("dh").at("d1").get<double>(), 0.089159, 1e-9);
    EXPECT_NEAR(m.at("dh").at("a3").get<double>(), -0.39225, 1e-9);
    EXPECT_NEAR(m.at("position_upper")[2].get<double>(), kPi, 1e-9);  // elbow +-pi
    EXPECT_NEAR(m.at("position_upper")[0].get<double>(), 2 * kPi, 1e-9);
  }
}

}  // namespace
