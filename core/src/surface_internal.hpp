#pragma once
// Internals of the surface-path methods (not installed).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "urcam/core/surface_path.hpp"

namespace urcam::surface_detail {

/// A point of one pick-to-pick segment: position, the face holding the piece that leaves it
/// (the end pick: its own face) and whether a feature edge is crossed here.
struct RawPoint {
  Vector3 p = Vector3::Zero();
  std::uint32_t face = 0;
  bool feature = false;
};

/// One pick-to-pick segment.
struct SegmentResult {
  bool ok = true;
  SurfacePathStatus status = SurfacePathStatus::kOk;
  std::string reason;            ///< why not ok (without the "picks I and J" prefix)
  std::vector<RawPoint> points;  ///< from the start pick to the end pick inclusive
  std::size_t passes = 0;
  std::size_t flips = 0;
  bool cap_hit = false;
  bool fallback = false;
};

/// Shortest path on the surface from a to b (see SurfaceMethod::kGeodesic).
[[nodiscard]] SegmentResult geodesic_segment(const SurfaceTopology& topology, const SurfacePoint& a,
                                             const SurfacePoint& b, int max_passes);

/// Plane section from a to b (see SurfaceMethod::kPlane).
[[nodiscard]] SegmentResult plane_segment(const SurfaceTopology& topology, const SurfacePoint& a,
                                          const SurfacePoint& b);

/// The paper's Middle Surface Node bisection from a to b (see SurfaceMethod::kPaper).
[[nodiscard]] SegmentResult paper_segment(
    const SurfaceTopology& topology, const SurfacePoint& a, const SurfacePoint& b,
    const std::function<SurfacePoint(const Vector3&)>& project);

/// Local edge index k of `face` joining vertices p and q (either order), or −1.
[[nodiscard]] int edge_index(const Triangle& t, std::uint32_t p, std::uint32_t q);

/// True when triangle t uses vertex v.
[[nodiscard]] inline bool uses_vertex(const Triangle& t, std::uint32_t v) {
  return t[0] == v || t[1] == v || t[2] == v;
}

}  // namespace urcam::surface_detail
