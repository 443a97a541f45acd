// The jerk NLP on a smooth path-speed profile (JerkSplineProblem, retime_jerk.hpp): exact
// derivatives of the duration integral and of the velocity, acceleration and jerk rows at fixed
// check points, each on the four control points of its knot span.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "urcam/solvers/retime_jerk.hpp"

namespace urcam::solvers {
namespace {

// Gauss-Legendre nodes on [0, 1] (4 points) and their weights, for the duration integral.
constexpr int kNodes = 4;
constexpr double kNode[kNodes] = {0.069431844202973713, 0.33000947820757187, 0.66999052179242813,
                                  0.93056815579702629};
constexpr double kWeight[kNodes] = {0.17392742256872693, 0.32607257743127307, 0.32607257743127307,
                                    0.17392742256872693};

// Passes of the per-control-point scaling of the start, and the fraction of the scale they
// keep.
constexpr int kStartPasses = 3;
constexpr double kStartFraction = 0.95;
constexpr double kTwoThirds = 2.0 / 3.0;
// Control points on either side whose need a control point's start scale also takes.
constexpr int kStartWindow = 2;
// Check points in an end span, per points_per_span.
constexpr int kEndPointsFactor = 3;

double dot4(const double* a, const Eigen::Ref<const Eigen::VectorXd>& x, int f) {
  return a[0] * x[f] + a[1] * x[f + 1] + a[2] * x[f + 2] + a[3] * x[f + 3];
}

}  // namespace

JerkSplineProblem::JerkSplineProblem(const JointSpline& spline, const RetimeOptions& o,
                                     const std::vector<double>& upper, int control_points,
                                     int points_per_span, double jerk_margin,
                                     const std::vector<double>& breaks)
    : m_(control_points) {
  if (!o.max_jerk) throw std::invalid_argument("expected max_jerk, got none");
  if (control_points < 8) {
    throw std::invalid_argument("expected at least 8 control points, got " +
                                std::to_string(control_points));
  }
  if (points_per_span < 1) {
    throw std::invalid_argument("expected at least 1 check point per span, got " +
                                std::to_string(points_per_span));
  }
  if (upper.size() < 2) {
    throw std::invalid_argument("expected an upper profile of at least 2 values, got " +
                                std::to_string(upper.size()));
  }
  const double top = *std::max_element(upper.begin(), upper.end());
  if (!(top > 0.0) || !std::isfinite(top)) {
    throw std::invalid_argument("expected a positive finite upper profile, got maximum " +
                                std::to_string(top));
  }
  fixed_ends_ = {upper.front(), upper.back()};
  // Far below any profile that moves in finite time, far above Ipopt's bound relaxation.
  lower_ = 1e-6 * top;
  const int spans = m_ - 3;
  std::vector<double> edges = breaks;
  if (edges.empty()) {
    for (int l = 0; l <= spans; ++l) edges.push_back(static_cast<double>(l) / spans);
    edges.back() = 1.0;
  }
  if (edges.size() != static_cast<std::size_t>(spans) + 1) {
    throw std::invalid_argument("expected " + std::to_string(spans + 1) +
                                " span boundaries (control points - 2), got " +
                                std::to_string(edges.size()));
  }
  const auto edge = [&](int l) { return edges[static_cast<std::size_t>(l)]; };
  const auto width = [&](int l) { return edge(l + 1) - edge(l); };
  const std::size_t grid = upper.size() - 1;
  const auto cap_at = [&](double s) {
    const double x = std::clamp(s, 0.0, 1.0) * static_cast<double>(grid);
    const std::size_t i = std::min(static_cast<std::size_t>(x), grid - 1);
    const double w = x - static_cast<double>(i);
    return (1.0 - w) * upper[i] + w * upper[i + 1];
  };
  const auto knot = [&](int k) { return edge(std::clamp(k - 3, 0, spans)); };
  greville_cap_.resize(static_cast<std::size_t>(m_));
  for (int i = 0; i < m_; ++i) {
    greville_cap_[static_cast<std::size_t>(i)] =
        cap_at((knot(i + 1) + knot(i + 2) + knot(i + 3)) / 3.0);
  }
  // Any valid spline of M control points gives the basis (it does not depend on the values).
  const SpeedSpline shape(std::vector<double>(static_cast<std::size_t>(m_), 1.0), edges);

  struct Point {
    double s;
    std::size_t piece;
  };
  std::vector<Point> points;
  for (int l = 0; l < spans; ++l) {
    if (l == 0 || l == spans - 1) {
      // From a rest end the jerk grows like sqrt(s) to its peak inside the end span (b ~ s,
      // q' ~ s): check points uniform in u = sqrt(distance from the end), three times as many.
      const int count = kEndPointsFactor * points_per_span;
      for (int p = 0; p < count; ++p) {
        const double u = static_cast<double>(p) / count;
        const double h = width(l);
        const double s = l == 0 ? h * u * u : 1.0 - h * (1.0 - u) * (1.0 - u);
        points.push_back({s, spline.piece(s)});
      }
      continue;
    }
    for (int p = 0; p < points_per_span; ++p) {
      const double s = edge(l) + width(l) * p / points_per_span;
      points.push_back({s, spline.piece(s)});
    }
  }
  points.push_back({1.0, spline.pieces() - 1});
  const std::vector<double>& knots = spline.knots();
  for (std::size_t k = 1; k + 1 < knots.size(); ++k) {
    points.push_back({knots[k], k - 1});
    points.push_back({knots[k], k});
  }
  const JointVector& amax = o.max_acceleration;
  const JointVector& jmax = *o.max_jerk;
  JointVector q, dq, ddq;
  int point_index = 0;
  for (const Point& pt : points) {
    // Every row is 0 where b is fixed at 0 (rest end): nothing to constrain, and sqrt(b) has no
    // derivative there.
    if ((pt.s == 0.0 && fixed_ends_[0] == 0.0) || (pt.s == 1.0 && fixed_ends_[1] == 0.0)) {
      continue;
    }
    double basis[3][4];
    const int f = static_cast<int>(shape.basis(pt.s, basis));
    spline.evaluate_on(pt.piece, pt.s, q, dq, ddq);
    const JointVector dddq = spline.third_derivative(pt.piece);
    const double cap = cap_at(pt.s);
    if (cap > 0.0) {
      Row r;
      r.kind = Kind::kVelocity;
      r.f = f;
      r.point = point_index;
      for (int k = 0; k < 4; ++k) r.lin[k] = basis[0][k] / cap;
      rows_.push_back(r);
      ++counts_[0];
    }
    for (int j = 0; j < kNumJoints; ++j) {
      Row r;
      r.kind = Kind::kAcceleration;
      r.f = f;
      r.point = point_index;
      for (int k = 0; k < 4; ++k) {
        r.lin[k] = (ddq[j] * basis[0][k] + 0.5 * dq[j] * basis[1][k]) / amax[j];
      }
      rows_.push_back(r);
      ++counts_[1];
    }
    for (int j = 0; j < kNumJoints; ++j) {
      Row r;
      r.kind = Kind::kJerk;
      r.f = f;
      r.point = point_index;
      const double scale = 1.0 / ((1.0 - jerk_margin) * jmax[j]);
      for (int k = 0; k < 4; ++k) {
        r.val[k] = basis[0][k];
        r.lin[k] =
            (dddq[j] * basis[0][k] + 1.5 * ddq[j] * basis[1][k] + 0.5 * dq[j] * basis[2][k]) *
            scale;
      }
      rows_.push_back(r);
      ++counts_[2];
    }
    ++point_index;
  }
  // Lazy velocity rows at every grid point of b*: between the check points b* can dip faster
  // than the spans resolve (where the TCP cap drops from the travel to the process speed), and
  // b <= b* there is what holds the TCP speed. Not screened in at the start; added by
  // activate_rows when an answer comes near them (the fillet weld job with a jerk limit: a
  // uniform scale of 0.81 for a TCP overshoot of 11 % between check points before).
  for (std::size_t i = 1; i < grid; ++i) {
    const double s = static_cast<double>(i) / static_cast<double>(grid);
    const double cap = upper[i];
    if (!(cap > 0.0)) continue;
    double basis[3][4];
    Row r;
    r.kind = Kind::kVelocity;
    r.lazy = true;
    r.f = static_cast<int>(shape.basis(s, basis));
    r.point = point_index - 1;
    for (int k = 0; k < 4; ++k) r.lin[k] = basis[0][k] / cap;
    rows_.push_back(r);
    ++counts_[3];
  }
  // Variables are the control points over the largest b* (so that they are O(1) for Ipopt,
  // whose bound push and tolerances are absolute): fold the scale into every coefficient.
  scale_ = top;
  for (Row& r : rows_) {
    for (int k = 0; k < 4; ++k) {
      r.lin[k] *= scale_;
      r.val[k] *= scale_;
    }
  }
  for (double& g : greville_cap_) g /= scale_;
  for (double& e : fixed_ends_) e /= scale_;
  lower_ /= scale_;
  active_.resize(rows_.size());
  for (std::size_t i = 0; i < rows_.size(); ++i) active_[i] = i;
  // Duration nodes. The end spans are integrated in u (s = h u^2 from the end): at a rest end
  // b ~ s and 1 / sqrt(b) is singular in s but smooth in u.
  for (int l = 0; l < spans; ++l) {
    for (int g = 0; g < kNodes; ++g) {
      double s = 0.0;
      double w = 0.0;
      const double h = width(l);
      if (l == 0 || l == spans - 1) {
        const double u = kNode[g];
        s = l == 0 ? h * u * u : 1.0 - h * u * u;
        w = kWeight[g] * 2.0 * h * u;
      } else {
        s = edge(l) + kNode[g] * h;
        w = kWeight[g] * h;
      }
      double basis[3][4];
      Node node;
      node.f = static_cast<int>(shape.basis(s, basis));
      node.weight = w;
      for (int k = 0; k < 4; ++k) node.val[k] = scale_ * basis[0][k];
      nodes_.push_back(node);
    }
  }
}

int JerkSplineProblem::hessian_index(int r, int c) const {
  // Rows 0..3 hold 1..4 entries, every later row 4: (r, max(0, r - 3)) .. (r, r).
  const int base = r <= 4 ? r * (r + 1) / 2 : 10 + 4 * (r - 4);
  return base + c - std::max(0, r - 3);
}

Bounds JerkSplineProblem::variable_bounds() const {
  Bounds b;
  b.lower = Eigen::VectorXd::Constant(m_, lower_);
  b.upper = Eigen::VectorXd::Constant(m_, kInfinity);
  b.lower[0] = b.upper[0] = fixed_ends_[0];
  b.lower[m_ - 1] = b.upper[m_ - 1] = fixed_ends_[1];
  return b;
}

Bounds JerkSplineProblem::constraint_bounds() const {
  Bounds b;
  const auto m = static_cast<Eigen::Index>(active_.size());
  b.lower.resize(m);
  b.upper = Eigen::VectorXd::Constant(m, 1.0);
  for (Eigen::Index i = 0; i < m; ++i) {
    b.lower[i] =
        rows_[active_[static_cast<std::size_t>(i)]].kind == Kind::kVelocity ? -kInfinity : -1.0;
  }
  return b;
}

double JerkSplineProblem::row_value(const Row& r, ConstVectorRef x) {
  double v = dot4(r.lin, x, r.f);
  if (r.kind == Kind::kJerk) v *= std::sqrt(std::max(dot4(r.val, x, r.f), 0.0));
  return r.kind == Kind::kVelocity ? v : std::abs(v);
}

double JerkSplineProblem::max_row_value(ConstVectorRef x, bool lazy) const {
  double worst = 0.0;
  for (const Row& r : rows_) {
    if (r.lazy == lazy) worst = std::max(worst, row_value(r, x));
  }
  return worst;
}

int JerkSplineProblem::activate_rows(ConstVectorRef x, double threshold) {
  std::vector<char> on(rows_.size(), 0);
  for (std::size_t i : active_) on[i] = 1;
  int added = 0;
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    if (!on[i] && row_value(rows_[i], x) >= threshold) {
      on[i] = 1;
      ++added;
    }
  }
  active_.clear();
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    if (on[i]) active_.push_back(i);
  }
  return added;
}

void JerkSplineProblem::screen_rows(ConstVectorRef x, double relative, double absolute) {
  // The largest acceleration and jerk row of each check point at x.
  std::vector<double> top(2 * static_cast<std::size_t>(rows_.back().point + 1), 0.0);
  std::vector<double> value(rows_.size());
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    value[i] = row_value(r, x);
    if (r.kind == Kind::kVelocity) continue;
    double& t = top[2 * static_cast<std::size_t>(r.point) + (r.kind == Kind::kJerk ? 1 : 0)];
    t = std::max(t, value[i]);
  }
  active_.clear();
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    if (r.lazy) continue;
    bool on = value[i] >= absolute;
    if (r.kind != Kind::kVelocity) {
      on = on ||
           value[i] >=
               relative *
                   top[2 * static_cast<std::size_t>(r.point) + (r.kind == Kind::kJerk ? 1 : 0)];
    }
    if (on) active_.push_back(i);
  }
}

void JerkSplineProblem::set_start(ConstVectorRef x) { start_ = x; }

Eigen::VectorXd JerkSplineProblem::starting_point() const {
  if (start_.size() == m_) return start_;
  return initial_point();
}

Eigen::VectorXd JerkSplineProblem::initial_point() const {
  Eigen::VectorXd x(m_);
  for (int i = 0; i < m_; ++i) x[i] = greville_cap_[static_cast<std::size_t>(i)];
  x[0] = fixed_ends_[0];
  x[m_ - 1] = fixed_ends_[1];
  // Scale each inner control point by what the rows on it need (velocity and acceleration rows
  // go like the profile, jerk rows like its 3/2 power), a few times because a row also moves with
  // its neighbours' scales: a start near the shape of the answer, so that the rows screened at
  // it are the ones that bind (one uniform scale left the anchor's start 18 % and the wave path's
  // 40 % slower than the answer, and the screen missed rows).
  std::vector<double> need(static_cast<std::size_t>(m_));
  for (int pass = 0; pass < kStartPasses; ++pass) {
    std::fill(need.begin(), need.end(), 1.0);
    for (const Row& r : rows_) {
      double v = std::abs(dot4(r.lin, x, r.f));
      if (r.kind == Kind::kJerk)
        v = std::pow(v * std::sqrt(std::max(dot4(r.val, x, r.f), 0.0)), kTwoThirds);
      if (!(v > 0.0)) continue;
      for (int k = 0; k < 4; ++k) {
        if (r.lin[k] == 0.0 && r.val[k] == 0.0) continue;
        auto& n = need[static_cast<std::size_t>(r.f + k)];
        n = std::min(n, 1.0 / v);
      }
    }
    // A scale that changes quickly from one control point to the next makes b'' and so the
    // jerk rows large: take the smallest need over the neighbours that share a span.
    std::vector<double> smooth(need.size());
    for (int i = 0; i < m_; ++i) {
      double v = 1.0;
      for (int d = -kStartWindow; d <= kStartWindow; ++d) {
        const int k = std::clamp(i + d, 0, m_ - 1);
        v = std::min(v, need[static_cast<std::size_t>(k)]);
      }
      smooth[static_cast<std::size_t>(i)] = v;
    }
    for (int i = 1; i + 1 < m_; ++i) {
      x[i] = std::max(kStartFraction * smooth[static_cast<std::size_t>(i)] * x[i], 2.0 * lower_);
    }
  }
  // Last, one uniform scale that makes every row hold: Ipopt starts inside the feasible set.
  return scaled_inside(x, kStartFraction);
}

Eigen::VectorXd JerkSplineProblem::scaled_inside(ConstVectorRef x, double fraction) const {
  // Scaling the inner control points by k scales b (exactly so with rest ends), so velocity and
  // acceleration rows by k and jerk rows by k^1.5: the worst row in those units gives k.
  double worst = 0.0;
  for (const Row& r : rows_) {
    double v = std::abs(dot4(r.lin, x, r.f));
    if (r.kind == Kind::kJerk) {
      v = std::pow(v * std::sqrt(std::max(dot4(r.val, x, r.f), 0.0)), kTwoThirds);
    }
    worst = std::max(worst, v);
  }
  Eigen::VectorXd out = x;
  if (worst > fraction) {
    for (int i = 1; i + 1 < m_; ++i) out[i] = std::max(fraction / worst * x[i], 2.0 * lower_);
  }
  return out;
}

SparsityPattern JerkSplineProblem::jacobian_sparsity() const {
  SparsityPattern p;
  for (std::size_t i = 0; i < active_.size(); ++i) {
    for (int k = 0; k < 4; ++k) p.add(static_cast<int>(i), rows_[active_[i]].f + k);
  }
  return p;
}

SparsityPattern JerkSplineProblem::hessian_sparsity() const {
  SparsityPattern p;
  for (int r = 0; r < m_; ++r) {
    for (int c = std::max(0, r - 3); c <= r; ++c) p.add(r, c);
  }
  return p;
}

bool JerkSplineProblem::objective(ConstVectorRef x, bool /*new_x*/, double& f) {
  double t = 0.0;
  for (const Node& n : nodes_) {
    const double b = dot4(n.val, x, n.f);
    if (!(b > 0.0)) return false;
    t += n.weight / std::sqrt(b);
  }
  f = t;
  return std::isfinite(f);
}

bool JerkSplineProblem::objective_gradient(ConstVectorRef x, bool /*new_x*/, VectorRef grad) {
  grad.setZero();
  for (const Node& n : nodes_) {
    const double b = dot4(n.val, x, n.f);
    if (!(b > 0.0)) return false;
    const double d = -0.5 * n.weight / (b * std::sqrt(b));
    for (int k = 0; k < 4; ++k) grad[n.f + k] += d * n.val[k];
  }
  return grad.allFinite();
}

bool JerkSplineProblem::constraints(ConstVectorRef x, bool /*new_x*/, VectorRef g) {
  for (std::size_t i = 0; i < active_.size(); ++i) {
    const Row& r = rows_[active_[i]];
    double v = dot4(r.lin, x, r.f);
    if (r.kind == Kind::kJerk) {
      const double b = dot4(r.val, x, r.f);
      if (!(b > 0.0)) return false;
      v *= std::sqrt(b);
    }
    g[static_cast<Eigen::Index>(i)] = v;
  }
  return true;
}

bool JerkSplineProblem::jacobian_values(ConstVectorRef x, bool /*new_x*/, VectorRef values) {
  Eigen::Index e = 0;
  for (std::size_t i : active_) {
    const Row& r = rows_[i];
    if (r.kind != Kind::kJerk) {
      for (int k = 0; k < 4; ++k) values[e++] = r.lin[k];
      continue;
    }
    const double b = dot4(r.val, x, r.f);
    if (!(b > 0.0)) return false;
    const double rb = std::sqrt(b);
    const double l = dot4(r.lin, x, r.f);
    for (int k = 0; k < 4; ++k) values[e++] = rb * r.lin[k] + 0.5 * l / rb * r.val[k];
  }
  return true;
}

bool JerkSplineProblem::hessian_values(ConstVectorRef x, bool /*new_x*/, double sigma,
                                       ConstVectorRef lambda, bool /*new_lambda*/,
                                       VectorRef values) {
  values.setZero();
  // Adds coef (u v' + v u') on the 4 x 4 block of f (lower triangle).
  const auto add_sym = [&](int f, const double* u, const double* v, double coef) {
    for (int a = 0; a < 4; ++a) {
      for (int c = 0; c <= a; ++c) {
        values[hessian_index(f + a, f + c)] += coef * (u[a] * v[c] + v[a] * u[c]);
      }
    }
  };
  if (sigma != 0.0) {
    for (const Node& n : nodes_) {
      const double b = dot4(n.val, x, n.f);
      if (!(b > 0.0)) return false;
      // d2 (w b^-1/2) = 3/4 w b^-5/2 val val'; add_sym doubles the outer product.
      add_sym(n.f, n.val, n.val, sigma * 0.375 * n.weight / (b * b * std::sqrt(b)));
    }
  }
  for (std::size_t i = 0; i < active_.size(); ++i) {
    const Row& r = rows_[active_[i]];
    const double l = lambda[static_cast<Eigen::Index>(i)];
    if (r.kind != Kind::kJerk || l == 0.0) continue;
    const double b = dot4(r.val, x, r.f);
    if (!(b > 0.0)) return false;
    const double rb = std::sqrt(b);
    const double lin = dot4(r.lin, x, r.f);
    // g = sqrt(b) L: d2g = -L / (4 b^3/2) val val' + (val lin' + lin val') / (2 sqrt(b)).
    add_sym(r.f, r.val, r.val, -0.125 * l * lin / (b * rb));
    add_sym(r.f, r.val, r.lin, 0.5 * l / rb);
  }
  return values.allFinite();
}

}  // namespace urcam::solvers
