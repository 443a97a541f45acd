// The smooth path-speed profile b(s) (a clamped cubic B-spline; Eigen's Splines module gives the
// basis) and its clock t(s). See retime.hpp and docs/retime.md ("Jerk limits").
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/Splines>
#include <utility>

#include "retime_internal.hpp"
#include "urcam/core/retime.hpp"

namespace urcam {
namespace {

using BSpline = Eigen::Spline<double, 1, 3>;

// Gauss-Legendre nodes on [0, 1] (8 points) and their weights.
constexpr int kGauss = 8;
constexpr double kGaussNode[kGauss] = {
    0.019855071751231856, 0.10166676129318664, 0.2372337950418355, 0.4082826787521751,
    0.5917173212478249,   0.7627662049581645,  0.8983332387068134, 0.9801449282487681};
constexpr double kGaussWeight[kGauss] = {
    0.050614268145188129, 0.11119051722668724, 0.15685332293894364, 0.18134189168918099,
    0.18134189168918099,  0.15685332293894364, 0.11119051722668724, 0.050614268145188129};

/// The clamped knot vector of a cubic B-spline on the span boundaries `breaks` (0 .. 1): the ends
/// four times, the inner boundaries once.
BSpline::KnotVectorType clamped_knots(const std::vector<double>& breaks) {
  const auto spans = static_cast<Eigen::Index>(breaks.size() - 1);
  BSpline::KnotVectorType k(spans + 7);
  for (Eigen::Index i = 0; i < k.size(); ++i) {
    k[i] = breaks[static_cast<std::size_t>(std::clamp<Eigen::Index>(i - 3, 0, spans))];
  }
  return k;
}

}  // namespace

SpeedSpline::SpeedSpline(std::vector<double> control, std::vector<double> breaks)
    : control_(std::move(control)), breaks_(std::move(breaks)) {
  const std::size_t m = control_.size();
  if (m < 4) {
    throw std::invalid_argument("SpeedSpline: expected at least 4 control points, got " +
                                std::to_string(m));
  }
  for (std::size_t i = 0; i < m; ++i) {
    const double c = control_[i];
    const bool end = i == 0 || i + 1 == m;
    if (!std::isfinite(c) || c < 0.0 || (!end && !(c > 0.0))) {
      throw std::invalid_argument("SpeedSpline: expected control point " + std::to_string(i) +
                                  (end ? " finite and >= 0" : " finite and > 0") + ", got " +
                                  std::to_string(c));
    }
  }
  const std::size_t spans = m - 3;
  if (breaks_.empty()) {
    breaks_.resize(spans + 1);
    for (std::size_t l = 0; l <= spans; ++l) {
      breaks_[l] = static_cast<double>(l) / static_cast<double>(spans);
    }
    breaks_.back() = 1.0;
  }
  if (breaks_.size() != spans + 1) {
    throw std::invalid_argument("SpeedSpline: expected " + std::to_string(spans + 1) +
                                " span boundaries (control points - 2), got " +
                                std::to_string(breaks_.size()));
  }
  if (breaks_.front() != 0.0 || breaks_.back() != 1.0) {
    throw std::invalid_argument("SpeedSpline: expected span boundaries from 0 to 1, got " +
                                std::to_string(breaks_.front()) + " to " +
                                std::to_string(breaks_.back()));
  }
  for (std::size_t l = 1; l < breaks_.size(); ++l) {
    if (!(breaks_[l] > breaks_[l - 1])) {
      throw std::invalid_argument("SpeedSpline: expected increasing span boundaries, got " +
                                  std::to_string(breaks_[l]) + " after " +
                                  std::to_string(breaks_[l - 1]));
    }
  }
  BSpline::ControlPointVectorType ctrl(1, static_cast<Eigen::Index>(m));
  for (std::size_t i = 0; i < m; ++i) ctrl(0, static_cast<Eigen::Index>(i)) = control_[i];
  const BSpline spline(clamped_knots(breaks_), ctrl);
  // Taylor coefficients at each span's start (the right-hand limits: Eigen picks the span that
  // starts at a knot), so that evaluation is a cubic in the hot loops of the clock.
  poly_.resize(spans);
  for (std::size_t l = 0; l < spans; ++l) {
    const auto d = spline.derivatives<3>(breaks_[l], 3);
    poly_[l] = {d(0, 0), d(0, 1), 0.5 * d(0, 2), d(0, 3) / 6.0};
  }
}

std::size_t SpeedSpline::span(double s) const {
  const auto it = std::upper_bound(breaks_.begin() + 1, breaks_.end() - 1, s);
  return static_cast<std::size_t>(it - breaks_.begin()) - 1;
}

void SpeedSpline::evaluate(double s, double& b, double& db, double& ddb) const {
  const double c = std::clamp(s, 0.0, 1.0);
  const std::size_t l = span(c);
  const auto& p = poly_[l];
  const double u = c - breaks_[l];
  b = p[0] + u * (p[1] + u * (p[2] + u * p[3]));
  db = p[1] + u * (2.0 * p[2] + 3.0 * u * p[3]);
  ddb = 2.0 * p[2] + 6.0 * u * p[3];
}

std::size_t SpeedSpline::basis(double s, double (&out)[3][4]) const {
  const BSpline::KnotVectorType knots = clamped_knots(breaks_);
  // Eigen's span index is that of the last knot <= s (the last span at s = 1); its basis
  // functions belong to the control points span - 3 .. span. (At a knot this may be the span on
  // the other side of `span(s)`'s: b is C2 there, so both give the same b, b', b''.)
  const double u = std::clamp(s, 0.0, 1.0);
  const auto d = BSpline::BasisFunctionDerivatives(u, 2, 3, knots);
  const auto first = static_cast<std::size_t>(BSpline::Span(u, 3, knots)) - 3;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 4; ++k) out[r][k] = d(r, k);
  }
  return first;
}

namespace detail {

SpeedClock::SpeedClock(const SpeedSpline& b) : b_(b) {
  const std::size_t n = b.spans() * kQuarters;
  start_.assign(n + 1, 0.0);
  for (std::size_t j = 0; j < n; ++j) start_[j + 1] = start_[j] + partial(j, 1.0);
}

double SpeedClock::piece_start(std::size_t j) const {
  const std::size_t l = j / kQuarters;
  const double a = b_.breaks()[l];
  return a + static_cast<double>(j % kQuarters) * (b_.breaks()[l + 1] - a) /
                 static_cast<double>(kQuarters);
}

double SpeedClock::piece_width(std::size_t j) const {
  const std::size_t l = j / kQuarters;
  return (b_.breaks()[l + 1] - b_.breaks()[l]) / static_cast<double>(kQuarters);
}

double SpeedClock::s_of(std::size_t j, double x) const {
  const double w = piece_width(j);
  if (j == 0) return w * x * x;
  if (j + 1 == pieces()) return 1.0 - w * x * x;
  return piece_start(j) + w * x;
}

double SpeedClock::density(std::size_t j, double x) const {
  const double w = piece_width(j);
  double bv = 0.0, db = 0.0, ddb = 0.0;
  b_.evaluate(s_of(j, x), bv, db, ddb);
  const double ds_dx = (j == 0 || j + 1 == pieces()) ? 2.0 * w * x : w;
  if (!(bv > 0.0)) return ds_dx == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return ds_dx / std::sqrt(bv);
}

double SpeedClock::partial(std::size_t j, double x) const {
  double sum = 0.0;
  for (int g = 0; g < kGauss; ++g) sum += kGaussWeight[g] * density(j, x * kGaussNode[g]);
  return x * sum;
}

double SpeedClock::time_at(double s) const {
  const double c = std::clamp(s, 0.0, 1.0);
  const std::size_t l = b_.span(c);
  const double width = (b_.breaks()[l + 1] - b_.breaks()[l]) / static_cast<double>(kQuarters);
  const auto q = std::min(static_cast<std::size_t>((c - b_.breaks()[l]) / width), kQuarters - 1);
  const std::size_t j = l * kQuarters + q;
  if (j == 0) return partial(0, std::sqrt(c / width));
  if (j + 1 == pieces()) {
    return start_.back() - partial(j, std::sqrt(std::max(1.0 - c, 0.0) / width));
  }
  return start_[j] + partial(j, std::clamp((c - piece_start(j)) / width, 0.0, 1.0));
}

double SpeedClock::s_at(double t) {
  const std::size_t n = pieces();
  if (!(t > 0.0)) return 0.0;
  if (t >= start_.back()) return 1.0;
  if (piece_ + 1 < n && start_[piece_ + 1] <= t) {
    while (piece_ + 1 < n && start_[piece_ + 1] <= t) ++piece_;
    x_ = -1.0;  // no usable previous point on this piece
  }
  const std::size_t j = piece_;
  const bool last = j + 1 == n;
  // The last piece runs backwards in x (x = 0 at s = 1): match the time still to go.
  const double target = last ? start_.back() - t : t - start_[j];
  const double span_time = start_[j + 1] - start_[j];
  double lo = 0.0, hi = 1.0;
  // First guess: from the previous call on this piece, a first-order step (dt / density);
  // otherwise t is nearly linear in x on every piece (u ~ t near a rest end).
  double x = std::clamp(target / span_time, 0.0, 1.0);
  if (x_ >= 0.0 && x_target_ >= 0.0) {
    const double d = density(j, x_);
    if (d > 0.0) x = std::clamp(x_ + (target - x_target_) / d, 0.0, 1.0);
  }
  const double tol = 1e-15 * (1.0 + start_.back());
  for (int it = 0; it < 60; ++it) {
    const double r = partial(j, x) - target;
    if (std::abs(r) <= tol) break;
    if (r > 0.0) {
      hi = x;
    } else {
      lo = x;
    }
    const double d = density(j, x);
    double next = d > 0.0 ? x - r / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo < 1e-16) break;
    // A Newton step this small converges quadratically (t(x) is smooth with a bounded second
    // derivative on the piece): the next residual is ~(step)^2, far below the tolerance.
    const bool tiny = std::abs(next - x) < 1e-8;
    x = next;
    if (tiny) break;
  }
  x_ = x;
  x_target_ = target;
  return s_of(j, x);
}

}  // namespace detail
}  // namespace urcam
