#pragma once
// Internal to urcam::core: the clock of a smooth path-speed profile (t <-> s), shared by
// retime_with_speed_spline (retime.cpp) and its tests through the public functions only.
#include <cstddef>
#include <vector>

#include "urcam/core/retime.hpp"

namespace urcam::detail {

/// t(s) = integral of ds / sqrt(b(s)) for a SpeedSpline, and its inverse for increasing t. Each
/// span is cut into kQuarters pieces with their start times precomputed by Gauss-Legendre
/// (8 nodes); the first and last piece are integrated in u with s = w u^2 (s = 1 - w u^2), which
/// removes the 1 / sqrt(s) singularity of a rest end. Holds a cursor: not thread-safe.
class SpeedClock {
 public:
  static constexpr std::size_t kQuarters = 4;

  explicit SpeedClock(const SpeedSpline& b);

  /// Total time (s); infinite if b is not positive inside.
  [[nodiscard]] double duration() const { return start_.back(); }
  /// Time at s in [0, 1]. O(1) (8 evaluations of b).
  [[nodiscard]] double time_at(double s) const;
  /// s at time t (clamped to [0, duration]), for non-decreasing t between rewinds (O(1)
  /// amortised; a safeguarded Newton iteration on the piece that contains t).
  double s_at(double t);
  void rewind() {
    piece_ = 0;
    x_ = -1.0;
  }
  /// Pieces (kQuarters per span) and where piece j starts.
  [[nodiscard]] std::size_t pieces() const { return start_.size() - 1; }
  [[nodiscard]] double piece_start(std::size_t j) const;
  [[nodiscard]] double piece_width(std::size_t j) const;

 private:
  // Time from the piece's start (or, for the last piece, to its end) to parameter x in [0, 1],
  // and its derivative dt/dx.
  [[nodiscard]] double partial(std::size_t j, double x) const;
  [[nodiscard]] double density(std::size_t j, double x) const;
  [[nodiscard]] double s_of(std::size_t j, double x) const;

  const SpeedSpline& b_;
  std::vector<double> start_;  // start_[j] = t at the start of piece j; start_.back() = duration
  std::size_t piece_ = 0;
  double x_ = -1.0;  // x and target of the last s_at on piece_ (-1: none)
  double x_target_ = -1.0;
};

}  // namespace urcam::detail
