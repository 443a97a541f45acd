// SurfaceTopology and the surface-point helpers (urcam/core/surface_path.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "urcam/core/surface_path.hpp"

namespace urcam {
namespace {

void check_face(const TriangleMesh& mesh, std::uint32_t face) {
  if (face >= mesh.triangles().size()) {
    std::string m = "expected a triangle index < ";
    m.append(std::to_string(mesh.triangles().size())).append(", got ").append(std::to_string(face));
    throw std::invalid_argument(m);
  }
}

double corner_angle(const Vector3& a, const Vector3& b, const Vector3& c) {
  // Angle at a; atan2 is accurate for small and near-π angles alike.
  const Vector3 u = b - a;
  const Vector3 w = c - a;
  return std::atan2(u.cross(w).norm(), u.dot(w));
}

}  // namespace

SurfaceTopology::SurfaceTopology(const TriangleMesh& mesh) : mesh_(&mesh) {
  const auto& tris = mesh.triangles();
  const auto& verts = mesh.vertices();
  if (tris.empty()) throw std::invalid_argument("expected a mesh with triangles, got none");
  const std::size_t nf = tris.size();
  const std::size_t nv = verts.size();

  // Undirected edges (min, max, face, k) sorted: equal keys are the uses of one edge.
  struct EdgeUse {
    std::uint32_t a, b, face;
    std::uint8_t k;
  };
  std::vector<EdgeUse> uses;
  uses.reserve(3 * nf);
  for (std::uint32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t p = tris[f][k];
      const std::uint32_t q = tris[f][(k + 1) % 3];
      uses.push_back({std::min(p, q), std::max(p, q), f, static_cast<std::uint8_t>(k)});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return std::tie(x.a, x.b, x.face, x.k) < std::tie(y.a, y.b, y.face, y.k);
  });

  neighbors_.assign(3 * nf, kNoFace);
  vertex_interior_.assign(nv, 1);
  std::vector<std::uint32_t> degree(nv, 0);
  std::size_t unique_edges = 0;
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    while (j < uses.size() && uses[j].a == uses[i].a && uses[j].b == uses[i].b) ++j;
    if (j - i == 2) {
      neighbors_[3 * uses[i].face + uses[i].k] = uses[i + 1].face;
      neighbors_[3 * uses[i + 1].face + uses[i + 1].k] = uses[i].face;
    } else {
      vertex_interior_[uses[i].a] = 0;
      vertex_interior_[uses[i].b] = 0;
    }
    ++degree[uses[i].a];
    ++degree[uses[i].b];
    ++unique_edges;
    i = j;
  }

  edge_offsets_.assign(nv + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) edge_offsets_[v + 1] = edge_offsets_[v] + degree[v];
  edge_targets_.resize(2 * unique_edges);
  edge_lengths_.resize(2 * unique_edges);
  std::vector<std::uint32_t> fill(edge_offsets_.begin(), edge_offsets_.end() - 1);
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    while (j < uses.size() && uses[j].a == uses[i].a && uses[j].b == uses[i].b) ++j;
    const std::uint32_t a = uses[i].a;
    const std::uint32_t b = uses[i].b;
    const double len = (verts[a] - verts[b]).norm();
    edge_targets_[fill[a]] = b;
    edge_lengths_[fill[a]++] = len;
    edge_targets_[fill[b]] = a;
    edge_lengths_[fill[b]++] = len;
    i = j;
  }

  vertex_angle_.assign(nv, 0.0);
  vertex_face_.assign(nv, kNoFace);
  for (std::uint32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = tris[f][k];
      vertex_angle_[v] +=
          corner_angle(verts[v], verts[tris[f][(k + 1) % 3]], verts[tris[f][(k + 2) % 3]]);
      if (vertex_face_[v] == kNoFace) vertex_face_[v] = f;
    }
  }
}

bool SurfaceTopology::feature_edge(std::uint32_t face, int k) const {
  const std::uint32_t g = neighbor(face, k);
  if (g == kNoFace) return true;
  const auto& tris = mesh_->triangles();
  const auto& cn = mesh_->corner_normals();
  for (int c = 0; c < 2; ++c) {
    const int kk = (k + c) % 3;
    const std::uint32_t v = tris[face][kk];
    for (int m = 0; m < 3; ++m) {
      if (tris[g][m] == v && cn[g][m] != cn[face][kk]) return true;
    }
  }
  return false;
}

Vector3 surface_position(const TriangleMesh& mesh, const SurfacePoint& point) {
  check_face(mesh, point.face);
  const Triangle& t = mesh.triangles()[point.face];
  const auto& v = mesh.vertices();
  return point.barycentric[0] * v[t[0]] + point.barycentric[1] * v[t[1]] +
         point.barycentric[2] * v[t[2]];
}

Vector3 surface_normal(const TriangleMesh& mesh, const SurfacePoint& point) {
  check_face(mesh, point.face);
  const Triangle& c = mesh.corner_normals()[point.face];
  const auto& n = mesh.normals();
  const Vector3 m = point.barycentric[0] * n[c[0]] + point.barycentric[1] * n[c[1]] +
                    point.barycentric[2] * n[c[2]];
  const double len = m.norm();
  if (!(len > 1e-12)) return mesh.face_normals()[point.face];
  return m / len;
}

SurfacePoint surface_point_at_vertex(const SurfaceTopology& topology, std::uint32_t v) {
  const TriangleMesh& mesh = topology.mesh();
  if (v >= mesh.vertices().size()) {
    std::string m = "expected a vertex index < ";
    m.append(std::to_string(mesh.vertices().size())).append(", got ").append(std::to_string(v));
    throw std::invalid_argument(m);
  }
  SurfacePoint p;
  p.face = topology.vertex_face(v);
  p.barycentric.setZero();
  const Triangle& t = mesh.triangles()[p.face];
  for (int k = 0; k < 3; ++k) {
    if (t[k] == v) p.barycentric[k] = 1.0;
  }
  return p;
}

SurfacePoint surface_point_in_face(const TriangleMesh& mesh, std::uint32_t face,
                                   const Vector3& p_P) {
  check_face(mesh, face);
  const Triangle& t = mesh.triangles()[face];
  const Vector3& a = mesh.vertices()[t[0]];
  const Vector3& b = mesh.vertices()[t[1]];
  const Vector3& c = mesh.vertices()[t[2]];
  // Closest point of the triangle to p (Ericson, Real-Time Collision Detection 5.1.5), expressed
  // in barycentric coordinates.
  const Vector3 ab = b - a;
  const Vector3 ac = c - a;
  const Vector3 ap = p_P - a;
  SurfacePoint r;
  r.face = face;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    r.barycentric = {1.0, 0.0, 0.0};
    return r;
  }
  const Vector3 bp = p_P - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    r.barycentric = {0.0, 1.0, 0.0};
    return r;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    r.barycentric = {1.0 - v, v, 0.0};
    return r;
  }
  const Vector3 cp = p_P - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    r.barycentric = {0.0, 0.0, 1.0};
    return r;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    r.barycentric = {1.0 - w, 0.0, w};
    return r;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    r.barycentric = {0.0, 1.0 - w, w};
    return r;
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom;
  const double w = vc * denom;
  r.barycentric = {1.0 - v - w, v, w};
  return r;
}

}  // namespace urcam
