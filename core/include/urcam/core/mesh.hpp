#pragma once
/// @file
/// Triangle meshes of CAD parts and scans (the STL path source): reading binary and ASCII STL,
/// clean-up (vertex welding, degenerate and duplicate faces), a defect report (boundary and
/// non-manifold edges, components), consistent outward orientation and feature-aware vertex
/// normals. See docs/mesh.md for the rules, tolerances and the numbers measured on real files.
///
/// Frame and units: every coordinate is in metres, in the part frame P of the file after the unit
/// conversion and the up-axis rotation (`MeshLoadOptions`), so +z is "up" in P. Nothing here
/// prints; bad input is a `MeshLoadStatus`, misuse (bad options, out-of-range indices) throws
/// std::invalid_argument "expected X, got Y".

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "urcam/core/types.hpp"

namespace urcam {

/// Three vertex indices of a triangle. In a built `TriangleMesh` the order is counter-clockwise
/// seen from the outside: (v1 − v0) × (v2 − v0) points along the outward normal.
using Triangle = std::array<std::uint32_t, 3>;

/// Length unit of the coordinates written in a mesh file.
enum class LengthUnit {
  kMillimetre,  ///< mm: what CAD exports write (the default)
  kCentimetre,  ///< cm
  kMetre,       ///< m
  kInch,        ///< in = 25.4 mm
};

/// Which file axis points up. urcam's part frame is Z-up.
enum class UpAxis {
  kZ,  ///< kept as written
  kY,  ///< rotated +90° about x: (x, y, z)_file → (x, −z, y)_P, so file +y becomes P +z (a
       ///< proper rotation: handedness and triangle orientation are kept)
};

/// The unit named "mm", "cm", "m" or "in" (as on the command line and in job files); empty for
/// any other text.
[[nodiscard]] std::optional<LengthUnit> length_unit_from_name(std::string_view name);

/// The up axis named "z" or "y"; empty for any other text.
[[nodiscard]] std::optional<UpAxis> up_axis_from_name(std::string_view name);

/// Factor that converts `unit` to metres (e.g. 0.001 for kMillimetre).
[[nodiscard]] double metres_per_unit(LengthUnit unit);

/// Default relative weld tolerance: vertices closer than this × the bounding-box diagonal are
/// merged. 1e-9 is far below float32 resolution of real parts (~6e-8 relative), so it merges
/// bit-identical and rounding-level duplicates only, never distinct features.
inline constexpr double kDefaultWeldTolerance = 1e-9;
/// Default feature angle (rad): vertex normals are split across edges whose two face normals
/// differ by more than this (30°).
inline constexpr double kDefaultFeatureAngle = 0.5235987755982988;
/// Relative area below which a triangle counts as zero-area: |e1 × e2| ≤ this × (longest edge)².
/// That is a sine of the smallest angle of about 1e-10, far below what float32 input can mean.
inline constexpr double kZeroAreaTolerance = 1e-10;
/// Default cap on the triangle count a file may announce or contain (refused before allocating).
inline constexpr std::uint64_t kDefaultMaxTriangles = 50'000'000;

/// How a triangle soup becomes a `TriangleMesh` (clean-up, orientation, normals).
struct MeshBuildOptions {
  /// Weld tolerance relative to the bounding-box diagonal, ≥ 0 (0: merge bit-identical only).
  double weld_tolerance = kDefaultWeldTolerance;
  /// Feature angle in rad, in [0, π]: see kDefaultFeatureAngle.
  double feature_angle = kDefaultFeatureAngle;
  /// Open components (with boundary or non-manifold edges) are oriented so their normals face
  /// this point (m, in P) on area-weighted average. At most one of point and direction.
  std::optional<Vector3> outside_point;
  /// Open components are oriented so their normals point along this direction (any length > 0).
  std::optional<Vector3> outside_direction;
};

/// How a mesh file is read.
struct MeshLoadOptions {
  LengthUnit units = LengthUnit::kMillimetre;  ///< unit of the file's numbers
  UpAxis up = UpAxis::kZ;                      ///< the file's up axis
  /// Files announcing or holding more triangles are refused (kTooManyTriangles), ≥ 1.
  std::uint64_t max_triangles = kDefaultMaxTriangles;
  MeshBuildOptions build;  ///< clean-up, orientation, normals
};

/// What the clean-up found and did. Counts refer to the mesh after the step named.
struct MeshReport {
  std::size_t triangles_read = 0;           ///< triangles in the input
  std::size_t vertices_read = 0;            ///< corner vertices in the input (3 × triangles)
  std::size_t vertices_welded = 0;          ///< distinct vertices after welding (used ones)
  double weld_distance = 0.0;               ///< absolute weld tolerance used (m)
  std::size_t degenerate_removed = 0;       ///< triangles with a repeated vertex after welding
  std::size_t zero_area_removed = 0;        ///< distinct-vertex triangles with zero area
  std::size_t duplicate_faces_removed = 0;  ///< later copies of a face with the same vertex set
  std::size_t triangles_kept = 0;           ///< triangles of the built mesh
  std::size_t boundary_edges = 0;           ///< edges used by exactly one triangle
  std::size_t non_manifold_edges = 0;       ///< edges used by three or more triangles
  std::size_t components = 0;               ///< edge-connected components
  std::size_t closed_components = 0;        ///< components without boundary/non-manifold edges
  std::size_t flipped_triangles = 0;        ///< triangles whose vertex order was reversed
  /// Manifold edges whose two triangles could not be made to agree (non-orientable surface).
  std::size_t orientation_conflicts = 0;
  std::size_t vertex_normals = 0;  ///< distinct vertex normals after splitting at feature edges
};

/// An immutable, cleaned, consistently oriented triangle mesh with normals. Cheap to move, safe
/// to share read-only between threads. Built by `build_triangle_mesh` or the STL loader.
class TriangleMesh {
 public:
  /// An empty mesh (no vertices, no triangles).
  TriangleMesh() = default;

  /// Vertex positions (m, in P); every vertex is used by at least one triangle.
  [[nodiscard]] const std::vector<Vector3>& vertices() const { return vertices_; }
  /// Triangles, counter-clockwise from outside (see `Triangle`).
  [[nodiscard]] const std::vector<Triangle>& triangles() const { return triangles_; }
  /// Unit outward normal of each triangle.
  [[nodiscard]] const std::vector<Vector3>& face_normals() const { return face_normals_; }
  /// Distinct unit vertex normals: angle-weighted means of the face normals of one smooth fan
  /// (faces joined across manifold edges not sharper than the feature angle). A cube corner has
  /// three.
  [[nodiscard]] const std::vector<Vector3>& normals() const { return normals_; }
  /// For each triangle and corner k, the index into `normals()` of that corner's normal.
  [[nodiscard]] const std::vector<Triangle>& corner_normals() const { return corner_normals_; }
  /// Component id (0 .. component_count()−1) of each triangle; components are edge-connected.
  [[nodiscard]] const std::vector<std::uint32_t>& face_components() const {
    return face_components_;
  }
  /// Number of edge-connected components.
  [[nodiscard]] std::size_t component_count() const { return component_count_; }
  /// True when there are triangles and no boundary and no non-manifold edge.
  [[nodiscard]] bool closed() const { return closed_; }
  /// Smallest corner of the axis-aligned bounding box (m, in P); zero for an empty mesh.
  [[nodiscard]] const Vector3& bbox_min() const { return bbox_min_; }
  /// Largest corner of the axis-aligned bounding box (m, in P).
  [[nodiscard]] const Vector3& bbox_max() const { return bbox_max_; }
  /// Enclosed volume (m³): the sum of the (positive, after outward orientation) volumes of the
  /// closed components; 0 when none is closed. Overlapping bodies are counted twice.
  [[nodiscard]] double volume() const { return volume_; }

 private:
  friend struct MeshBuilder;
  std::vector<Vector3> vertices_;
  std::vector<Triangle> triangles_;
  std::vector<Vector3> face_normals_;
  std::vector<Vector3> normals_;
  std::vector<Triangle> corner_normals_;
  std::vector<std::uint32_t> face_components_;
  std::size_t component_count_ = 0;
  bool closed_ = false;
  Vector3 bbox_min_ = Vector3::Zero();
  Vector3 bbox_max_ = Vector3::Zero();
  double volume_ = 0.0;
};

/// A built mesh and what was done to it.
struct MeshBuildResult {
  TriangleMesh mesh;
  MeshReport report;
};

/// Cleans a triangle soup and builds the mesh: weld (hash grid, O(n)), drop triangles with a
/// repeated vertex, zero-area and duplicate faces, drop unused vertices, find edges and
/// components (O(n log n) edge sort), orient each component consistently (BFS over manifold
/// edges) and outward (signed volume for closed components, `outside_*` or else the majority of
/// the input orientation for open ones), then compute vertex normals split at feature edges.
/// `vertices` in m. Throws std::invalid_argument on misuse: an index ≥ vertices.size(), a
/// non-finite vertex, more than 2³² − 1 vertices, or bad options. Zero triangles give an empty
/// mesh.
[[nodiscard]] MeshBuildResult build_triangle_mesh(std::vector<Vector3> vertices,
                                                  const std::vector<Triangle>& triangles,
                                                  const MeshBuildOptions& options = {});

/// Outcome of reading a mesh file.
enum class MeshLoadStatus {
  kOk,                ///< read and built
  kCannotRead,        ///< missing, a folder or unreadable
  kEmpty,             ///< zero bytes
  kTruncated,         ///< binary STL ending inside a triangle or inside the 84-byte header
  kCountExceedsFile,  ///< the binary header announces more triangles than the file holds
  kTooManyTriangles,  ///< more than MeshLoadOptions::max_triangles (checked before allocating)
  kNonFinite,         ///< a NaN or infinite vertex coordinate
  kMalformed,         ///< ASCII STL that does not follow the grammar
  kNoTriangles,       ///< no triangle left (none in the file, or all degenerate)
};

/// Short name of a status ("ok", "truncated", ...).
[[nodiscard]] std::string_view to_string(MeshLoadStatus status);

/// Which STL flavour a file was read as.
enum class StlFormat { kUnknown, kBinary, kAscii };

/// A loaded mesh, or why not. On failure `mesh` is empty and `message` says
/// "FILE: line N: ..." (ASCII, N from 1) or "FILE: triangle K: ..." (binary, K from 0) or
/// "FILE: ...".
struct MeshLoadResult {
  MeshLoadStatus status = MeshLoadStatus::kOk;
  std::string message;  ///< empty when kOk
  StlFormat format = StlFormat::kUnknown;
  std::size_t trailing_bytes = 0;  ///< bytes after the last announced binary triangle (ignored)
  TriangleMesh mesh;
  MeshReport report;
  [[nodiscard]] bool ok() const { return status == MeshLoadStatus::kOk; }
};

/// Reads the STL file `path` (binary or ASCII, detected by content: see `parse_stl`).
[[nodiscard]] MeshLoadResult load_stl(const std::filesystem::path& path,
                                      const MeshLoadOptions& options = {});

/// Parses STL `bytes`; `source` names it in messages. Binary when the size is exactly
/// 84 + 50·n for the count n in bytes 80..83 (even if the header starts with "solid"); else ASCII
/// when it starts with "solid" and its first 512 bytes hold no NUL; else binary (then truncated or
/// count-exceeds-file). O(n) plus the build; throws std::invalid_argument on bad options.
[[nodiscard]] MeshLoadResult parse_stl(std::string_view bytes, std::string_view source,
                                       const MeshLoadOptions& options = {});

}  // namespace urcam
