// Jerk-limited retiming through Ipopt: urcam::retime's time-optimal profile as the upper bound
// and warm start, the smooth-profile NLP of retime_jerk.hpp on the rows that can bind (added
// while Ipopt's answer breaks one), then the output timed and checked at 1 kHz.
#include "urcam/solvers/retime_jerk.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>

namespace urcam::solvers {
namespace {

// Uniform scalings of the solved profile tried before giving up.
constexpr int kMaxScalePasses = 8;
// Bisection steps on the scale after the passes (non-zero boundary speeds only).
constexpr int kBisectionSteps = 8;
// Smallest total scale of the profile tried (durations grow like 1 / sqrt(scale): 30x here).
constexpr double kMinScale = 1e-3;
// Rows given to Ipopt at first (JerkSplineProblem::screen_rows at the start point): at each
// check point the acceleration and jerk rows within this fraction of the point's largest (the
// joints that lead there), and every row at >= kScreenAbsolute of its bound. The others are
// checked on Ipopt's answer and added when they reach kAddThreshold. On the anchor: 428 of
// 1 287 rows and one solve; the wave path of the tests at jmax 5 needs a second solve.
constexpr double kScreenRelative = 0.7;
constexpr double kScreenAbsolute = 0.5;
constexpr double kAddThreshold = 0.9;
// Ipopt solves with added rows before the answer is taken as it is (and checked and scaled).
constexpr int kMaxRounds = 6;
// How far (relative, in b) the answer may rise above b* at its grid points without another
// solve (the final check and scale then decide; at most ~5 % of duration). The fillet weld
// job's 23 % is solved again.
constexpr double kLazyTolerance = 1.1;
// default_breaks: at least and at most this many spans, none shorter than this fraction of the
// mean path piece.
constexpr std::size_t kMinSpans = 17;
constexpr std::size_t kMaxSpans = 1997;
constexpr double kMinSpanFraction = 0.1;

JerkRetimeResult invalid(std::string message) {
  JerkRetimeResult out;
  out.timing.status = RetimeStatus::kInvalidInput;
  out.timing.message = std::move(message);
  return out;
}

}  // namespace

std::vector<double> default_breaks(const JointSpline& spline) {
  const std::vector<double>& knots = spline.knots();
  const double mean = 1.0 / static_cast<double>(knots.size() - 1);
  // Every path knot, but not one closer than a tenth of the mean piece to the last kept (tiny
  // pieces would only make the spline ill-conditioned).
  std::vector<double> breaks = {0.0};
  for (std::size_t k = 1; k + 1 < knots.size(); ++k) {
    if (knots[k] - breaks.back() >= kMinSpanFraction * mean &&
        1.0 - knots[k] >= kMinSpanFraction * mean) {
      breaks.push_back(knots[k]);
    }
  }
  breaks.push_back(1.0);
  if (breaks.size() - 1 > kMaxSpans) {
    // Every stride-th boundary.
    const std::size_t stride = (breaks.size() - 2) / kMaxSpans + 1;
    std::vector<double> kept = {0.0};
    for (std::size_t k = stride; k + 1 < breaks.size(); k += stride) kept.push_back(breaks[k]);
    kept.push_back(1.0);
    breaks = std::move(kept);
  }
  // Short paths: halve the longest span until there are enough.
  while (breaks.size() - 1 < kMinSpans) {
    std::size_t longest = 0;
    for (std::size_t l = 1; l + 1 < breaks.size(); ++l) {
      if (breaks[l + 1] - breaks[l] > breaks[longest + 1] - breaks[longest]) longest = l;
    }
    breaks.insert(breaks.begin() + static_cast<std::ptrdiff_t>(longest) + 1,
                  0.5 * (breaks[longest] + breaks[longest + 1]));
  }
  return breaks;
}

JerkRetimeResult retime_with_jerk(const Trajectory& path, const RetimeOptions& options,
                                  const JerkRetimeOptions& jerk) {
  if (!options.max_jerk) return invalid("max_jerk: expected jerk limits, got none");
  if (!(jerk.jerk_margin >= 0.0 && jerk.jerk_margin < 0.5)) {
    return invalid("jerk_margin: expected a value in [0, 0.5), got " +
                   std::to_string(jerk.jerk_margin));
  }
  if (jerk.control_points != 0 && jerk.control_points < 8) {
    return invalid("control_points: expected 0 (automatic) or >= 8, got " +
                   std::to_string(jerk.control_points));
  }
  if (jerk.points_per_span < 1) {
    return invalid("points_per_span: expected >= 1, got " + std::to_string(jerk.points_per_span));
  }
  JerkRetimeResult out;
  // Warm start and upper bound: the time-optimal profile without jerk limits (validates the
  // input too).
  RetimeOptions check = options;
  check.sample_period = 0.0;
  RetimeResult w = retime(path, check);
  if (!w.ok()) {
    out.timing = std::move(w);
    return out;
  }
  out.warm_start_duration = w.stats.duration;
  const JointSpline spline = retime_path_spline(path, options.knots);
  const std::vector<double> breaks =
      jerk.control_points == 0 ? default_breaks(spline) : std::vector<double>{};
  const int control_points =
      jerk.control_points == 0 ? static_cast<int>(breaks.size()) + 2 : jerk.control_points;
  JerkSplineProblem problem(spline, options, w.grid_b, control_points, jerk.points_per_span,
                            jerk.jerk_margin, breaks);
  out.control_points = control_points;
  out.candidate_rows = problem.candidate_rows();
  SolverOptions so;
  so.tolerance = jerk.tolerance;
  so.max_iterations = jerk.max_iterations;
  so.hessian = HessianMode::kExact;
  // From a feasible start a monotone barrier from mu = 1e-3 takes 8 iterations on the anchor
  // (the adaptive barrier 12, each ~2 ms, most of it MUMPS' and Ipopt's fixed cost per
  // iteration); the answer is checked and scaled to the limits afterwards anyway.
  so.string_options["mu_strategy"] = "monotone";
  so.number_options["mu_init"] = 1e-3;
  so.number_options["acceptable_tol"] = 10.0 * jerk.tolerance;
  so.int_options["acceptable_iter"] = 3;
  // MUMPS with approximate minimum degree and half its default workspace reserve (50 % instead
  // of 1000 %; Ipopt enlarges it if MUMPS runs short): 27 -> 18 ms on the anchor. The KKT system
  // is small (M + 2 x rows) and each factorization is dominated by fixed costs, of which the
  // workspace (allocated and touched per factorization) was the largest.
  so.int_options["mumps_pivot_order"] = 0;
  so.int_options["mumps_mem_percent"] = 50;
  const std::unique_ptr<NlpSolver> ipopt = make_solver("ipopt");
  problem.screen_rows(problem.initial_point(), kScreenRelative, kScreenAbsolute);
  SolveResult sr;
  for (int round = 0; round < kMaxRounds; ++round) {
    sr = ipopt->solve(problem, so);
    out.iterations += sr.iterations;
    out.solve_seconds += sr.solve_time_seconds;
    out.constraint_rows = problem.num_constraints();
    out.rounds = round + 1;
    if (!succeeded(sr.status)) break;
    // A grid point of b* a little below the answer is left to the final check and scale: b*
    // is itself a conservative discretisation (at N = 100 the anchor's answer rises 5.7 % above
    // it at a kink and holds every limit; a second solve made it 0.6 % slower).
    if (problem.max_row_value(sr.x) <= 1.0 + 1e-6 &&
        problem.max_row_value(sr.x, true) <= kLazyTolerance) {
      break;
    }
    // A row left out binds: add every row near its bound and solve again from this answer.
    if (problem.activate_rows(sr.x, kAddThreshold) == 0) break;
    problem.set_start(sr.x);
  }
  out.solve_status = sr.status;
  if (!succeeded(sr.status)) {
    out.timing.status = RetimeStatus::kInfeasible;
    out.timing.message = "jerk-limited retiming: Ipopt stopped with " +
                         std::string(to_string(sr.status)) + " after " +
                         std::to_string(sr.iterations) + " iterations (" + sr.message + ")";
    return out;
  }
  std::vector<double> solved(sr.x.data(), sr.x.data() + sr.x.size());
  for (double& v : solved) v *= problem.control_scale();
  // Ipopt may sit a relative 1e-8 outside a bound; the ends are exact.
  solved.front() = w.grid_b.front();
  solved.back() = w.grid_b.back();
  const double floor_c = problem.control_scale() * problem.variable_bounds().lower[1];
  for (std::size_t i = 1; i + 1 < solved.size(); ++i) solved[i] = std::max(solved[i], floor_c);
  // Checks run without the resampled rows; the last timing adds them when asked for.
  const auto time_with = [&](const std::vector<double>& c) {
    return retime_with_speed_spline(path, check, SpeedSpline(c, breaks));
  };
  out.timing = time_with(solved);
  // The rows hold at the check points only. Scaling the inner control points by k < 1 scales
  // b, so the joint accelerations by k, speeds by sqrt(k) and jerks by k^1.5 (exactly so with
  // rest ends): one scale makes the output hold the limits between them too.
  // In the units of the scale k: velocity and TCP speed go like sqrt(k).
  const auto excess_of = [](const RetimeStats& st) {
    return std::max({st.max_acceleration_ratio, st.max_velocity_ratio * st.max_velocity_ratio,
                     st.max_tcp_speed_ratio_1khz * st.max_tcp_speed_ratio_1khz,
                     st.max_jerk_ratio_1khz});
  };
  const auto needed_scale = [](const RetimeStats& st) {
    double k = 1.0;
    if (st.max_acceleration_ratio > 0.0) k = std::min(k, 1.0 / st.max_acceleration_ratio);
    if (st.max_velocity_ratio > 0.0) {
      k = std::min(k, 1.0 / (st.max_velocity_ratio * st.max_velocity_ratio));
    }
    if (st.max_tcp_speed_ratio_1khz > 0.0) {
      k = std::min(k, 1.0 / (st.max_tcp_speed_ratio_1khz * st.max_tcp_speed_ratio_1khz));
    }
    if (st.max_jerk_ratio_1khz > 0.0) {
      k = std::min(k, std::pow(st.max_jerk_ratio_1khz, -2.0 / 3.0));
    }
    return k;
  };
  // The ends stay the boundary speeds asked for; a limit broken next to a non-zero end then
  // shows as a remaining excess below.
  const auto scale_inner = [&solved](double k, std::vector<double>& c) {
    c.front() = solved.front();
    c.back() = solved.back();
    for (std::size_t i = 1; i + 1 < solved.size(); ++i) c[i] = k * solved[i];
  };
  double k_ok = 1.0;   // total scale of `c`
  double k_bad = 1.0;  // the smallest total scale known to break a limit
  std::vector<double> c = solved;
  for (int pass = 0; pass < kMaxScalePasses && out.timing.ok(); ++pass) {
    if (excess_of(out.timing.stats) <= 1.0) break;
    if (k_ok < kMinScale) break;
    out.scaled_passes = pass + 1;
    k_bad = k_ok;
    k_ok *= (1.0 - 1e-6) * needed_scale(out.timing.stats);
    scale_inner(k_ok, c);
    out.timing = time_with(c);
  }
  // With non-zero boundary speeds the scale is not exact: bisect between the last profile that
  // holds and the last that does not, unless the one that holds is within 0.1 % already.
  if (out.scaled_passes > 0 && out.timing.ok() && excess_of(out.timing.stats) <= 1.0 &&
      needed_scale(out.timing.stats) > 1.001) {
    std::vector<double> trial(c.size());
    for (int step = 0; step < kBisectionSteps && k_bad > k_ok * (1.0 + 1e-4); ++step) {
      const double mid = 0.5 * (k_ok + k_bad);
      scale_inner(mid, trial);
      RetimeResult t = time_with(trial);
      if (t.ok() && excess_of(t.stats) <= 1.0) {
        k_ok = mid;
        c = trial;
        out.timing = std::move(t);
      } else {
        k_bad = mid;
      }
    }
  }
  out.profile_scale = k_ok;
  if (out.timing.ok() && excess_of(out.timing.stats) > 1.0) {
    // Never hand out a profile that breaks a limit (retime_with_speed_spline reports, not
    // enforces).
    out.timing.status = RetimeStatus::kInfeasible;
    out.timing.message = "jerk-limited retiming: the profile still exceeds a limit by a factor " +
                         std::to_string(excess_of(out.timing.stats)) + " after " +
                         std::to_string(out.scaled_passes) +
                         " uniform scalings (non-zero boundary speeds are kept as asked)";
    return out;
  }
  if (out.timing.ok() && options.sample_period > 0.0) {
    out.timing = retime_with_speed_spline(path, options, SpeedSpline(c, breaks));
  }
  if (out.timing.ok()) out.profile = c;
  return out;
}

}  // namespace urcam::solvers
