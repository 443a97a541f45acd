// `urcam surface` as a child process: a box STL written here, Table 2 output read back with the
// library's CSV reader, the summary, determinism and bad inputs (exit 2 with file/pick named).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory_csv.hpp"

namespace urcam::test {
namespace {

namespace fs = std::filesystem;

void put(std::string& s, const void* p, std::size_t n) { s.append(static_cast<const char*>(p), n); }

/// Binary STL of the box [0, 100]³ (mm) with each side split in 4 × 4 squares.
std::string box_stl() {
  std::vector<std::array<float, 9>> tris;
  const int n = 4;
  const float a = 100.0F;
  auto side = [&](auto point) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const auto p00 = point(i, j), p10 = point(i + 1, j), p11 = point(i + 1, j + 1),
                   p01 = point(i, j + 1);
        tris.push_back({p00[0], p00[1], p00[2], p10[0], p10[1], p10[2], p11[0], p11[1], p11[2]});
        tris.push_back({p00[0], p00[1], p00[2], p11[0], p11[1], p11[2], p01[0], p01[1], p01[2]});
      }
    }
  };
  auto f = [&](int i) { return a * static_cast<float>(i) / n; };
  side([&](int i, int j) { return std::array<float, 3>{f(i), f(j), a}; });
  side([&](int i, int j) { return std::array<float, 3>{f(j), f(i), 0.0F}; });
  side([&](int i, int j) { return std::array<float, 3>{a, f(i), f(j)}; });
  side([&](int i, int j) { return std::array<float, 3>{0.0F, f(j), f(i)}; });
  side([&](int i, int j) { return std::array<float, 3>{f(j), 0.0F, f(i)}; });
  side([&](int i, int j) { return std::array<float, 3>{f(i), a, f(j)}; });
  std::string s(80, ' ');
  const auto count = static_cast<std::uint32_t>(tris.size());
  put(s, &count, 4);
  for (const auto& t : tris) {
    const float normal[3] = {0, 0, 0};
    put(s, normal, 12);
    put(s, t.data(), 36);
    s.append(2, '\0');
  }
  return s;
}

TEST(SurfaceCli, BoxEdgePathWritesTable2) {
  TempDir dir("surface_cli");
  const fs::path part = dir.path() / "box.stl";
  write_text(part, box_stl());
  const fs::path out = dir.path() / "path.csv";
  const auto r = run_urcam({"surface", part.string(), "--pick", "31mm,17mm,100mm", "--pick",
                            "100mm,83mm,42mm", "-o", out.string(), "--step", "5mm", "--part-pose",
                            "0.4,0.1,0.2,0,0,1.5707963267948966"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const double truth = std::hypot(200.0 - 42.0 - 31.0, 83.0 - 17.0);
  EXPECT_NE(r.out.find("length: " + std::to_string(truth).substr(0, 6)), std::string::npos)
      << r.out << " truth " << truth;
  EXPECT_NE(r.out.find("0 boundary edges, 0 non-manifold edges, 1 component"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("largest normal change: 90.000 deg"), std::string::npos) << r.out;
  const Trajectory t = read_trajectory_csv(out);
  ASSERT_GE(t.waypoints.size(), static_cast<std::size_t>(std::ceil(truth / 5.0)) + 1);
  // First waypoint: the pick rotated by 90° about z and moved; tool Z down (into the top face).
  const Isometry3 X0 = t.waypoints.front().X_BT();
  EXPECT_LE((X0.translation() - Vector3(0.4 - 0.017, 0.1 + 0.031, 0.3)).norm(), 1e-6);
  EXPECT_LE((X0.linear().col(2) - Vector3(0, 0, -1)).norm(), 1e-9);
  // Last: on the side x = 100 mm, which becomes y = 0.1 + 0.1; tool Z along −y in B.
  const Isometry3 X1 = t.waypoints.back().X_BT();
  EXPECT_LE((X1.linear().col(2) - Vector3(0, -1, 0)).norm(), 1e-9);
  // Byte-identical on a second run.
  const fs::path out2 = dir.path() / "path2.csv";
  const auto r2 = run_urcam({"surface", part.string(), "--pick", "31mm,17mm,100mm", "--pick",
                             "100mm,83mm,42mm", "-o", out2.string(), "--step", "5mm", "--part-pose",
                             "0.4,0.1,0.2,0,0,1.5707963267948966"});
  ASSERT_EQ(r2.exit_code, 0) << describe(r2);
  EXPECT_EQ(read_text(out), read_text(out2));
}

TEST(SurfaceCli, PicksFileNodesAndMethods) {
  TempDir dir("surface_cli");
  const fs::path part = dir.path() / "box.stl";
  write_text(part, box_stl());
  const fs::path picks = dir.path() / "picks.csv";
  write_text(picks, "x,y,z\n# top face\n10mm,47mm,100mm\n90mm,47mm,100mm\n90mm,88mm,100mm\n");
  for (const char* method : {"geodesic", "plane", "paper"}) {
    const fs::path out = dir.path() / (std::string(method) + ".csv");
    const auto r =
        run_urcam({"surface", part.string(), "--picks", picks.string(), "-o", out.string(),
                   "--method", method, "--lead-angle", "10deg", "--standoff", "2mm"});
    ASSERT_EQ(r.exit_code, 0) << method << describe(r);
    if (std::strcmp(method, "paper") != 0) {  // the paper's path only visits nodes
      EXPECT_NE(r.out.find("length: 121.000 mm"), std::string::npos) << method << r.out;
    }
    const Trajectory t = read_trajectory_csv(out);
    // Standoff 2 mm above the top face; lead 10° tilts Z off the normal by 10°.
    EXPECT_NEAR(t.waypoints[0].X_BT().translation().z(), 0.102, 1e-9);
    EXPECT_NEAR(std::acos(-t.waypoints[0].X_BT().linear()(2, 2)), 10.0 * M_PI / 180.0, 1e-9);
  }
  const auto r = run_urcam({"surface", part.string(), "--pick-node", "0", "--pick-node", "5", "-o",
                            (dir.path() / "n.csv").string()});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
}

/// Binary STL (mm) of an L bracket: profile (0,0) (60,0) (60,10) (10,10) (10,60) (0,60) in x–z,
/// 100 mm along y in 5 slices; the inner corner is the line x = z = 10 mm.
std::string l_bracket_stl() {
  const std::array<std::array<float, 2>, 6> prof = {
      {{0, 0}, {60, 0}, {60, 10}, {10, 10}, {10, 60}, {0, 60}}};
  const int n = 5;
  std::vector<std::array<float, 9>> tris;
  auto p = [&](int i, int j) {
    return std::array<float, 3>{prof[i % 6][0], 100.0F * static_cast<float>(j) / n, prof[i % 6][1]};
  };
  auto tri = [&](std::array<float, 3> a, std::array<float, 3> b, std::array<float, 3> c) {
    tris.push_back({a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]});
  };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < 6; ++i) {
      tri(p(i, j), p(i + 1, j), p(i + 1, j + 1));
      tri(p(i, j), p(i + 1, j + 1), p(i, j + 1));
    }
  }
  for (int j : {0, n}) {
    tri(p(0, j), p(1, j), p(2, j));
    tri(p(0, j), p(2, j), p(3, j));
    tri(p(0, j), p(3, j), p(4, j));
    tri(p(0, j), p(4, j), p(5, j));
  }
  std::string s(80, ' ');
  const auto count = static_cast<std::uint32_t>(tris.size());
  put(s, &count, 4);
  for (const auto& t : tris) {
    const float normal[3] = {0, 0, 0};
    put(s, normal, 12);
    put(s, t.data(), 36);
    s.append(2, '\0');
  }
  return s;
}

TEST(SurfaceCli, SeamFollowsTheLBracketCorner) {
  TempDir dir("surface_cli");
  const fs::path part = dir.path() / "l.stl";
  write_text(part, l_bracket_stl());
  const fs::path out = dir.path() / "seam.csv";
  const std::vector<std::string> args = {
      "surface", part.string(),    "--method", "seam",       "--pick", "10.5mm,20mm,10mm",
      "--pick",  "10mm,90mm,11mm", "-o",       out.string(), "--step", "5mm"};
  auto r = run_urcam(args);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("method: seam"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("seam: 5 seam edges (0 contact edges between components), picks moved "
                       "onto the seam by up to 1.000 mm"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("length: 70.000 mm"), std::string::npos) << r.out;
  const Trajectory t = read_trajectory_csv(out);
  ASSERT_EQ(t.waypoints.size(), 15U);  // 70 mm in 14 pieces of 5 mm
  const Vector3 z_truth = -Vector3(1, 0, 1).normalized();
  for (std::size_t i = 0; i < t.waypoints.size(); ++i) {
    const Isometry3 X = t.waypoints[i].X_BT();
    EXPECT_NEAR(X.translation().x(), 0.010, 1e-8) << i;  // on the corner (float32 file)
    EXPECT_NEAR(X.translation().z(), 0.010, 1e-8) << i;
    EXPECT_NEAR(X.translation().y(), 0.020 + 0.005 * static_cast<double>(i), 1e-8) << i;
    EXPECT_LE((X.linear().col(2) - z_truth).norm(), 1e-9) << i;  // 45° to both plates
    EXPECT_LE((X.linear().col(0) - Vector3::UnitY()).norm(), 1e-9) << i;
  }
  const fs::path out2 = dir.path() / "seam2.csv";
  std::vector<std::string> args2 = args;
  args2[9] = out2.string();
  r = run_urcam(args2);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(read_text(out), read_text(out2));
  // A pick on the outer face, far from the corner: exit 2 naming it; nothing written.
  const fs::path bad = dir.path() / "bad.csv";
  r = run_urcam({"surface", part.string(), "--method", "seam", "--pick", "10mm,20mm,10mm", "--pick",
                 "0,50mm,30mm", "-o", bad.string()});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("pick 2 (0.000, 50.000, 30.000 mm) is 22.361 mm from the nearest "
                       "concave feature edge (seam tolerance 2.000 mm)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(bad));
  r = run_urcam({"surface", part.string(), "--method", "seam", "--pick", "10mm,20mm,12.5mm",
                 "--pick", "10mm,50mm,10mm", "--seam-tolerance", "3mm", "-o", bad.string()});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("length: 30.000 mm"), std::string::npos) << r.out;
}

TEST(SurfaceCli, SeamRoundTheFilletWeldTubeFoot) {
  // examples/fillet_weld/plate_tube.stl, found from the test data folder (tests/data).
  const fs::path part = fs::path(URCAM_TEST_DATA_DIR).parent_path().parent_path() / "examples" /
                        "fillet_weld" / "plate_tube.stl";
  if (!fs::exists(part)) GTEST_SKIP() << "example part not found: " << part;
  TempDir dir("surface_cli");
  const fs::path out = dir.path() / "weld.csv";
  const auto r = run_urcam({"surface", part.string(), "--method", "seam", "--pick", "25mm,0,1mm",
                            "--pick", "0,25mm,1mm", "--pick", "-25mm,0,1mm", "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("seam: 96 seam edges (96 contact edges between components)"),
            std::string::npos)
      << r.out;
  // Half the 96-gon of radius 25 mm: 48 · 50 sin(π/96) mm.
  const double half = 48.0 * 50.0 * std::sin(M_PI / 96.0);
  const auto at = r.out.find("length: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_NEAR(std::stod(r.out.substr(at + 8)), half, 5e-4) << r.out;  // printed to 0.001 mm
  const Trajectory t = read_trajectory_csv(out);
  ASSERT_GE(t.waypoints.size(), 40U);
  for (std::size_t i = 0; i < t.waypoints.size(); ++i) {
    const Isometry3 X = t.waypoints[i].X_BT();
    const Vector3 p = X.translation();
    EXPECT_NEAR(std::hypot(p.x(), p.y()), 0.025, 1.4e-5) << i;  // on the ring's chords
    EXPECT_NEAR(p.z(), 0.0, 1e-9) << i;
    const Vector3 z = X.linear().col(2);
    EXPECT_NEAR(std::asin(-z.z()), M_PI / 4, 1e-9) << i;  // 45° to the plate
    const Vector3 radial = Vector3(p.x(), p.y(), 0).normalized();
    EXPECT_NEAR(std::acos(-z.dot(radial)), M_PI / 4, 0.5 * M_PI / 180) << i;  // and to the wall
  }
}

TEST(SurfaceCli, BadInputsExitTwoNamingThePlace) {
  TempDir dir("surface_cli");
  const fs::path part = dir.path() / "box.stl";
  write_text(part, box_stl());
  const std::string out = (dir.path() / "o.csv").string();
  auto r = run_urcam({"surface", part.string(), "--pick", "50mm,50mm,100mm", "--pick",
                      "1.05,0.05,0.05", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("pick 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("950.000 mm from the part"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_urcam({"surface", (dir.path() / "missing.stl").string(), "--pick", "0,0,0", "--pick",
                 "0,0,0", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("missing.stl"), std::string::npos) << r.err;
  const fs::path empty = dir.path() / "empty.stl";
  write_text(empty, "");
  r = run_urcam({"surface", empty.string(), "--pick", "0,0,0", "--pick", "0,0,0", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("empty.stl"), std::string::npos) << r.err;
  r = run_urcam({"surface", part.string(), "--pick", "0,0,0", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("at least 2 picks"), std::string::npos) << r.err;
  r = run_urcam({"surface", part.string(), "--pick", "0,0,0", "--pick", "0,0,0", "-o", out,
                 "--method", "spline"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("--method"), std::string::npos) << r.err;
  const fs::path bad = dir.path() / "bad.csv";
  write_text(bad, "0,0,0\n1,2\n");
  r = run_urcam({"surface", part.string(), "--picks", bad.string(), "-o", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("bad.csv:2"), std::string::npos) << r.err;
  r = run_urcam({"surface", part.string(), "--pick-node", "0", "--pick-node", "99999", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("--pick-node 2"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace urcam::test
