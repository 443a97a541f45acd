// Seam segments (SurfaceMethod::kSeam): concave feature edges and contact edges between
// components, snapping picks onto them and the shortest walk along the chain.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include "surface_internal.hpp"

namespace urcam::surface_detail {
namespace {

/// Distance from p to triangle f.
double face_distance(const TriangleMesh& mesh, std::uint32_t f, const Vector3& p) {
  return (surface_position(mesh, surface_point_in_face(mesh, f, p)) - p).norm();
}

/// The corner of triangle t that is not p or q.
std::uint32_t far_corner(const Triangle& t, std::uint32_t p, std::uint32_t q) {
  for (int c = 0; c < 3; ++c) {
    if (t[c] != p && t[c] != q) return t[c];
  }
  return t[0];
}

}  // namespace

Vector3 seam_normal(const TriangleMesh& mesh, std::uint32_t face, std::uint32_t other,
                    const Vector3& p) {
  const Vector3 n1 = surface_normal(mesh, surface_point_in_face(mesh, face, p));
  const Vector3 n2 = surface_normal(mesh, surface_point_in_face(mesh, other, p));
  const Vector3 m = n1 + n2;
  if (!(m.norm() > 1e-9)) return n1;
  return m.normalized();
}

SeamGraph build_seam_graph(const SurfaceTopology& topo, double contact_tolerance) {
  const TriangleMesh& mesh = topo.mesh();
  const auto& tris = mesh.triangles();
  const auto& V = mesh.vertices();
  const auto& N = mesh.face_normals();
  const auto& comp = mesh.face_components();
  SeamGraph g;
  const auto nf = static_cast<std::uint32_t>(tris.size());

  // Per-component bounding boxes, to skip far components in the contact search.
  const std::size_t nc = mesh.component_count();
  std::vector<Vector3> cmin(nc, Vector3::Constant(std::numeric_limits<double>::infinity()));
  std::vector<Vector3> cmax(nc, Vector3::Constant(-std::numeric_limits<double>::infinity()));
  for (std::uint32_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      cmin[comp[f]] = cmin[comp[f]].cwiseMin(V[tris[f][c]]);
      cmax[comp[f]] = cmax[comp[f]].cwiseMax(V[tris[f][c]]);
    }
  }
  std::vector<std::vector<std::uint32_t>> comp_faces(nc);
  for (std::uint32_t f = 0; f < nf; ++f) comp_faces[comp[f]].push_back(f);
  // Nearest face of another component than `own` to p within the tolerance (kNoFace if none);
  // only components whose (inflated) box holds p are scanned.
  auto contact_face = [&](std::uint32_t own, const Vector3& p, std::uint32_t only_comp) {
    std::uint32_t best = kNoFace;
    double best_d = contact_tolerance;
    for (std::uint32_t ch = 0; ch < nc; ++ch) {
      if (ch == own || (only_comp != kNoFace && ch != only_comp)) continue;
      if ((p.array() < cmin[ch].array() - contact_tolerance).any() ||
          (p.array() > cmax[ch].array() + contact_tolerance).any()) {
        continue;
      }
      for (const std::uint32_t h : comp_faces[ch]) {
        const Triangle& t = tris[h];
        const Vector3 lo = V[t[0]].cwiseMin(V[t[1]]).cwiseMin(V[t[2]]);
        const Vector3 hi = V[t[0]].cwiseMax(V[t[1]]).cwiseMax(V[t[2]]);
        if ((p.array() < lo.array() - best_d).any() || (p.array() > hi.array() + best_d).any()) {
          continue;
        }
        const double d = face_distance(mesh, h, p);
        if (d <= best_d) {
          best_d = d;
          best = h;
        }
      }
    }
    return best;
  };

  for (std::uint32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t h = topo.neighbor(f, k);
      if (h == kNoFace || h < f || !topo.feature_edge(f, k)) continue;
      const std::uint32_t a = tris[f][k];
      const std::uint32_t b = tris[f][(k + 1) % 3];
      const double len = (V[a] - V[b]).norm();
      // Concave: h's far corner lies on the outer side of f's plane.
      const Vector3 far_h = V[far_corner(tris[h], a, b)];
      if (N[f].dot(far_h - V[a]) > 1e-9 * std::max(len, (far_h - V[a]).norm())) {
        g.edges.push_back({a, b, f, h, false});
        continue;
      }
      if (nc < 2) continue;
      // Contact: the edge lies on a face of another component (ends and midpoint).
      const Vector3 mid = 0.5 * (V[a] + V[b]);
      const std::uint32_t hm = contact_face(comp[f], mid, kNoFace);
      if (hm == kNoFace) continue;
      if (contact_face(comp[f], V[a], comp[hm]) == kNoFace ||
          contact_face(comp[f], V[b], comp[hm]) == kNoFace) {
        continue;
      }
      // The visible face of the edge is the one facing away from the other body's face (the
      // tube wall, not its bottom cap pressed on the plate); it must rise from that face's plane
      // to its outer side (concave corner).
      const std::uint32_t vis = N[f].dot(N[hm]) >= N[h].dot(N[hm]) ? f : h;
      const Vector3 far_v = V[far_corner(tris[vis], a, b)];
      if (!(N[hm].dot(far_v - V[a]) > 1e-9 * std::max(len, (far_v - V[a]).norm()))) continue;
      g.edges.push_back({a, b, vis, hm, true});
    }
  }

  g.offsets.assign(V.size() + 1, 0);
  for (const SeamEdge& e : g.edges) {
    ++g.offsets[e.a + 1];
    ++g.offsets[e.b + 1];
  }
  for (std::size_t v = 0; v < V.size(); ++v) g.offsets[v + 1] += g.offsets[v];
  g.incident.resize(g.offsets.back());
  std::vector<std::uint32_t> fill(g.offsets.begin(), g.offsets.end() - 1);
  for (std::uint32_t i = 0; i < g.edges.size(); ++i) {
    g.incident[fill[g.edges[i].a]++] = i;
    g.incident[fill[g.edges[i].b]++] = i;
  }
  return g;
}

SeamSnap snap_to_seam(const TriangleMesh& mesh, const SeamGraph& graph, const Vector3& p) {
  const auto& V = mesh.vertices();
  SeamSnap best;
  best.distance = std::numeric_limits<double>::infinity();
  for (std::uint32_t i = 0; i < graph.edges.size(); ++i) {
    const Vector3& a = V[graph.edges[i].a];
    const Vector3 ab = V[graph.edges[i].b] - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Vector3 q = a + t * ab;
    const double d = (p - q).norm();
    if (d < best.distance) {
      best = {i, q, d};
    }
  }
  return best;
}

SegmentResult seam_segment(const TriangleMesh& mesh, const SeamGraph& graph, const SeamSnap& a,
                           const SeamSnap& b) {
  SegmentResult res;
  const auto& V = mesh.vertices();
  const SeamEdge& ea = graph.edges[a.edge];
  const SeamEdge& eb = graph.edges[b.edge];
  std::vector<RawPoint> pts{{a.p, ea.face, false, ea.other}};
  if (a.edge != b.edge) {
    // Dijkstra over seam vertices, seeded with both ends of a's edge; ties broken by vertex
    // index (the heap orders (distance, vertex) pairs), so the walk is deterministic.
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> dist(V.size(), inf);
    constexpr std::uint32_t kSeed = kNoFace - 1;        // a vertex of a's own edge, reached from a
    std::vector<std::uint32_t> via(V.size(), kNoFace);  // seam edge reaching the vertex
    using Item = std::pair<double, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    for (std::uint32_t v : {ea.a, ea.b}) {
      const double d = (V[v] - a.p).norm();
      if (d < dist[v]) {
        dist[v] = d;
        via[v] = kSeed;
        heap.emplace(d, v);
      }
    }
    while (!heap.empty()) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (d > dist[v]) continue;
      for (std::uint32_t k = graph.offsets[v]; k < graph.offsets[v + 1]; ++k) {
        const std::uint32_t ei = graph.incident[k];
        const SeamEdge& e = graph.edges[ei];
        const std::uint32_t w = e.a == v ? e.b : e.a;
        const double nd = d + (V[w] - V[v]).norm();
        if (nd < dist[w]) {
          dist[w] = nd;
          via[w] = ei;
          heap.emplace(nd, w);
        }
      }
    }
    std::uint32_t last = kNoFace;
    double total = inf;
    for (std::uint32_t v : {eb.a, eb.b}) {
      const double t = dist[v] + (V[v] - b.p).norm();
      if (t < total) {
        total = t;
        last = v;
      }
    }
    if (last == kNoFace) {
      res.ok = false;
      res.status = SurfacePathStatus::kNoRoute;
      res.reason = "are not joined by a chain of seam (concave feature) edges";
      return res;
    }
    // Back from `last` to a's edge; each vertex leaves along the next edge of the walk.
    std::vector<std::uint32_t> chain;
    for (std::uint32_t v = last;;) {
      chain.push_back(v);
      const std::uint32_t ei = via[v];
      if (ei == kSeed) break;
      const SeamEdge& e = graph.edges[ei];
      v = e.a == v ? e.b : e.a;
    }
    std::reverse(chain.begin(), chain.end());
    for (std::size_t i = 0; i < chain.size(); ++i) {
      const std::uint32_t out = i + 1 < chain.size() ? via[chain[i + 1]] : b.edge;
      const SeamEdge& e = graph.edges[out];
      RawPoint r{V[chain[i]], e.face, false, e.other};
      if ((r.p - pts.back().p).norm() <= 1e-15) {
        pts.back().face = r.face;  // a pick at a vertex leaves along the next edge
        pts.back().seam_face = r.seam_face;
        continue;
      }
      pts.push_back(r);
    }
  }
  if ((b.p - pts.back().p).norm() <= 1e-15 && pts.size() > 1) pts.pop_back();
  pts.push_back({b.p, eb.face, false, eb.other});
  res.points = std::move(pts);
  return res;
}

}  // namespace urcam::surface_detail
