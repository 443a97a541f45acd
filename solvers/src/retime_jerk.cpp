// Jerk-limited retiming through Ipopt: the NLP of retime_jerk.hpp with exact derivatives, warm
// started from urcam::retime's time-optimal profile.
#include "urcam/solvers/retime_jerk.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace urcam::solvers {
namespace {

constexpr int kLambdaCount = 3;
constexpr double kLambda[kLambdaCount] = {0.0, 0.5, 1.0};
// Uniform scalings of the solved profile tried before giving up (each divides b by the excess).
constexpr int kMaxScalePasses = 8;
// Bisection steps on the scale after the passes (each a retime_with_profile, ~1-4 ms at N = 2400).
constexpr int kBisectionSteps = 8;
// Smallest total scale of the profile tried (durations grow like 1 / sqrt(scale): 30x here).
constexpr double kMinScale = 1e-3;

}  // namespace

JerkRetimeProblem::JerkRetimeProblem(const JointSpline& spline, const RetimeOptions& o,
                                     std::vector<double> warm_start, double jerk_margin)
    : start_(std::move(warm_start)) {
  if (start_.size() < 3) {
    throw std::invalid_argument("expected a warm start of at least 3 values, got " +
                                std::to_string(start_.size()));
  }
  if (!o.max_jerk) throw std::invalid_argument("expected max_jerk, got none");
  n_ = static_cast<int>(start_.size()) - 1;
  ds_ = 1.0 / n_;
  const auto n = static_cast<std::size_t>(n_);
  std::vector<double> mid_alpha(n * kNumJoints), mid_beta(n * kNumJoints);
  JointVector q, dq, ddq;
  const double inv2ds = 0.5 / ds_;
  for (std::size_t i = 0; i < n; ++i) {
    for (int l = 0; l < kLambdaCount; ++l) {
      const double s = std::min((static_cast<double>(i) + kLambda[l]) * ds_, 1.0);
      spline.evaluate(s, q, dq, ddq);
      for (int j = 0; j < kNumJoints; ++j) {
        const double alpha = -dq[j] * inv2ds + ddq[j] * (1.0 - kLambda[l]);
        const double beta = dq[j] * inv2ds + ddq[j] * kLambda[l];
        // With 0 < b <= b* the row is at most |alpha| b*_i + |beta| b*_i+1: rows that cannot
        // reach the limit are left out (most of them), which keeps Ipopt's KKT system small.
        // Inner intervals get no midpoint row: the acceleration there is within O(ds^2) of the
        // mean of the two end rows (q' and q'' are smooth in s), the closed-form check of the
        // output bounds it exactly, and the rows are a quarter fewer (42 728 of 56 894, anchor).
        const double a_s = alpha / o.max_acceleration[j];
        const double b_s = beta / o.max_acceleration[j];
        const bool end_interval = i == 0 || i + 1 == n;
        if ((l != 1 || end_interval) &&
            std::abs(a_s) * start_[i] + std::abs(b_s) * start_[i + 1] > 1.0) {
          acc_rows_.push_back({static_cast<int>(i), a_s, b_s});
        }
        if (l == 1) {
          mid_alpha[i * kNumJoints + static_cast<std::size_t>(j)] = alpha;
          mid_beta[i * kNumJoints + static_cast<std::size_t>(j)] = beta;
        }
      }
    }
  }
  jerk_rows_.reserve((n + 1) * kNumJoints);
  for (std::size_t p = 1; p < n; ++p) {
    for (int j = 0; j < kNumJoints; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const double kappa = 1.0 / ((1.0 - jerk_margin) * (*o.max_jerk)[j] * ds_);
      JerkRow row;
      row.i0 = static_cast<int>(p) - 1;
      row.r = 1;
      row.c[0] = -mid_alpha[(p - 1) * kNumJoints + jj] * kappa;
      row.c[1] = (mid_alpha[p * kNumJoints + jj] - mid_beta[(p - 1) * kNumJoints + jj]) * kappa;
      row.c[2] = mid_beta[p * kNumJoints + jj] * kappa;
      add_jerk_row(row);
    }
  }
  // End intervals: from rest the acceleration grows ~ t^2 to A at the midpoint, reached after
  // ds sqrt(2) / sqrt(b_inner): the jerk there is 2 A / t = sqrt(2) A sqrt(b_inner) / ds.
  for (int e = 0; e < 2; ++e) {
    const std::size_t i = e == 0 ? 0 : n - 1;
    for (int j = 0; j < kNumJoints; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const double kappa = std::sqrt(2.0) / ((1.0 - jerk_margin) * (*o.max_jerk)[j] * ds_);
      JerkRow row;
      if (e == 0) {
        row.i0 = 0;
        row.r = 1;
        row.c[0] = mid_alpha[i * kNumJoints + jj] * kappa;
        row.c[1] = mid_beta[i * kNumJoints + jj] * kappa;
      } else {
        row.i0 = n_ - 2;
        row.r = 1;
        row.c[1] = mid_alpha[i * kNumJoints + jj] * kappa;
        row.c[2] = mid_beta[i * kNumJoints + jj] * kappa;
      }
      add_jerk_row(row);
    }
  }
}

void JerkRetimeProblem::add_jerk_row(const JerkRow& row) {
  // Bound over 0 < b <= b*: (sum |c_k| b*_k) sqrt(b*_r); rows below 1 cannot bind.
  double bound = 0.0;
  for (int k = 0; k < 3; ++k) {
    bound += std::abs(row.c[k]) * start_[static_cast<std::size_t>(row.i0 + k)];
  }
  bound *= std::sqrt(start_[static_cast<std::size_t>(row.i0 + row.r)]);
  if (bound > 1.0) jerk_rows_.push_back(row);
}

int JerkRetimeProblem::num_variables() const { return n_ + 1; }

int JerkRetimeProblem::num_constraints() const {
  return static_cast<int>(acc_rows_.size() + jerk_rows_.size());
}

Bounds JerkRetimeProblem::variable_bounds() const {
  Bounds b;
  b.lower.resize(n_ + 1);
  b.upper.resize(n_ + 1);
  const double top = *std::max_element(start_.begin(), start_.end());
  for (int i = 0; i <= n_; ++i) {
    const double w = start_[static_cast<std::size_t>(i)];
    if (i == 0 || i == n_) {
      b.lower[i] = w;
      b.upper[i] = w;
    } else {
      b.upper[i] = w;
      b.lower[i] = std::min(1e-10 * top, 0.5 * w);
    }
  }
  return b;
}

Bounds JerkRetimeProblem::constraint_bounds() const {
  Bounds b;
  b.lower = Eigen::VectorXd::Constant(num_constraints(), -1.0);
  b.upper = Eigen::VectorXd::Constant(num_constraints(), 1.0);
  return b;
}

Eigen::VectorXd JerkRetimeProblem::starting_point() const {
  Eigen::VectorXd x(n_ + 1);
  // Inside the upper bound b*: the jerk-limited profile lies below it.
  for (int i = 0; i <= n_; ++i) {
    x[i] = (i == 0 || i == n_ ? 1.0 : 0.8) * start_[static_cast<std::size_t>(i)];
  }
  return x;
}

SparsityPattern JerkRetimeProblem::jacobian_sparsity() const {
  SparsityPattern p;
  int row = 0;
  for (const AccRow& a : acc_rows_) {
    p.add(row, a.i);
    p.add(row, a.i + 1);
    ++row;
  }
  for (const JerkRow& jr : jerk_rows_) {
    for (int k = 0; k < 3; ++k) p.add(row, jr.i0 + k);
    ++row;
  }
  return p;
}

SparsityPattern JerkRetimeProblem::hessian_sparsity() const {
  SparsityPattern p;
  for (int i = 0; i <= n_; ++i) p.add(i, i);
  for (int i = 0; i < n_; ++i) p.add(i + 1, i);
  return p;
}

bool JerkRetimeProblem::objective(ConstVectorRef x, bool /*new_x*/, double& f) {
  double t = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double s = std::sqrt(std::max(x[i], 0.0)) + std::sqrt(std::max(x[i + 1], 0.0));
    if (!(s > 0.0)) return false;
    t += 2.0 * ds_ / s;
  }
  f = t;
  return std::isfinite(f);
}

bool JerkRetimeProblem::objective_gradient(ConstVectorRef x, bool /*new_x*/, VectorRef grad) {
  grad.setZero();
  for (int i = 0; i < n_; ++i) {
    const double r0 = std::sqrt(std::max(x[i], 0.0));
    const double r1 = std::sqrt(std::max(x[i + 1], 0.0));
    const double s = r0 + r1;
    if (!(s > 0.0)) return false;
    const double c = -2.0 * ds_ / (s * s);
    // d sqrt(b) / db = 1 / (2 sqrt(b)); a zero b is a fixed rest end (its component is unused).
    if (r0 > 0.0) grad[i] += c * 0.5 / r0;
    if (r1 > 0.0) grad[i + 1] += c * 0.5 / r1;
  }
  return grad.allFinite();
}

bool JerkRetimeProblem::constraints(ConstVectorRef x, bool /*new_x*/, VectorRef g) {
  std::size_t row = 0;
  for (const AccRow& a : acc_rows_) {
    g[static_cast<Eigen::Index>(row++)] = a.alpha * x[a.i] + a.beta * x[a.i + 1];
  }
  for (const JerkRow& jr : jerk_rows_) {
    const double d = jr.c[0] * x[jr.i0] + jr.c[1] * x[jr.i0 + 1] + jr.c[2] * x[jr.i0 + 2];
    g[static_cast<Eigen::Index>(row++)] = d * std::sqrt(std::max(x[jr.i0 + jr.r], 0.0));
  }
  return true;
}

bool JerkRetimeProblem::jacobian_values(ConstVectorRef x, bool /*new_x*/, VectorRef v) {
  Eigen::Index e = 0;
  for (const AccRow& a : acc_rows_) {
    v[e++] = a.alpha;
    v[e++] = a.beta;
  }
  for (const JerkRow& jr : jerk_rows_) {
    const double rb = std::sqrt(std::max(x[jr.i0 + jr.r], 0.0));
    if (!(rb > 0.0)) return false;
    const double d = jr.c[0] * x[jr.i0] + jr.c[1] * x[jr.i0 + 1] + jr.c[2] * x[jr.i0 + 2];
    for (int k = 0; k < 3; ++k) v[e++] = jr.c[k] * rb + (k == jr.r ? d * 0.5 / rb : 0.0);
  }
  return true;
}

bool JerkRetimeProblem::hessian_values(ConstVectorRef x, bool /*new_x*/, double sigma,
                                       ConstVectorRef lambda, bool /*new_lambda*/, VectorRef v) {
  v.setZero();
  const Eigen::Index off = n_ + 1;  // entry (i + 1, i) is off + i
  for (int i = 0; i < n_; ++i) {
    const double r0 = std::sqrt(std::max(x[i], 0.0));
    const double r1 = std::sqrt(std::max(x[i + 1], 0.0));
    const double s = r0 + r1;
    if (!(s > 0.0)) return false;
    const double u0 = r0 > 0.0 ? 0.5 / r0 : 0.0;
    const double u1 = r1 > 0.0 ? 0.5 / r1 : 0.0;
    const double du0 = r0 > 0.0 ? -0.25 / (r0 * r0 * r0) : 0.0;
    const double du1 = r1 > 0.0 ? -0.25 / (r1 * r1 * r1) : 0.0;
    const double c2 = 4.0 * ds_ / (s * s * s);
    const double c1 = -2.0 * ds_ / (s * s);
    v[i] += sigma * (c2 * u0 * u0 + c1 * du0);
    v[i + 1] += sigma * (c2 * u1 * u1 + c1 * du1);
    v[off + i] += sigma * c2 * u0 * u1;
  }
  // The acceleration rows are linear; the jerk rows D(b) sqrt(b_q).
  auto row = static_cast<Eigen::Index>(acc_rows_.size());
  for (const JerkRow& jr : jerk_rows_) {
    const double l = lambda[row++];
    if (l == 0.0) continue;
    const int r = jr.i0 + jr.r;
    const double rb = std::sqrt(std::max(x[r], 0.0));
    if (!(rb > 0.0)) return false;
    const double d = jr.c[0] * x[jr.i0] + jr.c[1] * x[jr.i0 + 1] + jr.c[2] * x[jr.i0 + 2];
    v[r] += l * (jr.c[jr.r] / rb - 0.25 * d / (rb * rb * rb));
    for (int k = 0; k < 3; ++k) {
      if (k == jr.r || jr.c[k] == 0.0) continue;
      const int col = jr.i0 + k;
      // Lower-triangle entry (max, min) of the pair, which is (m + 1, m) with m = min.
      v[off + std::min(col, r)] += l * jr.c[k] * 0.5 / rb;
    }
  }
  return v.allFinite();
}

JerkRetimeResult retime_with_jerk(const Trajectory& path, const RetimeOptions& options,
                                  const JerkRetimeOptions& jerk) {
  JerkRetimeResult out;
  if (!options.max_jerk) {
    out.timing.status = RetimeStatus::kInvalidInput;
    out.timing.message = "max_jerk: expected jerk limits, got none";
    return out;
  }
  if (!(jerk.jerk_margin >= 0.0 && jerk.jerk_margin < 0.5)) {
    out.timing.status = RetimeStatus::kInvalidInput;
    out.timing.message =
        "jerk_margin: expected a value in [0, 0.5), got " + std::to_string(jerk.jerk_margin);
    return out;
  }
  if (options.grid_intervals < 2) {
    out.timing.status = RetimeStatus::kInvalidInput;
    out.timing.message = "grid_intervals: expected >= 2 with jerk limits, got " +
                         std::to_string(options.grid_intervals);
    return out;
  }
  // Warm start: the time-optimal profile without jerk limits (validates the input too).
  RetimeOptions warm = options;
  warm.sample_period = 0.0;
  RetimeResult w = retime(path, warm);
  if (!w.ok()) {
    out.timing = std::move(w);
    return out;
  }
  out.warm_start_duration = w.stats.duration;
  const JointSpline spline = retime_path_spline(path, options.knots);
  JerkRetimeProblem problem(spline, options, w.grid_b, jerk.jerk_margin);
  SolverOptions so;
  so.tolerance = jerk.tolerance;
  so.max_iterations = jerk.max_iterations;
  so.hessian = HessianMode::kExact;
  so.string_options["mu_strategy"] = "adaptive";
  // The result is scaled to the 1 kHz check anyway, so a looser tolerance than 1e-6 (with an
  // acceptable level above it) costs no duration: 28 iterations on the anchor at N = 2400 (34 to
  // 1e-6) and 31 at N = 10 000, each output as short or shorter than the 1e-6 one. (A monotone
  // barrier from mu 1e-2 with tol 1e-4 takes 19 iterations and gives 5.05 s at N = 2400, but 51
  // iterations and a 6 % longer trajectory at N = 10 000; see docs/retime.md.)
  so.number_options["acceptable_tol"] = 10.0 * jerk.tolerance;
  so.int_options["acceptable_iter"] = 3;
  // One back-solve per KKT solve unless its residual asks for refinement.
  so.int_options["min_refinement_steps"] = 0;
  // MUMPS with approximate minimum degree: 6.5 s instead of 10.5 s on the anchor (N = 2400,
  // then 56 894 rows of 2-3 entries each, so the KKT system was ~116 000 wide with the slacks).
  so.int_options["mumps_pivot_order"] = 0;
  const std::unique_ptr<NlpSolver> ipopt = make_solver("ipopt");
  const SolveResult sr = ipopt->solve(problem, so);
  out.solve_status = sr.status;
  out.iterations = sr.iterations;
  out.constraint_rows = problem.num_constraints();
  out.solve_seconds = sr.solve_time_seconds;
  if (!succeeded(sr.status)) {
    out.timing.status = RetimeStatus::kInfeasible;
    out.timing.message = "jerk-limited retiming: Ipopt stopped with " +
                         std::string(to_string(sr.status)) + " after " +
                         std::to_string(sr.iterations) + " iterations (" + sr.message + ")";
    return out;
  }
  std::vector<double> b(sr.x.data(), sr.x.data() + sr.x.size());
  // Ipopt may sit a relative 1e-8 outside a bound; the ends are exact.
  b.front() = w.grid_b.front();
  b.back() = w.grid_b.back();
  for (std::size_t i = 1; i + 1 < b.size(); ++i) b[i] = std::min(b[i], w.grid_b[i]);
  out.timing = retime_with_profile(path, options, b);
  // The grid model of the jerk is approximate (the 1 kHz samples see the acceleration steps at
  // grid points), and the acceleration rows sample each inner interval at its ends only.
  // Scaling the whole profile by c < 1 scales every joint acceleration by c, speed by sqrt(c)
  // and jerk by c to c^1.5, so a uniform scale makes the output hold the limits (at the cost of
  // time).
  // The jerk across an acceleration step scales like c (the 1 kHz samples straddle the step),
  // elsewhere like c^1.5: dividing by the excess converges from above in a few passes.
  const auto excess_of = [](const RetimeStats& st) {
    return std::max({st.max_acceleration_ratio, st.max_velocity_ratio * st.max_velocity_ratio,
                     st.max_jerk_ratio_1khz});
  };
  const std::vector<double> solved = b;
  // The ends stay the boundary speeds asked for (0, 0 rest to rest: scaling would keep them
  // anyway); a limit broken next to an end then shows as a remaining excess below.
  const auto scale_inner = [&solved](double c, std::vector<double>& out_b) {
    out_b.front() = solved.front();
    out_b.back() = solved.back();
    for (std::size_t i = 1; i + 1 < solved.size(); ++i) out_b[i] = c * solved[i];
  };
  double c_ok = 1.0;   // total scale of `b`
  double c_bad = 1.0;  // the smallest total scale known to break a limit
  for (int pass = 0; pass < kMaxScalePasses && out.timing.ok(); ++pass) {
    const double excess = excess_of(out.timing.stats);
    if (excess <= 1.0) break;
    // A limit that scaling does not fix (next to a non-zero boundary speed, which stays) would
    // only stretch the trajectory, and its 1 kHz check, without end: stop and report it.
    if (c_ok < kMinScale) break;
    out.scaled_passes = pass + 1;
    c_bad = c_ok;
    c_ok *= (1.0 - 1e-6) / excess;
    scale_inner(c_ok, b);
    out.timing = retime_with_profile(path, options, b);
  }
  // Dividing by the excess overshoots where the jerk scales like c^1.5 (the anchor at N = 10 000
  // ended at 0.82 of the jerk limit): bisect the scale between the last profile that holds and
  // the last that does not. Each step only replaces the output by a faster one that holds.
  if (out.scaled_passes > 0 && out.timing.ok() && excess_of(out.timing.stats) <= 1.0) {
    std::vector<double> trial(b.size());
    for (int k = 0; k < kBisectionSteps && c_bad > c_ok * (1.0 + 1e-4); ++k) {
      const double c = 0.5 * (c_ok + c_bad);
      scale_inner(c, trial);
      RetimeResult t = retime_with_profile(path, options, trial);
      if (t.ok() && excess_of(t.stats) <= 1.0) {
        c_ok = c;
        out.timing = std::move(t);
      } else {
        c_bad = c;
      }
    }
  }
  if (out.timing.ok() && excess_of(out.timing.stats) > 1.0) {
    // Never hand out a profile that breaks a limit (retime_with_profile reports, not enforces).
    out.timing.status = RetimeStatus::kInfeasible;
    out.timing.message = "jerk-limited retiming: the profile still exceeds a limit by a factor " +
                         std::to_string(excess_of(out.timing.stats)) + " after " +
                         std::to_string(out.scaled_passes) +
                         " uniform scalings (non-zero boundary speeds are kept as asked)";
  }
  return out;
}

}  // namespace urcam::solvers
