#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "urcam/robots/robot_loader.hpp"

namespace urcam {
namespace {

namespace fs = std::filesystem;

// A minimal 6R chain base -> tool0 in URDF, with the joint list as a parameter so each test can
// break one thing.
std::string chain_urdf(const std::string& joints, const std::string& extra_links = "") {
  std::string links = "<link name='base'/><link name='tool0'/>";
  for (int i = 1; i <= 6; ++i) links += "<link name='l" + std::to_string(i) + "'/>";
  return "<?xml version='1.0'?><robot name='test'>" + links + extra_links + joints + "</robot>";
}

std::string revolute(int i, const std::string& parent, const std::string& child,
                     const std::string& type = "revolute") {
  return "<joint name='j" + std::to_string(i) + "' type='" + type + "'><parent link='" + parent +
         "'/><child link='" + child +
         "'/><origin xyz='0 0 0.1' rpy='0 0 0'/><axis xyz='0 0 1'/>"
         "<limit lower='-3' upper='3' velocity='1' effort='0'/></joint>";
}

std::string six_joints(const std::string& type3 = "revolute") {
  std::string j = revolute(1, "base", "l1") + revolute(2, "l1", "l2") +
                  revolute(3, "l2", "l3", type3) + revolute(4, "l3", "l4") +
                  revolute(5, "l4", "l5") + revolute(6, "l5", "l6");
  j += "<joint name='tip' type='fixed'><parent link='l6'/><child link='tool0'/></joint>";
  return j;
}

// Loads `xml` and returns the error message; fails the test if it loads.
std::string load_error(const std::string& xml, const robots::LoadOptions& options = {}) {
  try {
    (void)robots::load_robot_from_urdf_string(xml, "bad.urdf", fs::temp_directory_path(), options);
  } catch (const robots::RobotLoadError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected RobotLoadError";
  return "";
}

TEST(RobotLoader, AcceptsAWellFormedChain) {
  const RobotModel robot =
      robots::load_robot_from_urdf_string(chain_urdf(six_joints()), "ok.urdf", ".");
  EXPECT_EQ(robot.name(), "test");
  EXPECT_NEAR(robot.forward(JointVector::Zero()).translation().z(), 0.6, 1e-15);
  EXPECT_NEAR(robot.limits().position.upper[2], 3.0, 0.0);
  // Six parallel joints are not a UR geometry: no closed form, so IK is numeric. The chain is
  // planar (every axis along Base z): a pose in its plane is reached, one above it is not.
  EXPECT_FALSE(robot.ur_geometry().exact);
  EXPECT_FALSE(robot.has_analytic_ik());
  const JointVector q = (JointVector() << 0.3, -0.2, 0.4, 0.1, -0.5, 0.2).finished();
  const Isometry3 X = robot.forward(q);
  const IkSolutions in_plane = robot.inverse(X);
  ASSERT_TRUE(in_plane.ok()) << in_plane.reason;
  for (int i = 0; i < in_plane.count; ++i) {
    const Isometry3 Y = robot.forward(in_plane.q[static_cast<std::size_t>(i)]);
    EXPECT_LT((Y.translation() - X.translation()).norm(), 1e-9);
    EXPECT_LT((Y.linear() - X.linear()).norm(), 1e-9);
  }
  Isometry3 above = X;
  above.translation().z() += 0.1;
  EXPECT_FALSE(robot.inverse(above).ok());
}

TEST(RobotLoader, MalformedXml) {
  const std::string msg = load_error("<robot name='x'><link name='a'></robot");
  EXPECT_NE(msg.find("bad.urdf"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a valid URDF"), std::string::npos) << msg;
}

TEST(RobotLoader, EmptyFile) {
  EXPECT_NE(load_error("  \n").find("empty file"), std::string::npos);
}

TEST(RobotLoader, MissingJointGivesTheCount) {
  std::string j = six_joints();
  // Replace joint 6 by a fixed joint: 5 revolute joints remain.
  j.replace(j.find("name='j6' type='revolute'"), 25, "name='j6' type='fixed'   ");
  const std::string msg = load_error(chain_urdf(j));
  EXPECT_NE(msg.find("expected 6 revolute joints between 'base' and 'tool0', got 5"),
            std::string::npos)
      << msg;
}

TEST(RobotLoader, PrismaticJointIsNamed) {
  const std::string msg = load_error(chain_urdf(six_joints("prismatic")));
  EXPECT_NE(msg.find("joint 'j3' is prismatic, expected revolute"), std::string::npos) << msg;
}

TEST(RobotLoader, LoopIsRejected) {
  // l3 gets a second parent: a closed loop in a tree format.
  const std::string loop =
      "<joint name='extra' type='fixed'><parent link='l5'/><child link='l3'/></joint>";
  const std::string msg = load_error(chain_urdf(six_joints() + loop));
  EXPECT_NE(msg.find("bad.urdf: link 'l3' is the child of 2 joints ('extra', 'j3')"),
            std::string::npos)
      << msg;
}

TEST(RobotLoader, MissingBaseOrTipLink) {
  robots::LoadOptions options;
  options.tip_link = "flange";
  EXPECT_NE(load_error(chain_urdf(six_joints()), options).find("no link named 'flange'"),
            std::string::npos);
}

TEST(RobotLoader, MissingCollisionMeshNamesTheLinkAndPath) {
  const std::string link =
      "<link name='extra'><collision><geometry><mesh filename='package://nowhere/meshes/x.stl'/>"
      "</geometry></collision></link>"
      "<joint name='extra_joint' type='fixed'><parent link='l2'/><child link='extra'/></joint>";
  const std::string msg = load_error(chain_urdf(six_joints(), link));
  EXPECT_NE(msg.find("link 'extra': collision mesh 'package://nowhere/meshes/x.stl' not found"),
            std::string::npos)
      << msg;
  // Tolerated when asked.
  robots::LoadOptions options;
  options.require_collision_meshes = false;
  const RobotModel robot =
      robots::load_robot_from_urdf_string(chain_urdf(six_joints(), link), "ok.urdf", ".", options);
  ASSERT_EQ(robot.collision().size(), 1u);
  EXPECT_EQ(robot.collision()[0].frame, 1);  // rides on l2, moved by joint 2
}

TEST(RobotLoader, UnknownNameListsTheBuiltins) {
  try {
    (void)robots::load_robot("ur7");
    FAIL() << "expected RobotLoadError";
  } catch (const robots::RobotLoadError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("ur7"), std::string::npos);
    EXPECT_NE(msg.find("ur5e"), std::string::npos);
  }
}

TEST(RobotLoader, UnreadableFile) {
  const fs::path dir = fs::temp_directory_path() / "urcam_loader_test";
  fs::create_directories(dir);
  EXPECT_THROW((void)robots::load_robot((dir / "missing.urdf").string()), robots::RobotLoadError);
  const fs::path garbage = dir / "garbage.urdf";
  std::ofstream(garbage) << "\x01\x02 not xml";
  try {
    (void)robots::load_robot(garbage.string());
    FAIL() << "expected RobotLoadError";
  } catch (const robots::RobotLoadError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage.string()), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace urcam
