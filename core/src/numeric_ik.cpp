// Numeric IK of a generic 6R chain: Levenberg-Marquardt with random restarts (numeric_ik.hpp).
#include "urcam/core/numeric_ik.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "urcam/core/pose.hpp"

namespace urcam {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

// Damping schedule of the Levenberg-Marquardt iteration (lambda in m^2, the units of J^T J).
// Starting small lets the first steps be nearly Gauss-Newton, which converges from most seeds;
// a rejected step raises lambda tenfold (towards a short gradient step), an accepted one lowers it
// so that the last steps are Newton steps with quadratic convergence.
constexpr double kLambdaStart = 1e-3;
constexpr double kLambdaMin = 1e-12;
constexpr double kLambdaMax = 1e6;  // beyond: no descent direction left, a local minimum
constexpr double kLambdaUp = 10.0;
constexpr double kLambdaDown = 0.2;
// Longest joint step of one iteration (rad): a full Gauss-Newton step far from the solution can
// jump several radians into another basin; capping it keeps the iteration local.
constexpr double kMaxStep = 1.0;

/// splitmix64: tiny, fast and identical on every platform (std distributions are not).
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
  return std::string(buf, r.ptr);
}

[[noreturn]] void misuse(const char* what, const std::string& got) {
  std::string m = "numeric IK: expected ";
  m.append(what).append(", got ").append(got);
  throw std::invalid_argument(m);
}

/// The limits prepared once per call: which joints wrap (range >= 2 pi).
struct Box {
  JointVector lo;
  JointVector hi;
  std::array<bool, kNumJoints> periodic{};
};

Box make_box(const JointPositionLimits& limits) {
  Box b{limits.lower, limits.upper, {}};
  for (int j = 0; j < kNumJoints; ++j) {
    b.periodic[static_cast<std::size_t>(j)] = b.hi[j] - b.lo[j] >= kTwoPi - 1e-12;
  }
  return b;
}

/// Projects q into the box: a joint outside its limits is moved by a multiple of 2 pi when that
/// lands inside (same link poses), otherwise clamped onto the limit.
void project(const Box& b, JointVector& q) {
  for (int j = 0; j < kNumJoints; ++j) {
    double v = q[j];
    if (v >= b.lo[j] && v <= b.hi[j]) continue;
    const double w = v - kTwoPi * std::floor((v - b.lo[j]) / kTwoPi);  // in [lo, lo + 2 pi)
    if (w >= b.lo[j] && w <= b.hi[j]) {
      q[j] = w;
      continue;
    }
    // Not reachable by wrapping: clamp to the nearer limit (periodic distance).
    const double to_lo = std::abs(std::remainder(v - b.lo[j], kTwoPi));
    const double to_hi = std::abs(std::remainder(v - b.hi[j], kTwoPi));
    q[j] = to_lo < to_hi ? b.lo[j] : b.hi[j];
  }
}

/// A random configuration in the box (periodic joints in [-pi, pi) wrapped into the box).
JointVector random_in_box(const Box& b, SplitMix64& rng) {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) {
    const double u = rng.uniform();
    q[j] = b.periodic[static_cast<std::size_t>(j)] ? -kPi + kTwoPi * u
                                                   : b.lo[j] + (b.hi[j] - b.lo[j]) * u;
  }
  project(b, q);
  return q;
}

/// Weighted pose error at the FK in ws; returns the cost |e_w|^2.
struct Error {
  Vector6 e_w = Vector6::Zero();  // [e_p; s e_R]
  double position = 0.0;
  double rotation = 0.0;
  double cost = 0.0;
};

void pose_error(const Isometry3& X_target, const Isometry3& X, double s, Error& out) {
  const Vector3 e_p = X_target.translation() - X.translation();
  const Vector3 e_r = rotation_vector(X_target.linear() * X.linear().transpose());
  out.e_w.head<3>() = e_p;
  out.e_w.tail<3>() = s * e_r;
  out.position = e_p.norm();
  out.rotation = e_r.norm();
  out.cost = out.e_w.squaredNorm();
}

/// Everything one call shares between its attempts.
struct Problem {
  const KinematicChain& chain;
  const Box& box;
  const Isometry3& X_target;
  const NumericIkOptions& o;
  NumericIkWorkspace& ws;
};

struct Attempt {
  JointVector q = JointVector::Zero();
  Error err;
  bool converged = false;
  bool at_limit = false;
  int iterations = 0;
};

bool converged(const Error& e, const NumericIkOptions& o) {
  return e.position <= o.position_tolerance && e.rotation <= o.rotation_tolerance;
}

/// One Levenberg-Marquardt run from q0 (already in the box).
Attempt run_attempt(const Problem& p, const JointVector& q0) {
  Attempt a;
  a.q = q0;
  const double s = p.o.rotation_scale;
  pose_error(p.X_target, p.chain.forward(a.q, p.ws.chain), s, a.err);
  Matrix6 J;
  p.chain.jacobian_from_workspace(p.ws.chain, J);
  J.bottomRows<3>() *= s;
  double lambda = kLambdaStart;
  Error trial;
  while (!(a.converged = converged(a.err, p.o)) && a.iterations < p.o.max_iterations) {
    ++a.iterations;
    Matrix6 A = J.transpose() * J;
    A.diagonal().array() += lambda;
    const Vector6 g = J.transpose() * a.err.e_w;
    JointVector dq = A.llt().solve(g);
    if (!dq.allFinite()) break;
    const double step = dq.cwiseAbs().maxCoeff();
    if (step > kMaxStep) dq *= kMaxStep / step;
    JointVector q_try = a.q + dq;
    project(p.box, q_try);
    pose_error(p.X_target, p.chain.forward(q_try, p.ws.chain), s, trial);
    if (trial.cost < a.err.cost) {
      a.q = q_try;
      a.err = trial;
      p.chain.jacobian_from_workspace(p.ws.chain, J);
      J.bottomRows<3>() *= s;
      lambda = std::max(lambda * kLambdaDown, kLambdaMin);
    } else {
      lambda *= kLambdaUp;
      if (lambda > kLambdaMax) break;
    }
  }
  // Held at a limit: some joint that cannot wrap ends exactly on its bound (set by a clamp).
  for (int j = 0; j < kNumJoints && !a.converged; ++j) {
    a.at_limit = a.at_limit || (!p.box.periodic[static_cast<std::size_t>(j)] &&
                                (a.q[j] == p.box.lo[j] || a.q[j] == p.box.hi[j]));
  }
  return a;
}

bool valid_pose(const Isometry3& X) {
  if (!X.matrix().allFinite()) return false;
  const Matrix3 R = X.linear();
  return (R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff() <= 1e-9 &&
         R.determinant() > 0.0;
}

/// True when the target is provably beyond the chain: farther from joint 1's origin than the sum
/// of the distances between consecutive joint origins and the tip.
bool out_of_reach(const KinematicChain& chain, const Isometry3& X_BT) {
  double reach = chain.tip_offset().translation().norm();
  for (int i = 1; i < kNumJoints; ++i) reach += chain.joint_origin(i).translation().norm();
  const double d = (X_BT.translation() - chain.joint_origin(0).translation()).norm();
  return d > reach * (1.0 + 1e-9) + 1e-9;
}

/// The status and message of a failed call from its best attempt.
void failure(const Attempt& best, NumericIkStatus& status, const char*& message) {
  if (best.at_limit) {
    status = NumericIkStatus::kJointLimit;
    message =
        "numeric IK: no seed converged inside the joint limits (best attempt held at a limit)";
  } else {
    status = NumericIkStatus::kNotConverged;
    message = "numeric IK: no seed converged (pose out of reach or near it)";
  }
}

bool better(const Attempt& a, const Attempt& b) { return a.err.cost < b.err.cost; }

}  // namespace

void validate_numeric_ik_options(const NumericIkOptions& o) {
  auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  if (!in(o.position_tolerance, 1e-15, 1e-3)) {
    misuse("position_tolerance in [1e-15, 1e-3] m", num(o.position_tolerance));
  }
  if (!in(o.rotation_tolerance, 1e-15, 1e-3)) {
    misuse("rotation_tolerance in [1e-15, 1e-3] rad", num(o.rotation_tolerance));
  }
  if (!(o.rotation_scale > 0.0 && o.rotation_scale <= 100.0)) {
    misuse("rotation_scale in (0, 100] m/rad", num(o.rotation_scale));
  }
  if (o.max_iterations < 1 || o.max_iterations > 10000) {
    misuse("max_iterations in [1, 10000]", std::to_string(o.max_iterations));
  }
  if (o.max_restarts < 0 || o.max_restarts > 100000) {
    misuse("max_restarts in [0, 100000]", std::to_string(o.max_restarts));
  }
  if (o.multi_seeds < 0 || o.multi_seeds > 100000) {
    misuse("multi_seeds in [0, 100000]", std::to_string(o.multi_seeds));
  }
  if (!(o.distinct_tolerance > 0.0 && o.distinct_tolerance <= 0.1)) {
    misuse("distinct_tolerance in (0, 0.1] rad", num(o.distinct_tolerance));
  }
}

const char* to_string(NumericIkStatus status) {
  switch (status) {
    case NumericIkStatus::kConverged:
      return "converged";
    case NumericIkStatus::kNotConverged:
      return "not converged";
    case NumericIkStatus::kJointLimit:
      return "joint limit";
    case NumericIkStatus::kOutOfReach:
      return "out of reach";
    case NumericIkStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

NumericIkResult numeric_ik(const KinematicChain& chain, const JointPositionLimits& limits,
                           const Isometry3& X_BT, const JointVector& q_seed, NumericIkWorkspace& ws,
                           const NumericIkOptions& options) {
  NumericIkResult r;
  if (!valid_pose(X_BT) || !q_seed.allFinite()) {
    r.status = NumericIkStatus::kInvalidInput;
    r.message = "numeric IK: pose or seed not finite, or rotation not orthonormal";
    return r;
  }
  if (out_of_reach(chain, X_BT)) {
    r.status = NumericIkStatus::kOutOfReach;
    r.message = "numeric IK: target farther from joint 1 than the chain reaches";
    return r;
  }
  const Box box = make_box(limits);
  const Problem p{chain, box, X_BT, options, ws};
  SplitMix64 rng{options.seed};
  JointVector q0 = q_seed;
  project(box, q0);
  Attempt best;
  best.err.cost = std::numeric_limits<double>::infinity();
  for (int attempt = 0; attempt <= options.max_restarts; ++attempt) {
    if (attempt > 0) q0 = random_in_box(box, rng);
    const Attempt a = run_attempt(p, q0);
    r.statistics.iterations += a.iterations;
    r.statistics.restarts = attempt;
    if (better(a, best) || a.converged) best = a;
    if (a.converged) break;
  }
  r.q = best.q;
  r.statistics.position_error = best.err.position;
  r.statistics.rotation_error = best.err.rotation;
  if (best.converged) {
    r.status = NumericIkStatus::kConverged;
  } else {
    failure(best, r.status, r.message);
  }
  return r;
}

NumericIkSolutions numeric_ik_all(const KinematicChain& chain, const JointPositionLimits& limits,
                                  const Isometry3& X_BT, NumericIkWorkspace& ws,
                                  const NumericIkOptions& options, const JointVector* seeds,
                                  int seed_count) {
  NumericIkSolutions r;
  if (!valid_pose(X_BT)) {
    r.status = NumericIkStatus::kInvalidInput;
    r.message = "numeric IK: pose not finite or rotation not orthonormal";
    return r;
  }
  if (seeds == nullptr) seed_count = 0;
  if (out_of_reach(chain, X_BT)) {
    r.status = NumericIkStatus::kOutOfReach;
    r.message = "numeric IK: target farther from joint 1 than the chain reaches";
    return r;
  }
  const Box box = make_box(limits);
  const Problem p{chain, box, X_BT, options, ws};
  SplitMix64 rng{options.seed};
  Attempt best;
  best.err.cost = std::numeric_limits<double>::infinity();
  const int total = std::max(seed_count, 0) + options.multi_seeds;
  int tried = 0;
  for (int k = 0; k < total && r.count < NumericIkSolutions::kMaxSolutions; ++k) {
    JointVector q0;
    if (k < seed_count) {
      q0 = seeds[k];
      if (!q0.allFinite()) continue;
      project(box, q0);
    } else {
      q0 = random_in_box(box, rng);
    }
    const Attempt a = run_attempt(p, q0);
    r.statistics.iterations += a.iterations;
    r.statistics.restarts = tried++;
    if (!a.converged) {
      if (best.converged == false && better(a, best)) best = a;
      continue;
    }
    bool duplicate = false;
    for (int i = 0; i < r.count && !duplicate; ++i) {
      double d = 0.0;
      for (int j = 0; j < kNumJoints; ++j) {
        d = std::max(
            d, std::abs(std::remainder(a.q[j] - r.q[static_cast<std::size_t>(i)][j], kTwoPi)));
      }
      duplicate = d < options.distinct_tolerance;
    }
    if (duplicate) continue;
    r.q[static_cast<std::size_t>(r.count++)] = a.q;
    r.statistics.position_error = std::max(r.statistics.position_error, a.err.position);
    r.statistics.rotation_error = std::max(r.statistics.rotation_error, a.err.rotation);
    best = a;
  }
  if (r.count > 0) {
    r.status = NumericIkStatus::kConverged;
  } else {
    r.statistics.position_error = best.err.position;
    r.statistics.rotation_error = best.err.rotation;
    failure(best, r.status, r.message);
  }
  return r;
}

}  // namespace urcam
