#pragma once
// Private representation of urcam::solvers::CollisionScene (FCL types live only here and in the
// collision*.cpp files).

#include <fcl/fcl.h>

#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "urcam/core/kinematic_chain.hpp"
#include "urcam/solvers/collision.hpp"

namespace urcam::solvers {

/// A flat end face of a convex primitive, in the geometry's frame: the face lies in the plane
/// normal·x = offset, which is the primitive's support plane in direction `normal` (unit), and
/// it contains the disk of radius `radius` about `centre` in that plane. A triangle beyond the
/// plane whose nearest vertex projects into the disk is at exactly the plane distance: the
/// mesh–primitive distance takes it without GJK (see ShapeMeshDistance).
struct FlatEnd {
  Vector3 normal = Vector3::UnitZ();
  Vector3 centre = Vector3::Zero();
  double offset = 0.0;
  double radius = 0.0;
};

/// One FCL geometry rigidly attached to its body's frame.
struct CollisionPiece {
  std::shared_ptr<const fcl::CollisionGeometryd> geometry;
  bool is_bvh = false;
  /// An fcl::Convexd standing in for a link mesh (LinkGeometry::kHull).
  bool hull = false;
  /// The convex hull of a robot link's mesh kept as a BVH (LinkGeometry::kMesh), in the same
  /// frame: it contains the mesh, so its distance is a lower bound on the mesh's, one GJK
  /// instead of a traversal when that bound alone is past the cutoff.
  std::shared_ptr<const fcl::Convexd> bound;
  int body = -1;
  /// Pose of the geometry in its body frame (for the tool: already composed with X_L6T).
  Isometry3 X_FS = Isometry3::Identity();
  /// Local AABB of the geometry (centre and half extents), copied out of FCL at build time so
  /// that queries never touch FCL's mutable AABB members.
  Vector3 aabb_center = Vector3::Zero();
  Vector3 aabb_half = Vector3::Zero();
  /// Flat ends facing ±z (cylinders, boxes, frusta, a cone's base): `ends[0..num_ends)`.
  std::array<FlatEnd, 2> ends{};
  int num_ends = 0;
  /// > 0: the geometry is the polygonal frustum of make_frustum with this many sides (vertex k
  /// of ring r at index r·sides + k, angle 2πk/sides), whose support is found in O(1).
  int frustum_sides = 0;
};

struct CollisionBody {
  BodyInfo info;
  bool robot = false;  // a link or the tool (takes part in self-collision)
  std::vector<int> pieces;
  /// reach[j]: bound on the distance of any point of the body from joint j+1's axis (m), for
  /// the motion bound of the segment check; 0 for joints after the body's frame.
  std::array<double, kNumJoints> reach{};
};

struct CollisionPairInfo {
  int a = -1;
  int b = -1;
  double required = 0.0;
  /// evaluate() reports the pair below min(activation, activation_cap) (m): link–link pairs
  /// get self_margin + self_activation, the others +infinity.
  double activation_cap = std::numeric_limits<double>::infinity();
};

struct CollisionScene::Impl {
  KinematicChain chain;
  std::vector<CollisionBody> bodies;
  std::vector<BodyInfo> infos;
  std::vector<CollisionPiece> pieces;
  std::vector<CollisionPairInfo> pair_info;
  std::vector<std::pair<int, int>> pairs;
  double margin = 0.0;
};

}  // namespace urcam::solvers
