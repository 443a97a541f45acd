#pragma once
/// @file
/// Paths on the surface of a triangle mesh between picked points (the CAD-part path source):
/// geodesic (shortest path on the polyhedral surface, points anywhere on faces and edges), plane
/// section, a concave seam (inner corner, tube foot on a plate) with the corner-bisecting normal,
/// and the seed paper's node-only "Middle Surface Node" bisection as a baseline; then
/// resampling by arc length. See docs/surface.md for the algorithms and measured accuracy.
///
/// Picks are given already on the surface (`SurfacePoint`: a triangle and barycentric
/// coordinates). Snapping 3D points onto the part needs a spatial index, which lives in
/// urcam::solvers (urcam/solvers/mesh_query.hpp); core has no FCL dependency.
///
/// Frame and units: the mesh's part frame P, metres, radians. Nothing here prints.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// "No triangle": a boundary or non-manifold edge has no single neighbour.
inline constexpr std::uint32_t kNoFace = 0xffffffffU;

/// A point on a mesh surface: triangle `face` and barycentric coordinates (b0, b1, b2) of its
/// corners (each ≥ 0, sum 1), so the point is Σ b_k · vertices()[triangles()[face][k]].
struct SurfacePoint {
  std::uint32_t face = 0;
  Vector3 barycentric = Vector3::Constant(1.0 / 3.0);
};

/// Read-only adjacency of a `TriangleMesh` for walking on its surface: the neighbour of each
/// triangle across each edge (manifold edges only), vertex angle sums, vertex→triangle and
/// vertex→vertex (edge graph) lists. Built in O(n log n). Keeps a reference to the mesh, which
/// must outlive it and not move. Safe to share read-only between threads.
class SurfaceTopology {
 public:
  /// Builds the adjacency of `mesh`. Throws std::invalid_argument "expected a mesh with
  /// triangles, got none" for an empty mesh.
  explicit SurfaceTopology(const TriangleMesh& mesh);

  /// The mesh this was built from.
  [[nodiscard]] const TriangleMesh& mesh() const { return *mesh_; }
  /// Triangle across edge k (corners k → k+1 mod 3) of `face`; kNoFace at boundary and
  /// non-manifold edges.
  [[nodiscard]] std::uint32_t neighbor(std::uint32_t face, int k) const {
    return neighbors_[3 * static_cast<std::size_t>(face) + static_cast<std::size_t>(k)];
  }
  /// Sum of the corner angles (rad) of the triangles around vertex v (2π where flat).
  [[nodiscard]] double vertex_angle(std::uint32_t v) const { return vertex_angle_[v]; }
  /// True when every edge at v is manifold, so the triangles around v form one closed fan.
  [[nodiscard]] bool vertex_interior(std::uint32_t v) const { return vertex_interior_[v] != 0; }
  /// One triangle using vertex v.
  [[nodiscard]] std::uint32_t vertex_face(std::uint32_t v) const { return vertex_face_[v]; }
  /// Edge graph in CSR form: neighbours of v are edge_targets()[edge_offsets()[v] ..
  /// edge_offsets()[v + 1]) with lengths edge_lengths() (m).
  [[nodiscard]] const std::vector<std::uint32_t>& edge_offsets() const { return edge_offsets_; }
  [[nodiscard]] const std::vector<std::uint32_t>& edge_targets() const { return edge_targets_; }
  [[nodiscard]] const std::vector<double>& edge_lengths() const { return edge_lengths_; }
  /// True when the vertex normals of the two triangles differ along edge k of `face` (a feature
  /// edge: the normal switches there), or the edge has no single neighbour.
  [[nodiscard]] bool feature_edge(std::uint32_t face, int k) const;

 private:
  const TriangleMesh* mesh_;
  std::vector<std::uint32_t> neighbors_;
  std::vector<double> vertex_angle_;
  std::vector<std::uint8_t> vertex_interior_;
  std::vector<std::uint32_t> vertex_face_;
  std::vector<std::uint32_t> edge_offsets_;
  std::vector<std::uint32_t> edge_targets_;
  std::vector<double> edge_lengths_;
};

/// Position (m, in P) of a surface point. Throws std::invalid_argument for a face out of range.
[[nodiscard]] Vector3 surface_position(const TriangleMesh& mesh, const SurfacePoint& point);

/// Unit outward normal at a surface point: the barycentric blend of the triangle's corner
/// normals (`TriangleMesh::corner_normals`), so it is smooth across smooth edges and switches at
/// feature edges. Falls back to the face normal if the blend vanishes.
[[nodiscard]] Vector3 surface_normal(const TriangleMesh& mesh, const SurfacePoint& point);

/// The surface point at mesh vertex v (a triangle using v, barycentric 1 at that corner).
/// Throws std::invalid_argument "expected a vertex index < N, got V".
[[nodiscard]] SurfacePoint surface_point_at_vertex(const SurfaceTopology& topology,
                                                   std::uint32_t v);

/// Barycentric coordinates of p (m, in P) projected onto the plane of `face`, clamped to the
/// triangle (so the result is a valid SurfacePoint on that face).
[[nodiscard]] SurfacePoint surface_point_in_face(const TriangleMesh& mesh, std::uint32_t face,
                                                 const Vector3& p_P);

/// How consecutive picks are connected.
enum class SurfaceMethod {
  /// Shortest path on the polyhedral surface (default): A* on the edge graph, then exact
  /// straightening (funnel over the unfolded strip of triangles) with FlipOut-style rerouting
  /// around vertices where the path bends by less than π on one side, until it is a locally
  /// shortest geodesic. Three strips round the A* path are straightened (fewer faces at each
  /// vertex, all on its left, all on its right) and the shortest kept, since along a ring of
  /// cone vertices (a cylinder's wall/cap edge) both sides hold a local geodesic. Points lie on
  /// edges and inside faces.
  kGeodesic,
  /// Section of the surface by the plane through both picks that contains their mean normal
  /// (the "straight line across a curved panel"); the shorter of the two ways round.
  kPlane,
  /// The seed paper's Middle Surface Node bisection (section 2.4.1): mesh nodes only, consecutive
  /// nodes joined by straight chords. A baseline; needs `SurfacePathOptions::project`.
  kPaper,
  /// Follow a chain of concave feature edges (the inner corner of an L bracket, the foot of a
  /// tube standing on a plate): each pick is snapped to the nearest point of a seam edge (within
  /// `SurfacePathOptions::seam_tolerance`), consecutive picks are joined by the shortest walk
  /// along the chain (Dijkstra on the seam edges), and each point's normal `n_P` is the bisector
  /// normalised(n1 + n2) of the two faces meeting there, so tool Z = −n_P points into the
  /// corner. Seam edges: manifold feature edges whose dihedral seen from outside is < 180° (the
  /// second face's far corner lies on the outer side of the first face's plane), plus contact
  /// edges between components: a feature edge of one component lying on a face of another
  /// within `seam_contact_tolerance` (the tube's bottom ring on the plate), its faces then being
  /// the visible face of the edge (not facing the other body) and the other body's face.
  kSeam,
};

/// Name of a method ("geodesic", "plane", "paper", "seam").
[[nodiscard]] const char* to_string(SurfaceMethod method);

/// How the path is built.
struct SurfacePathOptions {
  SurfaceMethod method = SurfaceMethod::kGeodesic;  ///< see SurfaceMethod
  /// Resampling step (m, > 0, default 2 mm): each stretch between kept points (picks and feature
  /// edge crossings) is split into the fewest equal arc-length pieces no longer than this.
  double step = 0.002;
  /// Cap on straightening passes per geodesic segment (≥ 1, default 10 000); reaching it is
  /// reported in the statistics, the path is still valid but maybe not fully straightened.
  int max_straightening_passes = 10000;
  /// Closest point on the mesh for a point in space (m, in P). Needed by kPaper only (its
  /// "nearest face" step); urcam/solvers/mesh_query.hpp provides one.
  std::function<SurfacePoint(const Vector3& p_P)> project;
  /// kSeam: largest distance (m, ≥ 0, default 2 mm) from a pick to the nearest seam edge; a
  /// pick farther away fails with kSeamPickOff naming the pick and its distance.
  double seam_tolerance = 0.002;
  /// kSeam: an edge of one component counts as lying on another component when its end points
  /// and midpoint are within this distance (m, ≥ 0, default 0.01 mm) of that component's faces.
  double seam_contact_tolerance = 1e-5;
};

/// One point of a surface path.
struct SurfacePathPoint {
  Vector3 p_P = Vector3::Zero();   ///< position (m, in P)
  Vector3 n_P = Vector3::UnitZ();  ///< unit outward normal (see surface_normal) on `point.face`
  /// Where it is: the face is the one holding the path piece that leaves this point (at an edge
  /// crossing, the face entered), so `n_P` is the normal the tool sees from here on.
  SurfacePoint point;
  double s = 0.0;        ///< arc length from the first pick (m)
  int pick = -1;         ///< index of the pick this point is, or −1
  bool feature = false;  ///< the path crosses a feature edge here (normal switches)
  /// kSeam: the second face meeting at the seam here (kNoFace otherwise; may belong to another
  /// component); `n_P` is then normalised(n(point) + n(seam_face at p_P)), the corner bisector.
  std::uint32_t seam_face = kNoFace;
};

/// Outcome of find_surface_path.
enum class SurfacePathStatus {
  kOk,
  kNoRoute,      ///< two consecutive picks are on unconnected parts of the mesh
  kPlaneFailed,  ///< kPlane: the section leaves the surface (boundary) before the next pick
  kSeamPickOff,  ///< kSeam: a pick is farther than seam_tolerance from every seam edge
};

/// Statistics of a path.
struct SurfacePathStats {
  std::size_t straightening_passes = 0;  ///< funnel passes over all geodesic segments
  std::size_t flips = 0;                 ///< reroutes around vertices
  std::size_t pass_cap_hits = 0;         ///< segments that hit max_straightening_passes
  std::size_t fallback_segments = 0;     ///< segments left as edge paths (non-manifold fans)
  std::size_t feature_crossings = 0;     ///< feature edges crossed
  std::size_t seam_edges = 0;            ///< kSeam: seam edges found (concave + contact)
  std::size_t seam_contact_edges = 0;    ///< kSeam: of which contact edges between components
  double max_seam_snap = 0.0;            ///< kSeam: largest pick-to-seam distance (m)
};

/// A path through all picks, in order.
struct SurfacePath {
  SurfacePathStatus status = SurfacePathStatus::kOk;
  std::string message;          ///< empty when ok; names the segment "picks I and I+1" (from 1)
  std::size_t bad_segment = 0;  ///< 0-based index of the failing segment (pick i → i+1)
  std::size_t bad_pick = 0;     ///< kSeamPickOff: 0-based index of the pick off the seam
  /// The path as computed, before resampling: picks, every edge crossing and vertex touched.
  std::vector<SurfacePathPoint> exact;
  /// Resampled at `SurfacePathOptions::step`, keeping picks and feature crossings.
  std::vector<SurfacePathPoint> points;
  double length = 0.0;                  ///< total arc length (m)
  std::vector<double> segment_lengths;  ///< arc length of each pick-to-pick segment (m)
  SurfacePathStats stats;
  [[nodiscard]] bool ok() const { return status == SurfacePathStatus::kOk; }
};

/// Connects consecutive picks on the surface (see SurfaceMethod) and resamples. Needs ≥ 2 picks.
/// Throws std::invalid_argument on misuse: fewer than 2 picks, a face out of range, barycentric
/// coordinates that are negative (< −1e-9), non-finite or do not sum to 1 within 1e-9, a bad
/// step, kPaper without `project`. Deterministic. Complexity per segment: A* O(n log n) plus
/// O(k) per straightening pass over a strip of k triangles.
[[nodiscard]] SurfacePath find_surface_path(const SurfaceTopology& topology,
                                            const std::vector<SurfacePoint>& picks,
                                            const SurfacePathOptions& options = {});

}  // namespace urcam
