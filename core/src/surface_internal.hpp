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
  std::uint32_t seam_face = kNoFace;  ///< kSeam: the second face of the corner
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

/// One seam edge between mesh vertices a and b: `face` holds the edge (a mesh edge of it),
/// `other` is the second face of the corner (the neighbour, or a face of another component).
struct SeamEdge {
  std::uint32_t a = 0;
  std::uint32_t b = 0;
  std::uint32_t face = 0;
  std::uint32_t other = 0;
  bool contact = false;
};

/// The seam edges of a mesh and their vertex adjacency (CSR over mesh vertices).
struct SeamGraph {
  std::vector<SeamEdge> edges;
  std::vector<std::uint32_t> offsets;   ///< size vertices + 1
  std::vector<std::uint32_t> incident;  ///< edge indices at each vertex
};

/// Finds the concave feature edges and the contact edges (see SurfaceMethod::kSeam).
/// Contact search is O(candidate edges × faces) and only runs with several components.
[[nodiscard]] SeamGraph build_seam_graph(const SurfaceTopology& topology, double contact_tolerance);

/// A pick snapped onto a seam edge.
struct SeamSnap {
  std::uint32_t edge = 0;
  Vector3 p = Vector3::Zero();
  double distance = 0.0;
};

/// Nearest point of any seam edge to p (ties: lowest edge index). graph.edges must be non-empty.
[[nodiscard]] SeamSnap snap_to_seam(const TriangleMesh& mesh, const SeamGraph& graph,
                                    const Vector3& p);

/// Shortest walk along the seam chain from a to b (see SurfaceMethod::kSeam).
[[nodiscard]] SegmentResult seam_segment(const TriangleMesh& mesh, const SeamGraph& graph,
                                         const SeamSnap& a, const SeamSnap& b);

/// The corner bisector normalised(n(face at p) + n(other at p)); n(face) if they cancel.
[[nodiscard]] Vector3 seam_normal(const TriangleMesh& mesh, std::uint32_t face, std::uint32_t other,
                                  const Vector3& p);

/// Local edge index k of `face` joining vertices p and q (either order), or −1.
[[nodiscard]] int edge_index(const Triangle& t, std::uint32_t p, std::uint32_t q);

/// True when triangle t uses vertex v.
[[nodiscard]] inline bool uses_vertex(const Triangle& t, std::uint32_t v) {
  return t[0] == v || t[1] == v || t[2] == v;
}

}  // namespace urcam::surface_detail
