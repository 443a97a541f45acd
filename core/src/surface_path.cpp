// find_surface_path: validation, the per-segment methods, assembly and arc-length resampling.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "surface_internal.hpp"
#include "urcam/core/surface_path.hpp"

namespace urcam {
namespace {

void check_pick(const TriangleMesh& mesh, const SurfacePoint& p, std::size_t i) {
  std::string where = "pick ";
  where.append(std::to_string(i + 1)).append(": ");
  if (p.face >= mesh.triangles().size()) {
    std::string m = where;
    m.append("expected a triangle index < ")
        .append(std::to_string(mesh.triangles().size()))
        .append(", got ")
        .append(std::to_string(p.face));
    throw std::invalid_argument(m);
  }
  const Vector3& b = p.barycentric;
  if (!b.allFinite() || b.minCoeff() < -1e-9 || std::abs(b.sum() - 1.0) > 1e-9) {
    std::string m = where;
    m.append("expected barycentric coordinates >= 0 summing to 1, got (")
        .append(std::to_string(b[0]))
        .append(", ")
        .append(std::to_string(b[1]))
        .append(", ")
        .append(std::to_string(b[2]))
        .append(")");
    throw std::invalid_argument(m);
  }
}

SurfacePathPoint make_point(const TriangleMesh& mesh, const Vector3& p, std::uint32_t face,
                            std::uint32_t seam_face) {
  SurfacePathPoint q;
  q.point = surface_point_in_face(mesh, face, p);
  q.p_P = p;
  q.seam_face = seam_face;
  q.n_P = seam_face == kNoFace ? surface_normal(mesh, q.point)
                               : surface_detail::seam_normal(mesh, face, seam_face, p);
  return q;
}

std::string mm(double metres, int digits) {
  std::string s(32, '\0');
  const int n = std::snprintf(s.data(), s.size(), "%.*f", digits, metres * 1e3);
  s.resize(static_cast<std::size_t>(std::max(n, 0)));
  return s;
}

}  // namespace

const char* to_string(SurfaceMethod method) {
  switch (method) {
    case SurfaceMethod::kGeodesic:
      return "geodesic";
    case SurfaceMethod::kPlane:
      return "plane";
    case SurfaceMethod::kPaper:
      return "paper";
    case SurfaceMethod::kSeam:
      return "seam";
  }
  return "unknown";
}

SurfacePath find_surface_path(const SurfaceTopology& topology,
                              const std::vector<SurfacePoint>& picks,
                              const SurfacePathOptions& options) {
  const TriangleMesh& mesh = topology.mesh();
  if (picks.size() < 2) {
    throw std::invalid_argument("expected at least 2 picks, got " + std::to_string(picks.size()));
  }
  if (!(options.step > 0.0) || !std::isfinite(options.step)) {
    throw std::invalid_argument("expected a step > 0 m, got " + std::to_string(options.step));
  }
  if (options.max_straightening_passes < 1) {
    throw std::invalid_argument("expected max_straightening_passes >= 1, got " +
                                std::to_string(options.max_straightening_passes));
  }
  if (options.method == SurfaceMethod::kPaper && !options.project) {
    throw std::invalid_argument("expected a projection callback for method paper, got none");
  }
  for (const double t : {options.seam_tolerance, options.seam_contact_tolerance}) {
    if (!(t >= 0.0) || !std::isfinite(t)) {
      throw std::invalid_argument("expected seam tolerances >= 0 m, got " + std::to_string(t));
    }
  }
  for (std::size_t i = 0; i < picks.size(); ++i) check_pick(mesh, picks[i], i);

  SurfacePath path;
  // kSeam: the seam edges, and every pick snapped onto the nearest one.
  surface_detail::SeamGraph seam;
  std::vector<surface_detail::SeamSnap> snaps;
  std::vector<SurfacePoint> seam_picks;
  if (options.method == SurfaceMethod::kSeam) {
    seam = surface_detail::build_seam_graph(topology, options.seam_contact_tolerance);
    path.stats.seam_edges = seam.edges.size();
    for (const auto& e : seam.edges) path.stats.seam_contact_edges += e.contact ? 1 : 0;
    for (std::size_t i = 0; i < picks.size(); ++i) {
      const Vector3 p = surface_position(mesh, picks[i]);
      std::string m = "pick ";
      m.append(std::to_string(i + 1)).append(" (");
      m.append(mm(p.x(), 3)).append(", ").append(mm(p.y(), 3)).append(", ");
      m.append(mm(p.z(), 3)).append(" mm)");
      if (seam.edges.empty()) {
        path.status = SurfacePathStatus::kSeamPickOff;
        path.bad_pick = i;
        path.message = m.append(" has no seam to follow: the part has no concave feature edge");
        return path;
      }
      const surface_detail::SeamSnap sn = surface_detail::snap_to_seam(mesh, seam, p);
      if (sn.distance > options.seam_tolerance) {
        path.status = SurfacePathStatus::kSeamPickOff;
        path.bad_pick = i;
        path.message = m.append(" is ")
                           .append(mm(sn.distance, 3))
                           .append(" mm from the nearest concave feature edge (seam tolerance ")
                           .append(mm(options.seam_tolerance, 3))
                           .append(" mm)");
        return path;
      }
      path.stats.max_seam_snap = std::max(path.stats.max_seam_snap, sn.distance);
      snaps.push_back(sn);
      seam_picks.push_back(surface_point_in_face(mesh, seam.edges[sn.edge].face, sn.p));
    }
  }
  const std::vector<SurfacePoint>& P = seam_picks.empty() ? picks : seam_picks;
  for (std::size_t i = 0; i + 1 < picks.size(); ++i) {
    surface_detail::SegmentResult seg;
    switch (options.method) {
      case SurfaceMethod::kGeodesic:
        seg = surface_detail::geodesic_segment(topology, picks[i], picks[i + 1],
                                               options.max_straightening_passes);
        break;
      case SurfaceMethod::kPlane:
        seg = surface_detail::plane_segment(topology, picks[i], picks[i + 1]);
        break;
      case SurfaceMethod::kPaper:
        seg = surface_detail::paper_segment(topology, picks[i], picks[i + 1], options.project);
        break;
      case SurfaceMethod::kSeam:
        seg = surface_detail::seam_segment(mesh, seam, snaps[i], snaps[i + 1]);
        break;
    }
    if (!seg.ok) {
      path.status = seg.status;
      path.bad_segment = i;
      path.message = "picks ";
      path.message.append(std::to_string(i + 1))
          .append(" and ")
          .append(std::to_string(i + 2))
          .append(" ")
          .append(seg.reason);
      path.exact.clear();
      return path;
    }
    path.stats.straightening_passes += seg.passes;
    path.stats.flips += seg.flips;
    path.stats.pass_cap_hits += seg.cap_hit ? 1 : 0;
    path.stats.fallback_segments += seg.fallback ? 1 : 0;

    // Append: the start pick (given exactly), interior points (dropping coincident repeats),
    // and for the last segment the end pick.
    double seg_len = 0.0;
    const std::size_t first = path.exact.size();
    for (std::size_t k = 0; k < seg.points.size(); ++k) {
      const surface_detail::RawPoint& r = seg.points[k];
      const bool is_start = k == 0;
      const bool is_end = k + 1 == seg.points.size();
      if (is_end && i + 2 < picks.size()) continue;  // the next segment's start
      SurfacePathPoint q;
      if (is_start || is_end) {
        const SurfacePoint& pk = is_start ? P[i] : P[i + 1];
        q.p_P = surface_position(mesh, pk);
        // At the start, the normal is that of the face the path leaves through.
        q.point = is_start && r.face != pk.face ? surface_point_in_face(mesh, r.face, q.p_P) : pk;
        q.seam_face = r.seam_face;
        q.n_P = r.seam_face == kNoFace
                    ? surface_normal(mesh, q.point)
                    : surface_detail::seam_normal(mesh, q.point.face, r.seam_face, q.p_P);
        q.pick = static_cast<int>(is_start ? i : i + 1);
      } else {
        if ((r.p - path.exact.back().p_P).norm() <= 1e-15) {
          path.exact.back().feature = path.exact.back().feature || r.feature;
          if (path.exact.back().pick < 0) {
            SurfacePathPoint& back = path.exact.back();
            const SurfacePathPoint merged = make_point(mesh, back.p_P, r.face, r.seam_face);
            back.point = merged.point;
            back.n_P = merged.n_P;
            back.seam_face = merged.seam_face;
          }
          continue;
        }
        q = make_point(mesh, r.p, r.face, r.seam_face);
        q.feature = r.feature;
      }
      if (!path.exact.empty() && path.exact.size() > first) {
        seg_len += (q.p_P - path.exact.back().p_P).norm();
      }
      q.s = path.length + seg_len;
      path.stats.feature_crossings += q.feature ? 1 : 0;
      path.exact.push_back(q);
    }
    if (i + 2 < picks.size()) {
      // Length up to the next segment's start pick.
      seg_len += (surface_position(mesh, P[i + 1]) - path.exact.back().p_P).norm();
    }
    path.segment_lengths.push_back(seg_len);
    path.length += seg_len;
  }

  // Resample: split each stretch between kept points (picks, feature crossings) into the fewest
  // equal pieces no longer than the step.
  const auto& E = path.exact;
  std::size_t kept = 0;
  path.points.push_back(E[0]);
  for (std::size_t j = 1; j < E.size(); ++j) {
    if (E[j].pick < 0 && !E[j].feature && j + 1 < E.size()) continue;
    const double s0 = E[kept].s;
    const double len = E[j].s - s0;
    const auto pieces =
        static_cast<std::size_t>(std::max(1.0, std::ceil(len / options.step - 1e-9)));
    std::size_t e = kept;
    for (std::size_t k = 1; k < pieces; ++k) {
      const double s = s0 + len * static_cast<double>(k) / static_cast<double>(pieces);
      while (e + 1 < j && E[e + 1].s <= s) ++e;
      const double piece = E[e + 1].s - E[e].s;
      const double t = piece > 0.0 ? (s - E[e].s) / piece : 0.0;
      SurfacePathPoint q = make_point(mesh, E[e].p_P + t * (E[e + 1].p_P - E[e].p_P),
                                      E[e].point.face, E[e].seam_face);
      q.s = s;
      path.points.push_back(q);
    }
    path.points.push_back(E[j]);
    kept = j;
  }
  return path;
}

}  // namespace urcam
