// Tests of urcam::solvers: both back-ends against problems with known optima, the error and
// failure paths, and a finite-difference check of the test problems' own derivatives.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "urcam/solvers/derivative_check.hpp"
#include "urcam/solvers/nonlinear_program.hpp"
#include "urcam/solvers/solve.hpp"

namespace urcam::solvers {
namespace {

using Eigen::VectorXd;

}  // namespace

// Readable statuses in gtest failure messages (found by ADL).
void PrintTo(SolveStatus status, std::ostream* os) { *os << to_string(status); }

namespace {

// Records every x a callback sees and checks the new_x contract: new_x == false only when x is
// identical to the x of the previous callback.
class AuditedProgram : public NonlinearProgram {
 public:
  int new_x_violations() const { return new_x_violations_; }

 protected:
  void audit(ConstVectorRef x, bool new_x) {
    if (!new_x && (last_x_.size() != x.size() || last_x_ != x)) ++new_x_violations_;
    last_x_ = x;  // test code: allocation on first call only
  }

 private:
  VectorXd last_x_;
  int new_x_violations_ = 0;
};

// Hock-Schittkowski problem 71, Ipopt's example problem:
//   min x0 x3 (x0 + x1 + x2) + x2
//   s.t. x0 x1 x2 x3 >= 25, x0^2 + x1^2 + x2^2 + x3^2 = 40, 1 <= x <= 5, start (1, 5, 5, 1).
class Hs071 : public AuditedProgram {
 public:
  explicit Hs071(bool provide_hessian = true) : provide_hessian_(provide_hessian) {}

  int num_variables() const override { return 4; }
  int num_constraints() const override { return 2; }
  Bounds variable_bounds() const override {
    return {VectorXd::Constant(4, 1.0), VectorXd::Constant(4, 5.0)};
  }
  Bounds constraint_bounds() const override {
    return {VectorXd{{25.0, 40.0}}, VectorXd{{kInfinity, 40.0}}};
  }
  VectorXd starting_point() const override { return VectorXd{{1.0, 5.0, 5.0, 1.0}}; }
  SparsityPattern jacobian_sparsity() const override {
    SparsityPattern p;
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 4; ++j) p.add(i, j);
    }
    return p;
  }
  bool has_hessian() const override { return provide_hessian_; }
  SparsityPattern hessian_sparsity() const override {
    SparsityPattern p;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j <= i; ++j) p.add(i, j);
    }
    return p;
  }

  bool objective(ConstVectorRef x, bool new_x, double& f) override {
    audit(x, new_x);
    f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    return true;
  }
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef grad) override {
    audit(x, new_x);
    grad[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
    grad[1] = x[0] * x[3];
    grad[2] = x[0] * x[3] + 1.0;
    grad[3] = x[0] * (x[0] + x[1] + x[2]);
    return true;
  }
  bool constraints(ConstVectorRef x, bool new_x, VectorRef g) override {
    audit(x, new_x);
    g[0] = x[0] * x[1] * x[2] * x[3];
    g[1] = x.squaredNorm();
    return true;
  }
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef v) override {
    audit(x, new_x);
    v[0] = x[1] * x[2] * x[3];
    v[1] = x[0] * x[2] * x[3];
    v[2] = x[0] * x[1] * x[3];
    v[3] = x[0] * x[1] * x[2];
    for (int j = 0; j < 4; ++j) v[4 + j] = 2.0 * x[j];
    return true;
  }
  bool hessian_values(ConstVectorRef x, bool new_x, double s, ConstVectorRef l, bool /*new_l*/,
                      VectorRef v) override {
    audit(x, new_x);
    // Order: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3).
    v[0] = s * 2.0 * x[3] + l[1] * 2.0;
    v[1] = s * x[3] + l[0] * x[2] * x[3];
    v[2] = l[1] * 2.0;
    v[3] = s * x[3] + l[0] * x[1] * x[3];
    v[4] = l[0] * x[0] * x[3];
    v[5] = l[1] * 2.0;
    v[6] = s * (2.0 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2];
    v[7] = s * x[0] + l[0] * x[0] * x[2];
    v[8] = s * x[0] + l[0] * x[0] * x[1];
    v[9] = l[1] * 2.0;
    return true;
  }

 private:
  bool provide_hessian_;
};

const VectorXd kHs071Solution{{1.0, 4.74299963, 3.82114998, 1.37940829}};
constexpr double kHs071Objective = 17.0140173;

// Rosenbrock (1 - x)^2 + 100 (y - x^2)^2 from (-1.2, 1), optionally with bounds.
class Rosenbrock : public AuditedProgram {
 public:
  Rosenbrock() = default;
  Rosenbrock(VectorXd lower, VectorXd upper) : lower_(std::move(lower)), upper_(std::move(upper)) {}

  int num_variables() const override { return 2; }
  int num_constraints() const override { return 0; }
  Bounds variable_bounds() const override {
    if (lower_.size() == 0) return NonlinearProgram::variable_bounds();
    return {lower_, upper_};
  }
  VectorXd starting_point() const override { return VectorXd{{-1.2, 1.0}}; }
  bool has_hessian() const override { return true; }
  SparsityPattern hessian_sparsity() const override { return {{0, 1, 1}, {0, 0, 1}}; }

  bool objective(ConstVectorRef x, bool new_x, double& f) override {
    audit(x, new_x);
    f = (1.0 - x[0]) * (1.0 - x[0]) + 100.0 * std::pow(x[1] - x[0] * x[0], 2);
    return true;
  }
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef grad) override {
    audit(x, new_x);
    grad[0] = -2.0 * (1.0 - x[0]) - 400.0 * x[0] * (x[1] - x[0] * x[0]);
    grad[1] = 200.0 * (x[1] - x[0] * x[0]);
    return true;
  }
  bool constraints(ConstVectorRef, bool, VectorRef) override { return true; }
  bool jacobian_values(ConstVectorRef, bool, VectorRef) override { return true; }
  bool hessian_values(ConstVectorRef x, bool new_x, double s, ConstVectorRef, bool,
                      VectorRef v) override {
    audit(x, new_x);
    v[0] = s * (2.0 - 400.0 * (x[1] - x[0] * x[0]) + 800.0 * x[0] * x[0]);
    v[1] = s * (-400.0 * x[0]);
    v[2] = s * 200.0;
    return true;
  }

 private:
  VectorXd lower_, upper_;
};

// min |x - c|^2 subject to lower <= a.x <= upper (one row, possibly an equality).
// Closed form: x = c + (t - a.c) a / |a|^2 with t = clamp(a.c, lower, upper).
class SlabProjection : public AuditedProgram {
 public:
  SlabProjection(VectorXd a, VectorXd c, double lower, double upper)
      : a_(std::move(a)), c_(std::move(c)), lower_(lower), upper_(upper) {}

  VectorXd solution() const {
    const double ac = a_.dot(c_);
    const double t = std::clamp(ac, lower_, upper_);
    return c_ + (t - ac) / a_.squaredNorm() * a_;
  }

  int num_variables() const override { return static_cast<int>(a_.size()); }
  int num_constraints() const override { return 1; }
  // An inactive box: MMA needs finite bounds to work well.
  Bounds variable_bounds() const override {
    return {VectorXd::Constant(a_.size(), -10.0), VectorXd::Constant(a_.size(), 10.0)};
  }
  Bounds constraint_bounds() const override { return {VectorXd{{lower_}}, VectorXd{{upper_}}}; }
  VectorXd starting_point() const override { return VectorXd::Zero(a_.size()); }
  SparsityPattern jacobian_sparsity() const override {
    SparsityPattern p;
    for (int j = 0; j < num_variables(); ++j) p.add(0, j);
    return p;
  }
  bool has_hessian() const override { return true; }
  SparsityPattern hessian_sparsity() const override {
    SparsityPattern p;
    for (int j = 0; j < num_variables(); ++j) p.add(j, j);
    return p;
  }

  bool objective(ConstVectorRef x, bool new_x, double& f) override {
    audit(x, new_x);
    f = (x - c_).squaredNorm();
    return true;
  }
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef grad) override {
    audit(x, new_x);
    grad = 2.0 * (x - c_);
    return true;
  }
  bool constraints(ConstVectorRef x, bool new_x, VectorRef g) override {
    audit(x, new_x);
    g[0] = a_.dot(x);
    return true;
  }
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef v) override {
    audit(x, new_x);
    v = a_;
    return true;
  }
  bool hessian_values(ConstVectorRef x, bool new_x, double s, ConstVectorRef, bool,
                      VectorRef v) override {
    audit(x, new_x);
    v.setConstant(2.0 * s);
    return true;
  }

 private:
  VectorXd a_, c_;
  double lower_, upper_;
};

// min x^2 + y^2 s.t. x^2 + y^2 <= 1 and x + y >= 3: the disc and the half-plane do not meet.
class Infeasible : public NonlinearProgram {
 public:
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 2; }
  Bounds constraint_bounds() const override {
    return {VectorXd{{-kInfinity, 3.0}}, VectorXd{{1.0, kInfinity}}};
  }
  VectorXd starting_point() const override { return VectorXd{{0.5, 0.5}}; }
  SparsityPattern jacobian_sparsity() const override { return {{0, 0, 1, 1}, {0, 1, 0, 1}}; }
  bool objective(ConstVectorRef x, bool, double& f) override {
    f = x.squaredNorm();
    return true;
  }
  bool objective_gradient(ConstVectorRef x, bool, VectorRef grad) override {
    grad = 2.0 * x;
    return true;
  }
  bool constraints(ConstVectorRef x, bool, VectorRef g) override {
    g[0] = x.squaredNorm();
    g[1] = x[0] + x[1];
    return true;
  }
  bool jacobian_values(ConstVectorRef x, bool, VectorRef v) override {
    v[0] = 2.0 * x[0];
    v[1] = 2.0 * x[1];
    v[2] = 1.0;
    v[3] = 1.0;
    return true;
  }
};

// HS071 whose chosen callback fails (returns false or throws) from its `fail_after`-th call on.
class FailingHs071 : public Hs071 {
 public:
  enum class Where { kObjective, kGradient, kConstraints, kJacobian };
  enum class How { kReturnFalse, kThrow, kThrowNonStd, kNaN };
  FailingHs071(Where where, How how, int fail_after = 0)
      : Hs071(false), where_(where), how_(how), fail_after_(fail_after) {}

  bool objective(ConstVectorRef x, bool new_x, double& f) override {
    if (!Hs071::objective(x, new_x, f)) return false;
    return maybe_fail(Where::kObjective, f);
  }
  bool objective_gradient(ConstVectorRef x, bool new_x, VectorRef grad) override {
    if (!Hs071::objective_gradient(x, new_x, grad)) return false;
    return maybe_fail(Where::kGradient, grad[0]);
  }
  bool constraints(ConstVectorRef x, bool new_x, VectorRef g) override {
    if (!Hs071::constraints(x, new_x, g)) return false;
    return maybe_fail(Where::kConstraints, g[0]);
  }
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef v) override {
    if (!Hs071::jacobian_values(x, new_x, v)) return false;
    return maybe_fail(Where::kJacobian, v[0]);
  }

 private:
  bool maybe_fail(Where where, double& output) {
    if (where != where_ || calls_++ < fail_after_) return true;
    switch (how_) {
      case How::kReturnFalse:
        return false;
      case How::kThrow:
        throw std::runtime_error("boom from the test problem");
      case How::kThrowNonStd:
        throw 42;
      case How::kNaN:
        output = std::nan("");
        return true;
    }
    return true;
  }

  Where where_;
  How how_;
  int fail_after_;
  int calls_ = 0;
};

// min x - log(x) (minimum 1 at x = 1) from x = 10, with x unbounded: the first Newton step lands
// at x < 0, where the objective reports failure. Ipopt must cut the step back and still solve.
class LogBarrier : public NonlinearProgram {
 public:
  int num_variables() const override { return 1; }
  int num_constraints() const override { return 0; }
  VectorXd starting_point() const override { return VectorXd{{10.0}}; }
  bool has_hessian() const override { return true; }
  SparsityPattern hessian_sparsity() const override { return {{0}, {0}}; }
  bool objective(ConstVectorRef x, bool, double& f) override {
    if (x[0] <= 0.0) {
      ++domain_failures;
      return false;
    }
    f = x[0] - std::log(x[0]);
    return true;
  }
  bool objective_gradient(ConstVectorRef x, bool, VectorRef grad) override {
    if (x[0] <= 0.0) return false;
    grad[0] = 1.0 - 1.0 / x[0];
    return true;
  }
  bool constraints(ConstVectorRef, bool, VectorRef) override { return true; }
  bool jacobian_values(ConstVectorRef, bool, VectorRef) override { return true; }
  bool hessian_values(ConstVectorRef x, bool, double s, ConstVectorRef, bool,
                      VectorRef v) override {
    if (x[0] <= 0.0) return false;
    v[0] = s / (x[0] * x[0]);
    return true;
  }
  int domain_failures = 0;
};

// HS071 with a configurable defect in its setup data, for the misuse checks.
class BrokenHs071 : public Hs071 {
 public:
  enum class Defect { kStartSize, kBoundsSize, kJacobianIndex, kJacobianLengths, kUpperHessian };
  explicit BrokenHs071(Defect d) : defect_(d) {}
  VectorXd starting_point() const override {
    if (defect_ == Defect::kStartSize) return VectorXd::Ones(3);
    return Hs071::starting_point();
  }
  Bounds constraint_bounds() const override {
    if (defect_ == Defect::kBoundsSize) return {VectorXd::Zero(3), VectorXd::Zero(2)};
    return Hs071::constraint_bounds();
  }
  SparsityPattern jacobian_sparsity() const override {
    SparsityPattern p = Hs071::jacobian_sparsity();
    if (defect_ == Defect::kJacobianIndex) p.cols[5] = 4;
    if (defect_ == Defect::kJacobianLengths) p.rows.pop_back();
    return p;
  }
  SparsityPattern hessian_sparsity() const override {
    SparsityPattern p = Hs071::hessian_sparsity();
    if (defect_ == Defect::kUpperHessian) std::swap(p.rows[1], p.cols[1]);
    return p;
  }

 private:
  Defect defect_;
};

std::string expect_invalid_argument(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return {};
}

// ---------------------------------------------------------------------------------------------
// Problems with known optima, every back-end that can handle them.

// "nlopt-slsqp" -> "nlopt_slsqp" (test names must be identifiers).
std::string backend_test_name(const ::testing::TestParamInfo<const char*>& param) {
  std::string name = param.param;
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

class Backend : public ::testing::TestWithParam<const char*> {
 protected:
  std::unique_ptr<NlpSolver> solver_ = make_solver(GetParam());
};

TEST_P(Backend, RosenbrockUnconstrained) {
  // MMA builds its moving asymptotes from the variable bounds and crawls along Rosenbrock's
  // valley (about 6000 evaluations, x to ~2e-5): give it an inactive box, more evaluations and
  // a looser check.
  const bool mma = std::string_view(GetParam()) == "nlopt-mma";
  Rosenbrock problem =
      mma ? Rosenbrock(VectorXd::Constant(2, -5.0), VectorXd::Constant(2, 5.0)) : Rosenbrock();
  SolverOptions options;
  if (mma) options.max_iterations = 20000;
  const SolveResult r = solver_->solve(problem, options);
  ASSERT_TRUE(succeeded(r.status)) << to_string(r.status) << ": " << r.message;
  EXPECT_LT((r.x - VectorXd{{1.0, 1.0}}).norm(), mma ? 1e-4 : 1e-5) << r.x.transpose();
  EXPECT_NEAR(r.objective, 0.0, mma ? 1e-8 : 1e-10);
  EXPECT_EQ(r.constraint_violation, 0.0);
  EXPECT_EQ(problem.new_x_violations(), 0);
}

TEST_P(Backend, RosenbrockWithActiveBound) {
  // With x <= 0.5: for fixed x the best y is x^2, leaving (1 - x)^2, so x* = (0.5, 0.25), f = 0.25.
  Rosenbrock problem(VectorXd{{-2.0, -2.0}}, VectorXd{{0.5, 2.0}});
  const SolveResult r = solver_->solve(problem);
  ASSERT_TRUE(succeeded(r.status)) << to_string(r.status) << ": " << r.message;
  EXPECT_LT((r.x - VectorXd{{0.5, 0.25}}).norm(), 1e-6) << r.x.transpose();
  EXPECT_NEAR(r.objective, 0.25, 1e-8);
  EXPECT_LT(r.constraint_violation, 1e-8);
}

TEST_P(Backend, RosenbrockIterationLimit) {
  Rosenbrock problem;
  SolverOptions options;
  options.max_iterations = 3;
  const SolveResult r = solver_->solve(problem, options);
  EXPECT_EQ(r.status, SolveStatus::kMaxIterations) << r.message;
  EXPECT_EQ(r.x.size(), 2);
}

TEST_P(Backend, RosenbrockTimeLimit) {
  Rosenbrock problem;
  SolverOptions options;
  options.max_cpu_time = 1e-9;  // expires at the first check, long before convergence
  const SolveResult r = solver_->solve(problem, options);
  EXPECT_EQ(r.status, SolveStatus::kMaxTime) << r.message;
}

INSTANTIATE_TEST_SUITE_P(Solvers, Backend,
                         ::testing::Values("ipopt", "nlopt-slsqp", "nlopt-auglag", "nlopt-mma",
                                           "nlopt-lbfgs"),
                         backend_test_name);

// Back-ends that handle equality constraints.
class EqualityBackend : public Backend {};

TEST_P(EqualityBackend, MinimumNormOnHyperplane) {
  // min |x|^2 s.t. a.x = b  ->  x = b a / |a|^2.
  const VectorXd a{{1.0, -2.0, 3.0, 0.5, 4.0}};
  const double b = 3.0;
  SlabProjection problem(a, VectorXd::Zero(5), b, b);
  const VectorXd expected = b / a.squaredNorm() * a;
  ASSERT_LT((problem.solution() - expected).norm(), 1e-15);
  const SolveResult r = solver_->solve(problem);
  ASSERT_TRUE(succeeded(r.status)) << to_string(r.status) << ": " << r.message;
  EXPECT_LT((r.x - expected).cwiseAbs().maxCoeff(), 1e-6) << r.x.transpose();
  EXPECT_NEAR(r.objective, b * b / a.squaredNorm(), 1e-8);
  EXPECT_LT(r.constraint_violation, 1e-6);
  EXPECT_EQ(problem.new_x_violations(), 0);
}

TEST_P(EqualityBackend, Hs071LimitedMemory) {
  Hs071 problem(/*provide_hessian=*/false);
  const SolveResult r = solver_->solve(problem);
  ASSERT_TRUE(succeeded(r.status)) << to_string(r.status) << ": " << r.message;
  EXPECT_NEAR(r.objective, kHs071Objective, 1e-6);
  EXPECT_LT((r.x - kHs071Solution).cwiseAbs().maxCoeff(), 1e-5) << r.x.transpose();
  EXPECT_LT(r.constraint_violation, 1e-6);
  EXPECT_EQ(r.hessian_evaluations, 0);
  EXPECT_GT(r.objective_evaluations, 0);
  EXPECT_GT(r.jacobian_evaluations, 0);
  EXPECT_EQ(problem.new_x_violations(), 0);
  if (std::string_view(GetParam()) != "ipopt") {
    // The equality and the inequality block share one g(x) evaluation per x (+1 for the final
    // violation, usually served from the cache too).
    EXPECT_LE(r.constraint_evaluations, r.objective_evaluations + 1);
  }
  std::cout << "[ info     ] " << GetParam() << " HS071 (no Hessian): f = " << r.objective
            << ", x = " << r.x.transpose() << ", " << r.iterations << " iterations, "
            << r.objective_evaluations << " f evals, " << r.solve_time_seconds << " s\n";
}

TEST_P(EqualityBackend, Hs071WithEquality) {
  Hs071 problem(true);
  const SolveResult r = solver_->solve(problem);
  ASSERT_TRUE(succeeded(r.status)) << to_string(r.status) << ": " << r.message;
  EXPECT_NEAR(r.objective, kHs071Objective, 1e-6);
  EXPECT_LT((r.x - kHs071Solution).cwiseAbs().maxCoeff(), 1e-5) << r.x.transpose();
}

INSTANTIATE_TEST_SUITE_P(Solvers, EqualityBackend,
                         ::testing::Values("ipopt", "nlopt-slsqp", "nlopt-auglag"),
                         backend_test_name);

// Back-ends that handle inequality constraints: range, upper-only and lower-only rows.
class InequalityBackend : public Backend {};

TEST_P(InequalityBackend, ProjectionOntoSlab) {
  const VectorXd a{{2.0, -1.0, 0.5}};
  const VectorXd c{{1.0, 2.0, 3.0}};  // a.c = 1.5
  struct Case {
    double lower, upper;
  };
  for (const Case& k : {Case{2.0, 4.0}, Case{-1.0, 1.0}, Case{-kInfinity, 0.5},
                        Case{3.0, kInfinity}, Case{0.0, 2.0}}) {
    SCOPED_TRACE(::testing::Message() << "bounds [" << k.lower << ", " << k.upper << "]");
    SlabProjection problem(a, c, k.lower, k.upper);
    const SolveResult r = solver_->solve(problem);
    ASSERT_TRUE(succeeded(r.status)) << to_string(r.status) << ": " << r.message;
    // MMA's conservative inner iterations make its x-tolerance stop early (~2e-5 here).
    const double tol = std::string_view(GetParam()) == "nlopt-mma" ? 1e-4 : 1e-5;
    EXPECT_LT((r.x - problem.solution()).cwiseAbs().maxCoeff(), tol)
        << r.x.transpose() << " vs " << problem.solution().transpose();
    EXPECT_LT(r.constraint_violation, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, InequalityBackend,
                         ::testing::Values("ipopt", "nlopt-slsqp", "nlopt-auglag", "nlopt-mma"),
                         backend_test_name);

// ---------------------------------------------------------------------------------------------
// Ipopt specifics.

TEST(IpoptSolver, Hs071ExactHessian) {
  Hs071 problem(true);
  const SolveResult r = make_solver("ipopt")->solve(problem);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.message;
  // Ipopt relaxes every bound by bound_relax_factor = 1e-8 (relative) by default: the product
  // constraint >= 25 ends 2.5e-7 below its bound and f slightly below the true optimum
  // (Ipopt's documented result for this example is f = 17.014017145179164).
  EXPECT_NEAR(r.objective, kHs071Objective, 5e-7);
  EXPECT_LT((r.x - kHs071Solution).cwiseAbs().maxCoeff(), 1e-7) << r.x.transpose();
  EXPECT_LE(r.constraint_violation, 25.0 * 1e-8 * 1.01);
  EXPECT_GT(r.hessian_evaluations, 0);
  // Ipopt's documented run of this example takes 8 iterations with the exact Hessian.
  EXPECT_LE(r.iterations, 12);
  EXPECT_EQ(problem.new_x_violations(), 0);
  std::cout << std::setprecision(10) << "[ info     ] ipopt HS071 (exact): f = " << r.objective
            << ", x = " << r.x.transpose() << ", " << r.iterations << " iterations, "
            << r.solve_time_seconds << " s\n";
}

TEST(IpoptSolver, Hs071WithoutBoundRelaxation) {
  Hs071 problem(true);
  SolverOptions options;
  options.number_options["bound_relax_factor"] = 0.0;
  const SolveResult r = make_solver("ipopt")->solve(problem, options);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.message;
  EXPECT_NEAR(r.objective, kHs071Objective, 5e-8);
  EXPECT_LT((r.x - kHs071Solution).cwiseAbs().maxCoeff(), 1e-7) << r.x.transpose();
  EXPECT_LT(r.constraint_violation, 1e-9);
  std::cout << std::setprecision(10)
            << "[ info     ] ipopt HS071 (exact, bound_relax_factor 0): f = " << r.objective
            << ", violation " << r.constraint_violation << "\n";
}

TEST(IpoptSolver, LimitedMemoryModeIgnoresProvidedHessian) {
  Hs071 problem(true);
  SolverOptions options;
  options.hessian = HessianMode::kLimitedMemory;
  const SolveResult r = make_solver("ipopt")->solve(problem, options);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.message;
  EXPECT_EQ(r.hessian_evaluations, 0);
  EXPECT_NEAR(r.objective, kHs071Objective, 1e-6);
}

TEST(IpoptSolver, PrintsNothingByDefault) {
  Hs071 problem(true);
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const SolveResult r = make_solver("ipopt")->solve(problem);
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.status, SolveStatus::kSolved);
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST(IpoptSolver, ReportsInfeasibleProblem) {
  Infeasible problem;
  const SolveResult r = make_solver("ipopt")->solve(problem);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible) << to_string(r.status) << ": " << r.message;
  EXPECT_GT(r.constraint_violation, 0.1);
}

TEST(IpoptSolver, BacktracksFromFailedEvaluations) {
  LogBarrier problem;
  const SolveResult r = make_solver("ipopt")->solve(problem);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.message;
  EXPECT_NEAR(r.x[0], 1.0, 1e-7);
  EXPECT_NEAR(r.objective, 1.0, 1e-12);
  EXPECT_GT(problem.domain_failures, 0) << "the test should exercise a failed evaluation";
}

TEST(IpoptSolver, ExtraOptionsAreApplied) {
  Hs071 problem(true);
  SolverOptions options;
  options.string_options["mu_strategy"] = "adaptive";
  options.number_options["acceptable_tol"] = 1e-6;
  options.int_options["max_iter"] = 1;  // overrides max_iterations
  const SolveResult r = make_solver("ipopt")->solve(problem, options);
  EXPECT_EQ(r.status, SolveStatus::kMaxIterations) << r.message;
  EXPECT_EQ(r.iterations, 1);
}

TEST(IpoptSolver, UnknownOptionThrows) {
  Hs071 problem;
  SolverOptions options;
  options.string_options["no_such_option"] = "yes";
  const std::string what =
      expect_invalid_argument([&] { (void)make_solver("ipopt")->solve(problem, options); });
  EXPECT_NE(what.find("expected a valid Ipopt string option, got no_such_option = yes"),
            std::string::npos)
      << what;
}

// ---------------------------------------------------------------------------------------------
// NLopt specifics.

TEST(NloptSolver, InfeasibleProblemIsNotReportedSolved) {
  Infeasible problem;
  const SolveResult r = make_solver("nlopt-slsqp")->solve(problem);
  EXPECT_FALSE(succeeded(r.status)) << r.message;
  std::cout << "[ info     ] nlopt-slsqp on an infeasible problem: " << to_string(r.status) << " ("
            << r.message << "), violation " << r.constraint_violation << "\n";
}

TEST(NloptSolver, MmaRejectsEqualityConstraints) {
  Hs071 problem;
  const SolveResult r = make_solver("nlopt-mma")->solve(problem);
  EXPECT_EQ(r.status, SolveStatus::kInvalidProblem);
  EXPECT_EQ(r.message, "nlopt-mma handles no equality constraints, got 1");
}

TEST(NloptSolver, LbfgsRejectsConstraints) {
  Hs071 problem;
  const SolveResult r = make_solver("nlopt-lbfgs")->solve(problem);
  EXPECT_EQ(r.status, SolveStatus::kInvalidProblem);
}

TEST(NloptSolver, AuglagLocalAlgorithmOption) {
  Hs071 problem(false);
  SolverOptions options;
  options.string_options["local_algorithm"] = "mma";
  const SolveResult r = make_solver("nlopt-auglag")->solve(problem, options);
  ASSERT_TRUE(succeeded(r.status)) << r.message;
  EXPECT_NEAR(r.objective, kHs071Objective, 1e-4);
}

TEST(NloptSolver, UnknownOptionThrows) {
  Hs071 problem;
  SolverOptions options;
  options.number_options["tol"] = 1e-3;
  const std::string what =
      expect_invalid_argument([&] { (void)make_solver("nlopt-slsqp")->solve(problem, options); });
  EXPECT_NE(what.find("expected an NLopt number option"), std::string::npos) << what;
  EXPECT_NE(what.find("got tol"), std::string::npos) << what;
}

// ---------------------------------------------------------------------------------------------
// Failure paths, every back-end.

class FailureBackend : public Backend {};

TEST_P(FailureBackend, CallbackReturningFalseIsAnEvaluationError) {
  for (auto where : {FailingHs071::Where::kObjective, FailingHs071::Where::kGradient,
                     FailingHs071::Where::kConstraints, FailingHs071::Where::kJacobian}) {
    SCOPED_TRACE(static_cast<int>(where));
    FailingHs071 problem(where, FailingHs071::How::kReturnFalse);
    const SolveResult r = solver_->solve(problem);
    EXPECT_EQ(r.status, SolveStatus::kEvaluationError) << to_string(r.status) << ": " << r.message;
    EXPECT_NE(r.message.find("returned false"), std::string::npos) << r.message;
    EXPECT_EQ(r.x.size(), 4);
  }
}

TEST_P(FailureBackend, ThrowingCallbackDoesNotPropagate) {
  for (auto where : {FailingHs071::Where::kObjective, FailingHs071::Where::kJacobian}) {
    for (int fail_after : {0, 5}) {
      SCOPED_TRACE(::testing::Message() << static_cast<int>(where) << " after " << fail_after);
      FailingHs071 problem(where, FailingHs071::How::kThrow, fail_after);
      SolveResult r;
      EXPECT_NO_THROW(r = solver_->solve(problem));
      EXPECT_EQ(r.status, SolveStatus::kEvaluationError)
          << to_string(r.status) << ": " << r.message;
      EXPECT_NE(r.message.find("threw: boom from the test problem"), std::string::npos)
          << r.message;
    }
  }
  FailingHs071 problem(FailingHs071::Where::kConstraints, FailingHs071::How::kThrowNonStd);
  SolveResult r;
  EXPECT_NO_THROW(r = solver_->solve(problem));
  EXPECT_EQ(r.status, SolveStatus::kEvaluationError) << r.message;
}

TEST_P(FailureBackend, NonFiniteOutputIsAnEvaluationError) {
  FailingHs071 problem(FailingHs071::Where::kObjective, FailingHs071::How::kNaN);
  const SolveResult r = solver_->solve(problem);
  EXPECT_EQ(r.status, SolveStatus::kEvaluationError) << to_string(r.status) << ": " << r.message;
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
}

TEST_P(FailureBackend, InconsistentBoundsAreAnInvalidProblem) {
  Rosenbrock problem(VectorXd{{0.0, 1.0}}, VectorXd{{1.0, -1.0}});
  const SolveResult r = solver_->solve(problem);
  EXPECT_EQ(r.status, SolveStatus::kInvalidProblem);
  EXPECT_EQ(r.message, "variable 1: lower bound 1 > upper bound -1");
}

TEST_P(FailureBackend, MisuseThrowsExpectedGot) {
  using D = BrokenHs071::Defect;
  const std::pair<D, std::string> cases[] = {
      {D::kStartSize, "expected starting_point() of size 4, got 3"},
      {D::kBoundsSize, "expected constraint_bounds().lower of size 2, got 3"},
      {D::kJacobianIndex, "expected jacobian_sparsity() entry 5 in [0, 2) x [0, 4), got (1, 4)"},
      {D::kJacobianLengths,
       "expected jacobian_sparsity() rows and cols of equal size, got 7 and 8"},
      {D::kUpperHessian,
       "expected hessian_sparsity() entry 1 in the lower triangle (row >= col), got (0, 1)"},
  };
  for (const auto& [defect, message] : cases) {
    BrokenHs071 problem(defect);
    EXPECT_EQ(expect_invalid_argument([&] { (void)solver_->solve(problem); }), message);
  }
  Hs071 problem;
  SolverOptions options;
  options.tolerance = -1.0;
  EXPECT_EQ(expect_invalid_argument([&] { (void)solver_->solve(problem, options); }),
            "expected tolerance > 0, got -1");
  Hs071 no_hessian(false);
  options = {};
  options.hessian = HessianMode::kExact;
  EXPECT_EQ(expect_invalid_argument([&] { (void)solver_->solve(no_hessian, options); }),
            "expected a problem with has_hessian() for HessianMode::kExact, got "
            "has_hessian() == false");
}

INSTANTIATE_TEST_SUITE_P(Solvers, FailureBackend,
                         ::testing::Values("ipopt", "nlopt-slsqp", "nlopt-auglag"),
                         backend_test_name);

// ---------------------------------------------------------------------------------------------
// Factory and value types.

TEST(MakeSolver, KnownNames) {
  for (const std::string& name : solver_names()) {
    const auto solver = make_solver(name);
    ASSERT_NE(solver, nullptr);
    EXPECT_EQ(solver->name(), name);
  }
}

TEST(MakeSolver, UnknownNameThrowsWithTheList) {
  EXPECT_EQ(expect_invalid_argument([] { (void)make_solver("snopt"); }),
            "expected one of ipopt, nlopt-slsqp, nlopt-mma, nlopt-auglag, nlopt-lbfgs, got snopt");
}

TEST(SolveStatus, NamesAreDistinct) {
  const SolveStatus all[] = {SolveStatus::kSolved,           SolveStatus::kSolvedToAcceptableLevel,
                             SolveStatus::kInfeasible,       SolveStatus::kMaxIterations,
                             SolveStatus::kMaxTime,          SolveStatus::kDiverging,
                             SolveStatus::kNumericalFailure, SolveStatus::kEvaluationError,
                             SolveStatus::kInvalidProblem,   SolveStatus::kFailed,
                             SolveStatus::kStalled};
  std::set<std::string_view> names;
  for (SolveStatus s : all) names.insert(to_string(s));
  EXPECT_EQ(names.size(), std::size(all));
  EXPECT_EQ(to_string(SolveStatus::kEvaluationError), "evaluation-error");
  EXPECT_TRUE(succeeded(SolveStatus::kSolvedToAcceptableLevel));
  EXPECT_FALSE(succeeded(SolveStatus::kMaxIterations));
  EXPECT_FALSE(succeeded(SolveStatus::kStalled));
}

// ---------------------------------------------------------------------------------------------
// The test problems' own derivatives, by central differences at random points (fixed seed).

TEST(DerivativeCheck, TestProblemsAreConsistent) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> uniform(0.5, 4.5);
  const auto random_point = [&](int n) {
    VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = uniform(rng);
    return x;
  };
  DerivativeCheckOptions options;
  for (int trial = 0; trial < 5; ++trial) {
    options.lambda = VectorXd{{uniform(rng) - 2.5, uniform(rng) - 2.5}};
    options.objective_factor = uniform(rng);
    Hs071 hs;
    const DerivativeCheckResult a = check_derivatives(hs, random_point(4), options);
    ASSERT_TRUE(a.evaluated) << a.message;
    EXPECT_LT(a.max_error(), 1e-6) << "HS071 gradient " << a.gradient.error << ", Jacobian "
                                   << a.jacobian.error << ", Hessian " << a.hessian.error;
    EXPECT_EQ(a.hessian.row >= 0, true);

    Rosenbrock rb;
    const DerivativeCheckResult b =
        check_derivatives(rb, random_point(2) - VectorXd::Constant(2, 2.5));
    ASSERT_TRUE(b.evaluated) << b.message;
    EXPECT_LT(b.max_error(), 1e-6);

    SlabProjection slab(random_point(3), random_point(3), 0.0, 1.0);
    DerivativeCheckOptions slab_options;
    slab_options.lambda = VectorXd{{uniform(rng)}};
    const DerivativeCheckResult c = check_derivatives(slab, random_point(3), slab_options);
    ASSERT_TRUE(c.evaluated) << c.message;
    EXPECT_LT(c.max_error(), 1e-6);

    Infeasible inf;
    const DerivativeCheckResult d = check_derivatives(inf, random_point(2));
    ASSERT_TRUE(d.evaluated) << d.message;
    EXPECT_LT(d.max_error(), 1e-6);
  }
}

// A Jacobian pattern that misses an entry must show up as an error at that position.
class MissingJacobianEntry : public Hs071 {
 public:
  MissingJacobianEntry() : Hs071(false) {}
  SparsityPattern jacobian_sparsity() const override {
    SparsityPattern p = Hs071::jacobian_sparsity();
    p.rows.pop_back();  // drop (1, 3)
    p.cols.pop_back();
    return p;
  }
  bool jacobian_values(ConstVectorRef x, bool new_x, VectorRef v) override {
    Eigen::VectorXd full(8);
    Hs071::jacobian_values(x, new_x, full);
    v = full.head(7);
    return true;
  }
};

TEST(DerivativeCheck, FindsMissingPatternEntry) {
  MissingJacobianEntry problem;
  const VectorXd x{{1.0, 2.0, 3.0, 4.0}};
  const DerivativeCheckResult r = check_derivatives(problem, x);
  ASSERT_TRUE(r.evaluated);
  EXPECT_EQ(r.jacobian.row, 1);
  EXPECT_EQ(r.jacobian.col, 3);
  EXPECT_EQ(r.jacobian.analytic, 0.0);
  EXPECT_NEAR(r.jacobian.finite_difference, 8.0, 1e-6);  // d(sum x^2)/dx3 = 2 x3
  EXPECT_LT(r.gradient.error, 1e-6);
}

TEST(DerivativeCheck, WrongSizeThrows) {
  Hs071 problem;
  EXPECT_EQ(expect_invalid_argument([&] { (void)check_derivatives(problem, VectorXd::Ones(3)); }),
            "expected x of size 4, got 3");
}

}  // namespace
}  // namespace urcam::solvers
