// Time-optimal retiming of a fixed joint path: forward-backward reachability in (b = sdot^2,
// a = sddot) on a uniform grid, with constraints that hold between the grid points too. See
// docs/retime.md for the method and the guarantee.
#include "urcam/core/retime.hpp"

#include "retime_internal.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace urcam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Per-joint values for coefficient-wise arithmetic (vectorised per-joint loops).
using JointArray = Eigen::Array<double, kNumJoints, 1>;
using JointMask = Eigen::Array<bool, kNumJoints, 1>;
/// Largest grid accepted (memory is ~40 doubles per interval).
constexpr std::size_t kMaxGridIntervals = 10'000'000;
/// Largest number of forward-backward passes while tightening interval limits.
constexpr int kMaxPasses = 60;
/// Most constraint points (cuts) added to one interval; past it the interval's limits are scaled.
constexpr std::size_t kMaxCuts = 8;
/// Cuts after which an interval that is still over also has its limits scaled by the excess.
constexpr std::size_t kCutsBeforeScaling = 2;
/// Relative distance below a velocity limit within which b counts as on the limit.
constexpr double kOnLimit = 1e-9;
/// Relative slack of the closed-form check: rounding of the spline and time-law evaluation.
constexpr double kCheckSlack = 1e-12;
/// Relative margin below the limit that a tightened interval aims at (costs ~1e-6 of duration
/// on the intervals that need it, saves passes).
constexpr double kShrinkMargin = 1e-6;
/// The same for the velocity limits, smaller because a velocity-type cap that binds is the process
/// speed itself, which must be held to 1e-6 relative (see process_speed_tolerance).
constexpr double kVelocityShrinkMargin = 1e-8;
/// Exponent g of the time law in the first and last grid interval when the path starts (ends) at
/// rest: b(s) = b_1 (s / ds)^g instead of linear. The clamped spline has q'(0) = 0, so the joint
/// acceleration there is b_1 (s/ds)^g (2c (1 + g/2) + d s (6 + 3g/2)) (q = q0 + c s^2 + d s^3):
/// bounded in closed form, and the interval takes ds / (sqrt(b_1) (1 - g/2)) instead of the
/// constant-sddot law's 2 ds / sqrt(b_1) with a 1.5x smaller b_1. g = 0.5 keeps the start of the
/// acceleration continuous (q_ddot ~ t^(2/3)).
constexpr double kEndExponent = 0.5;
/// Most resampled rows accepted.
constexpr double kMaxSamples = 1e8;

std::string number_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  // Shortest readable form with 9 significant digits: "-1", "0.05", "1e-12".
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

RetimeResult invalid(std::string message) {
  RetimeResult r;
  r.status = RetimeStatus::kInvalidInput;
  r.message = std::move(message);
  return r;
}

std::string check_limits(const char* name, const JointVector& v) {
  for (int j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(v[j]) || !(v[j] > 0.0)) {
      std::string m = name;
      m.append(": joint ").append(std::to_string(j + 1)).append(" is ");
      m.append(number_text(v[j])).append(", expected a finite value > 0");
      return m;
    }
  }
  return {};
}

/// Lines y = p + slope * x in the (x = b_i, y = b_i+1) plane, at most kCapacity, stored by
/// coordinate. The line values are never NaN or -0 (offsets are non-zero, the K bounds are
/// >= +0), so the maximum and minimum do not depend on the order in which they are reduced.
template <std::size_t kCapacity>
struct LineSet {
  std::array<double, kCapacity> p;
  std::array<double, kCapacity> slope;
  std::size_t n = 0;

  void push(double p0, double s0) {
    p[n] = p0;
    slope[n] = s0;
    ++n;
  }
  /// max_m p_m + slope_m x (-inf when empty).
  [[nodiscard]] double max_at(double x) const {
    return best_at(x, -kInf, [](double v, double m) { return v > m; });
  }
  /// min_m p_m + slope_m x (+inf when empty).
  [[nodiscard]] double min_at(double x) const {
    return best_at(x, kInf, [](double v, double m) { return v < m; });
  }
  /// The same with the first line that attains it (index 0 when empty), as one scan with a
  /// strict comparison finds it.
  [[nodiscard]] double max_at(double x, std::size_t& index) const {
    return best_at(
        x, -kInf, [](double v, double m) { return v > m; }, &index);
  }
  [[nodiscard]] double min_at(double x, std::size_t& index) const {
    return best_at(
        x, kInf, [](double v, double m) { return v < m; }, &index);
  }

 private:
  /// The extreme line value at x by the strict order `better` (start `none`): two interleaved
  /// running extremes (the comparisons of one chain wait on each other), the earlier index on a
  /// tie when `index` is asked for.
  template <class Better>
  [[nodiscard]] double best_at(double x, double none, Better better,
                               std::size_t* index = nullptr) const {
    double m0 = none;
    double m1 = none;
    std::size_t i0 = 0;
    std::size_t i1 = 0;
    std::size_t m = 0;
    for (; m + 1 < n; m += 2) {
      const double v0 = p[m] + slope[m] * x;
      const double v1 = p[m + 1] + slope[m + 1] * x;
      if (better(v0, m0)) {
        m0 = v0;
        i0 = m;
      }
      if (better(v1, m1)) {
        m1 = v1;
        i1 = m + 1;
      }
    }
    if (m < n) {
      const double v0 = p[m] + slope[m] * x;
      if (better(v0, m0)) {
        m0 = v0;
        i0 = m;
      }
    }
    const bool second = better(m1, m0) || (m1 == m0 && i1 < i0);
    if (index != nullptr) *index = second ? i1 : i0;
    return second ? m1 : m0;
  }
};

/// Path derivatives at one sample point of an interval, with the velocity weight
/// w = max_j (q'_j / vmax_j)^2 (and (|p'| / vmax_tcp)^2): the velocity limit is w b <= 1.
struct Sample {
  // User-provided (not "= default") so that the grid's O(N) samples are not zero-filled before
  // fill_sample writes them: value-initialising a vector of them memset 0.5 MB per call at
  // N = 2400.
  Sample() {}
  JointVector dq;
  JointVector ddq;
  double w = 0.0;
  double tcp = 0.0;  ///< |dp/ds| of the TCP (m per unit s), with a TCP speed limit
};

/// A constraint point added inside a grid interval (at lambda in [0, 1]) where the check found a
/// limit exceeded: a cutting plane of the interval's exact feasible set in (b_i, b_i+1).
struct Cut {
  double lam = 0.0;
  Sample p;
  std::uint32_t next = 0;  ///< the interval's next cut in Retimer::cut_pool_ (kNoCut: none)
};

/// The cuts of one interval, in the order they were added, as a list in Retimer::cut_pool_
/// (one pool for all intervals instead of a vector per interval).
struct CutList {
  std::uint32_t first = 0;
  std::uint32_t last = 0;
  std::uint32_t count = 0;
};

constexpr std::uint32_t kNoCut = std::numeric_limits<std::uint32_t>::max();

/// The largest velocity and acceleration ratios of one interval and where they occur.
struct Excess {
  double rv = 0.0;
  double ra = 0.0;
  double tcp = 0.0;  ///< the TCP speed part of rv (or a bound of it)
  double vel_s = 0.0;
  double acc_s = 0.0;
  bool vel_at_knot = false;  ///< vel_s is a spline knot inside the interval
  std::size_t vel_piece = 0;
  std::size_t acc_piece = 0;
};

/// The b_i, b_i+1 with which an interval last passed the check, and its ratios then; and the
/// b_i, b_i+1 of its last TCP speed search that found the cap held, with the ratio found.
struct Passed {
  double x = std::numeric_limits<double>::quiet_NaN();
  double y = std::numeric_limits<double>::quiet_NaN();
  double rv = 0.0;
  double ra = 0.0;
  double tcp_x = std::numeric_limits<double>::quiet_NaN();
  double tcp_y = std::numeric_limits<double>::quiet_NaN();
  double tcp_ratio = 0.0;
};

/// Per interval i: the samples at lambda = 0, 1/2, 1 share the grid-point samples. Stored in
/// path order (grid point i at 2 i, the midpoint of interval i at 2 i + 1): an interval's three
/// samples are adjacent in memory, and one allocation holds them all.
struct Grid {
  std::size_t n = 0;       // intervals
  double ds = 0.0;         // interval length in s
  std::vector<Sample> pt;  // 2 n + 1 samples

  [[nodiscard]] const Sample& at(std::size_t i) const { return pt[2 * i]; }
  [[nodiscard]] const Sample& mid(std::size_t i) const { return pt[2 * i + 1]; }
};

class Retimer {
 public:
  Retimer(const JointSpline& spline, const RetimeOptions& o) : spline_(spline), o_(o) {}

  /// Samples the path on the grid. O(N).
  void sample_grid() {
    const std::size_t n = o_.grid_intervals;
    g_.n = n;
    g_.ds = 1.0 / static_cast<double>(n);
    g_.pt.resize(2 * n + 1);
    std::size_t hint = 0;
    for (std::size_t i = 0; i <= n; ++i) {
      const double s = grid_s(i);
      hint = spline_.piece(s, hint);
      fill_sample(hint, s, g_.pt[2 * i]);
      if (i < n) {
        const double sm = s + 0.5 * g_.ds;
        hint = spline_.piece(sm, hint);
        fill_sample(hint, sm, g_.pt[2 * i + 1]);
      }
    }
    setup_end_laws();
    acc_scale_.assign(n, 1.0);
    vel_scale_.assign(n, 1.0);
    cuts_.assign(n, CutList{kNoCut, kNoCut, 0});
    cut_pool_.clear();
    dirty_.assign(n, 0);
    dirty_list_.clear();
    k_changed_.assign(n + 1, 0);
    passed_.assign(n, Passed{});
    kmin_.assign(n + 1, 0.0);
    kmax_.assign(n + 1, 0.0);
    b_.assign(n + 1, 0.0);
  }

  /// Whether interval 0 (end = 0) or N-1 (end = 1) uses the end law, and its cap on b_1 / b_N-1.
  [[nodiscard]] bool end_law(int end) const { return end_law_[end]; }

  /// One backward (controllable sets) and forward (greedy) pass. Returns false with
  /// failure_index_/failure_ when infeasible.
  bool solve() {
    const std::size_t n = g_.n;
    const double b_end = o_.end_path_speed * o_.end_path_speed;
    const double b_start = o_.start_path_speed * o_.start_path_speed;
    kmin_[n] = b_end;
    kmax_[n] = b_end;
    if (g_.at(n).w * b_end > 1.0) return fail(n, "the end path speed exceeds the velocity limits");
    // After the first pass, only what the new cuts and scales change is recomputed: K_i depends
    // on K_i+1 and interval i's lines, b_i+1 on b_i, K_i+1 and interval i's lines, so an
    // interval that is not dirty and whose inputs came out bit-identical keeps its values (the
    // same as a full pass gives).
    const bool incremental = solved_;
    for (std::size_t i = n; i-- > 0;) {
      if (incremental && !dirty_[i] && !k_changed_[i + 1]) {
        k_changed_[i] = 0;
        continue;
      }
      const double kmin = kmin_[i];
      const double kmax = kmax_[i];
      if (!backward_step(i)) return false;
      k_changed_[i] = (kmin_[i] != kmin || kmax_[i] != kmax) ? 1 : 0;
    }
    bool b_changed = true;
    if (!incremental || k_changed_[0]) {
      if (b_start > kmax_[0] * (1 + 1e-12) || b_start < kmin_[0] * (1 - 1e-12)) {
        return fail(0, "the start path speed is outside what the limits allow");
      }
      const double before = b_[0];
      b_[0] = std::clamp(b_start, kmin_[0], kmax_[0]);
      b_changed = !incremental || b_[0] != before;
    } else {
      b_changed = false;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (incremental && !b_changed && !dirty_[i] && !k_changed_[i + 1]) continue;
      const double before = b_[i + 1];
      forward_step(i);
      b_changed = b_[i + 1] != before;
    }
    b_[n] = b_end;
    solved_ = true;
    for (const std::size_t i : dirty_list_) dirty_[i] = 0;
    dirty_list_.clear();
    return true;
  }

  /// Backward step: the controllable set K_i from K_i+1. False when infeasible.
  bool backward_step(std::size_t i) {
    const std::size_t n = g_.n;
    if (i == n - 1 && end_law_[1]) {
      kmin_[i] = 0.0;
      kmax_[i] = end_cap_[1];
      return true;
    }
    if (i == 0 && end_law_[0]) {
      if (kmin_[1] > end_cap_[0]) return fail(1, "no feasible path speed after the start");
      kmin_[0] = 0.0;
      kmax_[0] = 0.0;
      return true;
    }
    double xcap = kInf;
    build_lines(i, xcap);
    double xlo = 0.0;
    double xhi = xcap;
    lower_.push(kmin_[i + 1], 0.0);
    upper_.push(kmax_[i + 1], 0.0);
    if (kmin_[i + 1] == 0.0) {
      // The origin is feasible, so the feasible x form [0, xhi] and h(x) = min upper - max
      // lower is concave with h(0) >= 0: Newton steps from the right on the active pair reach
      // its largest root exactly in a few O(m) steps (each pair's root bounds it from above).
      if (!(xhi < kInf)) xhi = 1e100;
      bool found = false;
      for (int iter = 0; iter < 200; ++iter) {
        std::size_t lo = 0;
        std::size_t up = 0;
        const double lmax = lower_.max_at(xhi, lo);
        const double umin = upper_.min_at(xhi, up);
        if (umin - lmax >= -1e-13 * (std::abs(umin) + std::abs(lmax))) {
          found = true;
          break;
        }
        const double dslope = lower_.slope[lo] - upper_.slope[up];
        const double next = dslope > 0.0 ? (upper_.p[up] - lower_.p[lo]) / dslope : -1.0;
        if (!(next >= 0.0) || next >= xhi) break;
        xhi = next;
      }
      if (found) {
        kmin_[i] = 0.0;
        kmax_[i] = xhi;
        return true;
      }
      xhi = xcap;  // stalled on rounding: the exact pairwise bound below decides
    }
    // General case (a non-zero end speed): lower bounds on y (path constraints plus y >= kmin,
    // y >= 0) against upper bounds (path constraints plus y <= kmax): every pair must hold,
    // which bounds x. O(m^2) per interval.
    for (std::size_t l = 0; l < lower_.n; ++l) {
      for (std::size_t u = 0; u < upper_.n; ++u) {
        const double ds = lower_.slope[l] - upper_.slope[u];
        const double dp = upper_.p[u] - lower_.p[l];
        if (ds > 0.0) {
          xhi = std::min(xhi, dp / ds);
        } else if (ds < 0.0) {
          xlo = std::max(xlo, dp / ds);
        } else if (dp < -1e-15 * (std::abs(upper_.p[u]) + std::abs(lower_.p[l]))) {
          return fail(i, "no feasible path speed (acceleration limits)");
        }
      }
    }
    if (xhi < xlo) {
      if (xhi < xlo - 1e-12 * std::max(1.0, xlo)) {
        return fail(i, "no feasible path speed that can still reach the end");
      }
      xhi = xlo;
    }
    kmin_[i] = xlo;
    kmax_[i] = xhi;
    return true;
  }

  /// Forward step: the greedy b_i+1 from b_i.
  void forward_step(std::size_t i) {
    const std::size_t n = g_.n;
    if (i == 0 && end_law_[0]) {
      b_[1] = std::max(std::min(end_cap_[0], kmax_[1]), kmin_[1]);
      return;
    }
    if (i == n - 1 && end_law_[1]) {
      b_[n] = 0.0;
      return;
    }
    double xcap = kInf;
    build_lines(i, xcap);
    const double x = b_[i];
    double ylo = std::max(kmin_[i + 1], 0.0);
    double yhi = kmax_[i + 1];
    ylo = std::max(ylo, lower_.max_at(x));
    yhi = std::min(yhi, upper_.min_at(x));
    // yhi < ylo only by rounding here: K_i guarantees a successor.
    b_[i + 1] = std::max(yhi >= ylo ? yhi : ylo, 0.0);
  }

  /// Closed-form check of every interval: the largest joint velocity and acceleration ratios,
  /// and tightening of the intervals that exceed 1. Returns true when nothing needed tightening.
  ///
  /// An interval over a limit gets a cut: a constraint point at the place of its largest excess
  /// (acceleration and velocity lines there, with the margins), so the next pass holds the limit
  /// exactly where it was exceeded. Scaling the interval's limits by the excess instead (the
  /// fallback after kMaxCuts cuts) assumes that the excess shrinks in proportion, which fails
  /// where the peak is not at one of the interval's constraint points: at a spline knot inside
  /// the interval (the path's third derivative jumps there, and the TCP speed cap jumps where a
  /// travel segment meets a process segment) or where b_i is held by the neighbouring interval;
  /// there the excess only shrinks geometrically and 60 passes did not reach the check's 1e-12.
  /// Intervals whose b_i, b_i+1 did not change since they last passed are not checked again.
  bool check_and_tighten(double& vmax_ratio, double& amax_ratio) {
    vmax_ratio = 0.0;
    amax_ratio = 0.0;
    bool clean = true;
    std::size_t hint = 0;
    for (std::size_t i = 0; i < g_.n; ++i) {
      if ((i == 0 && end_law_[0]) || (i == g_.n - 1 && end_law_[1])) {
        // Bounded in closed form by construction (setup_end_laws).
        const int e = i == 0 ? 0 : 1;
        const double bb = b_[i == 0 ? 1 : i];
        vmax_ratio = std::max(vmax_ratio, std::sqrt(bb * end_vel_[e]));
        amax_ratio = std::max(amax_ratio, bb * end_acc_[e]);
        continue;
      }
      const double x = b_[i];
      const double y = b_[i + 1];
      Passed& memo = passed_[i];
      if (memo.x == x && memo.y == y) {
        vmax_ratio = std::max(vmax_ratio, memo.rv);
        amax_ratio = std::max(amax_ratio, memo.ra);
        continue;
      }
      // b only falls from pass to pass, and the TCP speed ratio is sqrt(b) times a function
      // of s: b_i <= f b_i', b_i+1 <= f b_i+1' bound it by sqrt(f) times the ratio found at
      // (b_i', b_i+1'), which saves the TCP search (the costly part) on most intervals.
      double tcp_bound = -1.0;
      if (o_.max_tcp_speed && x <= memo.tcp_x && y <= memo.tcp_y) {
        const double f = std::max(memo.tcp_x > 0.0 ? x / memo.tcp_x : 0.0,
                                  memo.tcp_y > 0.0 ? y / memo.tcp_y : 0.0);
        tcp_bound = memo.tcp_ratio * std::sqrt(f);
      }
      const Excess e = check_interval(i, x, y, hint, tcp_bound);
      if (o_.max_tcp_speed && tcp_bound < 0.0 && e.tcp <= 1.0 + kCheckSlack) {
        memo.tcp_x = x;
        memo.tcp_y = y;
        memo.tcp_ratio = e.tcp;
      }
      vmax_ratio = std::max(vmax_ratio, e.rv);
      amax_ratio = std::max(amax_ratio, e.ra);
      const bool acc_over = e.ra > 1.0 + kCheckSlack;
      const bool vel_over = e.rv > 1.0 + kCheckSlack;
      if (!acc_over && !vel_over) {
        memo.x = x;
        memo.y = y;
        memo.rv = e.rv;
        memo.ra = e.ra;
        continue;
      }
      clean = false;
      if (!dirty_[i]) {
        dirty_[i] = 1;
        dirty_list_.push_back(i);
      }
      memo.x = std::numeric_limits<double>::quiet_NaN();
      const CutList& cuts = cuts_[i];
      if (acc_over) {
        // A cut at the peak; an interval still over after kCutsBeforeScaling cuts (the peak
        // moves towards an end of the interval that sits on its limit: each cut only halves the
        // distance) also has its limit scaled by the excess, with a margin of kShrinkMargin so
        // that the small change of the neighbours' b does not bring the excess straight back.
        const bool repeated = cuts.count >= kCutsBeforeScaling;
        if (cuts.count < kMaxCuts) add_cut(i, e.acc_piece, e.acc_s);
        if (repeated) acc_scale_[i] *= (1.0 - kShrinkMargin) / e.ra;
      }
      if (vel_over) {
        // Where an end of the interval sits on its (scaled) velocity limit, the velocity
        // limits of both ends are scaled: an interior velocity line would couple b_i and b_i+1
        // and make the greedy pass chatter ~1e-5 below a speed cap. Where neither end is on it
        // (b held by the neighbours, so scaling would not bind for many passes) or the peak is
        // at a knot inside the interval (where a travel segment's cap meets a process
        // segment's): a cut at the peak.
        const double sv2 = vel_scale_[i] * vel_scale_[i];
        const bool on_limit = x * g_.at(i).w >= (1.0 - kOnLimit) * sv2 &&
                              y * g_.at(i + 1).w >= (1.0 - kOnLimit) * sv2;
        if ((e.vel_at_knot || !on_limit) && cuts.count < kMaxCuts) {
          add_cut(i, e.vel_piece, e.vel_s);
        } else {
          vel_scale_[i] *= (1.0 - kVelocityShrinkMargin) / e.rv;
        }
      }
    }
    return clean;
  }

  [[nodiscard]] double grid_s(std::size_t i) const {
    return i == g_.n ? 1.0 : static_cast<double>(i) * g_.ds;
  }
  [[nodiscard]] const std::vector<double>& b() const { return b_; }
  [[nodiscard]] std::size_t failure_index() const { return failure_index_; }
  [[nodiscard]] const std::string& failure() const { return failure_; }

  /// |dp/ds| of the TCP point at q with q' = dq (m per unit s).
  double tcp_rate(const JointVector& q, const JointVector& dq) {
    o_.robot->chain().jacobian(q, ws_, J_);
    const Vector3 v = J_.topRows<3>() * dq;
    const Vector3 w = J_.bottomRows<3>() * dq;
    const Vector3 r = ws_.X_BT.linear() * tcp_offset_;
    return (v + w.cross(r)).norm();
  }

  void set_tcp_offset(const Vector3& p) { tcp_offset_ = p; }

  /// Uses a given profile b (size N + 1) with constant sddot on every interval, end intervals
  /// included (no end law), e.g. the jerk-limited solver's.
  void set_profile(const std::vector<double>& b) {
    b_ = b;
    end_law_[0] = false;
    end_law_[1] = false;
  }

 private:
  /// The end laws apply at a rest end (path speed 0), when the end interval lies inside the end
  /// spline piece, N >= 2, and without a TCP speed limit (whose bound is not closed form).
  void setup_end_laws() {
    const std::size_t n = g_.n;
    const std::vector<double>& knots = spline_.knots();
    const double ds = g_.ds;
    const bool usable = n >= 2 && !o_.max_tcp_speed;
    end_law_[0] = usable && o_.start_path_speed == 0.0 && ds <= knots[1];
    end_law_[1] = usable && o_.end_path_speed == 0.0 && 1.0 - ds >= knots[knots.size() - 2];
    const double g = kEndExponent;
    for (int e = 0; e < 2; ++e) {
      if (!end_law_[e]) continue;
      // Second derivative at the end and one interval in give the cubic's 2c and d.
      const Sample& at_end = e == 0 ? g_.at(0) : g_.at(n);
      const Sample& inside = e == 0 ? g_.at(1) : g_.at(n - 1);
      double acc = 0.0;  // max_j (|A_j| + |B_j| ds) / amax_j: acceleration ratio per unit b_1
      double vel = 0.0;  // max_j ((|2c_j| ds + 3 |d_j| ds^2) / vmax_j)^2: speed ratio^2 per b_1
      for (int j = 0; j < kNumJoints; ++j) {
        const double c2 = std::abs(at_end.ddq[j]);
        const double d = std::abs(inside.ddq[j] - at_end.ddq[j]) / (6.0 * ds);
        acc = std::max(acc,
                       (c2 * (1.0 + 0.5 * g) + d * (6.0 + 1.5 * g) * ds) / o_.max_acceleration[j]);
        const double v = (c2 * ds + 3.0 * d * ds * ds) / o_.max_velocity[j];
        vel = std::max(vel, v * v);
      }
      end_acc_[e] = acc;
      end_vel_[e] = vel;
      double cap = kInf;
      if (acc > 0.0) cap = std::min(cap, 1.0 / acc);
      if (vel > 0.0) cap = std::min(cap, 1.0 / vel);
      end_cap_[e] = cap;
    }
  }

  /// The largest velocity and acceleration ratios over interval i with b_i = x, b_i+1 = y, and
  /// where they occur (s and spline piece). `hint` is the piece of the previous interval.
  /// `tcp_bound` >= 0: a known bound of the TCP speed ratio, used instead of searching.
  Excess check_interval(std::size_t i, double x, double y, std::size_t& hint, double tcp_bound) {
    const std::vector<double>& knots = spline_.knots();
    const double s0 = grid_s(i);
    const double s1 = grid_s(i + 1);
    const double a = (y - x) / (2.0 * g_.ds);
    Excess e;
    e.acc_s = s0;
    e.vel_s = s0;
    // Sub-ranges between the spline knots inside the interval: the joint acceleration
    // q' a + q'' b(s) is one quadratic in s on each.
    hint = spline_.piece(s0, hint);
    e.acc_piece = hint;
    e.vel_piece = hint;
    double u0 = s0;
    std::size_t k = hint;
    while (true) {
      const double u1 = (k + 1 < knots.size() - 1 && knots[k + 1] < s1) ? knots[k + 1] : s1;
      const bool whole = (u0 == s0 && u1 == s1);
      const Sample* p0 = nullptr;
      const Sample* pm = nullptr;
      const Sample* p1 = nullptr;
      if (whole) {
        p0 = &g_.at(i);
        pm = &g_.mid(i);
        p1 = &g_.at(i + 1);
      } else {
        fill_sample(k, u0, tmp_[0]);
        fill_sample(k, 0.5 * (u0 + u1), tmp_[1]);
        fill_sample(k, u1, tmp_[2]);
        p0 = &tmp_[0];
        pm = &tmp_[1];
        p1 = &tmp_[2];
      }
      const double bu0 = x + 2.0 * a * (u0 - s0);
      const double bum = x + 2.0 * a * (0.5 * (u0 + u1) - s0);
      const double bu1 = x + 2.0 * a * (u1 - s0);
      const auto note_vel = [&](double r, double s) {
        if (r > e.rv) {
          e.rv = r;
          e.vel_s = s;
          e.vel_piece = k;
          e.vel_at_knot = (s == u0 && u0 > s0) || (s == u1 && u1 < s1);
        }
      };
      // Each joint's acceleration is the quadratic p(t) = A t^2 + B t + C on t in [0, 1] with
      // p(0) = f0, p(1/2) = fm, p(1) = f1: its largest |p| (at an end or the vertex -B / 2A)
      // and its roots in (0, 1) (numerically stable pair). All joints at once: the divisions
      // and square roots of the six joints overlap instead of forming one dependency chain
      // per joint; the choices below stay in joint order.
      const JointArray f0 = p0->dq.array() * a + p0->ddq.array() * bu0;
      const JointArray fm = pm->dq.array() * a + pm->ddq.array() * bum;
      const JointArray f1 = p1->dq.array() * a + p1->ddq.array() * bu1;
      const JointArray qa = 2.0 * f0 - 4.0 * fm + 2.0 * f1;
      const JointArray qb = -3.0 * f0 + 4.0 * fm - f1;
      const JointArray disc = qb * qb - 4.0 * qa * f0;
      const JointArray sq = disc.sqrt();  // NaN where disc < 0: not used there
      const JointArray qq = -0.5 * (qb + (qb >= 0.0).select(sq, -sq));
      JointArray m;
      JointArray acc_where;
      for (int j = 0; j < kNumJoints; ++j) {
        m[j] = std::abs(f0[j]);
        acc_where[j] = 0.0;
        if (std::abs(f1[j]) > m[j]) {
          m[j] = std::abs(f1[j]);
          acc_where[j] = 1.0;
        }
        // The vertex t = -B / 2A is in (0, 1) only where -B and 2A have the same sign and |B|
        // < |2A| (a rounded quotient of modulus >= 1 stays >= 1, one <= 0 stays <= 0): on short
        // intervals rarely, so the division is skipped elsewhere.
        const double den = 2.0 * qa[j];
        if (((qb[j] < 0.0 && den > 0.0) || (qb[j] > 0.0 && den < 0.0)) &&
            std::abs(qb[j]) < std::abs(den)) {
          const double tv = -qb[j] / den;
          if (tv > 0.0 && tv < 1.0) {
            const double mv = std::abs(f0[j] + tv * (qb[j] + tv * qa[j]));
            if (mv > m[j]) {
              m[j] = mv;
              acc_where[j] = tv;
            }
          }
        }
      }
      const JointArray ra = m / o_.max_acceleration.array();
      // d/ds (q'^2 b) = 2 q' qddot: the speed peaks at the ends or where the acceleration is 0.
      const JointArray v0 =
          p0->dq.array().abs() * std::sqrt(std::max(bu0, 0.0)) / o_.max_velocity.array();
      const JointArray v1 =
          p1->dq.array().abs() * std::sqrt(std::max(bu1, 0.0)) / o_.max_velocity.array();
      for (int j = 0; j < kNumJoints; ++j) {
        const double vmax = o_.max_velocity[j];
        if (ra[j] > e.ra) {
          e.ra = ra[j];
          e.acc_s = u0 + acc_where[j] * (u1 - u0);
          e.acc_piece = k;
        }
        note_vel(v0[j], u0);
        note_vel(v1[j], u1);
        // The roots in (0, 1): the stable pair r1 = qq / A, r2 = C / qq with qq = -(B +
        // sign(B) sqrt(B^2 - 4 A C)) / 2, or -C / B where A = 0.
        double roots[2];
        int nroots = 0;
        if (qa[j] != 0.0) {
          // r1 = qq / A and r2 = C / qq are in (0, 1) only where numerator and denominator
          // have the same sign and the numerator is smaller in modulus (as for the vertex).
          if (disc[j] >= 0.0) {
            const double c0 = f0[j];
            const double q0 = qq[j];
            const double a0 = qa[j];
            if (((q0 > 0.0 && a0 > 0.0) || (q0 < 0.0 && a0 < 0.0)) && std::abs(q0) < std::abs(a0)) {
              const double r1 = q0 / a0;
              if (r1 > 0.0 && r1 < 1.0) roots[nroots++] = r1;
            }
            // (qq = 0 gives r2 = r1 = 0, outside.)
            if (((c0 > 0.0 && q0 > 0.0) || (c0 < 0.0 && q0 < 0.0)) && std::abs(c0) < std::abs(q0)) {
              const double r2 = c0 / q0;
              if (r2 > 0.0 && r2 < 1.0) roots[nroots++] = r2;
            }
          }
        } else if (qb[j] != 0.0) {
          const double r_linear = -f0[j] / qb[j];
          if (r_linear > 0.0 && r_linear < 1.0) roots[nroots++] = r_linear;
        }
        for (int r = 0; r < nroots; ++r) {
          const double sr = u0 + roots[r] * (u1 - u0);
          spline_.evaluate_on(k, sr, tq_, tdq_, tddq_);
          const double br = std::max(x + 2.0 * a * (sr - s0), 0.0);
          note_vel(std::abs(tdq_[j]) * std::sqrt(br) / vmax, sr);
        }
      }
      if (o_.max_tcp_speed && tcp_bound < 0.0) {
        double where = u0;
        const double rt = tcp_peak(k, u0, u1, s0, x, a, *p0, *p1, where);
        e.tcp = std::max(e.tcp, rt);
        note_vel(rt, where);
      }
      if (u1 >= s1) break;
      u0 = u1;
      ++k;
    }
    if (tcp_bound >= 0.0) {
      e.tcp = tcp_bound;
      e.rv = std::max(e.rv, tcp_bound);
    }
    return e;
  }

  /// Largest TCP speed ratio on the sub-range [u0, u1] of spline piece k (b = x + 2 a (s - s0)),
  /// and where (`where`). The TCP speed is not a polynomial in s: sampled at 9 points of the
  /// sub-range (the ends from p0, p1), then the neighbourhood of every local maximum of the
  /// samples is searched by golden section (the speed is smooth; a sub-range is at most one grid
  /// interval). Not a proof.
  double tcp_peak(std::size_t k, double u0, double u1, double s0, double x, double a,
                  const Sample& p0, const Sample& p1, double& where) {
    const double cap = tcp_cap(k);
    const auto tcp_ratio = [&](double sr) {
      spline_.evaluate_on(k, sr, tq_, tdq_, tddq_);
      const double br = std::max(x + 2.0 * a * (sr - s0), 0.0);
      return tcp_rate(tq_, tdq_) * std::sqrt(br) / cap;
    };
    constexpr int kSamples = 8;
    double v[kSamples + 1];
    for (int m = 0; m <= kSamples; ++m) {
      if (m == 0) {
        v[m] = p0.tcp * std::sqrt(std::max(x + 2.0 * a * (u0 - s0), 0.0)) / cap;
      } else if (m == kSamples) {
        v[m] = p1.tcp * std::sqrt(std::max(x + 2.0 * a * (u1 - s0), 0.0)) / cap;
      } else {
        v[m] = tcp_ratio(u0 + (m / double{kSamples}) * (u1 - u0));
      }
    }
    const double h = (u1 - u0) / kSamples;
    double best_ratio = v[0];
    where = u0;
    for (int m = 0; m <= kSamples; ++m) {
      if (v[m] > best_ratio) {
        best_ratio = v[m];
        where = u0 + m * h;
      }
      // Every local maximum of the samples: a peak between two samples that are both below a
      // higher end sample is not missed (the cuts pin the speed at their points, so a curve
      // with several humps is common).
      const bool left = m == 0 || v[m] >= v[m - 1];
      const bool right = m == kSamples || v[m] >= v[m + 1];
      if (!left || !right) continue;
      if (m > 0 && m < kSamples &&
          parabolic_peak(tcp_ratio, u0 + m * h, h, v[m - 1], v[m], v[m + 1], best_ratio, where)) {
        continue;
      }
      double lo = std::max(u0, u0 + (m - 1) * h);
      double hi = std::min(u1, u0 + (m + 1) * h);
      constexpr double kGolden = 0.6180339887498949;
      double c1 = hi - kGolden * (hi - lo);
      double c2 = lo + kGolden * (hi - lo);
      double v1 = tcp_ratio(c1);
      double v2 = tcp_ratio(c2);
      for (int it = 0; it < 24; ++it) {
        if (v1 < v2) {
          lo = c1;
          c1 = c2;
          v1 = v2;
          c2 = lo + kGolden * (hi - lo);
          v2 = tcp_ratio(c2);
        } else {
          hi = c2;
          c2 = c1;
          v2 = v1;
          c1 = hi - kGolden * (hi - lo);
          v1 = tcp_ratio(c1);
        }
      }
      if (v1 > best_ratio) {
        best_ratio = v1;
        where = c1;
      }
      if (v2 > best_ratio) {
        best_ratio = v2;
        where = c2;
      }
    }
    return best_ratio;
  }

  /// Successive parabolic interpolation for the maximum of a smooth f bracketed by f(b - h) =
  /// fa <= f(b) = fb >= f(b + h) = fc: raises `best` (and `where`) to the maximum found. Returns
  /// false when the parabolas stop being concave or leave the bracket (then golden section).
  template <class F>
  static bool parabolic_peak(const F& f, double b, double h, double fa, double fb, double fc,
                             double& best, double& where) {
    double a = b - h;
    double c = b + h;
    for (int it = 0; it < 12; ++it) {
      const double p = (b - a) * (fb - fc);
      const double q = (b - c) * (fb - fa);
      const double den = p - q;
      if (!(den > 0.0)) return fb == fa && fb == fc;  // flat: the value is the maximum
      const double x = b - 0.5 * ((b - a) * p - (b - c) * q) / den;
      if (!(x > a && x < c)) return false;
      const double fx = f(x);
      if (fx > best) {
        best = fx;
        where = x;
      }
      const bool done = std::abs(x - b) <= 1e-9 * h;
      if (x > b) {
        if (fx >= fb) {
          a = b;
          fa = fb;
          b = x;
          fb = fx;
        } else {
          c = x;
          fc = fx;
        }
      } else {
        if (fx >= fb) {
          c = b;
          fc = fb;
          b = x;
          fb = fx;
        } else {
          a = x;
          fa = fx;
        }
      }
      if (done) return true;
    }
    return true;
  }

  /// Adds a constraint point to interval i at s (on spline piece k).
  void add_cut(std::size_t i, std::size_t k, double s) {
    const auto index = static_cast<std::uint32_t>(cut_pool_.size());
    Cut& c = cut_pool_.emplace_back();
    c.lam = std::clamp((s - grid_s(i)) / g_.ds, 0.0, 1.0);
    fill_sample(k, s, c.p);
    c.next = kNoCut;
    CutList& list = cuts_[i];
    if (list.count == 0) {
      list.first = index;
    } else {
      cut_pool_[list.last].next = index;
    }
    list.last = index;
    ++list.count;
  }

  bool fail(std::size_t i, const char* why) {
    failure_index_ = i;
    failure_ = why;
    return false;
  }

  /// The TCP speed cap of spline piece (= segment) `piece` (m/s).
  [[nodiscard]] double tcp_cap(std::size_t piece) const {
    return o_.segment_tcp_speed.empty() ? *o_.max_tcp_speed : o_.segment_tcp_speed[piece];
  }

  void fill_sample(std::size_t piece, double s, Sample& out) {
    spline_.evaluate_on(piece, s, tq_, out.dq, out.ddq);
    double w = 0.0;
    for (int j = 0; j < kNumJoints; ++j) {
      const double r = out.dq[j] / o_.max_velocity[j];
      w = std::max(w, r * r);
    }
    out.tcp = 0.0;
    if (o_.max_tcp_speed) {
      out.tcp = tcp_rate(tq_, out.dq);
      const double r = out.tcp / tcp_cap(piece);
      w = std::max(w, r * r);
    }
    out.w = w;
  }

  /// The constraints of interval i as lines in (x, y) = (b_i, b_i+1): y >= lower_, y <= upper_,
  /// x <= xcap. Acceleration |q'(s) a + q''(s) b(s)| <= scale * amax and velocity w b(s) <=
  /// scale^2 at s_i, the midpoint and s_i+1, with a = (y - x) / (2 ds) and b linear in s.
  void build_lines(std::size_t i, double& xcap) {
    lower_.n = 0;
    upper_.n = 0;
    const double inv2ds = 0.5 / g_.ds;
    const double sa = acc_scale_[i];
    const double sv2 = vel_scale_[i] * vel_scale_[i];
    const JointArray c = sa * o_.max_acceleration.array();
    const Sample* samples[3] = {&g_.at(i), &g_.mid(i), &g_.at(i + 1)};
    constexpr double kLambda[3] = {0.0, 0.5, 1.0};
    for (int k = 0; k < 3; ++k) {
      const Sample& p = *samples[k];
      const double lam = kLambda[k];
      add_acceleration(p, lam, inv2ds, c, xcap);
      // Velocity only at the ends: a midpoint line couples b_i and b_i+1 and makes the greedy
      // pass chatter (b zig-zags ~1e-5 below a speed cap); the check below tightens the rare
      // interval whose linear b(s) rises above the cap between its ends.
      if (p.w > 0.0 && k != 1) add_velocity(p.w, sv2, lam, xcap);
    }
    // Cuts: the limits with their margins where the check found them exceeded.
    constexpr double kVelocityCut = (1.0 - kVelocityShrinkMargin) * (1.0 - kVelocityShrinkMargin);
    if (cuts_[i].count == 0) return;
    const JointArray c_cut = ((1.0 - kShrinkMargin) * sa) * o_.max_acceleration.array();
    for (std::uint32_t ci = cuts_[i].first; ci != kNoCut; ci = cut_pool_[ci].next) {
      const Cut& cut = cut_pool_[ci];
      add_acceleration(cut.p, cut.lam, inv2ds, c_cut, xcap);
      if (cut.p.w > 0.0) add_velocity(cut.p.w, kVelocityCut * sv2, cut.lam, xcap);
    }
  }

  /// w ((1 - lam) x + lam y) <= sv2.
  void add_velocity(double w, double sv2, double lam, double& xcap) {
    const double cap = sv2 / w;
    if (lam <= 0.0) {
      xcap = std::min(xcap, cap);
    } else {
      upper_.push(cap / lam, -(1.0 - lam) / lam);
    }
  }

  /// -c_j <= q'_j a + q''_j b(lam) <= c_j for every joint j at sample p, with a = (y - x) /
  /// (2 ds), b = (1 - lam) x + lam y: with beta_j the coefficient of y, y <= (c_j - alpha_j x) /
  /// |beta_j| on top and the mirror line below (c / |beta| = |c / beta| exactly, so the lines
  /// are the same numbers as dividing by a signed beta). All joints at once (the divisions are
  /// the cost), then the lines in joint order.
  void add_acceleration(const Sample& p, double lam, double inv2ds, const JointArray& c,
                        double& xcap) {
    const JointArray alpha = p.ddq.array() * (1.0 - lam) - p.dq.array() * inv2ds;
    const JointArray beta = p.ddq.array() * lam + p.dq.array() * inv2ds;
    const JointArray abs_beta = beta.abs();
    const JointArray offset = c / abs_beta;
    const JointArray slope = -alpha / beta;
    const JointArray degenerate_bound = 1e-13 * alpha.abs();
    // Local counts: stores into the line arrays could alias the members for the compiler.
    std::size_t nu = upper_.n;
    std::size_t nl = lower_.n;
    for (int j = 0; j < kNumJoints; ++j) {
      if (abs_beta[j] <= degenerate_bound[j]) {
        if (alpha[j] != 0.0) xcap = std::min(xcap, c[j] / std::abs(alpha[j]));
        continue;
      }
      upper_.p[nu] = offset[j];
      upper_.slope[nu] = slope[j];
      ++nu;
      lower_.p[nl] = -offset[j];
      lower_.slope[nl] = slope[j];
      ++nl;
    }
    upper_.n = nu;
    lower_.n = nl;
  }

  const JointSpline& spline_;
  const RetimeOptions& o_;
  Grid g_;
  std::vector<double> acc_scale_, vel_scale_, kmin_, kmax_, b_;
  std::vector<CutList> cuts_;  // per interval
  std::vector<Cut> cut_pool_;  // every interval's cuts
  bool solved_ = false;        // a full pass has run
  std::vector<char> dirty_;    // per interval: lines changed since the last pass
  std::vector<std::size_t> dirty_list_;
  std::vector<char> k_changed_;  // per grid point: K_i changed in this pass
  std::vector<Passed> passed_;   // per interval
  // The current interval's constraint lines (build_lines), and room for the K lines.
  LineSet<(3 + kMaxCuts) * kNumJoints + 1> lower_;
  LineSet<(3 + kMaxCuts) * (kNumJoints + 1) + 1> upper_;
  bool end_law_[2] = {false, false};
  double end_cap_[2] = {kInf, kInf};
  double end_acc_[2] = {0.0, 0.0};
  double end_vel_[2] = {0.0, 0.0};
  Sample tmp_[3];
  JointVector tq_, tdq_, tddq_;
  ChainWorkspace ws_;
  Matrix6 J_;
  Vector3 tcp_offset_ = Vector3::Zero();
  std::size_t failure_index_ = 0;
  std::string failure_;
};

/// Time from s_i to s inside interval i with b_i = x and sddot = a.
double time_in_interval(double x, double a, double u) {
  const double v0 = std::sqrt(x);
  const double v1 = std::sqrt(std::max(x + 2.0 * a * u, 0.0));
  const double den = v0 + v1;
  return den > 0.0 ? 2.0 * u / den : (u == 0.0 ? 0.0 : kInf);
}

const char* to_string_impl(RetimeStatus status) {
  switch (status) {
    case RetimeStatus::kOk:
      return "ok";
    case RetimeStatus::kInfeasible:
      return "infeasible";
    case RetimeStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

/// The knots s_k in [0, 1] of the distinct points q (uniform or by chord length).
std::vector<double> make_knots(const std::vector<JointVector>& q, KnotSpacing spacing) {
  std::vector<double> knots(q.size());
  knots[0] = 0.0;
  for (std::size_t k = 1; k < q.size(); ++k) {
    knots[k] = spacing == KnotSpacing::kUniform ? static_cast<double>(k)
                                                : knots[k - 1] + (q[k] - q[k - 1]).norm();
  }
  const double total = knots.back();
  for (double& s : knots) s /= total;
  knots.back() = 1.0;
  return knots;
}

/// Where a time law is at time t: s, sdot, sddot.
struct LawState {
  double s = 0.0;
  double sd = 0.0;
  double sdd = 0.0;
};

/// What both time laws share once their duration is known: the waypoint times, the 1 kHz check
/// (velocity, acceleration, TCP speed and shortfalls, jerk) and the resampled rows. `time_at(s)`
/// gives t at s; `state_at(t)` the law's state for non-decreasing t until `rewind()`.
template <class TimeAt, class StateAt, class Rewind>
void finish_timing(const Trajectory& path, const RetimeOptions& o, const JointSpline& spline,
                   const std::vector<double>& knots, const std::vector<std::size_t>& point_of,
                   double duration, const TimeAt& time_at, const StateAt& state_at,
                   const Rewind& rewind, RetimeResult& result) {
  const std::size_t nw = path.waypoints.size();
  result.trajectory = path;
  for (std::size_t k = 0; k < nw; ++k) {
    result.trajectory.waypoints[k].t = time_at(knots[point_of[k]]);
  }

  JointVector qs, dqs, ddqs;
  ChainWorkspace ws;
  Matrix6 J;
  std::size_t piece = 0;
  const auto samples_1khz = static_cast<std::size_t>(std::floor(duration / 1e-3));
  double v1k = 0.0, a1k = 0.0, tcp1k = 0.0, j1k = 0.0;
  JointArray prev_acc = JointArray::Zero();
  double prev_time = 0.0;
  // Process segments: the segment into waypoint k + 1 when its process flag is set; all segments
  // when no waypoint carries the flag.
  std::vector<char> process_segment(nw - 1, 1);
  if (std::any_of(path.waypoints.begin(), path.waypoints.end(),
                  [](const Waypoint& w) { return w.process.has_value(); })) {
    for (std::size_t k = 0; k + 1 < nw; ++k) {
      process_segment[k] = path.waypoints[k + 1].process.value_or(false) ? 1 : 0;
    }
  }
  std::size_t last_short = std::numeric_limits<std::size_t>::max() - 1;
  for (std::size_t k = 0; k <= samples_1khz + 1; ++k) {
    const double time = k <= samples_1khz ? static_cast<double>(k) * 1e-3 : duration;
    const LawState st = state_at(time);
    const double sd = st.sd;
    const double a = st.sdd;
    piece = spline.piece(st.s, piece);
    spline.evaluate_on(piece, st.s, qs, dqs, ddqs);
    // All joints at once (the maxima do not depend on the joint order).
    v1k = std::max(v1k, ((dqs.array() * sd).abs() / o.max_velocity.array()).maxCoeff());
    const JointArray acc = dqs.array() * a + ddqs.array() * sd * sd;
    a1k = std::max(a1k, (acc.abs() / o.max_acceleration.array()).maxCoeff());
    if (o.max_jerk && k > 0 && time > prev_time) {
      const JointArray jr = (acc - prev_acc).abs() / (time - prev_time) / o.max_jerk->array();
      j1k = std::max(j1k, jr.maxCoeff());
    }
    prev_acc = acc;
    prev_time = time;
    if (o.max_tcp_speed) {
      o.robot->chain().jacobian(qs, ws, J);
      const Vector3 v = J.topRows<3>() * dqs;
      const Vector3 w = J.bottomRows<3>() * dqs;
      const Vector3 r = ws.X_BT.linear() * o.tcp.head<3>();
      const double cap =
          o.segment_tcp_speed.empty() ? *o.max_tcp_speed : o.segment_tcp_speed[piece];
      const double ratio = (v + w.cross(r)).norm() * sd / cap;
      tcp1k = std::max(tcp1k, ratio);
      // Segment `piece` runs from waypoint piece to piece + 1 (no merged points).
      if (process_segment[piece] && ratio < 1.0 - o.process_speed_tolerance) {
        const double speed = ratio * cap;
        std::vector<SpeedShortfall>& out = result.speed_shortfalls;
        // Contiguous samples, or a range sharing a waypoint with the last one (the dips of
        // ~1e-5 that the grid's chattering leaves next to a limited stretch), extend it.
        if (!out.empty() && (last_short + 1 == k || out.back().last_waypoint >= piece)) {
          SpeedShortfall& f = out.back();
          f.last_waypoint = std::max(f.last_waypoint, piece + 1);
          f.end_time = time;
          f.min_speed = std::min(f.min_speed, speed);
        } else {
          out.push_back({piece, piece + 1, time, time, speed});
        }
        last_short = k;
      }
    }
  }
  result.stats.max_velocity_ratio_1khz = v1k;
  result.stats.max_acceleration_ratio_1khz = a1k;
  result.stats.max_tcp_speed_ratio_1khz = tcp1k;
  result.stats.max_jerk_ratio_1khz = j1k;

  if (o.sample_period > 0.0) {
    if (duration / o.sample_period > kMaxSamples) {
      result = invalid("sample_period: " + number_text(o.sample_period) + " s gives more than " +
                       number_text(kMaxSamples) + " samples");
      return;
    }
    rewind();
    piece = 0;
    const auto count = static_cast<std::size_t>(std::floor(duration / o.sample_period));
    result.samples.waypoints.reserve(count + 2);
    for (std::size_t k = 0; k <= count + 1; ++k) {
      double time = static_cast<double>(k) * o.sample_period;
      if (k == count + 1 && duration - static_cast<double>(count) * o.sample_period <= 1e-12) {
        break;
      }
      // The last row stays on the period grid (a controller streams set-points every period):
      // the first multiple at or after the end, where the robot has arrived and rests.
      const LawState st = state_at(std::min(time, duration));
      piece = spline.piece(st.s, piece);
      spline.evaluate_on(piece, st.s, qs, dqs, ddqs);
      Waypoint w;
      w.move = MoveType::kServoJ;
      w.q = qs;
      w.t = time;
      result.samples.waypoints.push_back(std::move(w));
    }
  }
  result.status = RetimeStatus::kOk;
}

/// The smooth law of a SpeedSpline (retime_with_speed_spline), after the shared validation.
RetimeResult time_speed_spline(const Trajectory& path, const RetimeOptions& o,
                               const JointSpline& spline, const std::vector<double>& knots,
                               const std::vector<std::size_t>& point_of, const SpeedSpline& b) {
  const std::vector<double>& c = b.control();
  for (const auto& [name, end, speed] :
       {std::tuple{"start_path_speed", c.front(), o.start_path_speed},
        std::tuple{"end_path_speed", c.back(), o.end_path_speed}}) {
    // The ends are the caller's boundary speeds, to rounding.
    if (std::abs(end - speed * speed) > 1e-12 * std::max(1.0, speed * speed)) {
      std::string m = "profile: b at the ";
      m.append(name[0] == 's' ? "start" : "end").append(" is ").append(number_text(end));
      m.append(", expected ").append(name).append("^2 = ").append(number_text(speed * speed));
      return invalid(m);
    }
  }
  RetimeResult result;
  result.stats.waypoints = path.waypoints.size();
  result.stats.grid_intervals = o.grid_intervals;
  detail::SpeedClock clock(b);
  const double duration = clock.duration();
  if (!std::isfinite(duration)) {
    result.status = RetimeStatus::kInfeasible;
    result.message = "the path speed is zero inside the path";
    return result;
  }
  result.stats.duration = duration;
  // Dense check of velocity and acceleration (10 points per piece of the clock, both ends
  // included): the smooth law has no closed-form bound, the 1 kHz samples add to it below.
  JointVector q, dq, ddq;
  double vr = 0.0;
  double ar = 0.0;
  std::size_t piece = 0;
  const std::size_t pieces = clock.pieces();
  constexpr int kDense = 10;
  for (std::size_t j = 0; j < pieces; ++j) {
    for (int k = 0; k < kDense; ++k) {
      const double s = clock.piece_start(j) + clock.piece_width(j) * k / kDense;
      double bv = 0.0, db = 0.0, ddb = 0.0;
      b.evaluate(s, bv, db, ddb);
      piece = spline.piece(s, piece);
      spline.evaluate_on(piece, s, q, dq, ddq);
      vr = std::max(vr, (dq.array().abs() * std::sqrt(bv) / o.max_velocity.array()).maxCoeff());
      const JointArray acc = ddq.array() * bv + dq.array() * (0.5 * db);
      ar = std::max(ar, (acc.abs() / o.max_acceleration.array()).maxCoeff());
    }
  }
  const std::size_t n = o.grid_intervals;
  result.grid_s.resize(n + 1);
  result.grid_b.resize(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    const double s = i == n ? 1.0 : static_cast<double>(i) / static_cast<double>(n);
    double db = 0.0, ddb = 0.0;
    result.grid_s[i] = s;
    b.evaluate(s, result.grid_b[i], db, ddb);
  }
  result.grid_b.front() = c.front();
  result.grid_b.back() = c.back();
  const auto time_at = [&clock](double s) { return clock.time_at(s); };
  const auto state_at = [&clock, &b](double time) {
    const double s = clock.s_at(time);
    double bv = 0.0, db = 0.0, ddb = 0.0;
    b.evaluate(s, bv, db, ddb);
    return LawState{s, std::sqrt(std::max(bv, 0.0)), 0.5 * db};
  };
  finish_timing(
      path, o, spline, knots, point_of, duration, time_at, state_at, [&clock] { clock.rewind(); },
      result);
  result.stats.max_velocity_ratio = std::max(vr, result.stats.max_velocity_ratio_1khz);
  result.stats.max_acceleration_ratio = std::max(ar, result.stats.max_acceleration_ratio_1khz);
  return result;
}

RetimeResult retime_impl(const Trajectory& path, const RetimeOptions& o,
                         const std::vector<double>* profile, const SpeedSpline* smooth) {
  // ---- validate
  if (std::string m = check_limits("max_velocity", o.max_velocity); !m.empty()) return invalid(m);
  if (std::string m = check_limits("max_acceleration", o.max_acceleration); !m.empty()) {
    return invalid(m);
  }
  if (o.grid_intervals < 1 || o.grid_intervals > kMaxGridIntervals) {
    return invalid("grid_intervals: expected 1.." + std::to_string(kMaxGridIntervals) + ", got " +
                   std::to_string(o.grid_intervals));
  }
  for (const auto& [name, v] : {std::pair{"start_path_speed", o.start_path_speed},
                                std::pair{"end_path_speed", o.end_path_speed}}) {
    if (!std::isfinite(v) || v < 0.0) {
      std::string m = name;
      m.append(": expected a finite value >= 0, got ").append(number_text(v));
      return invalid(m);
    }
  }
  if (o.max_tcp_speed) {
    if (!std::isfinite(*o.max_tcp_speed) || !(*o.max_tcp_speed > 0.0)) {
      return invalid("max_tcp_speed: expected a finite value > 0, got " +
                     number_text(*o.max_tcp_speed));
    }
    if (o.robot == nullptr) return invalid("max_tcp_speed: needs a robot model (robot is null)");
    if (!o.tcp.allFinite()) return invalid("tcp: expected finite numbers");
  }
  if (!o.segment_tcp_speed.empty()) {
    if (!o.max_tcp_speed) return invalid("segment_tcp_speed: needs max_tcp_speed");
    if (o.segment_tcp_speed.size() + 1 != path.waypoints.size()) {
      return invalid("segment_tcp_speed: expected " +
                     std::to_string(path.waypoints.size() > 0 ? path.waypoints.size() - 1 : 0) +
                     " values (one per segment), got " +
                     std::to_string(o.segment_tcp_speed.size()));
    }
    for (std::size_t k = 0; k < o.segment_tcp_speed.size(); ++k) {
      const double v = o.segment_tcp_speed[k];
      if (!std::isfinite(v) || !(v > 0.0)) {
        return invalid("segment_tcp_speed: segment " + std::to_string(k) +
                       " expected a finite value > 0, got " + number_text(v));
      }
    }
  }
  if (o.max_jerk) {
    if (std::string m = check_limits("max_jerk", *o.max_jerk); !m.empty()) return invalid(m);
  }
  if (!std::isfinite(o.sample_period) || o.sample_period < 0.0) {
    return invalid("sample_period: expected a finite value >= 0, got " +
                   number_text(o.sample_period));
  }
  if (!std::isfinite(o.duplicate_tolerance) || o.duplicate_tolerance < 0.0) {
    return invalid("duplicate_tolerance: expected a finite value >= 0, got " +
                   number_text(o.duplicate_tolerance));
  }
  if (!(o.process_speed_tolerance >= 0.0 && o.process_speed_tolerance < 1.0)) {
    return invalid("process_speed_tolerance: expected a value in [0, 1), got " +
                   number_text(o.process_speed_tolerance));
  }
  const std::size_t nw = path.waypoints.size();
  if (nw < 2) {
    return invalid("path: expected at least 2 waypoints, got " + std::to_string(nw));
  }
  // ---- distinct points and knots
  std::vector<JointVector> q;
  std::vector<std::size_t> point_of(nw);  // waypoint -> distinct point index
  q.reserve(nw);
  for (std::size_t k = 0; k < nw; ++k) {
    const Waypoint& w = path.waypoints[k];
    if (!w.q) return invalid("waypoint " + std::to_string(k + 1) + ": has no joints");
    for (int j = 0; j < kNumJoints; ++j) {
      if (!std::isfinite((*w.q)[j])) {
        std::string m = "waypoint ";
        m.append(std::to_string(k + 1)).append(": joint ").append(std::to_string(j + 1));
        m.append(" is ").append(number_text((*w.q)[j])).append(", expected a finite angle");
        return invalid(m);
      }
    }
    if (!q.empty() && (*w.q - q.back()).cwiseAbs().maxCoeff() <= o.duplicate_tolerance) {
      // A repeated point has no path length, so no s(t) can move through it: reject it by index
      // rather than merge it silently (the caller decides whether a dwell or a typo was meant).
      std::string m = "waypoints ";
      m.append(std::to_string(k)).append(" and ").append(std::to_string(k + 1));
      m.append(" are the same point (joints differ by at most ");
      m.append(number_text(o.duplicate_tolerance)).append(" rad); a path with repeated points");
      m.append(" cannot be retimed: remove the repeat");
      return invalid(m);
    }
    point_of[k] = q.size();
    q.push_back(*w.q);
  }
  const std::vector<double> knots = make_knots(q, o.knots);
  const JointSpline spline(knots, q);
  if (profile != nullptr) {
    const std::vector<double>& pb = *profile;
    if (pb.size() != o.grid_intervals + 1) {
      return invalid("profile: expected " + std::to_string(o.grid_intervals + 1) +
                     " values (grid_intervals + 1), got " + std::to_string(pb.size()));
    }
    for (std::size_t i = 0; i < pb.size(); ++i) {
      const bool end = i == 0 || i + 1 == pb.size();
      if (!std::isfinite(pb[i]) || pb[i] < 0.0 || (!end && !(pb[i] > 0.0))) {
        return invalid("profile: value " + std::to_string(i) + " is " + number_text(pb[i]) +
                       ", expected a finite b > 0 (>= 0 at the ends)");
      }
    }
  }

  if (smooth != nullptr) return time_speed_spline(path, o, spline, knots, point_of, *smooth);

  // ---- solve, check, tighten
  Retimer rt(spline, o);
  if (o.max_tcp_speed) rt.set_tcp_offset(o.tcp.head<3>());
  rt.sample_grid();
  RetimeResult result;
  result.stats.waypoints = nw;
  result.stats.grid_intervals = o.grid_intervals;
  double vr = 0.0;
  double ar = 0.0;
  bool clean = false;
  int passes = 0;
  if (profile != nullptr) {
    // A given profile is checked (closed form, 1 kHz), not tightened.
    rt.set_profile(*profile);
    (void)rt.check_and_tighten(vr, ar);
    clean = true;
    passes = kMaxPasses;
  }
  while (passes < kMaxPasses) {
    ++passes;
    if (!rt.solve()) {
      result.status = RetimeStatus::kInfeasible;
      result.grid_index = rt.failure_index();
      result.message = "grid point " + std::to_string(rt.failure_index()) + " of " +
                       std::to_string(o.grid_intervals) +
                       " (s = " + number_text(rt.grid_s(rt.failure_index())) + "): " + rt.failure();
      return result;
    }
    clean = rt.check_and_tighten(vr, ar);
    if (clean) break;
  }
  result.stats.tightening_passes = profile != nullptr ? 0 : passes;
  if (!clean) {
    result.status = RetimeStatus::kInfeasible;
    result.message = "the limits still exceeded after " + std::to_string(kMaxPasses) +
                     " tightening passes (velocity ratio " + number_text(vr) +
                     ", acceleration ratio " + number_text(ar) + ")";
    return result;
  }
  result.stats.max_velocity_ratio = vr;
  result.stats.max_acceleration_ratio = ar;

  // ---- time law
  const std::size_t n = o.grid_intervals;
  const double ds = 1.0 / static_cast<double>(n);
  const std::vector<double>& b = rt.b();
  std::vector<double> t(n + 1, 0.0);
  const double g = kEndExponent;
  const bool law0 = rt.end_law(0);
  const bool law1 = rt.end_law(1);
  // Time from the rest end to distance r (<= ds) inside an end interval with b at its inner end.
  const auto end_time = [&](double b_inner, double r) {
    return ds * std::pow(r / ds, 1.0 - 0.5 * g) / (std::sqrt(b_inner) * (1.0 - 0.5 * g));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double a = (b[i + 1] - b[i]) / (2.0 * ds);
    const double len = rt.grid_s(i + 1) - rt.grid_s(i);
    double dt = 0.0;
    if (i == 0 && law0) {
      dt = b[1] > 0.0 ? end_time(b[1], len) : kInf;
    } else if (i == n - 1 && law1) {
      dt = b[n - 1] > 0.0 ? end_time(b[n - 1], len) : kInf;
    } else {
      dt = time_in_interval(b[i], a, len);
    }
    t[i + 1] = t[i] + dt;
  }
  if (!std::isfinite(t[n])) {
    result.status = RetimeStatus::kInfeasible;
    result.message = "the path speed is zero inside the path (a zero-length grid interval)";
    return result;
  }
  result.stats.duration = t[n];
  result.grid_s.resize(n + 1);
  for (std::size_t i = 0; i <= n; ++i) result.grid_s[i] = rt.grid_s(i);
  result.grid_b = b;

  // s -> t, for the waypoints.
  const auto time_at = [&](double s) {
    if (s >= 1.0) return t[n];
    const auto i = std::min(static_cast<std::size_t>(s / ds), n - 1);
    if (i == 0 && law0) return end_time(b[1], s);
    if (i == n - 1 && law1) return t[n] - end_time(b[n - 1], std::max(1.0 - s, 0.0));
    const double a = (b[i + 1] - b[i]) / (2.0 * ds);
    return t[i] + time_in_interval(b[i], a, std::max(s - rt.grid_s(i), 0.0));
  };
  // t -> s with constant sddot per interval (the 1 kHz check and the resampled rows).
  std::size_t i = 0;
  const auto state_at = [&](double time) {
    while (i + 1 < n && t[i + 1] <= time) ++i;
    double s = 0.0;
    double sd = 0.0;
    double a = 0.0;
    const bool end0 = i == 0 && law0;
    if (end0 || (i == n - 1 && law1)) {
      // Inverse of end_time: r = ds ((1 - g/2) sqrt(b_inner) tau / ds)^(1 / (1 - g/2)), with
      // tau measured from the rest end; b(r) = b_inner (r / ds)^g, sddot = +-b'(r) / 2.
      const double b_in = end0 ? b[1] : b[n - 1];
      const double tau = std::max(end0 ? time - t[0] : t[n] - time, 0.0);
      const double r = std::min(
          ds * std::pow((1.0 - 0.5 * g) * std::sqrt(b_in) * tau / ds, 1.0 / (1.0 - 0.5 * g)), ds);
      s = end0 ? r : 1.0 - r;
      sd = std::sqrt(b_in * std::pow(r / ds, g));
      // At the rest end itself q' = 0 and q' sddot -> 0 (q' ~ r, sddot ~ r^(g-1)).
      a = r > 0.0 ? 0.5 * b_in * g * std::pow(r / ds, g - 1.0) / ds : 0.0;
      if (!end0) a = -a;
    } else {
      a = (b[i + 1] - b[i]) / (2.0 * ds);
      const double tau = std::min(std::max(time - t[i], 0.0), t[i + 1] - t[i]);
      const double sd0 = std::sqrt(b[i]);
      s = std::min(rt.grid_s(i) + sd0 * tau + 0.5 * a * tau * tau, 1.0);
      sd = sd0 + a * tau;
    }
    return LawState{s, sd, a};
  };
  finish_timing(
      path, o, spline, knots, point_of, t[n], time_at, state_at, [&] { i = 0; }, result);
  return result;
}

}  // namespace

const char* to_string(RetimeStatus status) { return to_string_impl(status); }

RetimeResult retime(const Trajectory& path, const RetimeOptions& options) {
  return retime_impl(path, options, nullptr, nullptr);
}

RetimeResult retime_with_profile(const Trajectory& path, const RetimeOptions& options,
                                 const std::vector<double>& grid_b) {
  return retime_impl(path, options, &grid_b, nullptr);
}

RetimeResult retime_with_speed_spline(const Trajectory& path, const RetimeOptions& options,
                                      const SpeedSpline& profile) {
  return retime_impl(path, options, nullptr, &profile);
}

JointSpline retime_path_spline(const Trajectory& path, KnotSpacing knots) {
  std::vector<JointVector> q;
  q.reserve(path.waypoints.size());
  for (std::size_t k = 0; k < path.waypoints.size(); ++k) {
    if (!path.waypoints[k].q) {
      throw std::invalid_argument("expected joints on every waypoint, got none on waypoint " +
                                  std::to_string(k + 1));
    }
    q.push_back(*path.waypoints[k].q);
  }
  if (q.size() < 2) {
    throw std::invalid_argument("expected at least 2 waypoints, got " + std::to_string(q.size()));
  }
  return JointSpline(make_knots(q, knots), q);
}

}  // namespace urcam
