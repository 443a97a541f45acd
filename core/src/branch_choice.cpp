// Stage 1 of the joint-path solver: dynamic programming over the IK candidates of every waypoint.
#include "urcam/core/branch_choice.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "urcam/core/parallel.hpp"
#include "urcam/core/pose.hpp"
#include "urcam/core/ur_kinematics.hpp"

namespace urcam {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The DP's pairs are pruned by a window on a sorted linear key of the joints,
/// s(q) = sum_{i<m} 2^-i q_J(i) / delta_J(i), J = kKeyJoint. delta_j is the spacing at which
/// candidates repeat in joint j: 2pi (the +-2pi variants), for joint 6 with free-Z the sample
/// spacing (2pi / n for the full circle, which divides 2pi). A pair within the speed limits
/// (|dq_j| <= L_j) has |ds| <= sum_{i<m} 2^-i L_J(i) / delta_J(i), so the window never loses an
/// allowed pair, whatever m and delta. Candidates that repeat differ in s by a signed sum of
/// distinct powers of two, at least 2^-(m-1), so m is chosen per step as large as keeps that
/// clear of the window: a window then holds about one candidate per continuous track instead of
/// every variant sharing a joint value. Joint 6 first: it is the one free-Z samples change.
constexpr int kKeyJoint[kNumJoints] = {5, 0, 3, 1, 4, 2};

/// Coefficients of the key for one step (zero past its length m).
using KeyCoefficients = std::array<double, kNumJoints>;

double sort_key(const JointVector& q, const KeyCoefficients& c) {
  double s = 0.0;
  for (int i = 0; i < kNumJoints; ++i) s += c[static_cast<std::size_t>(i)] * q[kKeyJoint[i]];
  return s;
}

/// Locale-independent short number for messages (3 significant digits).
std::string num(double v, int precision = 3) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
  return std::string(buf, r.ptr);
}

[[noreturn]] void misuse(const char* what, const std::string& got) {
  std::string m = "choose_branches: expected ";
  m.append(what).append(", got ").append(got);
  throw std::invalid_argument(m);
}

std::string vec_text(const JointVector& v) {
  std::string s = "[";
  for (int j = 0; j < kNumJoints; ++j) s.append(j ? ", " : "").append(num(v[j], 6));
  return s.append("]");
}

void validate(const BranchChoiceOptions& o, std::size_t n) {
  if (n == 0) misuse("at least one target", "0");
  if (!(o.speed > 0.0) || !std::isfinite(o.speed)) misuse("speed > 0 m/s", num(o.speed));
  if (!(o.angular_speed > 0.0) || !std::isfinite(o.angular_speed)) {
    misuse("angular_speed > 0 rad/s", num(o.angular_speed));
  }
  if (!(o.min_step_time > 0.0) || !std::isfinite(o.min_step_time)) {
    misuse("min_step_time > 0 s", num(o.min_step_time));
  }
  if (!(o.speed_slack >= 1.0) || !std::isfinite(o.speed_slack)) {
    misuse("speed_slack >= 1", num(o.speed_slack));
  }
  if (!o.weights.allFinite() || (o.weights.array() < 0.0).any() || !(o.weights.maxCoeff() > 0.0)) {
    misuse("finite weights >= 0 with one > 0", vec_text(o.weights));
  }
  if (o.max_velocity && (!o.max_velocity->allFinite() || !(o.max_velocity->minCoeff() > 0.0))) {
    misuse("max_velocity > 0 rad/s for every joint", vec_text(*o.max_velocity));
  }
  if (!(o.free_z_weight >= 0.0) || !std::isfinite(o.free_z_weight)) {
    misuse("free_z_weight >= 0", num(o.free_z_weight));
  }
  if (o.q_start && !o.q_start->allFinite()) misuse("a finite q_start", vec_text(*o.q_start));
  if (o.clearance_threads < 1 || o.clearance_threads > 64) {
    misuse("clearance_threads in [1, 64]", std::to_string(o.clearance_threads));
  }
  const Matrix3 R = o.X_FT.linear();
  if (!o.X_FT.matrix().allFinite() ||
      (R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff() > 1e-9 ||
      R.determinant() < 0.0) {
    misuse("X_FT a finite rigid transform", "a matrix that is not");
  }
}

/// The candidates of one waypoint: joint configurations and the free-Z sample of each.
struct Rung {
  std::vector<JointVector> q;
  std::vector<int> sample;
  /// Clearance id of each candidate (see ClearanceKnown).
  std::vector<std::uint16_t> id;
  /// (sort_key, index) sorted by key: the window search of the speed limit (filled per step).
  std::vector<std::pair<double, int>> by_key;
  /// Candidates the clearance hook rejected (one per IK solution), measured only when no
  /// candidate is left, for the message.
  std::vector<JointVector> rejected_q;
  BranchChoiceStatus status = BranchChoiceStatus::kOk;
  std::string reason;
};

/// What is known of the clearance of one waypoint's IK solutions, each named by its id
/// (free-Z sample * IkSolutions::kMaxSolutions + IK index; its +-2 pi variants place every link
/// identically and share it). Sorted, no duplicates.
struct ClearanceKnown {
  std::vector<std::uint16_t> colliding;
  std::vector<std::uint16_t> clear;
  /// Lazy passes query every candidate of this waypoint (a chosen one collided here).
  bool query_all = false;
  static bool has(const std::vector<std::uint16_t>& v, std::uint16_t id) {
    return std::binary_search(v.begin(), v.end(), id);
  }
  static void add(std::vector<std::uint16_t>& v, std::uint16_t id) {
    v.insert(std::lower_bound(v.begin(), v.end(), id), id);
  }
};

/// Asks the clearance hook, on `o.clearance_threads` blocks of waypoints, about every IK
/// candidate of the waypoints `query(k)` selects that `known` has no answer for yet: the
/// queries build_rung would make in kQuery mode, for the same configurations (the first
/// variant inside the limits of each IK solution), made beforehand so that they run in
/// parallel and build_rung only reads `known`. The answers are exact, so they do not depend on
/// which evaluator gives them.
template <typename Query>
void prefill_clearance(const RobotModel& model, const std::vector<Isometry3>& targets,
                       const std::vector<double>& angles, const BranchChoiceOptions& o,
                       std::vector<ClearanceKnown>& known, Query&& query) {
  const JointPositionLimits& limits = model.limits().position;
  std::vector<ClearanceEvaluator*> eval = {o.clearance};
  for (int t = 1; t < o.clearance_threads; ++t) {
    ClearanceEvaluator* w = o.clearance->worker(t);
    if (w == nullptr) break;
    eval.push_back(w);
  }
  const int n = static_cast<int>(targets.size());
  auto block = [&](int t, int b, int e) noexcept {
    try {
      ClearanceEvaluator& c = *eval[static_cast<std::size_t>(t)];
      std::vector<JointVector> variants;
      for (int k = b; k < e; ++k) {
        const auto u = static_cast<std::size_t>(k);
        if (!query(u)) continue;
        ClearanceKnown& kk = known[u];
        for (std::size_t s = 0; s < angles.size(); ++s) {
          Isometry3 X = targets[u];
          if (angles[s] != 0.0) X.rotate(Eigen::AngleAxisd(angles[s], Vector3::UnitZ()));
          const IkSolutions ik = model.inverse_tcp(X, o.X_FT);
          if (!ik.ok()) continue;
          for (int i = 0; i < ik.count; ++i) {
            const auto id = static_cast<std::uint16_t>(s * IkSolutions::kMaxSolutions +
                                                       static_cast<std::size_t>(i));
            if (ClearanceKnown::has(kk.clear, id) || ClearanceKnown::has(kk.colliding, id)) {
              continue;
            }
            variants.clear();
            if (expand_into_limits(ik.q[static_cast<std::size_t>(i)], limits, variants) == 0) {
              continue;
            }
            ClearanceKnown::add(c.is_clear(variants.front()) ? kk.clear : kk.colliding, id);
          }
        }
      }
      return true;
    } catch (...) {
      return false;  // build_rung asks what is missing
    }
  };
  (void)detail::run_blocks(static_cast<int>(eval.size()), n, block);
}

/// How build_rung treats the clearance hook.
enum class ClearanceMode {
  kNone,   ///< no hook: every candidate inside the limits
  kQuery,  ///< query every IK solution not known yet (remember the answer), drop colliding ones
  kKnown,  ///< no queries: drop the solutions known to collide, keep the rest
};

/// Fills `rung` with every candidate of the target; sets status/reason when there is none.
/// `known` (may be null with kNone) is this waypoint's clearance cache.
void build_rung(const RobotModel& model, const Isometry3& X_BT, const std::vector<double>& angles,
                const BranchChoiceOptions& o, const JointPositionLimits& limits, Rung& rung,
                ClearanceMode mode = ClearanceMode::kNone, ClearanceKnown* known = nullptr) {
  rung.q.clear();
  rung.sample.clear();
  rung.id.clear();
  rung.by_key.clear();
  rung.rejected_q.clear();
  rung.status = BranchChoiceStatus::kOk;
  rung.reason.clear();
  int solutions = 0;
  IkSolutions first_failure;
  bool failed = false;
  // Clearance rejections (candidates counted inside the joint limits).
  std::size_t rejected = 0;
  for (std::size_t s = 0; s < angles.size(); ++s) {
    Isometry3 X = X_BT;
    if (angles[s] != 0.0) X.rotate(Eigen::AngleAxisd(angles[s], Vector3::UnitZ()));
    const IkSolutions ik = model.inverse_tcp(X, o.X_FT);
    if (!ik.ok()) {
      if (!failed) first_failure = ik;
      failed = true;
      continue;
    }
    solutions += ik.count;
    for (int i = 0; i < ik.count; ++i) {
      const std::size_t first = rung.q.size();
      const int added = expand_into_limits(ik.q[static_cast<std::size_t>(i)], limits, rung.q);
      const auto id =
          static_cast<std::uint16_t>(s * IkSolutions::kMaxSolutions + static_cast<std::size_t>(i));
      if (added > 0 && mode == ClearanceMode::kKnown && ClearanceKnown::has(known->colliding, id)) {
        rung.q.resize(first);
        continue;
      }
      if (added > 0 && mode == ClearanceMode::kQuery && !ClearanceKnown::has(known->clear, id)) {
        // The +-2 pi variants of one IK solution place every link identically, so one
        // clearance query decides for all of them.
        // is_clear prunes each pair at its margin and stops at the first miss: a fraction of
        // min_margin's cost (the fillet weld's stage 1: 3.5 s of its 4.3 s in min_margin).
        // Known-colliding ones are not asked again (prefill_clearance asked them all, on the
        // clearance threads); they still go to rejected_q for the failure message.
        if (ClearanceKnown::has(known->colliding, id) || !o.clearance->is_clear(rung.q[first])) {
          rejected += added;
          rung.rejected_q.push_back(rung.q[first]);
          if (!ClearanceKnown::has(known->colliding, id)) ClearanceKnown::add(known->colliding, id);
          rung.q.resize(first);
          continue;
        }
        ClearanceKnown::add(known->clear, id);
      }
      rung.sample.insert(rung.sample.end(), static_cast<std::size_t>(added), static_cast<int>(s));
      rung.id.insert(rung.id.end(), static_cast<std::size_t>(added), id);
    }
  }
  if (rung.q.empty() && rejected > 0) {
    // The best miss, measured now that it is needed.
    double best_margin = -kInf;
    ClearanceWitness worst;
    for (const JointVector& q : rung.rejected_q) {
      ClearanceWitness witness;
      const double margin = o.clearance->min_margin(q, &witness);
      if (margin > best_margin) {
        best_margin = margin;
        worst = witness;
      }
    }
    rung.status = BranchChoiceStatus::kNoClearance;
    rung.reason = std::to_string(rejected);
    rung.reason.append(
        " candidates inside the joint limits, none clear: best misses its margin by ");
    rung.reason.append(num(-best_margin)).append(" m (");
    rung.reason.append(worst.body_a).append(" - ").append(worst.body_b).append(")");
    return;
  }
  if (rung.q.empty()) {
    if (solutions > 0) {
      rung.status = BranchChoiceStatus::kOutsideJointLimits;
      rung.reason = std::to_string(solutions);
      rung.reason.append(" IK solutions, none inside the joint limits");
    } else {
      rung.status = first_failure.status == IkStatus::kInvalidPose
                        ? BranchChoiceStatus::kInvalidPose
                        : BranchChoiceStatus::kUnreachable;
      rung.reason =
          first_failure.status == IkStatus::kInvalidPose ? "invalid pose: " : "no IK solution: ";
      rung.reason.append(first_failure.reason);
    }
    return;
  }
}

/// Sorts the candidates of `rung` by sort_key(., c).
void sort_rung(Rung& rung, const KeyCoefficients& c) {
  rung.by_key.clear();
  rung.by_key.reserve(rung.q.size());
  for (std::size_t i = 0; i < rung.q.size(); ++i) {
    rung.by_key.emplace_back(sort_key(rung.q[i], c), static_cast<int>(i));
  }
  std::sort(rung.by_key.begin(), rung.by_key.end());
}

std::string waypoint_prefix(std::size_t k) {
  std::string m = "waypoint ";
  m.append(std::to_string(k)).append(": ");
  return m;
}

/// Why no candidate of `cur` is reachable from the reachable candidates of `prev`: the pair that
/// comes closest (least max_j |dq_j| / limit_j), its worst joint and the numbers. O(C^2), once.
std::string explain_no_transition(std::size_t k, const Rung& prev, const std::vector<double>& cost,
                                  const Rung& cur, const JointVector& v_max, double dt) {
  double best = kInf;
  int best_joint = 0;
  double best_dq = 0.0;
  for (std::size_t i = 0; i < prev.q.size(); ++i) {
    if (!(cost[i] < kInf)) continue;
    for (const JointVector& qc : cur.q) {
      double worst = 0.0;
      int worst_joint = 0;
      for (int j = 0; j < kNumJoints; ++j) {
        const double r = std::abs(qc[j] - prev.q[i][j]) / v_max[j];
        if (r > worst) {
          worst = r;
          worst_joint = j;
        }
      }
      if (worst < best) {
        best = worst;
        best_joint = worst_joint;
        best_dq = std::abs(qc[worst_joint] - prev.q[i][worst_joint]);
      }
    }
  }
  std::string m = waypoint_prefix(k);
  m.append("no transition from waypoint ").append(std::to_string(k - 1));
  m.append(" within joint speed limits: best needs joint ").append(std::to_string(best_joint + 1));
  m.append(" to move ").append(num(best_dq)).append(" rad in ").append(num(dt));
  m.append(" s, limit ").append(num(v_max[best_joint])).append(" rad/s");
  return m;
}

}  // namespace

const char* to_string(BranchChoiceStatus status) {
  switch (status) {
    case BranchChoiceStatus::kOk:
      return "ok";
    case BranchChoiceStatus::kUnreachable:
      return "unreachable";
    case BranchChoiceStatus::kInvalidPose:
      return "invalid pose";
    case BranchChoiceStatus::kOutsideJointLimits:
      return "outside joint limits";
    case BranchChoiceStatus::kNoContinuousPath:
      return "no continuous path";
    case BranchChoiceStatus::kNoClearance:
      return "no clearance";
  }
  return "unknown";
}

double step_time(const Isometry3& X_BT_a, const Isometry3& X_BT_b,
                 const BranchChoiceOptions& options) {
  const double length = (X_BT_b.translation() - X_BT_a.translation()).norm();
  const double angle = rotation_angle_between(X_BT_a.linear(), X_BT_b.linear());
  return std::max({length / options.speed, angle / options.angular_speed, options.min_step_time});
}

std::vector<double> free_z_angles(const BranchChoiceOptions& o) {
  if (!(o.free_z_range >= 0.0 && o.free_z_range <= kPi)) {
    misuse("free_z_range in [0, pi] rad", num(o.free_z_range));
  }
  if (o.free_z_samples < 1 || o.free_z_samples > 360) {
    misuse("free_z_samples in [1, 360]", std::to_string(o.free_z_samples));
  }
  const int n = o.free_z_samples;
  std::vector<double> angles;
  if (o.free_z_range == 0.0 || n == 1) {
    angles.push_back(0.0);
  } else if (o.free_z_range >= kPi) {
    // The full circle: -pi and +pi are the same rotation, so n samples are spaced 2 pi / n.
    for (int i = 0; i < n; ++i) {
      double a = 2.0 * kPi * i / n;
      if (a > kPi) a -= 2.0 * kPi;
      angles.push_back(a);
    }
  } else {
    for (int i = 0; i < n; ++i) {
      angles.push_back(-o.free_z_range + 2.0 * o.free_z_range * i / (n - 1));
    }
  }
  return angles;
}

namespace {

/// The dynamic programme over the rungs (the body of choose_branches). `mode` is how the forward
/// pass treats the clearance hook (the trace back then reuses what it learnt: kKnown); `known`
/// (one per waypoint, or null with kNone) the clearance cache; `chosen_ids` (may be null) gets
/// the clearance id of the chosen candidate per waypoint.
BranchChoiceResult run_dp(const RobotModel& model, const std::vector<Isometry3>& X_BT_targets,
                          const BranchChoiceOptions& options, const std::vector<double>& angles,
                          ClearanceMode mode, std::vector<ClearanceKnown>* known,
                          std::vector<std::uint16_t>* chosen_ids) {
  const std::size_t n = X_BT_targets.size();
  auto known_at = [&](std::size_t k) { return known != nullptr ? &(*known)[k] : nullptr; };
  const ClearanceMode trace_mode = mode == ClearanceMode::kNone ? mode : ClearanceMode::kKnown;
  const JointVector v_max = options.max_velocity ? *options.max_velocity : model.limits().velocity;
  const JointPositionLimits& limits = model.limits().position;
  const JointVector& w = options.weights;

  // Spacing at which candidates repeat per joint (see kKeyJoint).
  JointVector delta = JointVector::Constant(2.0 * kPi);
  if (angles.size() > 1) delta[5] = std::min(2.0 * kPi, std::abs(angles[1] - angles[0]));

  BranchChoiceResult result;
  result.candidate_counts.reserve(n);
  auto fail = [&](std::size_t k, BranchChoiceStatus status, const std::string& message) {
    result.status = status;
    result.failed_index = k;
    result.message = message;
    return result;
  };

  // offsets[k] = first back-pointer of waypoint k in `back`: N*C int32 in all, the only
  // per-waypoint memory (the candidates themselves are regenerated when tracing back).
  std::vector<std::size_t> offsets;
  offsets.reserve(n + 1);
  std::vector<std::int32_t> back;
  Rung prev;
  Rung cur;
  std::vector<double> cost_prev;
  std::vector<double> cost_cur;

  for (std::size_t k = 0; k < n; ++k) {
    const ClearanceMode mode_k =
        mode == ClearanceMode::kKnown && (*known)[k].query_all ? ClearanceMode::kQuery : mode;
    build_rung(model, X_BT_targets[k], angles, options, limits, cur, mode_k, known_at(k));
    result.candidate_counts.push_back(static_cast<int>(cur.q.size()));
    if (cur.status != BranchChoiceStatus::kOk) {
      return fail(k, cur.status, waypoint_prefix(k).append(cur.reason));
    }
    // Rungs of one path are usually the same size: one reservation instead of doubling.
    if (k == 0) back.reserve(n * cur.q.size());
    offsets.push_back(back.size());
    back.resize(back.size() + cur.q.size(), -1);
    std::int32_t* bp = back.data() + offsets.back();
    cost_cur.assign(cur.q.size(), kInf);
    auto free_z_cost = [&](std::size_t c) {
      const double a = angles[static_cast<std::size_t>(cur.sample[c])];
      return options.free_z_weight * a * a;
    };
    if (k == 0) {
      for (std::size_t c = 0; c < cur.q.size(); ++c) {
        cost_cur[c] = free_z_cost(c);
        if (options.q_start) {
          cost_cur[c] += ((cur.q[c] - *options.q_start).array().square() * w.array()).sum();
        }
      }
    } else {
      const double dt = step_time(X_BT_targets[k - 1], X_BT_targets[k], options);
      const JointVector step_max = v_max * (dt * options.speed_slack);
      // Key length m: add joints while the repeat separation 2^-m stays well above the window
      // (at most 2 max_j L_j / delta_j).
      double reach = 0.0;  // max_j L_j / delta_j
      for (int j = 0; j < kNumJoints; ++j) reach = std::max(reach, step_max[j] / delta[j]);
      int m = 1;
      while (m < kNumJoints && std::ldexp(1.0, -m) > 3.0 * reach) ++m;
      KeyCoefficients coef{};
      double window = 0.0;
      for (int i = 0; i < m; ++i) {
        const int j = kKeyJoint[i];
        coef[static_cast<std::size_t>(i)] = std::ldexp(1.0, -i) / delta[j];
        window += coef[static_cast<std::size_t>(i)] * step_max[j];
      }
      // Rounding of the key sums: never lose a pair that is exactly at the limit.
      window = window * (1.0 + 1e-12) + 1e-12;
      sort_rung(prev, coef);
      bool any = false;
      for (std::size_t c = 0; c < cur.q.size(); ++c) {
        const JointVector& qc = cur.q[c];
        // Only candidates of the previous rung within the key window can be predecessors.
        const double key = sort_key(qc, coef);
        auto it = std::lower_bound(prev.by_key.begin(), prev.by_key.end(),
                                   std::make_pair(key - window, -1));
        double best = kInf;
        std::int32_t best_i = -1;
        for (; it != prev.by_key.end() && it->first <= key + window; ++it) {
          const auto i = static_cast<std::size_t>(it->second);
          if (!(cost_prev[i] < kInf)) continue;
          const JointVector& qp = prev.q[i];
          double c_step = 0.0;
          bool allowed = true;
          for (int j = 0; j < kNumJoints && allowed; ++j) {
            const double d = qc[j] - qp[j];
            allowed = std::abs(d) <= step_max[j];
            c_step += w[j] * d * d;
          }
          if (!allowed) continue;
          const double total = cost_prev[i] + c_step;
          // Ties go to the lower index, so the result does not depend on the window order.
          if (total < best || (total == best && it->second < best_i)) {
            best = total;
            best_i = it->second;
          }
        }
        cost_cur[c] = best + free_z_cost(c);
        bp[c] = best_i;
        any = any || best_i >= 0;
      }
      if (!any) {
        return fail(k, BranchChoiceStatus::kNoContinuousPath,
                    explain_no_transition(k, prev, cost_prev, cur, v_max, dt));
      }
    }
    std::swap(prev, cur);
    std::swap(cost_prev, cost_cur);
  }

  // Trace back from the cheapest end; regenerate each rung to turn indices into joints.
  std::int32_t c = 0;
  for (std::size_t i = 1; i < cost_prev.size(); ++i) {
    if (cost_prev[i] < cost_prev[static_cast<std::size_t>(c)]) c = static_cast<std::int32_t>(i);
  }
  result.cost = cost_prev[static_cast<std::size_t>(c)];
  result.q.resize(n);
  result.free_z.resize(n);
  if (chosen_ids != nullptr) chosen_ids->assign(n, 0);
  for (std::size_t k = n; k-- > 0;) {
    build_rung(model, X_BT_targets[k], angles, options, limits, cur, trace_mode, known_at(k));
    const auto ci = static_cast<std::size_t>(c);
    result.q[k] = cur.q[ci];
    result.free_z[k] = angles[static_cast<std::size_t>(cur.sample[ci])];
    if (chosen_ids != nullptr) (*chosen_ids)[k] = cur.id[ci];
    if (k > 0) c = back[offsets[k] + ci];
  }
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = step_time(X_BT_targets[k - 1], X_BT_targets[k], options);
    const JointVector ratio = (result.q[k] - result.q[k - 1]).cwiseAbs().cwiseQuotient(v_max) / dt;
    result.max_speed_ratio = std::max(result.max_speed_ratio, ratio.maxCoeff());
  }
  result.message = "ok";
  return result;
}

}  // namespace

BranchChoiceResult choose_branches(const RobotModel& model,
                                   const std::vector<Isometry3>& X_BT_targets,
                                   const BranchChoiceOptions& options) {
  const std::size_t n = X_BT_targets.size();
  validate(options, n);
  const std::vector<double> angles = free_z_angles(options);
  if (options.clearance == nullptr) {
    return run_dp(model, X_BT_targets, options, angles, ClearanceMode::kNone, nullptr, nullptr);
  }
  // Lazy clearance: solve without queries (dropping what is known to collide), query only the
  // chosen candidates, and solve again until the chosen path is clear; where a chosen candidate
  // collides, every candidate of that waypoint is queried in the next pass (its neighbours on
  // the ladder often collide too: one pass per waypoint instead of one per candidate). Only
  // candidates that do collide are ever dropped, so the answer is the optimum over the clear
  // candidates, as if every candidate had been queried, for about one query per waypoint where
  // the cheapest path is clear, and never more than one per candidate plus one per waypoint.
  // After kLazyPasses, or when a pass finds no path, the eager pass (every candidate queried,
  // the answers so far reused) decides and explains failures.
  constexpr int kLazyPasses = 6;
  std::vector<ClearanceKnown> known(n);
  std::vector<std::uint16_t> ids;
  for (int pass = 0; pass < kLazyPasses; ++pass) {
    prefill_clearance(model, X_BT_targets, angles, options, known,
                      [&](std::size_t k) { return known[k].query_all; });
    BranchChoiceResult r =
        run_dp(model, X_BT_targets, options, angles, ClearanceMode::kKnown, &known, &ids);
    if (!r.ok()) break;
    bool all_clear = true;
    for (std::size_t k = 0; k < n; ++k) {
      ClearanceKnown& kk = known[k];
      if (ClearanceKnown::has(kk.clear, ids[k])) continue;
      if (!options.clearance->is_clear(r.q[k])) {
        ClearanceKnown::add(kk.colliding, ids[k]);
        kk.query_all = true;
        all_clear = false;
      } else {
        ClearanceKnown::add(kk.clear, ids[k]);
      }
    }
    if (all_clear) return r;
  }
  prefill_clearance(model, X_BT_targets, angles, options, known, [](std::size_t) { return true; });
  return run_dp(model, X_BT_targets, options, angles, ClearanceMode::kQuery, &known, nullptr);
}

}  // namespace urcam
