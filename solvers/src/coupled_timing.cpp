// solve_path_coupled: the joint path and its step times in one NLP (see coupled_timing.hpp).
// The pose rows and the stage-2 objective are PathProblem's (composition: its step rows are made
// inert by huge step times, the coupled speed rows replace them); this file adds the dt
// variables, the finite-difference speed and acceleration rows and the time objective.

#include "urcam/solvers/coupled_timing.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "urcam/core/pose.hpp"
#include "urcam/core/trajectory.hpp"
#include "urcam/solvers/solve.hpp"

#include "path_check.hpp"

namespace urcam::solvers {
namespace {

// Step time given to the inner PathProblem so that its rows |dq| <= v dt never bind: the coupled
// speed rows take their place.
constexpr double kInertStepTime = 1e6;
// Smallest step time (s): keeps the acceleration rows away from dt = 0 where they degenerate.
constexpr double kMinStepTime = 1e-5;

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 4);
  return std::string(buf, r.ptr);
}

[[noreturn]] void misuse(const std::string& what, const std::string& got) {
  std::string m = "solve_path_coupled: expected ";
  m.append(what).append(", got ").append(got);
  throw std::invalid_argument(m);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}



/// Scales the step times uniformly until the finite-difference limits hold at (q, dt), so the NLP
/// starts feasible: the two-stage timing is along the spline, whose clamped ends and
/// interval-wise bounds differ from the finite differences by a few percent. Speeds scale with
/// 1/lambda and accelerations with 1/lambda^2, so one factor does it exactly. (Stretching only
/// the violated steps cascades: a longer step raises the acceleration at its neighbours.)
void make_feasible(const std::vector<JointVector>& q, const JointVector& v, const JointVector& a,
                   std::vector<double>& dt) {
  const std::size_t n = q.size();
  double vr = 0.0;
  double ar = 0.0;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    for (int j = 0; j < 6; ++j) vr = std::max(vr, std::abs(q[k + 1][j] - q[k][j]) / (v[j] * dt[k]));
  }
  for (std::size_t k = 0; k < n; ++k) {
    for (int j = 0; j < 6; ++j) {
      double acc = 0.0;
      if (k == 0 || k == n - 1) {
        const std::size_t k0 = k == 0 ? 0 : k - 1;
        acc = 2.0 * std::abs(q[k0 + 1][j] - q[k0][j]) / (dt[k0] * dt[k0]);
      } else {
        const double v1 = (q[k][j] - q[k - 1][j]) / dt[k - 1];
        const double v2 = (q[k + 1][j] - q[k][j]) / dt[k];
        acc = std::abs(v2 - v1) / (0.5 * (dt[k - 1] + dt[k]));
      }
      ar = std::max(ar, acc / a[j]);
    }
  }
  const double lambda = std::max({1.0, vr, std::sqrt(ar)}) * (1.0 + 1e-6);
  if (lambda > 1.0 + 1e-6) {
    for (double& d : dt) d *= lambda;
  }
}

}  // namespace

CoupledPathProblem::CoupledPathProblem(PathProblem& inner, std::vector<double> dt0,
                                       std::vector<double> dt_min, const JointVector& v_max,
                                       const JointVector& a_max, double time_weight)
    : in_(inner),
      n_(static_cast<int>(dt0.size()) + 1),
      nq_(6 * n_),
      m_in_(inner.num_constraints()),
      dt0_(std::move(dt0)),
      dt_min_(std::move(dt_min)),
      v_(v_max),
      a_(a_max),
      w_t_(time_weight) {
  if (inner.num_variables() != nq_) {
    misuse("an inner problem of " + std::to_string(nq_) + " variables (6 per waypoint)",
           std::to_string(inner.num_variables()));
  }
  if (dt_min_.size() != dt0_.size()) {
    misuse("dt_min of size " + std::to_string(dt0_.size()), std::to_string(dt_min_.size()));
  }
  for (std::size_t k = 0; k < dt0_.size(); ++k) {
    if (!(dt0_[k] > 0.0) || !(dt_min_[k] > 0.0) || !std::isfinite(dt0_[k])) {
      misuse("step times > 0", "step " + std::to_string(k) + ": dt0 = " + num(dt0_[k]) +
                                   ", dt_min = " + num(dt_min_[k]));
    }
  }
  for (int j = 0; j < 6; ++j) {
    if (!(v_[j] > 0.0) || !(a_[j] > 0.0)) {
      misuse("joint limits > 0",
             "joint " + std::to_string(j + 1) + ": " + num(v_[j]) + ", " + num(a_[j]));
    }
  }
  j_in_ = inner.jacobian_sparsity().size();
  h_in_ = inner.hessian_sparsity().size();
  sv_.resize(static_cast<std::size_t>(n_ - 1) * 6);
  sa_.resize(static_cast<std::size_t>(n_) * 6);
  for (int k = 0; k + 1 < n_; ++k) {
    for (int j = 0; j < 6; ++j) sv_[idx(k, j)] = 1.0 / (v_[j] * dt0_[k]);
  }
  for (int k = 0; k < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      if (k == 0 || k == n_ - 1) {
        const double b = dt0_[k == 0 ? 0 : k - 1];
        sa_[idx(k, j)] = 1.0 / (a_[j] * b * b);
      } else {
        const double a = dt0_[k - 1];
        const double b = dt0_[k];
        sa_[idx(k, j)] = 2.0 / (a_[j] * a * b * (a + b));
      }
    }
  }
}

Bounds CoupledPathProblem::variable_bounds() const {
  const Bounds b = in_.variable_bounds();
  Bounds out;
  out.lower.resize(num_variables());
  out.upper.resize(num_variables());
  out.lower.head(nq_) = b.lower;
  out.upper.head(nq_) = b.upper;
  for (int k = 0; k + 1 < n_; ++k) {
    out.lower[nq_ + k] = dt_min_[k];
    out.upper[nq_ + k] = kInfinity;
  }
  return out;
}

Bounds CoupledPathProblem::constraint_bounds() const {
  const Bounds b = in_.constraint_bounds();
  Bounds out;
  const int m = num_constraints();
  out.lower.resize(m);
  out.upper.resize(m);
  out.lower.head(m_in_) = b.lower;
  out.upper.head(m_in_) = b.upper;
  // Every coupled row comes as a pair: "value - limit <= 0", then "value + limit >= 0".
  for (int r = m_in_; r < m; r += 2) {
    out.lower[r] = -kInfinity;
    out.upper[r] = 0.0;
    out.lower[r + 1] = 0.0;
    out.upper[r + 1] = kInfinity;
  }
  return out;
}

Eigen::VectorXd CoupledPathProblem::starting_point() const {
  Eigen::VectorXd x(num_variables());
  x.head(nq_) = in_.starting_point();
  for (int k = 0; k + 1 < n_; ++k) x[nq_ + k] = dt0_[k];
  return x;
}

SparsityPattern CoupledPathProblem::jacobian_sparsity() const {
  SparsityPattern p = in_.jacobian_sparsity();
  int r = m_in_;
  for (int k = 0; k + 1 < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      for (int s = 0; s < 2; ++s, ++r) {
        p.add(r, qi(k, j));
        p.add(r, qi(k + 1, j));
        p.add(r, ti(k));
      }
    }
  }
  for (int k = 0; k < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      for (int s = 0; s < 2; ++s, ++r) {
        if (k == 0 || k == n_ - 1) {
          const int k0 = k == 0 ? 0 : k - 1;
          p.add(r, qi(k0, j));
          p.add(r, qi(k0 + 1, j));
          p.add(r, ti(k0));
        } else {
          p.add(r, qi(k - 1, j));
          p.add(r, qi(k, j));
          p.add(r, qi(k + 1, j));
          p.add(r, ti(k - 1));
          p.add(r, ti(k));
        }
      }
    }
  }
  return p;
}

SparsityPattern CoupledPathProblem::hessian_sparsity() const {
  SparsityPattern p = in_.hessian_sparsity();
  for (int k = 0; k < n_; ++k) {
    if (k == 0 || k == n_ - 1) {
      const int k0 = k == 0 ? 0 : k - 1;
      p.add(ti(k0), ti(k0));  // the end rows are linear in q: no q-dt entries
      continue;
    }
    p.add(ti(k - 1), ti(k - 1));
    p.add(ti(k), ti(k));
    p.add(ti(k), ti(k - 1));
    for (int j = 0; j < 6; ++j) {
      p.add(ti(k - 1), qi(k + 1, j));
      p.add(ti(k - 1), qi(k, j));
      p.add(ti(k), qi(k, j));
      p.add(ti(k), qi(k - 1, j));
    }
  }
  return p;
}

bool CoupledPathProblem::objective(ConstVectorRef x, bool new_x, double& f) noexcept {
  double fq = 0.0;
  if (!in_.objective(x.head(nq_), new_x, fq)) return false;
  f = fq + w_t_ * x.tail(n_ - 1).sum();
  return std::isfinite(f);
}

bool CoupledPathProblem::objective_gradient(ConstVectorRef x, bool new_x, VectorRef g) noexcept {
  if (!in_.objective_gradient(x.head(nq_), new_x, g.head(nq_))) return false;
  g.tail(n_ - 1).setConstant(w_t_);
  return true;
}

bool CoupledPathProblem::constraints(ConstVectorRef x, bool new_x, VectorRef g) noexcept {
  if (m_in_ > 0 && !in_.constraints(x.head(nq_), new_x, g.head(m_in_))) return false;
  int r = m_in_;
  for (int k = 0; k + 1 < n_; ++k) {
    const double dt = x[ti(k)];
    for (int j = 0; j < 6; ++j) {
      const double d = x[qi(k + 1, j)] - x[qi(k, j)];
      const double s = sv_[idx(k, j)];
      g[r++] = s * (d - v_[j] * dt);
      g[r++] = s * (d + v_[j] * dt);
    }
  }
  for (int k = 0; k < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      const double s = sa_[idx(k, j)];
      double h = 0.0;
      double c = 0.0;
      if (k == 0 || k == n_ - 1) {
        const int k0 = k == 0 ? 0 : k - 1;
        const double b = x[ti(k0)];
        h = 2.0 * (x[qi(k0 + 1, j)] - x[qi(k0, j)]);
        c = a_[j] * b * b;
      } else {
        const double a = x[ti(k - 1)];
        const double b = x[ti(k)];
        const double d1 = x[qi(k, j)] - x[qi(k - 1, j)];
        const double d2 = x[qi(k + 1, j)] - x[qi(k, j)];
        h = d2 * a - d1 * b;
        c = 0.5 * a_[j] * a * b * (a + b);
      }
      g[r++] = s * (h - c);
      g[r++] = s * (h + c);
    }
  }
  return g.allFinite();
}

bool CoupledPathProblem::jacobian_values(ConstVectorRef x, bool new_x, VectorRef v) noexcept {
  if (m_in_ > 0 && !in_.jacobian_values(x.head(nq_), new_x, v.head(j_in_))) return false;
  int e = j_in_;
  for (int k = 0; k + 1 < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      const double s = sv_[idx(k, j)];
      for (int sign = -1; sign <= 1; sign += 2) {
        v[e++] = -s;
        v[e++] = s;
        v[e++] = s * sign * v_[j];
      }
    }
  }
  for (int k = 0; k < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      const double s = sa_[idx(k, j)];
      for (int sign = -1; sign <= 1; sign += 2) {
        if (k == 0 || k == n_ - 1) {
          const double b = x[ti(k == 0 ? 0 : k - 1)];
          v[e++] = -2.0 * s;
          v[e++] = 2.0 * s;
          v[e++] = s * sign * 2.0 * a_[j] * b;
        } else {
          const double a = x[ti(k - 1)];
          const double b = x[ti(k)];
          const double d1 = x[qi(k, j)] - x[qi(k - 1, j)];
          const double d2 = x[qi(k + 1, j)] - x[qi(k, j)];
          const double ha = 0.5 * a_[j];
          v[e++] = s * b;
          v[e++] = -s * (a + b);
          v[e++] = s * a;
          v[e++] = s * (d2 + sign * ha * (2.0 * a * b + b * b));
          v[e++] = s * (-d1 + sign * ha * (a * a + 2.0 * a * b));
        }
      }
    }
  }
  return v.allFinite();
}

bool CoupledPathProblem::hessian_values(ConstVectorRef x, bool new_x, double objective_factor,
                                        ConstVectorRef lambda, bool new_lambda,
                                        VectorRef v) noexcept {
  if (!in_.hessian_values(x.head(nq_), new_x, objective_factor, lambda.head(m_in_), new_lambda,
                          v.head(h_in_))) {
    return false;
  }
  int e = h_in_;
  const int acc0 = m_in_ + 12 * (n_ - 1);
  for (int k = 0; k < n_; ++k) {
    auto lam = [&](int j, int sign) { return lambda[acc0 + 12 * k + 2 * j + (sign > 0)]; };
    if (k == 0 || k == n_ - 1) {
      double tt = 0.0;
      for (int j = 0; j < 6; ++j) {
        // Row s: 2 d + s a_j b^2, so d2/db2 = 2 s a_j.
        tt += sa_[idx(k, j)] * (lam(j, 1) - lam(j, -1)) * 2.0 * a_[j];
      }
      v[e++] = tt;
      continue;
    }
    const double a = x[ti(k - 1)];
    const double b = x[ti(k)];
    double aa = 0.0, bb = 0.0, ab = 0.0;
    const int cross = e + 3;
    for (int j = 0; j < 6; ++j) {
      const double s = sa_[idx(k, j)];
      // Row s = h + s c with h bilinear in (q, dt) and c = a_j/2 (a^2 b + a b^2).
      const double wc = s * (lam(j, 1) - lam(j, -1)) * a_[j];
      aa += wc * b;
      bb += wc * a;
      ab += wc * (a + b);
      const double wh = s * (lam(j, 1) + lam(j, -1));
      v[cross + 4 * j + 0] = wh;   // d2h / (da dq_{k+1})
      v[cross + 4 * j + 1] = -wh;  // d2h / (da dq_k)
      v[cross + 4 * j + 2] = -wh;  // d2h / (db dq_k)
      v[cross + 4 * j + 3] = wh;   // d2h / (db dq_{k-1})
    }
    v[e++] = aa;
    v[e++] = bb;
    v[e++] = ab;
    e += 24;
  }
  return v.allFinite();
}

void CoupledPathProblem::limit_ratios(const Eigen::VectorXd& x, double& vr, double& ar) const {
  vr = 0.0;
  ar = 0.0;
  for (int k = 0; k + 1 < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      vr = std::max(vr, std::abs(x[qi(k + 1, j)] - x[qi(k, j)]) / (v_[j] * x[ti(k)]));
    }
  }
  for (int k = 0; k < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      double acc = 0.0;
      if (k == 0 || k == n_ - 1) {
        const int k0 = k == 0 ? 0 : k - 1;
        const double b = x[ti(k0)];
        acc = 2.0 * std::abs(x[qi(k0 + 1, j)] - x[qi(k0, j)]) / (b * b);
      } else {
        const double a = x[ti(k - 1)];
        const double b = x[ti(k)];
        const double v1 = (x[qi(k, j)] - x[qi(k - 1, j)]) / a;
        const double v2 = (x[qi(k + 1, j)] - x[qi(k, j)]) / b;
        acc = std::abs(v2 - v1) / (0.5 * (a + b));
      }
      ar = std::max(ar, acc / a_[j]);
    }
  }
}

Trajectory joint_trajectory(const std::vector<JointVector>& q,
                            const std::vector<Isometry3>& targets) {
  if (q.size() != targets.size()) {
    std::string m = "joint_trajectory: expected as many joint vectors as targets (";
    m.append(std::to_string(targets.size())).append("), got ").append(std::to_string(q.size()));
    throw std::invalid_argument(m);
  }
  Trajectory t;
  t.waypoints.resize(q.size());
  for (std::size_t k = 0; k < q.size(); ++k) {
    t.waypoints[k].q = q[k];
    t.waypoints[k].pose_BT = pose_to_vector(targets[k]);
  }
  return t;
}

CoupledTimingResult solve_path_coupled(const RobotModel& model,
                                       const std::vector<Isometry3>& targets,
                                       const PathSolveOptions& options,
                                       const CoupledTimingOptions& timing) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = targets.size();
  if (n < 2) misuse("at least 2 targets", std::to_string(n));
  if (!(timing.time_weight > 0.0) || !std::isfinite(timing.time_weight)) {
    misuse("time_weight > 0", num(timing.time_weight));
  }
  if (timing.max_iterations < 1)
    misuse("max_iterations >= 1", std::to_string(timing.max_iterations));
  if (!(timing.tolerance > 0.0)) misuse("tolerance > 0", num(timing.tolerance));
  if (options.allow_partial) misuse("allow_partial = false", "true");
  if (!options.run_stage2) misuse("run_stage2 = true", "false");
  RetimeOptions ro = timing.retime;
  if (ro.robot == nullptr) ro.robot = &model;
  const JointVector& v_max = ro.max_velocity;
  const JointVector& a_max = ro.max_acceleration;
  for (int j = 0; j < 6; ++j) {
    if (!(v_max[j] > 0.0) || !std::isfinite(v_max[j])) {
      misuse("retime.max_velocity > 0", "joint " + std::to_string(j + 1) + " = " + num(v_max[j]));
    }
    if (!(a_max[j] > 0.0) || !std::isfinite(a_max[j])) {
      misuse("retime.max_acceleration > 0",
             "joint " + std::to_string(j + 1) + " = " + num(a_max[j]));
    }
  }
  if (!ro.segment_tcp_speed.empty() && ro.segment_tcp_speed.size() != n - 1) {
    misuse("retime.segment_tcp_speed of size " + std::to_string(n - 1),
           std::to_string(ro.segment_tcp_speed.size()));
  }

  CoupledTimingResult out;
  // ---- warm start: the two-stage answer
  out.warm_start = solve_path(model, targets, options);
  if (!out.warm_start.ok()) {
    out.status = out.warm_start.status;
    out.message = "warm start (two-stage solve): " + out.warm_start.message;
    out.failed_index = out.warm_start.failed_index;
    return out;
  }
  out.two_stage_timing = retime(joint_trajectory(out.warm_start.q, targets), ro);
  out.statistics.warm_start_seconds = seconds_since(t0);
  if (!out.two_stage_timing.ok()) {
    out.status = PathSolveStatus::kSolverFailure;
    out.message = "two-stage retiming: " + out.two_stage_timing.message;
    return out;
  }
  std::vector<double> dt0(n - 1), dt_min(n - 1);
  const std::vector<Waypoint>& timed = out.two_stage_timing.trajectory.waypoints;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    double cap = kInfinity;
    if (!ro.segment_tcp_speed.empty()) {
      cap = ro.segment_tcp_speed[k];
    } else if (ro.max_tcp_speed) {
      cap = *ro.max_tcp_speed;
    }
    const double chord = (targets[k + 1].translation() - targets[k].translation()).norm();
    dt_min[k] = std::max(kMinStepTime, std::isfinite(cap) ? chord / cap : 0.0);
    dt0[k] = std::max(dt_min[k], *timed[k + 1].t - *timed[k].t);
  }

  make_feasible(out.warm_start.q, v_max, a_max, dt0);

  // ---- the coupled NLP
  const auto t1 = std::chrono::steady_clock::now();
  PathProblemOptions po = options.problem;
  po.free_z_range = options.stage1.free_z_range;
  po.speed_slack = 1.0;
  po.max_velocity = v_max;
  po.X_FT = options.stage1.X_FT;
  const std::vector<double> inert(n - 1, kInertStepTime);
  PathProblem inner(model, targets, out.warm_start.q, inert, po, true);
  CoupledPathProblem problem(inner, dt0, dt_min, v_max, a_max, timing.time_weight);
  out.statistics.variables = problem.num_variables();
  out.statistics.constraints = problem.num_constraints();

  SolverOptions so;
  so.tolerance = timing.tolerance;
  so.constraint_tolerance = 1e-8;
  so.max_iterations = timing.max_iterations;
  so.print_level = options.print_level;
  so.hessian = HessianMode::kExact;
  // The start is feasible (make_feasible) and the two-stage answer is close to the optimum.
  // mu_max 1e-3: uncapped, the adaptive oracle raises the barrier to 1e5 on the first
  // iterations from this start (the time objective and the cubic acceleration rows), and the
  // iterates wander off.
  detail::set_warm_start_ipopt_options(so, 1e-4, 1e-3);
  so.number_options["acceptable_tol"] = 1e-5;
  const std::unique_ptr<NlpSolver> solver = make_solver("ipopt");
  const SolveResult r = solver->solve(problem, so);
  out.statistics.nlp_seconds = seconds_since(t1);
  out.statistics.iterations = r.iterations;
  out.statistics.solver_status = std::string(to_string(r.status));

  std::vector<JointVector> q(n);
  for (std::size_t k = 0; k < n; ++k) q[k] = r.x.segment<6>(6 * static_cast<Eigen::Index>(k));
  problem.limit_ratios(r.x, out.statistics.max_velocity_ratio,
                       out.statistics.max_acceleration_ratio);
  if (!succeeded(r.status)) {
    out.status = (r.status == SolveStatus::kMaxIterations || r.status == SolveStatus::kMaxTime)
                     ? PathSolveStatus::kIterationLimit
                     : PathSolveStatus::kSolverFailure;
    out.message = "coupled NLP did not converge: " + r.message;
    return out;
  }
  out.margins = inner.margins(q);
  std::string why;
  const int bad = detail::first_violation(out.margins, po, options.check_slack, why);
  if (bad >= 0) {
    out.status = PathSolveStatus::kSolverFailure;
    out.failed_index = static_cast<std::size_t>(bad);
    out.message = why + " after the coupled NLP reported success (" + r.message + ")";
    return out;
  }
  constexpr double kRatioSlack = 1e-6;
  if (out.statistics.max_velocity_ratio > 1.0 + kRatioSlack ||
      out.statistics.max_acceleration_ratio > 1.0 + kRatioSlack) {
    out.status = PathSolveStatus::kSolverFailure;
    out.message = "coupled NLP: finite-difference limits missed (speed ratio " +
                  num(out.statistics.max_velocity_ratio) + ", acceleration ratio " +
                  num(out.statistics.max_acceleration_ratio) + ")";
    return out;
  }
  out.step_times.resize(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    out.step_times[k] = r.x[6 * static_cast<Eigen::Index>(n) + static_cast<Eigen::Index>(k)];
    out.nlp_duration += out.step_times[k];
    // The speed ratio of the margins is the coupled one (the inner step rows were inert).
    double ratio = 0.0;
    for (int j = 0; j < 6; ++j) {
      ratio = std::max(ratio, std::abs(q[k + 1][j] - q[k][j]) / (v_max[j] * out.step_times[k]));
    }
    out.margins[k + 1].speed_ratio = ratio;
  }

  // ---- the output timing, proven at 1 kHz
  const auto t2 = std::chrono::steady_clock::now();
  out.timing = retime(joint_trajectory(q, targets), ro);
  out.statistics.retime_seconds = seconds_since(t2);
  if (!out.timing.ok()) {
    out.status = PathSolveStatus::kSolverFailure;
    out.message = "retiming the coupled joints: " + out.timing.message;
    return out;
  }
  out.q = std::move(q);
  out.status = PathSolveStatus::kSolved;
  out.message = "solved";
  return out;
}

}  // namespace urcam::solvers
