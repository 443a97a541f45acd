#pragma once
/// @file
/// Closest-point queries on a triangle mesh through a bounding-volume hierarchy (FCL's
/// BVHModel<AABB> with urcam's fitter, splitter and exact leaf test; no FCL type is in this
/// header). Used to snap picked points onto a part
/// before `urcam::find_surface_path` (core), which takes picks already on the surface.
///
/// Frame and units: the mesh's part frame P, metres.

#include <cstdint>
#include <memory>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/surface_path.hpp"
#include "urcam/core/types.hpp"

namespace urcam {

/// The point of a mesh closest to a query point.
struct MeshClosestPoint {
  SurfacePoint point;             ///< triangle index and barycentric coordinates
  Vector3 p_P = Vector3::Zero();  ///< the closest point (m, in P)
  double distance = 0.0;          ///< |query − p_P| (m)
};

/// An immutable closest-point index over a `TriangleMesh` (it keeps the mesh alive: shared, or
/// a private copy). Built in O(n log n); each query is O(log n) typically. Queries are const and
/// safe to run from several threads at once.
class MeshClosestPointIndex {
 public:
  /// Builds the hierarchy over a copy of `mesh`. Throws std::invalid_argument "expected a mesh
  /// with triangles, got none" for an empty mesh.
  explicit MeshClosestPointIndex(const TriangleMesh& mesh);
  /// Builds the hierarchy over a shared mesh (no copy: ~0.1 s less for a million triangles).
  /// Throws as above for a null or empty mesh.
  explicit MeshClosestPointIndex(std::shared_ptr<const TriangleMesh> mesh);
  ~MeshClosestPointIndex();
  MeshClosestPointIndex(MeshClosestPointIndex&&) noexcept;
  MeshClosestPointIndex& operator=(MeshClosestPointIndex&&) noexcept;
  MeshClosestPointIndex(const MeshClosestPointIndex&) = delete;
  MeshClosestPointIndex& operator=(const MeshClosestPointIndex&) = delete;

  /// The closest point of the mesh to `p_P` (m, in P): exact (the BVH finds the triangle, the
  /// point on it is computed in closed form). Throws std::invalid_argument for a non-finite
  /// query.
  [[nodiscard]] MeshClosestPoint closest_point(const Vector3& p_P) const;

  /// Number of triangles indexed.
  [[nodiscard]] std::size_t triangle_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Why a pick could not be placed on the surface.
enum class SnapStatus {
  kOk,          ///< every pick is within the tolerance
  kOffSurface,  ///< a pick is farther from the part than the tolerance
};

/// Picks snapped to the surface.
struct SnapResult {
  SnapStatus status = SnapStatus::kOk;
  std::string message;  ///< "pick I (x, y, z) is D mm from the part (tolerance T mm)"; I from 1
  std::size_t bad_index = 0;        ///< 0-based index of the first offending pick (when not kOk)
  std::vector<SurfacePoint> picks;  ///< one per input pick (when kOk)
  std::vector<double> distances;    ///< distance of each input pick to the part (m)
  [[nodiscard]] bool ok() const { return status == SnapStatus::kOk; }
};

/// Snaps each point of `p_P` (m, in P) to its closest point on the mesh. A pick farther than
/// `tolerance` (m, ≥ 0) is reported by index and distance. O(k log n).
[[nodiscard]] SnapResult snap_picks(const MeshClosestPointIndex& index,
                                    const std::vector<Vector3>& p_P, double tolerance);

}  // namespace urcam
