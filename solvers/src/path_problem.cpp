// The whole-path NLP (stage 2 of the joint-path solver): constraint rows, analytic first and
// second derivatives of the TCP point and tool axes, the banded sparsity.
//
// Second derivatives of a revolute chain: for a point or axis a(q) carried by the last link with
// columns c_j = z_j x (a - o_j) (point) or z_j x a (axis), d c_j / d q_i = z_min(i,j) x c_max(i,j)
// (Jacobi identity), so every term v . a(q) of the Lagrangian contributes v . (z_i x c_j) =
// z_i . (c_j x v) to the Hessian entry (j, i), i <= j.

#include "urcam/solvers/path_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "urcam/core/parallel.hpp"

namespace urcam::solvers {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void misuse(const std::string& what, const std::string& got) {
  std::string m = "PathProblem: expected ";
  m.append(what).append(", got ").append(got);
  throw std::invalid_argument(m);
}

/// phi(s) = w c^2 / (s^2 + c^2) and its first two derivatives in s.
struct Penalty {
  double f, d1, d2;
};
Penalty penalty(double w, double scale, double s) {
  const double c2 = scale * scale;
  const double den = s * s + c2;
  return {w * c2 / den, -2.0 * w * c2 * s / (den * den),
          w * c2 * (6.0 * s * s - 2.0 * c2) / (den * den * den)};
}

/// Index of the lower-triangle entry (a, b), a >= b, inside a waypoint's 21-entry block.
constexpr int block_index(int a, int b) { return a * (a + 1) / 2 + b; }

}  // namespace

PathProblem::PathProblem(const RobotModel& model, const std::vector<Isometry3>& targets,
                         const std::vector<JointVector>& q_start,
                         const std::vector<double>& step_times, const PathProblemOptions& options,
                         bool exact_hessian)
    : model_(model), o_(options), exact_hessian_(exact_hessian) {
  n_ = static_cast<int>(targets.size());
  if (n_ < 2) misuse("at least 2 targets", std::to_string(n_));
  if (q_start.size() != targets.size()) {
    misuse(std::to_string(n_) + " starting configurations", std::to_string(q_start.size()));
  }
  if (step_times.size() + 1 != targets.size()) {
    misuse(std::to_string(n_ - 1) + " step times", std::to_string(step_times.size()));
  }
  if (!(o_.position_tolerance >= 0.0) || !std::isfinite(o_.position_tolerance)) {
    misuse("position_tolerance >= 0 m", std::to_string(o_.position_tolerance));
  }
  if (!(o_.tilt_tolerance >= 0.0 && o_.tilt_tolerance < kPi / 2)) {
    misuse("tilt_tolerance in [0, pi/2) rad", std::to_string(o_.tilt_tolerance));
  }
  if (!(o_.free_z_range >= 0.0 && o_.free_z_range <= kPi)) {
    misuse("free_z_range in [0, pi] rad", std::to_string(o_.free_z_range));
  }
  if (!(o_.speed_slack >= 1.0) || !std::isfinite(o_.speed_slack)) {
    misuse("speed_slack >= 1", std::to_string(o_.speed_slack));
  }
  if (!(o_.clearance_activation > 0.0) || !std::isfinite(o_.clearance_activation)) {
    misuse("clearance_activation > 0 m", std::to_string(o_.clearance_activation));
  }
  if (o_.clearance_threads < 1 || o_.clearance_threads > 64) {
    misuse("clearance_threads in [1, 64]", std::to_string(o_.clearance_threads));
  }
  const PathObjectiveWeights& w = o_.weights;
  const double scalars[] = {w.wrist, w.elbow, w.shoulder, w.tilt, w.rotation};
  for (double v : scalars) {
    if (!(v >= 0.0) || !std::isfinite(v)) misuse("objective weights >= 0", std::to_string(v));
  }
  if (!(w.wrist_scale > 0.0 && w.elbow_scale > 0.0 && w.shoulder_scale > 0.0)) {
    misuse("singularity scales > 0", "a scale <= 0");
  }
  if (!w.first_difference.allFinite() || (w.first_difference.array() < 0.0).any() ||
      !w.second_difference.allFinite() || (w.second_difference.array() < 0.0).any()) {
    misuse("difference weights >= 0", "a negative or non-finite weight");
  }
  const JointVector v_max = o_.max_velocity ? *o_.max_velocity : model.limits().velocity;
  if (!v_max.allFinite() || !(v_max.minCoeff() > 0.0)) misuse("max_velocity > 0", "<= 0");

  // Pose rows.
  if (o_.position_tolerance == 0.0) {
    kinds_.insert(kinds_.end(), {Row::kPosX, Row::kPosY, Row::kPosZ});
  } else {
    kinds_.push_back(Row::kPosBall);
  }
  if (o_.tilt_tolerance == 0.0) {
    kinds_.insert(kinds_.end(), {Row::kTiltX, Row::kTiltY});
  } else {
    kinds_.push_back(Row::kTiltCone);
  }
  if (o_.free_z_range == 0.0) {
    kinds_.push_back(Row::kRotY);
  } else if (o_.free_z_range < kPi) {
    kinds_.push_back(Row::kRotCone);
  }
  if (o_.clearance != nullptr) kinds_.push_back(Row::kClearance);
  if (!o_.step_rows.empty() && o_.step_rows.size() != static_cast<std::size_t>(6 * (n_ - 1))) {
    misuse(std::to_string(6 * (n_ - 1)) + " step-row flags (or none)",
           std::to_string(o_.step_rows.size()));
  }
  if (!o_.joint_bounds.empty() && o_.joint_bounds.size() != static_cast<std::size_t>(6 * n_)) {
    misuse(std::to_string(6 * n_) + " joint-bound flags (or none)",
           std::to_string(o_.joint_bounds.size()));
  }
  for (int i = 0; i < 6 * (n_ - 1); ++i) {
    if (o_.step_rows.empty() || o_.step_rows[static_cast<std::size_t>(i)] != 0) {
      step_rows_.push_back(i);
    }
  }
  m_ = n_ * rows_per_waypoint() + static_cast<int>(step_rows_.size());

  for (int k = 0; k < n_; ++k) {
    const Isometry3& X = targets[static_cast<std::size_t>(k)];
    if (!X.matrix().allFinite()) misuse("finite targets", "a NaN at waypoint " + std::to_string(k));
    p_hat_.push_back(X.translation());
    x_hat_.push_back(X.linear().col(0));
    y_hat_.push_back(X.linear().col(1));
    z_hat_.push_back(X.linear().col(2));
    if (!q_start[static_cast<std::size_t>(k)].allFinite()) {
      misuse("a finite warm start", "a NaN at waypoint " + std::to_string(k));
    }
  }
  q0_ = q_start;
  for (double dt : step_times) {
    if (!(dt > 0.0) || !std::isfinite(dt)) misuse("step times > 0 s", std::to_string(dt));
    step_max_.push_back(v_max * (dt * o_.speed_slack));
  }
  t_FT_ = o_.X_FT.translation();
  x_FT_ = o_.X_FT.linear().col(0);
  z_FT_ = o_.X_FT.linear().col(2);

  // Wrist point: the point of axis 6 nearest axis 5, fixed in link frame 5 (both axes ride on it).
  {
    const Isometry3& X_56 = model.chain().joint_origin(5);
    const Vector3 o6 = X_56.translation();
    const Vector3 a6 = X_56.linear().col(2);
    const Vector3 e5 = Vector3::UnitZ();
    const double b = e5.dot(a6);
    const double den = 1.0 - b * b;
    if (den < 1e-12) {
      w_L5_ = o6;  // parallel axes: any point of axis 6
    } else {
      // Minimise |s e5 - (o6 + t a6)|: t = (b (e5.o6) - a6.o6) / den.
      const double t = (b * e5.dot(o6) - a6.dot(o6)) / den;
      w_L5_ = o6 + t * a6;
    }
    // Shoulder plane: spanned by axes 1 and 2; its normal is fixed in link frame 1.
    const Vector3 a2 = model.chain().joint_origin(1).linear().col(2);
    Vector3 nn = Vector3::UnitZ().cross(a2);
    n_L1_ = nn.norm() > 1e-9 ? Vector3(nn.normalized()) : Vector3::UnitX();
  }

  // Constant Hessian of the smoothness terms.
  h_diag_ = Eigen::VectorXd::Zero(6 * n_);
  h_off1_ = Eigen::VectorXd::Zero(6 * n_);  // entry (k+1, k) at 6k + j
  h_off2_ = Eigen::VectorXd::Zero(6 * n_);  // entry (k+2, k) at 6k + j
  for (int k = 0; k + 1 < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      const double a = 2.0 * w.first_difference[j];
      h_diag_[6 * k + j] += a;
      h_diag_[6 * (k + 1) + j] += a;
      h_off1_[6 * k + j] -= a;
    }
  }
  for (int k = 1; k + 1 < n_; ++k) {
    for (int j = 0; j < 6; ++j) {
      const double a = 2.0 * w.second_difference[j];
      h_diag_[6 * (k - 1) + j] += a;
      h_diag_[6 * k + j] += 4.0 * a;
      h_diag_[6 * (k + 1) + j] += a;
      h_off1_[6 * (k - 1) + j] -= 2.0 * a;
      h_off1_[6 * k + j] -= 2.0 * a;
      h_off2_[6 * (k - 1) + j] += a;
    }
  }

  kin_.resize(static_cast<std::size_t>(n_));
  clr_value_.assign(static_cast<std::size_t>(n_), 0.0);
  clr_grad_.assign(static_cast<std::size_t>(n_), JointVector::Zero());
  if (o_.clearance != nullptr) {
    clr_eval_.push_back(o_.clearance);
    for (int t = 1; t < std::min(o_.clearance_threads, n_); ++t) {
      ClearanceEvaluator* worker = o_.clearance->worker(t);
      if (worker == nullptr) break;
      clr_eval_.push_back(worker);
    }
  }
}

Bounds PathProblem::variable_bounds() const {
  Bounds b;
  b.lower.resize(6 * n_);
  b.upper.resize(6 * n_);
  const JointPositionLimits& lim = model_.limits().position;
  for (int k = 0; k < n_; ++k) {
    b.lower.segment<6>(6 * k) = lim.lower;
    b.upper.segment<6>(6 * k) = lim.upper;
  }
  if (!o_.joint_bounds.empty()) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 6 * n_; ++i) {
      if (o_.joint_bounds[static_cast<std::size_t>(i)] == 0) {
        b.lower[i] = -kInf;
        b.upper[i] = kInf;
      }
    }
  }
  return b;
}

Bounds PathProblem::constraint_bounds() const {
  Bounds b;
  b.lower = Eigen::VectorXd::Zero(m_);
  b.upper = Eigen::VectorXd::Zero(m_);
  const int r = rows_per_waypoint();
  for (int k = 0; k < n_; ++k) {
    for (int i = 0; i < r; ++i) {
      const int row = k * r + i;
      switch (kinds_[static_cast<std::size_t>(i)]) {
        case Row::kPosBall:
          b.lower[row] = -kInfinity;
          b.upper[row] = 0.5 * o_.position_tolerance;
          break;
        case Row::kTiltCone:
          b.lower[row] = std::cos(o_.tilt_tolerance);
          b.upper[row] = kInfinity;
          break;
        case Row::kRotCone:
          b.lower[row] = std::cos(o_.free_z_range);
          b.upper[row] = kInfinity;
          break;
        case Row::kClearance:
          b.lower[row] = 0.0;
          b.upper[row] = kInfinity;
          break;
        default:
          break;  // equalities = 0
      }
    }
  }
  const int base = n_ * r;
  for (std::size_t s = 0; s < step_rows_.size(); ++s) {
    const int i = step_rows_[s];
    const double v = step_max_[static_cast<std::size_t>(i / 6)][i % 6];
    b.lower[base + static_cast<int>(s)] = -v;
    b.upper[base + static_cast<int>(s)] = v;
  }
  return b;
}

Eigen::VectorXd PathProblem::starting_point() const {
  Eigen::VectorXd x(6 * n_);
  for (int k = 0; k < n_; ++k) x.segment<6>(6 * k) = q0_[static_cast<std::size_t>(k)];
  return x;
}

SparsityPattern PathProblem::jacobian_sparsity() const {
  SparsityPattern s;
  const int r = rows_per_waypoint();
  s.rows.reserve(6 * static_cast<std::size_t>(n_ * r) + 2 * step_rows_.size());
  s.cols.reserve(s.rows.capacity());
  for (int k = 0; k < n_; ++k) {
    for (int i = 0; i < r; ++i) {
      for (int j = 0; j < 6; ++j) s.add(k * r + i, 6 * k + j);
    }
  }
  const int base = n_ * r;
  for (std::size_t t = 0; t < step_rows_.size(); ++t) {
    const int i = step_rows_[t];  // 6 k + j: variables 6 k + j and 6 (k + 1) + j
    s.add(base + static_cast<int>(t), i);
    s.add(base + static_cast<int>(t), i + 6);
  }
  return s;
}

SparsityPattern PathProblem::hessian_sparsity() const {
  SparsityPattern s;
  for (int k = 0; k < n_; ++k) {
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b <= a; ++b) s.add(6 * k + a, 6 * k + b);
    }
    if (k + 1 < n_) {
      for (int j = 0; j < 6; ++j) s.add(6 * (k + 1) + j, 6 * k + j);
    }
    if (k + 2 < n_) {
      for (int j = 0; j < 6; ++j) s.add(6 * (k + 2) + j, 6 * k + j);
    }
  }
  return s;
}

void PathProblem::kinematics(const JointVector& q, Kin& k) const {
  const ChainWorkspace& ws = ws_;
  model_.chain().forward(q, ws_);
  const Matrix3 R = ws.X_BT.linear();
  k.p = ws.X_BT.translation() + R * t_FT_;
  k.z = R * z_FT_;
  k.x = R * x_FT_;
  k.w = ws.X_BL[4] * w_L5_;
  k.n = ws.X_BL[0].linear() * n_L1_;
  k.shoulder = k.n.dot(k.w - ws.X_BL[0].translation());
}

void PathProblem::columns(const double* q, const Kin& k, KinColumns& c) const {
  // The joint frames again rather than from the cache: 288 bytes less per waypoint (2.9 MB at
  // N = 10 000) for one more FK per waypoint in each derivative callback (~1 % of stage 2).
  model_.chain().forward(Eigen::Map<const JointVector>(q), ws_);
  for (std::size_t j = 0; j < 6; ++j) {
    const Vector3 zj = ws_.X_BL[j].linear().col(2);
    const Vector3 oj = ws_.X_BL[j].translation();
    c.zj[j] = zj;
    c.cp[j] = zj.cross(k.p - oj);
    c.cz[j] = zj.cross(k.z);
    c.cx[j] = zj.cross(k.x);
    c.cw[j] = j <= 4 ? Vector3(zj.cross(k.w - oj)) : Vector3::Zero();
  }
}

void PathProblem::update(const double* x, bool new_x) {
  if (!new_x && kin_valid_) return;
  for (int k = 0; k < n_; ++k) {
    const JointVector q = Eigen::Map<const JointVector>(x + 6 * k);
    kinematics(q, kin_[static_cast<std::size_t>(k)]);
  }
  kin_valid_ = true;
  clr_valid_ = false;
}

bool PathProblem::update_clearance(const double* x) {
  if (o_.clearance == nullptr) return true;
  if (clr_valid_) return clr_ok_;
  // Waypoints [b, e) with thread t's evaluator; false on a failed pair (or an exception: the
  // callbacks never throw).
  auto rows = [&](int t, int b, int e) noexcept {
    try {
      ClearanceEvaluator& c = *clr_eval_[static_cast<std::size_t>(t)];
      for (int k = b; k < e; ++k) {
        const JointVector q = Eigen::Map<const JointVector>(x + 6 * k);
        const auto u = static_cast<std::size_t>(k);
        if (!c.evaluate_row(q, o_.clearance_activation, clr_value_[u], clr_grad_[u], k)) {
          return false;
        }
      }
      return true;
    } catch (...) {
      return false;
    }
  };
  clr_ok_ = urcam::detail::run_blocks(static_cast<int>(clr_eval_.size()), n_, rows);
  clr_valid_ = true;
  return clr_ok_;
}

bool PathProblem::objective(ConstVectorRef x, bool new_x, double& f) noexcept {
  update(x.data(), new_x);
  const PathObjectiveWeights& w = o_.weights;
  double sum = 0.0;
  for (int k = 0; k + 1 < n_; ++k) {
    const JointVector d = x.segment<6>(6 * (k + 1)) - x.segment<6>(6 * k);
    sum += (w.first_difference.array() * d.array().square()).sum();
  }
  for (int k = 1; k + 1 < n_; ++k) {
    const JointVector d =
        x.segment<6>(6 * (k - 1)) - 2.0 * x.segment<6>(6 * k) + x.segment<6>(6 * (k + 1));
    sum += (w.second_difference.array() * d.array().square()).sum();
  }
  for (int k = 0; k < n_; ++k) {
    const Kin& kk = kin_[static_cast<std::size_t>(k)];
    sum += penalty(w.wrist, w.wrist_scale, std::sin(x[6 * k + 4])).f;
    sum += penalty(w.elbow, w.elbow_scale, std::sin(x[6 * k + 2])).f;
    sum += penalty(w.shoulder, w.shoulder_scale, kk.shoulder).f;
    sum += w.tilt * (1.0 - kk.z.dot(z_hat_[static_cast<std::size_t>(k)]));
    sum += w.rotation * (1.0 - kk.x.dot(x_hat_[static_cast<std::size_t>(k)]));
  }
  f = sum;
  return std::isfinite(f);
}

bool PathProblem::objective_gradient(ConstVectorRef x, bool new_x, VectorRef g) noexcept {
  update(x.data(), new_x);
  const PathObjectiveWeights& w = o_.weights;
  g.setZero();
  for (int k = 0; k + 1 < n_; ++k) {
    const JointVector d = x.segment<6>(6 * (k + 1)) - x.segment<6>(6 * k);
    const JointVector a = 2.0 * w.first_difference.cwiseProduct(d);
    g.segment<6>(6 * (k + 1)) += a;
    g.segment<6>(6 * k) -= a;
  }
  for (int k = 1; k + 1 < n_; ++k) {
    const JointVector d =
        x.segment<6>(6 * (k - 1)) - 2.0 * x.segment<6>(6 * k) + x.segment<6>(6 * (k + 1));
    const JointVector a = 2.0 * w.second_difference.cwiseProduct(d);
    g.segment<6>(6 * (k - 1)) += a;
    g.segment<6>(6 * k) -= 2.0 * a;
    g.segment<6>(6 * (k + 1)) += a;
  }
  for (int k = 0; k < n_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const Kin& kk = kin_[u];
    KinColumns c;
    columns(x.data() + 6 * k, kk, c);
    const double q5 = x[6 * k + 4];
    const double q3 = x[6 * k + 2];
    g[6 * k + 4] += penalty(w.wrist, w.wrist_scale, std::sin(q5)).d1 * std::cos(q5);
    g[6 * k + 2] += penalty(w.elbow, w.elbow_scale, std::sin(q3)).d1 * std::cos(q3);
    const double ds = penalty(w.shoulder, w.shoulder_scale, kk.shoulder).d1;
    for (int j = 0; j < 6; ++j) {
      const auto v = static_cast<std::size_t>(j);
      double gj = -w.tilt * z_hat_[u].dot(c.cz[v]) - w.rotation * x_hat_[u].dot(c.cx[v]);
      // The shoulder distance does not depend on q1 (the plane turns with the arm).
      if (j >= 1) gj += ds * kk.n.dot(c.cw[v]);
      g[6 * k + j] += gj;
    }
  }
  return g.allFinite();
}

bool PathProblem::constraints(ConstVectorRef x, bool new_x, VectorRef g) noexcept {
  update(x.data(), new_x);
  if (!update_clearance(x.data())) return false;
  const int r = rows_per_waypoint();
  for (int k = 0; k < n_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const Kin& kk = kin_[u];
    for (int i = 0; i < r; ++i) {
      double v = 0.0;
      switch (kinds_[static_cast<std::size_t>(i)]) {
        case Row::kPosX:
          v = kk.p.x() - p_hat_[u].x();
          break;
        case Row::kPosY:
          v = kk.p.y() - p_hat_[u].y();
          break;
        case Row::kPosZ:
          v = kk.p.z() - p_hat_[u].z();
          break;
        case Row::kPosBall:
          v = (kk.p - p_hat_[u]).squaredNorm() / (2.0 * o_.position_tolerance);
          break;
        case Row::kTiltX:
          v = kk.z.dot(x_hat_[u]);
          break;
        case Row::kTiltY:
          v = kk.z.dot(y_hat_[u]);
          break;
        case Row::kTiltCone:
          v = kk.z.dot(z_hat_[u]);
          break;
        case Row::kRotY:
          v = kk.x.dot(y_hat_[u]);
          break;
        case Row::kRotCone:
          v = kk.x.dot(x_hat_[u]);
          break;
        case Row::kClearance:
          v = clr_value_[u];
          break;
      }
      g[k * r + i] = v;
    }
  }
  const int base = n_ * r;
  for (std::size_t t = 0; t < step_rows_.size(); ++t) {
    const int i = step_rows_[t];
    g[base + static_cast<int>(t)] = x[i + 6] - x[i];
  }
  return g.allFinite();
}

bool PathProblem::jacobian_values(ConstVectorRef x, bool new_x, VectorRef values) noexcept {
  update(x.data(), new_x);
  if (!update_clearance(x.data())) return false;
  const int r = rows_per_waypoint();
  int e = 0;
  for (int k = 0; k < n_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const Kin& kk = kin_[u];
    KinColumns c;
    columns(x.data() + 6 * k, kk, c);
    const Vector3 err = kk.p - p_hat_[u];
    for (int i = 0; i < r; ++i) {
      const Row kind = kinds_[static_cast<std::size_t>(i)];
      for (int j = 0; j < 6; ++j) {
        const auto v = static_cast<std::size_t>(j);
        double d = 0.0;
        switch (kind) {
          case Row::kPosX:
            d = c.cp[v].x();
            break;
          case Row::kPosY:
            d = c.cp[v].y();
            break;
          case Row::kPosZ:
            d = c.cp[v].z();
            break;
          case Row::kPosBall:
            d = err.dot(c.cp[v]) / o_.position_tolerance;
            break;
          case Row::kTiltX:
            d = x_hat_[u].dot(c.cz[v]);
            break;
          case Row::kTiltY:
            d = y_hat_[u].dot(c.cz[v]);
            break;
          case Row::kTiltCone:
            d = z_hat_[u].dot(c.cz[v]);
            break;
          case Row::kRotY:
            d = y_hat_[u].dot(c.cx[v]);
            break;
          case Row::kRotCone:
            d = x_hat_[u].dot(c.cx[v]);
            break;
          case Row::kClearance:
            d = clr_grad_[u][j];
            break;
        }
        values[e++] = d;
      }
    }
  }
  for (std::size_t t = 0; t < step_rows_.size(); ++t) {
    values[e++] = -1.0;
    values[e++] = 1.0;
  }
  return values.allFinite();
}

bool PathProblem::hessian_values(ConstVectorRef x, bool new_x, double sigma, ConstVectorRef lambda,
                                 bool /*new_lambda*/, VectorRef values) noexcept {
  update(x.data(), new_x);
  const PathObjectiveWeights& w = o_.weights;
  const int r = rows_per_waypoint();
  int e = 0;
  for (int k = 0; k < n_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const Kin& kk = kin_[u];
    KinColumns c;
    columns(x.data() + 6 * k, kk, c);
    const Vector3 err = kk.p - p_hat_[u];
    // Multiplier vectors of the terms v . p, v . z, v . x, and the Gauss-Newton factor of the
    // squared position error.
    Vector3 vp = Vector3::Zero();
    Vector3 vz = -sigma * w.tilt * z_hat_[u];
    Vector3 vx = -sigma * w.rotation * x_hat_[u];
    double gn = 0.0;
    for (int i = 0; i < r; ++i) {
      const double l = lambda[k * r + i];
      switch (kinds_[static_cast<std::size_t>(i)]) {
        case Row::kPosX:
          vp.x() += l;
          break;
        case Row::kPosY:
          vp.y() += l;
          break;
        case Row::kPosZ:
          vp.z() += l;
          break;
        case Row::kPosBall:
          vp += (l / o_.position_tolerance) * err;
          gn += l / o_.position_tolerance;
          break;
        case Row::kTiltX:
          vz += l * x_hat_[u];
          break;
        case Row::kTiltY:
          vz += l * y_hat_[u];
          break;
        case Row::kTiltCone:
          vz += l * z_hat_[u];
          break;
        case Row::kRotY:
          vx += l * y_hat_[u];
          break;
        case Row::kRotCone:
          vx += l * x_hat_[u];
          break;
        case Row::kClearance:
          break;  // piecewise first-order: no curvature (docs/solve.md)
      }
    }
    std::array<Vector3, 6> t;  // c_j x v summed over the families
    for (std::size_t j = 0; j < 6; ++j) {
      t[j] = c.cp[j].cross(vp) + c.cz[j].cross(vz) + c.cx[j].cross(vx);
    }
    const Penalty sh = penalty(w.shoulder, w.shoulder_scale, kk.shoulder);
    std::array<double, 6> gs{};  // shoulder distance gradient (0 for joint 1)
    for (std::size_t j = 1; j < 6; ++j) gs[j] = kk.n.dot(c.cw[j]);
    double block[21];
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b <= a; ++b) {
        const auto ua = static_cast<std::size_t>(a);
        const auto ub = static_cast<std::size_t>(b);
        double h = c.zj[ub].dot(t[ua]) + gn * c.cp[ua].dot(c.cp[ub]);
        if (b >= 1) {
          h += sigma * (sh.d2 * gs[ua] * gs[ub] + sh.d1 * kk.n.dot(c.zj[ub].cross(c.cw[ua])));
        }
        block[block_index(a, b)] = h;
      }
      block[block_index(a, a)] += sigma * h_diag_[6 * k + a];
    }
    {
      const double q5 = x[6 * k + 4];
      const Penalty p5 = penalty(w.wrist, w.wrist_scale, std::sin(q5));
      block[block_index(4, 4)] +=
          sigma * (p5.d2 * std::cos(q5) * std::cos(q5) - p5.d1 * std::sin(q5));
      const double q3 = x[6 * k + 2];
      const Penalty p3 = penalty(w.elbow, w.elbow_scale, std::sin(q3));
      block[block_index(2, 2)] +=
          sigma * (p3.d2 * std::cos(q3) * std::cos(q3) - p3.d1 * std::sin(q3));
    }
    for (double h : block) values[e++] = h;
    if (k + 1 < n_) {
      for (int j = 0; j < 6; ++j) values[e++] = sigma * h_off1_[6 * k + j];
    }
    if (k + 2 < n_) {
      for (int j = 0; j < 6; ++j) values[e++] = sigma * h_off2_[6 * k + j];
    }
  }
  return values.allFinite();
}

std::vector<WaypointMargins> PathProblem::margins(const std::vector<JointVector>& q) const {
  std::vector<WaypointMargins> out(q.size());
  const JointPositionLimits& lim = model_.limits().position;
  ChainWorkspace ws;
  Matrix6 J;
  for (std::size_t k = 0; k < q.size(); ++k) {
    WaypointMargins& m = out[k];
    model_.chain().jacobian(q[k], ws, J);
    const Isometry3 X = ws.X_BT * o_.X_FT;
    const Vector3 z = X.linear().col(2);
    const Vector3 xa = X.linear().col(0);
    const std::size_t t = std::min(k, p_hat_.size() - 1);
    m.position_error = (X.translation() - p_hat_[t]).norm();
    m.tilt = std::atan2(z.cross(z_hat_[t]).norm(), z.dot(z_hat_[t]));
    // Rotation about the tool axis: the angle of x projected on the target's x-y plane.
    m.z_rotation = std::atan2(xa.dot(y_hat_[t]), xa.dot(x_hat_[t]));
    m.wrist = std::abs(std::sin(q[k][4]));
    m.elbow = std::abs(std::sin(q[k][2]));
    const Vector3 wp = ws.X_BL[4] * w_L5_;
    const Vector3 nn = ws.X_BL[0].linear() * n_L1_;
    m.shoulder = std::abs(nn.dot(wp - ws.X_BL[0].translation()));
    m.joint_limit = std::min((q[k] - lim.lower).minCoeff(), (lim.upper - q[k]).minCoeff());
    m.manipulability = std::abs(J.determinant());
    if (k > 0 && k - 1 < step_max_.size()) {
      m.speed_ratio =
          ((q[k] - q[k - 1]).cwiseAbs().cwiseQuotient(step_max_[k - 1]) * o_.speed_slack)
              .maxCoeff();
    }
  }
  if (!clr_eval_.empty()) {
    auto block = [&](int t, int b, int e) noexcept {
      try {
        ClearanceEvaluator& c = *clr_eval_[static_cast<std::size_t>(t)];
        for (int k = b; k < e; ++k) {
          const auto u = static_cast<std::size_t>(k);
          out[u].clearance = c.margin_at(q[u], k);
        }
        return true;
      } catch (...) {
        return false;
      }
    };
    if (!urcam::detail::run_blocks(static_cast<int>(clr_eval_.size()), static_cast<int>(q.size()),
                                   block)) {
      throw std::runtime_error("PathProblem::margins: a clearance query failed");
    }
  }
  return out;
}

}  // namespace urcam::solvers
