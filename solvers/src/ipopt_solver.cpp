// Ipopt back-end: an Ipopt::TNLP over NonlinearProgram.
//
// All setup data are asked from the problem once (detail::setup_problem) before Ipopt starts, so
// the TNLP structure callbacks only copy; evaluation callbacks hand Ipopt's own arrays to the
// problem (no copies, no allocation) through detail::Evaluator, which also keeps exceptions from
// unwinding through Ipopt's C++/Fortran frames.

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "backends.hpp"
#include "problem_setup.hpp"

namespace urcam::solvers::detail {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats |bound| >= 1e19 as "no bound" (nlp_lower/upper_bound_inf); pass a value beyond that
// instead of an IEEE infinity so no arithmetic inside Ipopt ever sees inf.
constexpr double kIpoptInfinity = 1e20;

double to_ipopt_bound(double b) {
  if (b <= -kIpoptInfinity) return -kIpoptInfinity;
  if (b >= kIpoptInfinity) return kIpoptInfinity;
  return b;
}

class IpoptAdapter final : public Ipopt::TNLP {
 public:
  /// Takes the patterns of `setup` away once Ipopt has copied them (a few MB at N = 10 000).
  IpoptAdapter(ProblemSetup& setup, Evaluator& evaluator)
      : setup_(setup),
        evaluator_(evaluator),
        nnz_jacobian_(setup.jacobian.size()),
        nnz_hessian_(setup.use_hessian ? setup.hessian.size() : 0),
        x_(setup.x0) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = setup_.n;
    m = setup_.m;
    nnz_jac_g = nnz_jacobian_;
    nnz_h_lag = nnz_hessian_;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = to_ipopt_bound(setup_.x_lower[i]);
      x_u[i] = to_ipopt_bound(setup_.x_upper[i]);
    }
    for (Index i = 0; i < m; ++i) {
      g_l[i] = to_ipopt_bound(setup_.g_lower[i]);
      g_u[i] = to_ipopt_bound(setup_.g_upper[i]);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* /*z_L*/,
                          Number* /*z_U*/, Index /*m*/, bool init_lambda,
                          Number* /*lambda*/) override {
    // Only primal warm starts are offered; Ipopt asks for multipliers only if told to.
    if (init_z || init_lambda) return false;
    if (init_x) {
      for (Index i = 0; i < n; ++i) x[i] = setup_.x0[i];
    }
    return true;
  }

  bool eval_f(Index /*n*/, const Number* x, bool new_x, Number& obj_value) override {
    return evaluator_.objective(x, new_x, obj_value);
  }

  bool eval_grad_f(Index /*n*/, const Number* x, bool new_x, Number* grad_f) override {
    return evaluator_.gradient(x, new_x, grad_f);
  }

  bool eval_g(Index /*n*/, const Number* x, bool new_x, Index m, Number* g) override {
    // Ipopt evaluates g even when m == 0; there is nothing to ask the problem then.
    if (m == 0) return true;
    return evaluator_.constraints(x, new_x, g);
  }

  bool eval_jac_g(Index /*n*/, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow,
                  Index* jCol, Number* values) override {
    if (values == nullptr) {
      // Structure call (once): copy the pattern asked for during setup, then drop it.
      if (setup_.jacobian.size() != nele_jac) return false;
      for (Index k = 0; k < nele_jac; ++k) {
        iRow[k] = setup_.jacobian.rows[static_cast<std::size_t>(k)];
        jCol[k] = setup_.jacobian.cols[static_cast<std::size_t>(k)];
      }
      setup_.jacobian = SparsityPattern{};
      return true;
    }
    if (m == 0 || nele_jac == 0) return true;
    return evaluator_.jacobian(x, new_x, values);
  }

  bool eval_h(Index /*n*/, const Number* x, bool new_x, Number obj_factor, Index /*m*/,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* iRow, Index* jCol,
              Number* values) override {
    if (!setup_.use_hessian) return false;  // not called in limited-memory mode
    if (values == nullptr) {
      if (setup_.hessian.size() != nele_hess) return false;
      for (Index k = 0; k < nele_hess; ++k) {
        iRow[k] = setup_.hessian.rows[static_cast<std::size_t>(k)];
        jCol[k] = setup_.hessian.cols[static_cast<std::size_t>(k)];
      }
      setup_.hessian = SparsityPattern{};
      return true;
    }
    if (nele_hess == 0) return true;
    return evaluator_.hessian(x, new_x, obj_factor, lambda, new_lambda, values);
  }

  void finalize_solution(Ipopt::SolverReturn /*status*/, Index n, const Number* x,
                         const Number* /*z_L*/, const Number* /*z_U*/, Index m, const Number* g,
                         const Number* /*lambda*/, Number obj_value,
                         const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    finalized_ = true;
    if (x != nullptr) x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    objective_ = obj_value;
    if (m > 0 && g != nullptr) {
      g_ = Eigen::Map<const Eigen::VectorXd>(g, m);
    } else {
      g_.resize(0);
    }
  }

  bool finalized() const { return finalized_; }
  const Eigen::VectorXd& x() const { return x_; }
  double objective() const { return objective_; }
  const Eigen::VectorXd& g() const { return g_; }

 private:
  ProblemSetup& setup_;
  Evaluator& evaluator_;
  Index nnz_jacobian_;
  Index nnz_hessian_;
  bool finalized_ = false;
  Eigen::VectorXd x_;
  double objective_ = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd g_;
};

struct StatusInfo {
  SolveStatus status;
  const char* name;
};

StatusInfo map_status(Ipopt::ApplicationReturnStatus s) {
  using S = SolveStatus;
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return {S::kSolved, "Solve_Succeeded"};
    case Ipopt::Solved_To_Acceptable_Level:
      return {S::kSolvedToAcceptableLevel, "Solved_To_Acceptable_Level"};
    case Ipopt::Infeasible_Problem_Detected:
      return {S::kInfeasible, "Infeasible_Problem_Detected"};
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return {S::kStalled, "Search_Direction_Becomes_Too_Small"};
    case Ipopt::Diverging_Iterates:
      return {S::kDiverging, "Diverging_Iterates"};
    case Ipopt::User_Requested_Stop:
      return {S::kFailed, "User_Requested_Stop"};
    case Ipopt::Feasible_Point_Found:
      // Only produced for square problems (n == m equalities): a feasible point is the answer.
      return {S::kSolved, "Feasible_Point_Found"};
    case Ipopt::Maximum_Iterations_Exceeded:
      return {S::kMaxIterations, "Maximum_Iterations_Exceeded"};
    case Ipopt::Restoration_Failed:
      return {S::kNumericalFailure, "Restoration_Failed"};
    case Ipopt::Error_In_Step_Computation:
      return {S::kNumericalFailure, "Error_In_Step_Computation"};
    case Ipopt::Maximum_CpuTime_Exceeded:
      return {S::kMaxTime, "Maximum_CpuTime_Exceeded"};
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return {S::kInvalidProblem, "Not_Enough_Degrees_Of_Freedom"};
    case Ipopt::Invalid_Problem_Definition:
      return {S::kInvalidProblem, "Invalid_Problem_Definition"};
    case Ipopt::Invalid_Option:
      return {S::kFailed, "Invalid_Option"};
    case Ipopt::Invalid_Number_Detected:
      return {S::kEvaluationError, "Invalid_Number_Detected"};
    case Ipopt::Unrecoverable_Exception:
      return {S::kFailed, "Unrecoverable_Exception"};
    case Ipopt::NonIpopt_Exception_Thrown:
      return {S::kFailed, "NonIpopt_Exception_Thrown"};
    case Ipopt::Insufficient_Memory:
      return {S::kFailed, "Insufficient_Memory"};
    case Ipopt::Internal_Error:
      return {S::kFailed, "Internal_Error"};
  }
  return {S::kFailed, "unknown Ipopt status"};
}

// A failed callback makes Ipopt give up in one of several ways (cannot evaluate at the start,
// restoration fails after repeated step cuts, ...). When callbacks did fail and Ipopt stopped
// for a reason other than a limit or a verdict on the problem, blame the callbacks.
bool caused_by_evaluation(SolveStatus s) {
  return s == SolveStatus::kNumericalFailure || s == SolveStatus::kStalled ||
         s == SolveStatus::kFailed || s == SolveStatus::kInvalidProblem ||
         s == SolveStatus::kEvaluationError;
}

template <class T>
std::string to_text(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

class IpoptSolver final : public NlpSolver {
 public:
  std::string_view name() const override { return "ipopt"; }

  SolveResult solve(NonlinearProgram& problem, const SolverOptions& options) override {
    const std::int64_t start = now_ns();
    check_options(options);
    ProblemSetup setup = setup_problem(problem, options);

    // Without a console journal Ipopt has nowhere to print, whatever happens (option errors
    // included); one is created only when output was asked for.
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
        new Ipopt::IpoptApplication(/*create_console_out=*/options.print_level > 0);
    apply_options(*app, options, setup);

    if (!setup.invalid_reason.empty()) {
      SolveResult r = invalid_problem_result(setup, setup.invalid_reason);
      r.solve_time_seconds = seconds_since(start);
      return r;
    }

    // Empty file name: never read an ipopt.opt lying in the working directory.
    Ipopt::ApplicationReturnStatus init = app->Initialize(std::string());
    if (init != Ipopt::Solve_Succeeded) {
      SolveResult r;
      r.status = SolveStatus::kFailed;
      r.message = std::string("Ipopt initialisation failed: ") + map_status(init).name;
      r.x = setup.x0;
      r.solve_time_seconds = seconds_since(start);
      return r;
    }

    Evaluator evaluator(problem, setup);
    Ipopt::SmartPtr<IpoptAdapter> adapter = new IpoptAdapter(setup, evaluator);
    Ipopt::ApplicationReturnStatus ipopt_status = Ipopt::Internal_Error;
    std::string exception_text;
    try {
      ipopt_status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(Ipopt::GetRawPtr(adapter)));
    } catch (const std::exception& e) {
      // Ipopt catches its own exceptions; this is a last line of defence (e.g. bad_alloc).
      exception_text = e.what();
    } catch (...) {
      exception_text = "unknown exception";
    }

    SolveResult r;
    const StatusInfo info = map_status(ipopt_status);
    r.status = info.status;
    r.message = std::string("Ipopt: ") + info.name;
    if (!exception_text.empty()) {
      r.status = SolveStatus::kFailed;
      r.message += "; exception from Ipopt: " + exception_text;
    }
    if (evaluator.failure_count() > 0) {
      if (caused_by_evaluation(r.status)) r.status = SolveStatus::kEvaluationError;
      r.message += "; " + std::to_string(evaluator.failure_count()) +
                   " failed evaluation(s), first: " + evaluator.first_failure();
    }

    r.x = adapter->x();
    r.objective = adapter->objective();
    if (adapter->finalized() && adapter->g().size() == setup.m) {
      r.constraint_violation = max_violation(setup, r.x.data(), adapter->g().data());
    }
    evaluator.fill_counts(r);
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    if (Ipopt::IsValid(stats)) r.iterations = stats->IterationCount();
    r.solve_time_seconds = seconds_since(start);
    return r;
  }

 private:
  static void set(Ipopt::IpoptApplication& app, const std::string& name, const std::string& v) {
    if (!app.Options()->SetStringValue(name, v)) {
      throw std::invalid_argument("expected a valid Ipopt string option, got " + name + " = " + v);
    }
  }
  static void set(Ipopt::IpoptApplication& app, const std::string& name, double v) {
    if (!app.Options()->SetNumericValue(name, v)) {
      throw std::invalid_argument("expected a valid Ipopt numeric option, got " + name + " = " +
                                  to_text(v));
    }
  }
  static void set(Ipopt::IpoptApplication& app, const std::string& name, int v) {
    if (!app.Options()->SetIntegerValue(name, v)) {
      throw std::invalid_argument("expected a valid Ipopt integer option, got " + name + " = " +
                                  std::to_string(v));
    }
  }

  static void apply_options(Ipopt::IpoptApplication& app, const SolverOptions& options,
                            const ProblemSetup& setup) {
    set(app, "sb", std::string("yes"));  // no banner
    set(app, "print_level", options.print_level);
    set(app, "tol", options.tolerance);
    set(app, "constr_viol_tol", options.constraint_tolerance);
    set(app, "max_iter", options.max_iterations);
    if (std::isfinite(options.max_cpu_time)) set(app, "max_cpu_time", options.max_cpu_time);
    set(app, "hessian_approximation", std::string(setup.use_hessian ? "exact" : "limited-memory"));
    for (const auto& [name, value] : options.string_options) set(app, name, value);
    for (const auto& [name, value] : options.number_options) set(app, name, value);
    for (const auto& [name, value] : options.int_options) set(app, name, value);
  }
};

}  // namespace

std::unique_ptr<NlpSolver> make_ipopt_solver() { return std::make_unique<IpoptSolver>(); }

}  // namespace urcam::solvers::detail
