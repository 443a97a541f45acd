// Geodesic between two surface points: A* on the edge graph, then exact straightening of the
// strip of triangles around it (unfold + funnel) with FlipOut-style rerouting at vertices where
// the path bends by less than π on one side (Sharp & Crane 2020 use the same local criterion;
// here the strip is rerouted instead of flipping edges, so the mesh is never modified).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <queue>
#include <utility>
#include <vector>

#include "surface_internal.hpp"

namespace urcam::surface_detail {
namespace {

using Vector2 = Eigen::Vector2d;

constexpr std::int64_t kSourceId = -1;
constexpr std::int64_t kTargetId = -2;
// Safety cap on one walk round a vertex (a fan longer than this is treated as unwalkable).
constexpr int kMaxFanSteps = 100000;

double cross2(const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Crosses the edge (v, w) of face f: the neighbour g and the third vertex of g (not v, w).
bool across(const SurfaceTopology& topo, std::uint32_t f, std::uint32_t v, std::uint32_t w,
            std::uint32_t& g, std::uint32_t& w_next) {
  const auto& tris = topo.mesh().triangles();
  const int k = edge_index(tris[f], v, w);
  if (k < 0) return false;
  g = topo.neighbor(f, k);
  if (g == kNoFace) return false;
  const Triangle& t = tris[g];
  for (int c = 0; c < 3; ++c) {
    if (t[c] != v && t[c] != w) {
      w_next = t[c];
      return true;
    }
  }
  return false;
}

/// Walks round vertex v from face f (which uses v) by first crossing edge (v, w), appending the
/// faces entered to `out`, until `goal(face)` holds. False when a boundary is met first.
template <typename Goal>
bool walk_fan(const SurfaceTopology& topo, std::uint32_t f, std::uint32_t v, std::uint32_t w,
              const Goal& goal, std::vector<std::uint32_t>& out) {
  std::uint32_t cur = f;
  for (int step = 0; step < kMaxFanSteps; ++step) {
    std::uint32_t g = kNoFace;
    std::uint32_t wn = 0;
    if (!across(topo, cur, v, w, g, wn)) return false;
    out.push_back(g);
    if (goal(g)) return true;
    if (g == f) return false;  // went all the way round
    cur = g;
    w = wn;
  }
  return false;
}

/// The two other corners of face f seen from v.
std::pair<std::uint32_t, std::uint32_t> others(const Triangle& t, std::uint32_t v) {
  for (int c = 0; c < 3; ++c) {
    if (t[c] == v) return {t[(c + 1) % 3], t[(c + 2) % 3]};
  }
  return {t[0], t[1]};
}

/// Walks round v from f both ways and keeps the shorter successful walk (fewer faces).
template <typename Goal>
bool shorter_fan(const SurfaceTopology& topo, std::uint32_t f, std::uint32_t v, const Goal& goal,
                 std::vector<std::uint32_t>& out) {
  const auto [x, y] = others(topo.mesh().triangles()[f], v);
  std::vector<std::uint32_t> a;
  std::vector<std::uint32_t> b;
  const bool ok_a = walk_fan(topo, f, v, x, goal, a);
  const bool ok_b = walk_fan(topo, f, v, y, goal, b);
  if (!ok_a && !ok_b) return false;
  const std::vector<std::uint32_t>& best = (ok_a && (!ok_b || a.size() <= b.size())) ? a : b;
  out.insert(out.end(), best.begin(), best.end());
  return true;
}

/// Removes spurs from a strip: f, g, f (into a neighbour and straight back across the same edge)
/// becomes f, and repeats collapse. A spur adds no room for the path but two copies of one
/// portal whose ends the funnel can touch; reroutes create them when a fan walk ends next to
/// the strip's continuation. The result is the same corridor (same homotopy class).
void remove_spurs(std::vector<std::uint32_t>& strip) {
  std::size_t k = 0;  // strip[0, k) is spur-free
  for (const std::uint32_t f : strip) {
    if (k >= 1 && strip[k - 1] == f) continue;
    if (k >= 2 && strip[k - 2] == f) {
      --k;  // drop g; f is already there
      continue;
    }
    strip[k++] = f;
  }
  strip.resize(k);
}

struct Portal {
  Vector2 l, r;
  std::int64_t lid = 0, rid = 0;
};

struct Apex {
  std::int64_t id;
  std::size_t portal;  // index into the funnel portal list
  Vector2 q;
};

struct Unfolded {
  std::vector<Portal> portals;             // 0: source, 1..m: edges, m+1: target
  std::vector<std::array<Vector2, 2>> uw;  // 2D of edge portal j's (u, w) (j = portal − 1)
  std::vector<std::array<std::uint32_t, 2>> uw_id;
};

/// Lays the strip flat (each face unfolded across the edge it shares with the previous one) and
/// builds the funnel portals. False when consecutive faces share no edge.
bool unfold(const SurfaceTopology& topo, const std::vector<std::uint32_t>& strip, const Vector3& pa,
            const Vector3& pb, Unfolded& u) {
  const auto& tris = topo.mesh().triangles();
  const auto& V = topo.mesh().vertices();
  const std::size_t m = strip.size() - 1;
  u.portals.assign(m + 2, Portal{});
  u.uw.resize(m);
  u.uw_id.resize(m);
  // 2D corners of the current face, aligned with tris[strip[j]].
  std::array<Vector2, 3> cur{};
  {
    const Triangle& t = tris[strip[0]];
    const Vector3 e = V[t[1]] - V[t[0]];
    const double le = e.norm();
    const Vector3 ex = e / le;
    const Vector3 d = V[t[2]] - V[t[0]];
    const double x = d.dot(ex);
    cur = {Vector2(0.0, 0.0), Vector2(le, 0.0), Vector2(x, (d - x * ex).norm())};
  }
  auto point_2d = [&](const Triangle& t, const std::array<Vector2, 3>& c, const Vector3& p) {
    // Barycentric of p in t (p lies on t), mapped to the 2D corners.
    const Vector3 e1 = V[t[1]] - V[t[0]];
    const Vector3 e2 = V[t[2]] - V[t[0]];
    const Vector3 d = p - V[t[0]];
    const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
    const double r1 = d.dot(e1), r2 = d.dot(e2);
    const double den = d11 * d22 - d12 * d12;
    const double b1 = (d22 * r1 - d12 * r2) / den;
    const double b2 = (d11 * r2 - d12 * r1) / den;
    return Vector2(c[0] + b1 * (c[1] - c[0]) + b2 * (c[2] - c[0]));
  };
  const Vector2 s2 = point_2d(tris[strip[0]], cur, pa);
  u.portals[0] = {s2, s2, kSourceId, kSourceId};
  for (std::size_t j = 0; j < m; ++j) {
    const Triangle& t = tris[strip[j]];
    const Triangle& n = tris[strip[j + 1]];
    int iu = -1, iw = -1, io = -1;
    for (int c = 0; c < 3; ++c) {
      if (uses_vertex(n, t[c])) {
        (iu < 0 ? iu : iw) = c;
      } else {
        io = c;
      }
    }
    if (iu < 0 || iw < 0 || io < 0) return false;
    const Vector2 U = cur[iu];
    const Vector2 W = cur[iw];
    const Vector2 O = cur[io];
    u.uw[j] = {U, W};
    u.uw_id[j] = {t[iu], t[iw]};
    Portal& P = u.portals[j + 1];
    if (cross2(U - O, W - O) < 0.0) {
      P = {U, W, t[iu], t[iw]};
    } else {
      P = {W, U, t[iw], t[iu]};
    }
    // Unfold the next face across (u, w).
    std::array<Vector2, 3> nxt{};
    int ix = -1;
    for (int c = 0; c < 3; ++c) {
      if (n[c] == t[iu]) {
        nxt[c] = U;
      } else if (n[c] == t[iw]) {
        nxt[c] = W;
      } else {
        ix = c;
      }
    }
    const Vector3 pu = V[t[iu]];
    const Vector3 e3 = V[t[iw]] - pu;
    const Vector3 ex3 = e3 / e3.norm();
    const Vector3 dx = V[n[ix]] - pu;
    const double along = dx.dot(ex3);
    const double perp = (dx - along * ex3).norm();
    const Vector2 dir = (W - U).normalized();
    const Vector2 nrm(-dir.y(), dir.x());
    const double side = cross2(dir, O - U) > 0.0 ? 1.0 : -1.0;
    nxt[ix] = U + along * dir - side * perp * nrm;
    cur = nxt;
  }
  const Vector2 t2 = point_2d(tris[strip[m]], cur, pb);
  u.portals[m + 1] = {t2, t2, kTargetId, kTargetId};
  return true;
}

/// True when q lies on the segment [l, r] (within 1e-9 of its length, which is ≫ the rounding of
/// an unfolded pick on an edge and ≪ any real distance on a valid mesh).
bool on_segment(const Vector2& q, const Vector2& l, const Vector2& r) {
  const Vector2 d = r - l;
  const double len2 = d.squaredNorm();
  const double tol = 1e-9 * std::sqrt(len2);
  if ((q - l).norm() <= tol || (q - r).norm() <= tol) return true;
  if (len2 == 0.0) return false;
  const double t = (q - l).dot(d) / len2;
  return t >= 0.0 && t <= 1.0 && std::abs(cross2(d, q - l)) <= tol * std::sqrt(len2);
}

/// Simple stupid funnel algorithm over the portals: the apexes of the shortest path in the strip.
/// A portal endpoint that is the apex itself (the fan round an apex vertex) constrains nothing.
/// Empty when it fails to make progress (a safeguard; never seen).
std::vector<Apex> funnel(const std::vector<Portal>& portals) {
  std::vector<Apex> path;
  Vector2 apex = portals[0].l;
  Vector2 left = apex;
  Vector2 right = apex;
  std::int64_t apex_id = portals[0].lid, left_id = apex_id, right_id = apex_id;
  std::size_t apex_i = 0, left_i = 0, right_i = 0;
  path.push_back({apex_id, 0, apex});
  const std::size_t cap = 64 * portals.size() + 64;
  std::size_t steps = 0;
  auto restart = [&](const Vector2& q, std::int64_t id, std::size_t at) {
    apex = q;
    apex_id = id;
    apex_i = at;
    if (path.back().id != id) path.push_back({id, at, q});
    right = left = apex;
    right_id = left_id = apex_id;
    right_i = left_i = apex_i;
  };
  for (std::size_t i = 1; i < portals.size(); ++i) {
    if (++steps > cap) return {};
    const Portal& P = portals[i];
    // An end at the apex (the apex vertex, or a pick lying at that vertex) constrains nothing on
    // its side. A portal with the apex strictly inside (a pick lying on that edge) is crossed at
    // the apex and constrains nothing at all: it must be skipped, as its two ends lie on
    // opposite sides of the apex, a 180° wedge that the cross-product tests below cannot tell
    // from an empty one, so the funnel would wrongly pin the path to one of the ends.
    const double tol = 1e-9 * (P.r - P.l).norm();
    const bool l_at_apex = P.lid == apex_id || (P.l - apex).norm() <= tol;
    const bool r_at_apex = P.rid == apex_id || (P.r - apex).norm() <= tol;
    if (i + 1 < portals.size() && !l_at_apex && !r_at_apex && on_segment(apex, P.l, P.r)) continue;
    if (!r_at_apex && cross2(right - apex, P.r - apex) >= 0.0) {
      if (right_id == apex_id || left_id == apex_id || cross2(left - apex, P.r - apex) < 0.0) {
        right = P.r;
        right_id = P.rid;
        right_i = i;
      } else {
        restart(left, left_id, left_i);
        i = apex_i;
        continue;
      }
    }
    if (!l_at_apex && cross2(left - apex, P.l - apex) <= 0.0) {
      if (left_id == apex_id || right_id == apex_id || cross2(right - apex, P.l - apex) > 0.0) {
        left = P.l;
        left_id = P.lid;
        left_i = i;
      } else {
        restart(right, right_id, right_i);
        i = apex_i;
        continue;
      }
    }
  }
  const Portal& last = portals.back();
  if (path.back().id != last.lid) path.push_back({last.lid, portals.size() - 1, last.l});
  return path;
}

/// True when the straight piece A → B crosses portal P strictly between its ends: not at a
/// portal through A or B (a vertex apex, or a pick lying on that edge).
bool crossed(const Portal& P, const Apex& A, const Apex& B) {
  if (P.lid == A.id || P.rid == A.id || P.lid == B.id || P.rid == B.id) return false;
  return !on_segment(A.q, P.l, P.r) && !on_segment(B.q, P.l, P.r);
}

/// Adds as apexes the portal vertices that a straight piece passes exactly through (a path
/// running along a chain of edges, where the funnel's collinear ties hide them): FlipOut must
/// test every vertex the path touches, or a path along a ring of cone vertices is never
/// rerouted.
std::vector<Apex> split_at_touched_vertices(const std::vector<Apex>& apexes,
                                            const std::vector<Portal>& portals) {
  std::vector<Apex> out;
  out.reserve(apexes.size());
  for (std::size_t j = 0; j + 1 < apexes.size(); ++j) {
    const Apex& A = apexes[j];
    const Apex& B = apexes[j + 1];
    out.push_back(A);
    for (std::size_t i = A.portal + 1; i < B.portal; ++i) {
      const Portal& P = portals[i];
      for (int side = 0; side < 2; ++side) {
        const std::int64_t id = side == 0 ? P.lid : P.rid;
        const Vector2& q = side == 0 ? P.l : P.r;
        if (id < 0 || id == A.id || id == B.id || id == out.back().id) continue;
        if (on_segment(q, out.back().q, B.q)) out.push_back({id, i, q});
      }
    }
  }
  out.push_back(apexes.back());
  return out;
}

/// Strip faces holding the picks: the source lies in strip[0 .. src_last], the target in
/// strip[tgt_first .. m] (more than one face when a pick lies on the edges between them).
struct PickFaces {
  std::size_t src_last = 0;
  std::size_t tgt_first = 0;
};

PickFaces pick_faces(const std::vector<Portal>& portals) {
  const std::size_t m = portals.size() - 2;
  PickFaces r{0, m};
  while (r.src_last < m &&
         on_segment(portals[0].l, portals[r.src_last + 1].l, portals[r.src_last + 1].r)) {
    ++r.src_last;
  }
  while (r.tgt_first > 0 &&
         on_segment(portals[m + 1].l, portals[r.tgt_first].l, portals[r.tgt_first].r)) {
    --r.tgt_first;
  }
  return r;
}

bool face_has(const Triangle& t, std::int64_t id, std::size_t strip_index, const PickFaces& pf) {
  if (id == kSourceId) return strip_index <= pf.src_last;
  if (id == kTargetId) return strip_index >= pf.tgt_first;
  return uses_vertex(t, static_cast<std::uint32_t>(id));
}

}  // namespace

int edge_index(const Triangle& t, std::uint32_t p, std::uint32_t q) {
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t a = t[k];
    const std::uint32_t b = t[(k + 1) % 3];
    if ((a == p && b == q) || (a == q && b == p)) return k;
  }
  return -1;
}

namespace {

/// Straightens the path inside `strip` (funnel + FlipOut reroutes) into res.points, passes,
/// flips and cap_hit. False when the strip cannot be unfolded or the funnel fails.
bool straighten(const SurfaceTopology& topo, std::vector<std::uint32_t> strip, const Vector3& pa,
                const Vector3& pb, const SurfacePoint& b, int max_passes, SegmentResult& res) {
  const TriangleMesh& mesh = topo.mesh();
  const auto& tris = mesh.triangles();
  const auto& V = mesh.vertices();
  remove_spurs(strip);
  Unfolded u;
  std::vector<std::uint32_t> best_strip;
  double best_length = std::numeric_limits<double>::infinity();
  bool no_progress = false;
  std::vector<Apex> apexes;
  std::vector<std::size_t> piece_face;  // strip index of the face where piece j starts
  std::vector<std::size_t> piece_end;   // ... and where it ends
  for (;;) {
    std::size_t m = strip.size() - 1;
    if (!unfold(topo, strip, pa, pb, u)) return false;
    apexes = funnel(u.portals);
    if (apexes.size() < 2) return false;
    apexes = split_at_touched_vertices(apexes, u.portals);
    // Every reroute strictly shortens the path (FlipOut's invariant). A pass that does not is a
    // degenerate configuration (near-collinear portals, rounding): go back to the best strip and
    // stop, so the reroutes can never cycle until the pass cap.
    double length = 0.0;
    for (std::size_t j = 0; j + 1 < apexes.size(); ++j)
      length += (apexes[j + 1].q - apexes[j].q).norm();
    if (length >= best_length * (1.0 - 1e-12) && !best_strip.empty()) {
      strip.swap(best_strip);
      m = strip.size() - 1;
      if (!unfold(topo, strip, pa, pb, u)) return false;
      apexes = funnel(u.portals);
      if (apexes.size() < 2) return false;
      apexes = split_at_touched_vertices(apexes, u.portals);
      no_progress = true;
    } else {
      best_length = length;
      best_strip = strip;
    }
    ++res.passes;
    // The strip faces holding the start and the end of each straight piece (apex j → j+1).
    const PickFaces pf = pick_faces(u.portals);
    piece_face.assign(apexes.size() - 1, 0);
    piece_end.assign(apexes.size() - 1, 0);
    for (std::size_t j = 0; j + 1 < apexes.size(); ++j) {
      const Apex& A = apexes[j];
      const Apex& B = apexes[j + 1];
      constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
      std::size_t first = kNone;
      std::size_t last = kNone;
      for (std::size_t i = A.portal + 1; i < B.portal; ++i) {
        const Portal& P = u.portals[i];
        if (crossed(P, A, B)) {
          if (first == kNone) first = i - 1;
          last = i;
        }
      }
      if (first == kNone) {
        const std::size_t lo = A.portal == 0 ? 0 : A.portal - 1;
        const std::size_t hi = std::min(B.portal, m);
        first = hi;
        for (std::size_t i = lo; i <= hi; ++i) {
          if (face_has(tris[strip[i]], A.id, i, pf) && face_has(tris[strip[i]], B.id, i, pf)) {
            first = i;
            break;
          }
        }
        last = first;
      }
      piece_face[j] = first;
      piece_end[j] = last;
    }
    if (no_progress) break;
    if (static_cast<int>(res.passes) >= max_passes) {
      res.cap_hit = true;
      break;
    }
    // Reroute round vertices with less than π on the far side, last first so that earlier
    // strip indices stay valid; overlapping reroutes wait for the next pass.
    std::size_t limit = m;
    bool changed = false;
    for (std::size_t j = apexes.size() - 2; j >= 1; --j) {
      const Apex& A = apexes[j];
      const std::uint32_t v = static_cast<std::uint32_t>(A.id);
      const std::size_t lo = piece_end[j - 1];
      const std::size_t hi = piece_face[j];
      if (lo < hi && hi <= limit && topo.vertex_interior(v)) {
        const Vector2 din = A.q - apexes[j - 1].q;
        const Vector2 dout = apexes[j + 1].q - A.q;
        const double tau = std::atan2(cross2(din, dout), din.dot(dout));
        const double far = topo.vertex_angle(v) - (std::numbers::pi + std::abs(tau));
        if (far < std::numbers::pi - 1e-9 && uses_vertex(tris[strip[lo]], v) &&
            uses_vertex(tris[strip[hi]], v)) {
          const auto [x, y] = others(tris[strip[lo]], v);
          const std::uint32_t w = uses_vertex(tris[strip[lo + 1]], x) ? y : x;
          std::vector<std::uint32_t> fan;
          const std::uint32_t target = strip[hi];
          if (walk_fan(
                  topo, strip[lo], v, w, [&](std::uint32_t f) { return f == target; }, fan)) {
            std::vector<std::uint32_t> next(strip.begin(), strip.begin() + lo + 1);
            next.insert(next.end(), fan.begin(), fan.end());
            next.insert(next.end(), strip.begin() + hi + 1, strip.end());
            remove_spurs(next);
            strip.swap(next);
            ++res.flips;
            changed = true;
            limit = lo;
          }
        }
      }
      if (j == 1) break;
    }
    if (!changed) break;
  }

  // 3D points: the apexes and every portal crossed between them.
  const std::size_t m = strip.size() - 1;
  res.points.clear();
  res.points.push_back({pa, strip[piece_face[0]], false});
  for (std::size_t j = 0; j + 1 < apexes.size(); ++j) {
    const Apex& A = apexes[j];
    const Apex& B = apexes[j + 1];
    const Vector2 d = B.q - A.q;
    for (std::size_t i = A.portal + 1; i < B.portal; ++i) {
      const Portal& P = u.portals[i];
      if (!crossed(P, A, B)) continue;
      const auto& [U, W] = u.uw[i - 1];
      const double den = cross2(d, W - U);
      double t = den != 0.0 ? cross2(d, A.q - U) / den : 0.5;
      t = std::clamp(t, 0.0, 1.0);
      const Vector3 pu = V[u.uw_id[i - 1][0]];
      const Vector3 pw = V[u.uw_id[i - 1][1]];
      const int k = edge_index(tris[strip[i - 1]], u.uw_id[i - 1][0], u.uw_id[i - 1][1]);
      res.points.push_back({pu + t * (pw - pu), strip[i], topo.feature_edge(strip[i - 1], k)});
    }
    if (j + 2 < apexes.size()) {
      const std::uint32_t v = static_cast<std::uint32_t>(B.id);
      const std::uint32_t fin = strip[piece_end[j]];
      const std::uint32_t fout = strip[piece_face[j + 1]];
      bool feature = false;
      if (fin != fout) {
        const auto& cn = mesh.corner_normals();
        std::uint32_t nin = 0, nout = 0;
        for (int c = 0; c < 3; ++c) {
          if (tris[fin][c] == v) nin = cn[fin][c];
          if (tris[fout][c] == v) nout = cn[fout][c];
        }
        feature = nin != nout;
      }
      res.points.push_back({V[v], fout, feature});
    }
  }
  res.points.push_back({pb, b.face, false});
  (void)m;
  return true;
}

}  // namespace

SegmentResult geodesic_segment(const SurfaceTopology& topo, const SurfacePoint& a,
                               const SurfacePoint& b, int max_passes) {
  SegmentResult res;
  const TriangleMesh& mesh = topo.mesh();
  const auto& tris = mesh.triangles();
  const auto& V = mesh.vertices();
  const Vector3 pa = surface_position(mesh, a);
  const Vector3 pb = surface_position(mesh, b);
  if (a.face == b.face) {
    res.points = {{pa, a.face, false}, {pb, b.face, false}};
    return res;
  }

  // A* from the source (joined to its face's corners) to the target (reached from its face's
  // corners); the straight-line distance to the target is an admissible heuristic.
  const std::uint32_t nv = static_cast<std::uint32_t>(V.size());
  const std::uint32_t S = nv;
  const std::uint32_t T = nv + 1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(nv + 2, kInf);
  std::vector<std::uint32_t> prev(nv + 2, kNoFace);
  std::vector<std::uint8_t> done(nv + 2, 0);
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  auto pos = [&](std::uint32_t v) -> Vector3 { return v == S ? pa : (v == T ? pb : V[v]); };
  auto relax = [&](std::uint32_t from, std::uint32_t to, double w) {
    const double d = dist[from] + w;
    if (d < dist[to]) {
      dist[to] = d;
      prev[to] = from;
      open.push({d + (pos(to) - pb).norm(), to});
    }
  };
  dist[S] = 0.0;
  open.push({(pa - pb).norm(), S});
  const Triangle& tb = tris[b.face];
  while (!open.empty()) {
    const std::uint32_t v = open.top().second;
    open.pop();
    if (done[v]) continue;
    done[v] = 1;
    if (v == T) break;
    if (v == S) {
      for (int c = 0; c < 3; ++c) relax(S, tris[a.face][c], (V[tris[a.face][c]] - pa).norm());
      continue;
    }
    const auto& off = topo.edge_offsets();
    for (std::uint32_t e = off[v]; e < off[v + 1]; ++e) {
      relax(v, topo.edge_targets()[e], topo.edge_lengths()[e]);
    }
    if (uses_vertex(tb, v)) relax(v, T, (V[v] - pb).norm());
  }
  if (!done[T]) {
    res.ok = false;
    res.status = SurfacePathStatus::kNoRoute;
    res.reason = "are on unconnected parts of the mesh";
    return res;
  }
  std::vector<std::uint32_t> vpath;
  for (std::uint32_t v = prev[T]; v != S; v = prev[v]) vpath.push_back(v);
  std::reverse(vpath.begin(), vpath.end());

  auto fallback = [&]() {
    res.fallback = true;
    res.points.clear();
    res.points.push_back({pa, a.face, false});
    for (std::uint32_t v : vpath) res.points.push_back({V[v], topo.vertex_face(v), false});
    res.points.push_back({pb, b.face, false});
    return res;
  };

  // The strip: from a's face round each path vertex to a face using the next one. Which side of
  // a vertex the strip passes decides the homotopy class FlipOut then stays in, and where the
  // edge path runs along a chain of cone vertices (a ring between a wall and a cap) both sides
  // hold a locally shortest path. So three strips are straightened — the fewer-faces side at
  // each vertex, always one side, always the other — and the shortest result is kept.
  std::vector<std::vector<std::uint32_t>> strips;
  for (int mode = 0; mode < 3; ++mode) {
    std::vector<std::uint32_t> strip{a.face};
    bool ok = true;
    for (std::size_t i = 0; i < vpath.size() && ok; ++i) {
      const std::uint32_t v = vpath[i];
      const bool last = i + 1 == vpath.size();
      const std::uint32_t next = last ? 0 : vpath[i + 1];
      auto goal = [&](std::uint32_t f) { return last ? f == b.face : uses_vertex(tris[f], next); };
      if (goal(strip.back())) continue;
      if (!uses_vertex(tris[strip.back()], v)) {
        ok = false;
      } else if (mode == 0) {
        ok = shorter_fan(topo, strip.back(), v, goal, strip);
      } else {
        const auto [x, y] = others(tris[strip.back()], v);
        ok = walk_fan(topo, strip.back(), v, mode == 1 ? x : y, goal, strip);
      }
    }
    if (!ok) continue;
    remove_spurs(strip);
    if (std::find(strips.begin(), strips.end(), strip) == strips.end()) strips.push_back(strip);
  }
  bool found = false;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& strip : strips) {
    SegmentResult r;
    if (!straighten(topo, strip, pa, pb, b, max_passes, r)) continue;
    double len = 0.0;
    for (std::size_t i = 1; i < r.points.size(); ++i)
      len += (r.points[i].p - r.points[i - 1].p).norm();
    res.passes += r.passes;
    res.flips += r.flips;
    if (len < best) {
      best = len;
      found = true;
      res.points = std::move(r.points);
      res.cap_hit = r.cap_hit;
    }
  }
  if (!found) return fallback();
  return res;
}

}  // namespace urcam::surface_detail
