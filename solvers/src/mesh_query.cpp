// Closest-point index over a triangle mesh with FCL (urcam/solvers/mesh_query.hpp).
//
// Why not fcl::distance with a zero-radius sphere (the obvious call): with BVHModel<OBBRSS> the
// tree build of a 1M-triangle part takes ~4 s (an eigen-decomposition and ~250 bytes per node);
// with the cheap BVHModel<AABB> FCL 0.7's BVH–shape distancer copies the whole model on every
// query (BVHShapeDistancer<AABB> in distance_func_matrix-inl.h). So the index is FCL's AABB tree
// (FCL's recursive builder, node layout and depth-first distance traversal), fed through FCL's
// extension points: a box fitter and a mean splitter that read the mesh arrays directly (FCL's
// own call a non-inlined AABB operator per corner), and a traversal node whose leaf test is the
// closed-form closest point of urcam::surface_point_in_face, so the answer is exact by
// construction (the box distance is a true lower bound, no error tolerance is used).
#include "urcam/solvers/mesh_query.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fcl/fcl.h>

namespace urcam {

namespace {

using Box = fcl::AABBd;
using Tree = fcl::BVHModel<Box>;

/// Bounding box of a set of triangles, straight from the mesh arrays.
class BoxFitter final : public fcl::detail::BVFitterBase<Box> {
 public:
  explicit BoxFitter(const TriangleMesh& mesh) : v_(mesh.vertices()), t_(mesh.triangles()) {}
  void set(fcl::Vector3d*, fcl::Triangle*, fcl::BVHModelType) override {}
  void set(fcl::Vector3d*, fcl::Vector3d*, fcl::Triangle*, fcl::BVHModelType) override {}
  Box fit(unsigned int* primitives, int count) override {
    Vector3 lo = v_[t_[primitives[0]][0]];
    Vector3 hi = lo;
    for (int i = 0; i < count; ++i) {
      for (const std::uint32_t k : t_[primitives[i]]) {
        lo = lo.cwiseMin(v_[k]);
        hi = hi.cwiseMax(v_[k]);
      }
    }
    Box box;
    box.min_ = lo;
    box.max_ = hi;
    return box;
  }
  void clear() override {}

 private:
  const std::vector<Vector3>& v_;
  const std::vector<Triangle>& t_;
};

/// FCL's SPLIT_METHOD_MEAN rule for boxes (the longest axis, at the mean of the triangle
/// centroids on it), from precomputed centroid sums.
class MeanSplitter final : public fcl::detail::BVSplitterBase<Box> {
 public:
  explicit MeanSplitter(const std::vector<Vector3>& centroid_sums) : c3_(centroid_sums) {}
  void set(fcl::Vector3d*, fcl::Triangle*, fcl::BVHModelType) override {}
  void computeRule(const Box& box, unsigned int* primitives, int count) override {
    const Vector3 extent = box.max_ - box.min_;
    axis_ = extent[0] >= extent[1] && extent[0] >= extent[2] ? 0 : (extent[1] >= extent[2] ? 1 : 2);
    double sum = 0.0;
    for (int i = 0; i < count; ++i) sum += c3_[primitives[i]][axis_];
    value_ = sum / (3.0 * count);
  }
  // FCL passes the centroid (p1 + p2 + p3) / 3 of a triangle.
  bool apply(const fcl::Vector3d& q) const override { return q[axis_] > value_; }
  void clear() override {}

 private:
  const std::vector<Vector3>& c3_;
  int axis_ = 0;
  double value_ = 0.0;
};

/// Depth-first closest-triangle search over the tree (FCL's distance traversal drives it: it
/// visits the nearer child first and prunes a subtree whose box is not closer than the best).
class ClosestTriangleNode final : public fcl::detail::DistanceTraversalNodeBase<double> {
 public:
  ClosestTriangleNode(const Tree& tree, const TriangleMesh& mesh, const Vector3& p_P)
      : tree_(tree), mesh_(mesh), p_(p_P) {}
  bool isFirstNodeLeaf(int b) const override { return tree_.getBV(b).isLeaf(); }
  int getFirstLeftChild(int b) const override { return tree_.getBV(b).leftChild(); }
  int getFirstRightChild(int b) const override { return tree_.getBV(b).rightChild(); }
  double BVTesting(int b, int) const override {
    const Box& box = tree_.getBV(b).bv;
    const Vector3 outside = (box.min_ - p_).cwiseMax(p_ - box.max_).cwiseMax(0.0);
    return outside.norm();
  }
  void leafTesting(int b, int) const override {
    const auto face = static_cast<std::uint32_t>(tree_.getBV(b).primitiveId());
    const SurfacePoint s = surface_point_in_face(mesh_, face, p_);
    const double d = (surface_position(mesh_, s) - p_).norm();
    if (d < best_distance_) {  // strict: the first of equally close triangles wins (determinism)
      best_distance_ = d;
      best_ = s;
    }
  }
  bool canStop(double c) const override { return c >= best_distance_; }
  [[nodiscard]] const SurfacePoint& best() const { return best_; }
  [[nodiscard]] double best_distance() const { return best_distance_; }
  void enableStatistics(bool) override {}

 private:
  const Tree& tree_;
  const TriangleMesh& mesh_;
  Vector3 p_;
  mutable SurfacePoint best_;
  mutable double best_distance_ = std::numeric_limits<double>::infinity();
};

}  // namespace

struct MeshClosestPointIndex::Impl {
  // The geometry, shared (or a private copy): the fitter, the leaf test and the answer read it.
  std::shared_ptr<const TriangleMesh> mesh;
  Tree tree;
};

MeshClosestPointIndex::MeshClosestPointIndex(const TriangleMesh& mesh)
    : MeshClosestPointIndex(std::make_shared<const TriangleMesh>(mesh)) {}

MeshClosestPointIndex::MeshClosestPointIndex(std::shared_ptr<const TriangleMesh> mesh)
    : impl_(std::make_unique<Impl>()) {
  if (mesh == nullptr || mesh->triangles().empty()) {
    throw std::invalid_argument("expected a mesh with triangles, got none");
  }
  impl_->mesh = std::move(mesh);
  const TriangleMesh& m = *impl_->mesh;
  const auto& V = m.vertices();
  const auto& F = m.triangles();
  std::vector<Vector3> centroid_sums(F.size());
  std::vector<fcl::Triangle> tris;
  tris.reserve(F.size());
  for (std::size_t f = 0; f < F.size(); ++f) {
    const Triangle& t = F[f];
    centroid_sums[f] = V[t[0]] + V[t[1]] + V[t[2]];
    tris.emplace_back(t[0], t[1], t[2]);
  }
  Tree& tree = impl_->tree;
  tree.bv_fitter = std::make_shared<BoxFitter>(m);
  tree.bv_splitter = std::make_shared<MeanSplitter>(centroid_sums);
  // Sized up front: no regrowth while adding.
  tree.beginModel(static_cast<int>(F.size()), static_cast<int>(V.size()));
  tree.addSubModel(V, tris);
  tree.endModel();
  // The splitter refers to this scope's centroids: back to FCL's own (never used again; the
  // tree is not refitted).
  tree.bv_splitter = std::make_shared<fcl::detail::BVSplitter<Box>>(fcl::detail::SPLIT_METHOD_MEAN);
  tree.bv_fitter = std::make_shared<fcl::detail::BVFitter<Box>>();
}

MeshClosestPointIndex::~MeshClosestPointIndex() = default;
MeshClosestPointIndex::MeshClosestPointIndex(MeshClosestPointIndex&&) noexcept = default;
MeshClosestPointIndex& MeshClosestPointIndex::operator=(MeshClosestPointIndex&&) noexcept = default;

std::size_t MeshClosestPointIndex::triangle_count() const {
  return impl_->mesh->triangles().size();
}

MeshClosestPoint MeshClosestPointIndex::closest_point(const Vector3& p_P) const {
  if (!p_P.allFinite()) throw std::invalid_argument("expected a finite query point, got NaN/Inf");
  ClosestTriangleNode node(impl_->tree, *impl_->mesh, p_P);
  fcl::detail::distance(&node, nullptr, 2);
  if (!std::isfinite(node.best_distance())) {
    throw std::logic_error("the FCL traversal visited no triangle for a closest-point query");
  }
  MeshClosestPoint r;
  r.point = node.best();
  r.p_P = surface_position(*impl_->mesh, r.point);
  r.distance = (p_P - r.p_P).norm();
  return r;
}

SnapResult snap_picks(const MeshClosestPointIndex& index, const std::vector<Vector3>& p_P,
                      double tolerance) {
  if (!(tolerance >= 0.0)) {
    throw std::invalid_argument("expected a tolerance >= 0 m, got " + std::to_string(tolerance));
  }
  SnapResult r;
  for (std::size_t i = 0; i < p_P.size(); ++i) {
    const MeshClosestPoint c = index.closest_point(p_P[i]);
    r.distances.push_back(c.distance);
    if (c.distance > tolerance && r.ok()) {
      r.status = SnapStatus::kOffSurface;
      r.bad_index = i;
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "pick %zu (%.6f, %.6f, %.6f m) is %.3f mm from the part (tolerance %.3f mm)",
                    i + 1, p_P[i].x(), p_P[i].y(), p_P[i].z(), c.distance * 1e3, tolerance * 1e3);
      r.message = buf;
    }
    r.picks.push_back(c.point);
  }
  if (!r.ok()) r.picks.clear();
  return r;
}

}  // namespace urcam
