// Closest-point index over a triangle mesh with FCL (urcam/solvers/mesh_query.hpp).
#include "urcam/solvers/mesh_query.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcl/fcl.h>

namespace urcam {

struct MeshClosestPointIndex::Impl {
  // A copy of the geometry: the exact closest point is recomputed from it in closed form.
  TriangleMesh mesh;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> model;
  std::unique_ptr<fcl::CollisionObjectd> object;
  std::shared_ptr<fcl::Sphered> probe;
};

MeshClosestPointIndex::MeshClosestPointIndex(const TriangleMesh& mesh)
    : impl_(std::make_unique<Impl>()) {
  if (mesh.triangles().empty()) {
    throw std::invalid_argument("expected a mesh with triangles, got none");
  }
  impl_->mesh = mesh;
  const auto& V = mesh.vertices();
  const auto& F = mesh.triangles();
  std::vector<fcl::Vector3d> points(V.begin(), V.end());
  std::vector<fcl::Triangle> tris;
  tris.reserve(F.size());
  for (const Triangle& t : F) tris.emplace_back(t[0], t[1], t[2]);
  impl_->model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  impl_->model->beginModel(static_cast<int>(tris.size()), static_cast<int>(points.size()));
  impl_->model->addSubModel(points, tris);
  impl_->model->endModel();
  impl_->object = std::make_unique<fcl::CollisionObjectd>(impl_->model);
  impl_->probe = std::make_shared<fcl::Sphered>(0.0);
}

MeshClosestPointIndex::~MeshClosestPointIndex() = default;
MeshClosestPointIndex::MeshClosestPointIndex(MeshClosestPointIndex&&) noexcept = default;
MeshClosestPointIndex& MeshClosestPointIndex::operator=(MeshClosestPointIndex&&) noexcept = default;

std::size_t MeshClosestPointIndex::triangle_count() const { return impl_->mesh.triangles().size(); }

MeshClosestPoint MeshClosestPointIndex::closest_point(const Vector3& p_P) const {
  if (!p_P.allFinite()) throw std::invalid_argument("expected a finite query point, got NaN/Inf");
  // A zero-radius sphere: FCL's sphere-triangle distance is exact, and the BVH traversal with
  // zero error bounds visits every triangle that could be closer.
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = p_P;
  fcl::CollisionObjectd query(impl_->probe, tf);
  fcl::DistanceRequestd request(true);
  fcl::DistanceResultd result;
  fcl::distance(impl_->object.get(), &query, request, result);
  const int face = result.b1;
  if (face < 0 || static_cast<std::size_t>(face) >= impl_->mesh.triangles().size()) {
    throw std::logic_error("FCL returned no triangle for a closest-point query");
  }
  MeshClosestPoint r;
  r.point = surface_point_in_face(impl_->mesh, static_cast<std::uint32_t>(face), p_P);
  r.p_P = surface_position(impl_->mesh, r.point);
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
