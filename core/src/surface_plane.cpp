// Plane-section and Middle-Surface-Node segments (urcam/core/surface_path.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "surface_internal.hpp"

namespace urcam::surface_detail {
namespace {

double point_segment_distance(const Vector3& p, const Vector3& a, const Vector3& b) {
  const Vector3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double polyline_length(const std::vector<RawPoint>& pts) {
  double s = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) s += (pts[i].p - pts[i - 1].p).norm();
  return s;
}

}  // namespace

SegmentResult plane_segment(const SurfaceTopology& topo, const SurfacePoint& a,
                            const SurfacePoint& b) {
  SegmentResult res;
  const TriangleMesh& mesh = topo.mesh();
  const auto& tris = mesh.triangles();
  const auto& V = mesh.vertices();
  const Vector3 pa = surface_position(mesh, a);
  const Vector3 pb = surface_position(mesh, b);
  const Vector3 d = pb - pa;
  if (a.face == b.face || d.norm() == 0.0) {
    res.points = {{pa, a.face, false}, {pb, b.face, false}};
    return res;
  }
  Vector3 nbar = surface_normal(mesh, a) + surface_normal(mesh, b);
  if (!(nbar.norm() > 1e-9)) nbar = surface_normal(mesh, a);
  Vector3 m = d.cross(nbar);
  if (!(m.norm() > 1e-12 * d.norm())) {
    res.ok = false;
    res.status = SurfacePathStatus::kPlaneFailed;
    res.reason = "have their mean normal along the line joining them (no section plane)";
    return res;
  }
  m.normalize();
  const double scale = (mesh.bbox_max() - mesh.bbox_min()).norm();
  const double tol = 1e-9 * scale;
  // Vertices exactly on the plane count as positive (symbolic perturbation), so every edge is
  // either crossed or not and a triangle has 0 or 2 crossed edges.
  auto h = [&](std::uint32_t v) { return m.dot(V[v] - pa); };
  auto crossed = [&](std::uint32_t f, int k) {
    return (h(tris[f][k]) >= 0.0) != (h(tris[f][(k + 1) % 3]) >= 0.0);
  };
  auto crossing = [&](std::uint32_t f, int k) {
    const Vector3& P = V[tris[f][k]];
    const Vector3& Q = V[tris[f][(k + 1) % 3]];
    const double hp = h(tris[f][k]);
    const double hq = h(tris[f][(k + 1) % 3]);
    const double t = std::clamp(hp / (hp - hq), 0.0, 1.0);
    return Vector3(P + t * (Q - P));
  };

  const std::size_t max_steps = 2 * tris.size() + 8;
  std::vector<RawPoint> best;
  bool boundary = false;
  for (int k0 = 0; k0 < 3; ++k0) {
    if (!crossed(a.face, k0)) continue;
    std::vector<RawPoint> pts{{pa, a.face, false}};
    std::uint32_t f = a.face;
    int k = k0;
    bool ok = false;
    for (std::size_t step = 0; step < max_steps; ++step) {
      const Vector3 x = crossing(f, k);
      const std::uint32_t g = topo.neighbor(f, k);
      if (g == kNoFace) {
        boundary = true;
        break;
      }
      pts.push_back({x, g, topo.feature_edge(f, k)});
      if (g == b.face) {
        ok = true;
        break;
      }
      const int back = edge_index(tris[g], tris[f][k], tris[f][(k + 1) % 3]);
      int next = -1;
      for (int c = 0; c < 3; ++c) {
        if (c != back && crossed(g, c)) next = c;
      }
      if (next < 0) break;
      if (point_segment_distance(pb, x, crossing(g, next)) <= tol) {
        ok = true;
        break;
      }
      f = g;
      k = next;
    }
    if (!ok) continue;
    pts.push_back({pb, b.face, false});
    if (best.empty() || polyline_length(pts) < polyline_length(best)) best.swap(pts);
  }
  if (best.empty()) {
    res.ok = false;
    res.status = SurfacePathStatus::kPlaneFailed;
    res.reason = boundary ? "are not joined by the plane section (it reaches a boundary edge)"
                          : "are not joined by the plane section";
    return res;
  }
  res.points = std::move(best);
  return res;
}

SegmentResult paper_segment(const SurfaceTopology& topo, const SurfacePoint& a,
                            const SurfacePoint& b,
                            const std::function<SurfacePoint(const Vector3&)>& project) {
  SegmentResult res;
  const TriangleMesh& mesh = topo.mesh();
  const auto& tris = mesh.triangles();
  const auto& V = mesh.vertices();
  // The paper's "Nearest Node from Face": the corner of the face nearest to a point.
  auto node_of = [&](std::uint32_t face, const Vector3& p) {
    std::uint32_t best = tris[face][0];
    for (int c = 1; c < 3; ++c) {
      if ((V[tris[face][c]] - p).squaredNorm() < (V[best] - p).squaredNorm()) best = tris[face][c];
    }
    return best;
  };
  const Vector3 pa = surface_position(mesh, a);
  const Vector3 pb = surface_position(mesh, b);
  std::vector<std::uint32_t> nodes{node_of(a.face, pa), node_of(b.face, pb)};
  std::vector<std::uint8_t> listed(V.size(), 0);
  listed[nodes[0]] = 1;
  listed[nodes[1]] = 1;
  // "Surface Path": bisect each pair until the middle surface node is one of the pair.
  for (std::size_t i = 0; i + 1 < nodes.size();) {
    if (nodes[i] == nodes[i + 1]) {
      ++i;
      continue;
    }
    const Vector3 msp = 0.5 * (V[nodes[i]] + V[nodes[i + 1]]);
    const std::uint32_t msn = node_of(project(msp).face, msp);
    if (msn == nodes[i] || msn == nodes[i + 1] || listed[msn]) {
      ++i;
    } else {
      listed[msn] = 1;
      nodes.insert(nodes.begin() + static_cast<std::ptrdiff_t>(i) + 1, msn);
    }
  }
  res.points.push_back({pa, topo.vertex_face(nodes[0]), false});
  for (std::uint32_t n : nodes) {
    if ((V[n] - res.points.back().p).norm() == 0.0) continue;
    res.points.push_back({V[n], topo.vertex_face(n), false});
  }
  res.points.push_back({pb, b.face, false});
  return res;
}

}  // namespace urcam::surface_detail
