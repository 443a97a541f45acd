#pragma once
/// @file
/// The clearance hook between the joint-path solver and a collision checker. The solver only
/// sees this interface (core includes no FCL header); urcam::solvers implements it with FCL.

#include <string>
#include <vector>

#include "urcam/core/types.hpp"

namespace urcam {

/// One measured pair: a moving body of the robot (a link or the tool) against another body
/// (another link, the part, an obstacle). Frames: everything in the robot Base frame B.
struct ClearanceWitness {
  /// Signed distance between the two bodies (m). Negative: penetration depth where the checker
  /// can measure it, otherwise a negative placeholder documented by the implementation.
  double distance = 0.0;
  /// d(distance)/dq at the queried joints (1/rad·m): the witness-point Jacobian of each moving
  /// body projected on the contact normal (n_ab = (p_B_b - p_B_a) / |...|).
  JointVector gradient_q = JointVector::Zero();
  /// Closest points on body a and body b, in Base (m).
  Vector3 p_B_a = Vector3::Zero();
  Vector3 p_B_b = Vector3::Zero();
  /// Names of the two bodies, e.g. "forearm_link" and "part".
  std::string body_a;
  std::string body_b;
  /// The margin this pair must keep (m): the global margin, or 0 for the tool tip against the
  /// part inside the tip allowance.
  double required = 0.0;
  /// The distance under which `evaluate` reports this pair (m): the activation asked for, or
  /// a smaller one the implementation applies to this pair (documented by it). 0: the one
  /// asked for.
  double activation = 0.0;
};

/// The factor by which the path solver's clearance row scales the margin (distance − required)
/// of witness `w` at row activation `activation` (m): 1, or activation / (w.activation −
/// w.required) for a pair reported only below a smaller activation, so that such a pair enters
/// the row at the row's no-witness value (continuous) and is still 0 at contact.
[[nodiscard]] inline double clearance_row_scale(double required, double pair_activation,
                                                double activation) {
  return pair_activation > required && pair_activation < activation
             ? activation / (pair_activation - required)
             : 1.0;
}

/// clearance_row_scale for witness `w` (its `required` and `activation`).
[[nodiscard]] inline double clearance_row_scale(const ClearanceWitness& w, double activation) {
  return clearance_row_scale(w.required, w.activation, activation);
}

/// Clearance queries at one joint configuration. Implementations keep mutable query state
/// (transforms of collision objects), so one instance per thread.
class ClearanceEvaluator {
 public:
  virtual ~ClearanceEvaluator() = default;

  /// Appends to `out` (without clearing it) every checked pair whose distance is below
  /// `activation` (m), with its gradient; an implementation may apply a smaller activation to
  /// some pairs (it documents which and says so in ClearanceWitness::activation). Pairs
  /// farther than their activation may be skipped.
  /// Returns false when a pair could not be evaluated (unsupported geometry), never throws.
  virtual bool evaluate(const JointVector& q, double activation,
                        std::vector<ClearanceWitness>& out) = 0;

  /// The path solver's clearance row at `q`: over the pairs evaluate() would report, the least
  /// v = clearance_row_scale(w, activation)·(w.distance − w.required), with its gradient
  /// (1/rad·m); `value` = `activation` and a zero gradient when there is none. Of tied pairs
  /// the default keeps the first in evaluate()'s order (an implementation documents its own).
  /// Returns false when a pair could not be evaluated. The default reduces evaluate(); an
  /// implementation may instead skip the pairs it proves cannot attain the least value (the
  /// same value for less work). `key` (≥ 0, or −1 for none): the caller's name for this
  /// configuration across calls, e.g. the waypoint index, for an implementation that keeps
  /// state per configuration (the solver asks for the same waypoints at every iterate); the
  /// value never depends on it.
  virtual bool evaluate_row(const JointVector& q, double activation, double& value,
                            JointVector& gradient, int key) {
    (void)key;
    row_witnesses_.clear();
    value = activation;
    gradient.setZero();
    if (!evaluate(q, activation, row_witnesses_)) return false;
    for (const ClearanceWitness& w : row_witnesses_) {
      const double scale = clearance_row_scale(w, activation);
      const double v = scale * (w.distance - w.required);
      if (v < value) {
        value = v;
        gradient = scale * w.gradient_q;
      }
    }
    return true;
  }

  /// The smallest (distance - required) over all checked pairs at `q` (m); negative means a
  /// margin is violated. `worst`, when not null, receives the pair attaining it.
  virtual double min_margin(const JointVector& q, ClearanceWitness* worst) = 0;

  /// min_margin(q, nullptr), where `key` names q as in evaluate_row (an implementation may start
  /// from what it learnt there about q; the value never depends on it). The default asks
  /// min_margin.
  virtual double margin_at(const JointVector& q, int key) {
    (void)key;
    return min_margin(q, nullptr);
  }

  /// True when every checked pair keeps its required margin at `q` (min_margin(q) >= 0), false
  /// when one does not or cannot be evaluated. An implementation may answer faster than
  /// min_margin (it need not find the minimum); the default asks min_margin.
  virtual bool is_clear(const JointVector& q) { return min_margin(q, nullptr) >= 0.0; }

  /// Another evaluator over the same cell for worker thread `i` (≥ 1), with its own query
  /// state, owned by this one and kept (state included) until it is destroyed, so that a caller
  /// that splits its waypoints over threads finds its caches again at the next call. Null when
  /// the implementation has none (the caller then stays on one thread; the default). Ask from
  /// one thread only, before handing the workers out.
  virtual ClearanceEvaluator* worker(int i) {
    (void)i;
    return nullptr;
  }

 private:
  std::vector<ClearanceWitness> row_witnesses_;  // evaluate_row()'s, reused
};

}  // namespace urcam
