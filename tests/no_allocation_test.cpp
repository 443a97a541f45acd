// The kinematics hot calls must not allocate: this executable replaces the global operator new
// with a counting one and runs each call many times.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "test_support.hpp"
#include "urcam/core/numeric_ik.hpp"
#include "urcam/core/ur_kinematics.hpp"
#include "urcam/robots/robot_loader.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace urcam {
namespace {

TEST(NoAllocation, KinematicsHotCalls) {
  const RobotModel robot = robots::load_robot("ur5");
  std::mt19937_64 rng(4);
  std::vector<JointVector> qs;
  std::vector<Isometry3> poses;
  for (int k = 0; k < 1000; ++k) {
    qs.push_back(test::random_joints(rng));
    poses.push_back(robot.forward(qs.back()));
  }
  ChainWorkspace ws;
  Matrix6 J;
  JointPositionLimits limits = robot.limits().position;
  double sink = 0.0;
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) {
    sink += robot.forward(qs[k]).translation().x();
    robot.chain().jacobian(qs[k], ws, J);
    sink += J(0, 0);
    const IkSolutions a = ur_ik(robot.ur_geometry().dh, poses[k]);
    const IkSolutions b = robot.inverse(poses[k]);
    sink += a.count + b.count;
    if (b.count > 0) {
      const auto n = nearest_in_limits(b.q[0], qs[k], limits);
      sink += n ? (*n)[0] : 0.0;
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
  // The counter itself works: an allocation is seen.
  const long control = g_allocations.load();
  std::vector<JointVector> grown;
  (void)expand_into_limits(qs[0], limits, grown);
  EXPECT_GT(g_allocations.load() - control, 0);
}

TEST(NoAllocation, NumericIk) {
  // A UR5 whose joint-4 frame is shifted 30 mm and tilted 0.1 rad: not a UR geometry, so
  // RobotModel::inverse runs the numeric IK (numeric_ik_all with the fitted-geometry seeds).
  KinematicChain ur5_chain = test::chain_from_dh(test::kUr5);
  std::array<Isometry3, kNumJoints> X_PJ;
  std::array<Vector3, kNumJoints> axes;
  for (int i = 0; i < kNumJoints; ++i) {
    X_PJ[static_cast<std::size_t>(i)] = ur5_chain.joint_origin(i);
    axes[static_cast<std::size_t>(i)] = Vector3::UnitZ();
  }
  X_PJ[3].translate(Vector3(0.03, 0, 0));
  X_PJ[3].rotate(Eigen::AngleAxisd(0.1, Vector3::UnitX()));
  RobotDescription d;
  d.name = "ur5-tilted";
  d.chain = KinematicChain(X_PJ, axes, ur5_chain.tip_offset());
  const RobotModel tilted(std::move(d));
  ASSERT_FALSE(tilted.has_analytic_ik());
  std::mt19937_64 rng(5);
  std::vector<Isometry3> poses;
  std::vector<JointVector> seeds;
  for (int k = 0; k < 50; ++k) {
    poses.push_back(tilted.forward(test::random_joints(rng)));
    seeds.push_back(test::random_joints(rng));
  }
  Isometry3 far = Isometry3::Identity();
  far.translation() = Vector3(0.965, 0.0, 0.09);  // out of reach, inside the link-length bound
  poses.push_back(far);
  seeds.push_back(seeds.back());
  NumericIkWorkspace ws;
  const JointPositionLimits& limits = tilted.limits().position;
  long solved = 0;
  const long before = g_allocations.load();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const IkSolutions a = tilted.inverse(poses[k]);
    const NumericIkResult b = numeric_ik(tilted.chain(), limits, poses[k], seeds[k], ws);
    const NumericIkSolutions c = numeric_ik_all(tilted.chain(), limits, poses[k], ws);
    solved += a.count + (b.ok() ? 1 : 0) + c.count;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(solved, 50 * 6);  // the calls did real work
}

}  // namespace
}  // namespace urcam
