// `urcam retime` run as a child process (URCAM_CLI_EXE): the timed CSV it writes, its summary, and
// the messages / exit codes of bad inputs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "urcam/core/trajectory_csv.hpp"

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

fs::path temp_path(const std::string& stem) {
  static std::atomic<int> counter{0};
  std::string name = "urcam_retime_cli_test_";
  name.append(std::to_string(::getpid())).append("_").append(std::to_string(counter++));
  name.append("_").append(stem);
  return fs::temp_directory_path() / name;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs urcam with this checkout's robot descriptions.
RunResult run_urcam(const std::vector<std::string>& args) {
  const fs::path err_file = temp_path("stderr.txt");
  std::string cmd = "URCAM_DATA_DIR=";
  cmd.append(quote(URCAM_ROBOTS_DATA_DIR)).append(" ").append(quote(URCAM_CLI_EXE));
  for (const std::string& a : args) cmd.append(" ").append(quote(a));
  cmd.append(" 2>").append(quote(err_file.string()));
  RunResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.err = read_all(err_file);
  fs::remove(err_file);
  return r;
}

/// A 4-waypoint movej path (joints only) written to a temporary CSV.
fs::path write_path(const std::string& text) {
  const fs::path p = temp_path("in.csv");
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

const char* kPath =
    "move,x,y,z,rx,ry,rz,q1,q2,q3,q4,q5,q6\n"
    "1,,,,,,,0,-1.5708,1.5708,-1.5708,-1.5708,0\n"
    "1,,,,,,,0.5,-1.6,1.6,-1.5,-1.5,0.2\n"
    "1,,,,,,,0.9,-1.7,1.4,-1.4,-1.6,0.4\n"
    "1,,,,,,,1.2,-1.5708,1.5708,-1.5708,-1.5708,0.5\n";

TEST(RetimeCli, WritesTimes) {
  const fs::path in = write_path(kPath);
  const fs::path out = temp_path("out.csv");
  const RunResult r = run_urcam(
      {"retime", in.string(), "-o", out.string(), "--vmax", "1", "--amax", "2", "--grid", "1000"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" of the limits at 1 kHz"), std::string::npos) << r.out;
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  ASSERT_EQ(t.waypoints.size(), 4U);
  EXPECT_EQ(*t.waypoints[0].t, 0.0);
  for (std::size_t k = 1; k < 4; ++k) EXPECT_GT(*t.waypoints[k].t, *t.waypoints[k - 1].t);
  // Joint 1 moves 1.2 rad at <= 1 rad/s, <= 2 rad/s^2: at least 1.2 + 0.5 s.
  EXPECT_GE(*t.waypoints[3].t, 1.7);
  EXPECT_EQ(*t.waypoints[2].q,
            (urcam::JointVector() << 0.9, -1.7, 1.4, -1.4, -1.6, 0.4).finished());
  fs::remove(in);
  fs::remove(out);
}

TEST(RetimeCli, DefaultsToRobotLimitsAndResamples) {
  const fs::path in = write_path(kPath);
  const fs::path out = temp_path("out.csv");
  const RunResult r = run_urcam(
      {"retime", in.string(), "-o", out.string(), "--robot", "ur5", "--resample", "0.008"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  ASSERT_GT(t.waypoints.size(), 10U);
  EXPECT_EQ(t.waypoints[0].move, urcam::MoveType::kServoJ);
  EXPECT_NEAR(*t.waypoints[1].t - *t.waypoints[0].t, 0.008, 1e-12);
  fs::remove(in);
  fs::remove(out);
}

TEST(RetimeCli, JerkLimitThroughIpopt) {
  const fs::path in = write_path(kPath);
  const fs::path out = temp_path("out.csv");
  const RunResult r = run_urcam({"retime", in.string(), "-o", out.string(), "--vmax", "1", "--amax",
                                 "2", "--jmax", "20", "--grid", "300"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(", jerk "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Ipopt"), std::string::npos) << r.out;
  const urcam::Trajectory t = urcam::read_trajectory_csv(out);
  ASSERT_EQ(t.waypoints.size(), 4U);
  // Slower than the 1.7 s bound of the jerk-free case.
  EXPECT_GE(*t.waypoints[3].t, 1.7);
  fs::remove(in);
  fs::remove(out);
}

TEST(RetimeCli, ReportsWhereTheProcessSpeedIsNotHeld) {
  // 50 mm/s with the UR5's limits: the TCP cannot start or stop at that speed, so at least the
  // start ramp (from waypoint 1) and the end ramp (to waypoint 4) are reported.
  const fs::path in = write_path(kPath);
  const fs::path out = temp_path("out.csv");
  const RunResult r = run_urcam({"retime", in.string(), "-o", out.string(), "--robot", "ur5",
                                 "--speed", "50mm", "--grid", "400"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("process speed not held: waypoints 1-"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-4 (t "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" mm/s of 50.000 mm/s"), std::string::npos) << r.out;
  fs::remove(in);
  fs::remove(out);
}

TEST(RetimeCli, BadInputs) {
  const fs::path in = write_path(kPath);
  const fs::path out = temp_path("out.csv");
  RunResult r = run_urcam({"retime", in.string(), "-o", out.string(), "--vmax", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "urcam retime: --vmax: value 1 is 0.000000, expected > 0\n");
  r = run_urcam({"retime", in.string(), "-o", out.string(), "--amax", "1,2,3"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "urcam retime: --amax: expected 6 values, got 3\n");
  r = run_urcam({"retime", in.string(), "-o", out.string(), "--grid", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "urcam retime: --grid: expected an integer in [1, 10000000], got '0'\n");
  r = run_urcam({"retime", in.string(), "-o", out.string(), "--speed", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "urcam retime: --speed: expected a TCP speed > 0 m/s, got 0\n");
  const fs::path no_joints = write_path(
      "move,x,y,z,rx,ry,rz,q1,q2,q3,q4,q5,q6\n"
      "1,,,,,,,0,-1.5708,1.5708,-1.5708,-1.5708,0\n"
      "0,0.1,0.2,0.3,0,0,0,,,,,,\n");
  r = run_urcam({"retime", no_joints.string(), "-o", out.string(), "--vmax", "1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("waypoint 2 has no joints (columns 7-12)"), std::string::npos) << r.err;
  const fs::path same = write_path(
      "move,x,y,z,rx,ry,rz,q1,q2,q3,q4,q5,q6\n"
      "1,,,,,,,0,0,0,0,0,0\n"
      "1,,,,,,,0,0,0,0,0,0\n");
  r = run_urcam({"retime", same.string(), "-o", out.string(), "--vmax", "1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("in.csv: waypoints 1 and 2 are the same point (joints differ by at most "
                       "1e-12 rad); a path with repeated points cannot be retimed"),
            std::string::npos)
      << r.err;
  r = run_urcam({"retime", in.string(), "-o", out.string(), "--jmax", "-3"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "urcam retime: --jmax: value 1 is -3.000000, expected > 0\n");
  EXPECT_FALSE(fs::exists(out));
  fs::remove(in);
  fs::remove(no_joints);
  fs::remove(same);
}

}  // namespace
