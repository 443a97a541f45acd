// Per-thread clearance queries over a CollisionScene: distances, witnesses, gradients, and the
// conservative-advancement segment check.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "collision_internal.hpp"
#include "fcl/narrowphase/detail/convexity_based_algorithm/minkowski_diff.h"

namespace urcam::solvers {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
/// GJK/EPA tolerance handed to FCL (m). FCL's default 1e-6 leaves errors of that order in
/// primitive distances; 1e-10 makes them round-off sized at a few more iterations.
constexpr double kGjkTolerance = 1e-10;
/// Subtrees whose bound is within this of the best distance found are not opened (m): the answer
/// is then the minimum over the triangles to this much, well below GJK's own error.
constexpr double kTieSlack = 1e-12;
/// libccd and FCL's own GJK measured the same in bench_collision; libccd is FCL's default.
constexpr fcl::GJKSolverType kGjkSolver = fcl::GST_LIBCCD;
/// Contacts collected when a mesh pair overlaps, to take the deepest.
constexpr std::size_t kMaxContacts = 64;

/// Result of one FCL shape pair.
struct PieceResult {
  bool ok = true;
  double distance = kInf;
  Vector3 p_a = Vector3::Zero();
  Vector3 p_b = Vector3::Zero();
  Vector3 n_ab = Vector3::Zero();  // unit normal from a to b (zero when undefined)
  double depth = 0.0;
  bool bound_only = false;  // distance is only a lower bound (the pair was pruned)
};

/// Lower bound on the distance between two world AABBs (centre, half extents).
double aabb_gap(const Vector3& ca, const Vector3& ha, const Vector3& cb, const Vector3& hb) {
  const Vector3 gap = ((ca - cb).cwiseAbs() - ha - hb).cwiseMax(0.0);
  return gap.norm();
}

/// Exact distance from a convex FCL primitive K to a triangle-mesh BVH M below a cutoff, by our
/// own branch and bound over FCL's BVH nodes with FCL's GJK for the triangles (FCL 0.7's
/// mesh–shape traversal bounds the whole shape by one loose bounding volume and tests hundreds
/// of triangles per query; see docs/collision.md "Speed").
///
/// Pruning uses separating-plane lower bounds: for a unit direction n, every point x of a node
/// and k of K satisfy |x − k| ≥ n·x − n·k, so min_node(n·x) − max_K(n·k) is a lower bound on
/// their distance. Directions: K's axis both ways, the normal of the best pair so far, and the
/// direction from K's centre to the node's centre. A node (or triangle) whose bound is not below
/// the best distance so far cannot improve it and is skipped: the result is the exact minimum
/// over the triangles, computed by the same GJK as FCL's own traversal.
///
/// Flat ends skip GJK where the answer is known: if a triangle lies beyond the plane of a flat
/// end of K (outward normal n, K's support plane in n) at plane distance m, its nearest vertex v
/// along n has v − m·n inside the end's disk, so inside K, and |x − k| ≥ n·(x − k) ≥ m for every
/// pair: the distance is m, attained at v. This is the common case of a tool's end facing a
/// part, where GJK ran on a dozen near-equidistant triangles per query.
class ShapeMeshDistance {
 public:
  enum class Outcome {
    kExact,    ///< distance < cutoff, exact, with witness points
    kBounded,  ///< every triangle is at least `cutoff` away
    kOverlap,  ///< a triangle touches or overlaps K: the caller measures the depth
    kError,    ///< GJK failed on a triangle
  };

  struct Result {
    Outcome outcome = Outcome::kBounded;
    double distance = kInf;
    Vector3 p_K = Vector3::Zero();  // in M
    Vector3 p_M = Vector3::Zero();  // in M
    int triangle = -1;
  };

  /// `X_MK`: pose of K in M. `hint`: a triangle to try first (the last query's closest), or −1.
  /// `piece`: K's piece (its flat ends, and whether K is a frustum).
  template <typename BV, typename Shape, typename Solver>
  Result run(const fcl::BVHModel<BV>& mesh, const Shape& shape, const fcl::Transform3d& X_MK,
             double cutoff, int hint, const Solver& solver, const CollisionPiece& piece) {
    shape_ = &shape;
    frustum_sides_ = piece.frustum_sides;
    cylinder_ = false;
    if constexpr (std::is_same_v<Shape, fcl::Cylinderd>) {
      cylinder_ = true;
      cylinder_radius_ = shape.radius;
      cylinder_half_ = 0.5 * shape.lz;
    }
    num_ends_ = 0;
    for (int e = 0; e < piece.num_ends; ++e) {
      const FlatEnd& end = piece.ends[static_cast<std::size_t>(e)];
      EndInM& m = ends_[static_cast<std::size_t>(num_ends_++)];
      m.normal = X_MK.linear() * end.normal;
      m.centre = X_MK * end.centre;
      m.offset = m.normal.dot(m.centre);
      m.radius2 = end.radius * end.radius;
    }
    X_MK_ = X_MK;
    c_K_ = X_MK * (0.5 * (shape.aabb_local.min_ + shape.aabb_local.max_));
    n_dirs_ = 0;
    const Vector3 z = X_MK.linear().col(2);
    add_direction(z);
    add_direction(-z);
    Result best;
    best.distance = cutoff;
    best.outcome = Outcome::kBounded;
    // What is opened: bounds below the best distance, less kTieSlack once a triangle was measured
    // (exact ties, a flat end over a flat face, would otherwise open every tied node on
    // round-off), or below the cutoff.
    double open_below = cutoff;
    // kBounded: the smallest bound of what was pruned (≥ cutoff), a lower bound on the distance.
    double pruned = kInf;
    auto prune = [&](double bound) { pruned = std::min(pruned, bound); };
    const fcl::Vector3d* v = mesh.vertices;
    const fcl::Triangle* t = mesh.tri_indices;
    auto leaf = [&](int tri) -> bool {
      const fcl::Triangle& f = t[tri];
      double d = 0.0;
      Vector3 p_K;
      Vector3 p_M;
      bool separated = end_distance(v[f[0]], v[f[1]], v[f[2]], d, p_K, p_M);
      if (!separated) {
        double face_bound = -kInf;
        Vector3 n_K = Vector3::Zero();
        separated = face_distance(v[f[0]], v[f[1]], v[f[2]], d, p_K, p_M, face_bound, &n_K);
        if (!separated && face_bound >= open_below) {
          // The triangle's plane is already too far: it cannot improve the best.
          prune(face_bound);
          return true;
        }
        if constexpr (std::is_same_v<Shape, fcl::Cylinderd>) {
          // A cylinder with one nearest point to the triangle's plane (its axis neither along
          // nor across the normal), above the plane, not over the triangle: the nearest point of
          // the triangle is on its edges (the distance is convex over the plane with its only
          // minimum outside), so the edges' bound holds.
          const double axial = std::abs(n_K.z());
          if (!separated && face_bound > 0.0 && axial > 1e-6 && axial < 1.0 - 1e-6) {
            const double eb =
                edges_distance(shape, v[f[0]], v[f[1]], v[f[2]], open_below, d, p_K, p_M);
            if (eb >= open_below) {
              prune(eb);
              return true;
            }
            separated = eb > 0.0;  // else an edge end is inside: GJK decides
          }
        }
      }
      if (!separated) {
        separated =
            solver.shapeTriangleDistance(shape, X_MK, v[f[0]], v[f[1]], v[f[2]], &d, &p_K, &p_M);
      }
      ++leaf_tests_;
      if (!separated || !(d > 0.0)) {
        best.outcome = std::isfinite(d) ? Outcome::kOverlap : Outcome::kError;
        return false;
      }
      if (d >= best.distance) prune(d);
      if (d < best.distance) {
        best.outcome = Outcome::kExact;
        best.distance = d;
        open_below = d - kTieSlack;
        best.p_K = p_K;
        best.p_M = p_M;
        best.triangle = tri;
        const Vector3 n = p_M - p_K;
        const double len = n.norm();
        if (len > 0.0) set_best_direction(n / len);
      }
      return true;
    };
    if (hint >= 0 && hint < mesh.num_tris) {
      const double bh = triangle_bound(v, t[hint], open_below);
      if (bh < open_below) {
        if (!leaf(hint)) return best;
      } else {
        prune(bh);
      }
    }
    stack_.clear();
    const fcl::BVNode<BV>& root = mesh.getBV(0);
    const double lb_root = node_bound(root.bv, open_below);
    if (lb_root < open_below) {
      stack_.push_back({0, lb_root});
    } else {
      prune(lb_root);
    }
    while (!stack_.empty()) {
      const Entry e = stack_.back();
      stack_.pop_back();
      if (e.bound >= open_below) {
        prune(e.bound);
        continue;
      }
      const fcl::BVNode<BV>& node = mesh.getBV(e.node);
      if (node.isLeaf()) {
        const int tri = node.primitiveId();
        if (tri == hint) continue;
        const double bt = triangle_bound(v, t[tri], open_below);
        if (bt >= open_below) {
          prune(bt);
          continue;
        }
        if (!leaf(tri)) return best;
        continue;
      }
      const int c0 = node.leftChild();
      const int c1 = node.rightChild();
      const double b0 = node_bound(mesh.getBV(c0).bv, open_below);
      const double b1 = node_bound(mesh.getBV(c1).bv, open_below);
      if (b0 >= open_below) prune(b0);
      if (b1 >= open_below) prune(b1);
      // The nearer child is popped first, so the best distance drops early.
      if (b0 <= b1) {
        if (b1 < open_below) stack_.push_back({c1, b1});
        if (b0 < open_below) stack_.push_back({c0, b0});
      } else {
        if (b0 < open_below) stack_.push_back({c0, b0});
        if (b1 < open_below) stack_.push_back({c1, b1});
      }
    }
    if (best.outcome == Outcome::kBounded) best.distance = std::max(cutoff, pruned);
    return best;
  }

  /// Triangles handed to GJK since construction (statistics for the benchmark).
  [[nodiscard]] long leaf_tests() const { return leaf_tests_; }

 private:
  struct Entry {
    int node;
    double bound;
  };

  struct EndInM {
    Vector3 normal;
    Vector3 centre;
    double offset;
    double radius2;
  };

  /// The frustum's vertex index (in a ring) nearest in angle to n_K: its support point is that
  /// vertex of either ring, found in O(1) where FCL scans every vertex (a third of the torch's
  /// distance query did).
  int frustum_vertex(const Vector3& n_K) const {
    const int n = frustum_sides_;
    const double turns = std::atan2(n_K.y(), n_K.x()) * (n / (2.0 * kPi));
    int k = static_cast<int>(std::lround(turns)) % n;
    if (k < 0) k += n;
    return k;
  }

  /// The distance of triangle abc when its plane certifies it: with n its unit normal towards
  /// K and k the point of K farthest along −n, every pair has |x − k'| ≥ n·(k' − x) ≥
  /// n·(k − a) = g; if g > 0 and k − g·n lies in the triangle the pair attains it (K's nearest
  /// point faces the triangle's interior: a tool's rim over a part's face). Else false, with
  /// `bound` = g, still a lower bound (−inf for a degenerate triangle).
  bool face_distance(const Vector3& a, const Vector3& b, const Vector3& c, double& d, Vector3& p_K,
                     Vector3& p_M, double& bound, Vector3* n_out = nullptr) const {
    Vector3 n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 0.0)) return false;
    n /= len;
    if (n.dot(c_K_ - a) < 0.0) n = -n;
    const Vector3 n_K = X_MK_.linear().transpose() * (-n);
    if (n_out != nullptr) *n_out = n_K;
    const Vector3 k = X_MK_ * support_point(n_K);
    const double gap = n.dot(k - a);
    bound = gap;
    if (!(gap > 0.0)) return false;
    const Vector3 foot = k - gap * n;
    // Inside the triangle: on the inner side of each edge (n orients the edges).
    if (n.dot((b - a).cross(foot - a)) < 0.0 || n.dot((c - b).cross(foot - b)) < 0.0 ||
        n.dot((a - c).cross(foot - c)) < 0.0) {
      // abc may wind either way round n: test the opposite orientation too.
      if (n.dot((b - a).cross(foot - a)) > 0.0 || n.dot((c - b).cross(foot - b)) > 0.0 ||
          n.dot((a - c).cross(foot - c)) > 0.0) {
        return false;
      }
    }
    d = gap;
    p_K = k;
    p_M = foot;
    return true;
  }

  /// Distance f of p from cylinder C (radius R, half length h; p in C's frame) and its derivative
  /// along d; false when p is inside. The distance to a convex set is convex and, outside it,
  /// differentiable with gradient (p − closest)/f. `closest` (may be null): C's nearest point.
  static bool cylinder_distance(const Vector3& p, const Vector3& d, double R, double h, double& f,
                                double& df, Vector3* closest = nullptr) {
    const double r = std::sqrt(p.x() * p.x() + p.y() * p.y());
    Vector3 e(0.0, 0.0, p.z() - std::clamp(p.z(), -h, h));
    if (r > R) {
      const double s = (r - R) / r;
      e.x() = p.x() * s;
      e.y() = p.y() * s;
    }
    f = e.norm();
    if (closest != nullptr) *closest = p - e;
    if (!(f > 0.0)) return false;
    df = e.dot(d) / f;
    return true;
  }

  /// The distance of cylinder C from the edges of triangle abc (in M) with its witness points
  /// (in M), or, when that is at least `enough`, a lower bound ≥ `enough` (then d and the points
  /// are untouched); −inf when an edge end is inside C. On each edge the distance is convex in
  /// the edge parameter and differentiable (C is convex, the edge outside it): the tangents at
  /// the two ends bound it from below, and where they do not prune, the derivative's root is
  /// bracketed and found by regula falsi (Illinois) to 1e-12 in the parameter.
  double edges_distance(const fcl::Cylinderd& C, const Vector3& a, const Vector3& b,
                        const Vector3& c, double enough, double& d, Vector3& p_K,
                        Vector3& p_M) const {
    const Matrix3 R_KM = X_MK_.linear().transpose();
    const Vector3 t = X_MK_.translation();
    const std::array<Vector3, 3> x = {R_KM * (a - t), R_KM * (b - t), R_KM * (c - t)};
    const double h = 0.5 * C.lz;
    const double R = C.radius;
    double best = kInf;  // exact minimum over the edges measured
    double lb = kInf;    // least bound over the edges pruned
    Vector3 best_x = Vector3::Zero();
    for (int i = 0; i < 3; ++i) {
      const Vector3& u = x[static_cast<std::size_t>(i)];
      const Vector3 dir = x[static_cast<std::size_t>((i + 1) % 3)] - u;
      double s0 = 0.0;
      double s1 = 1.0;
      double f0 = 0.0;
      double d0 = 0.0;
      double f1 = 0.0;
      double d1 = 0.0;
      if (!cylinder_distance(u, dir, R, h, f0, d0) ||
          !cylinder_distance(u + dir, dir, R, h, f1, d1)) {
        return -kInf;
      }
      double e = 0.0;
      double s_min = 0.0;
      if (d0 >= 0.0) {
        e = f0;
      } else if (d1 <= 0.0) {
        e = f1;
        s_min = 1.0;
      } else {
        // Tangent bound first: an edge that cannot beat the best so far is not solved.
        const double tangents = f0 + d0 * (f1 - d1 - f0) / (d0 - d1);
        if (tangents >= std::min(best, enough)) {
          lb = std::min(lb, tangents);
          continue;
        }
        int side = 0;
        double s = 0.5;
        for (int it = 0; it < 200; ++it) {
          s = s0 - d0 * (s1 - s0) / (d1 - d0);
          // Every fourth step a bisection: the bracket shrinks however the slope behaves.
          if (!(s > s0 && s < s1) || it % 4 == 3) s = 0.5 * (s0 + s1);
          double ds = 0.0;
          if (!cylinder_distance(u + s * dir, dir, R, h, e, ds)) return -kInf;
          if (ds < 0.0) {
            s0 = s;
            d0 = ds;
            if (side == -1) d1 *= 0.5;  // Illinois: the end that stays loses half its weight
            side = -1;
          } else if (ds > 0.0) {
            s1 = s;
            d1 = ds;
            if (side == 1) d0 *= 0.5;
            side = 1;
          } else {
            break;
          }
          if (s1 - s0 <= 1e-12) break;
        }
        s_min = s;
      }
      if (e < best) {
        best = e;
        best_x = u + s_min * dir;
      }
    }
    if (!(best < enough)) return std::min(best, lb);
    // Witnesses: the edge point and its nearest point of C, back in M.
    Vector3 k = Vector3::Zero();
    double f = 0.0;
    double df = 0.0;
    (void)cylinder_distance(best_x, Vector3::Zero(), R, h, f, df, &k);
    d = best;
    p_K = X_MK_ * k;
    p_M = X_MK_ * best_x;
    return best;
  }

  /// The distance of triangle abc when a flat end certifies it (see the class comment): true
  /// with d > 0 and the witness points, else false (GJK decides).
  bool end_distance(const Vector3& a, const Vector3& b, const Vector3& c, double& d, Vector3& p_K,
                    Vector3& p_M) const {
    for (int e = 0; e < num_ends_; ++e) {
      const EndInM& m = ends_[static_cast<std::size_t>(e)];
      const double da = m.normal.dot(a);
      const double db = m.normal.dot(b);
      const double dc = m.normal.dot(c);
      // The first of tied vertices: the same witness on every run.
      const Vector3* x = &a;
      double lo = da;
      if (db < lo) {
        x = &b;
        lo = db;
      }
      if (dc < lo) {
        x = &c;
        lo = dc;
      }
      const double gap = lo - m.offset;
      if (!(gap > 0.0)) continue;
      const Vector3 foot = *x - gap * m.normal;
      if ((foot - m.centre).squaredNorm() > m.radius2) continue;
      d = gap;
      p_K = foot;
      p_M = *x;
      return true;
    }
    return false;
  }

  /// A point of K farthest along n_K (both in K).
  Vector3 support_point(const Vector3& n_K) const {
    if (frustum_sides_ > 0) {
      const auto& cv = static_cast<const fcl::Convexd&>(*shape_);
      const std::vector<Vector3>& v = cv.getVertices();
      const int k = frustum_vertex(n_K);
      const Vector3& v0 = v[static_cast<std::size_t>(k)];
      const Vector3& v1 = v[static_cast<std::size_t>(frustum_sides_ + k)];
      return n_K.dot(v0) >= n_K.dot(v1) ? v0 : v1;
    }
    return fcl::detail::getSupport<double>(shape_, n_K);
  }

  /// max over K of n·k (n unit, in M).
  double support(const Vector3& n) const {
    const Vector3 n_K = X_MK_.linear().transpose() * n;
    if (frustum_sides_ > 0) return n.dot(X_MK_.translation()) + n_K.dot(support_point(n_K));
    if (cylinder_) {  // closed form, inline (FCL's getSupport dispatches on the type per call)
      return n.dot(X_MK_.translation()) +
             cylinder_radius_ * std::sqrt(n_K.x() * n_K.x() + n_K.y() * n_K.y()) +
             cylinder_half_ * std::abs(n_K.z());
    }
    const Vector3 k = fcl::detail::getSupport<double>(shape_, n_K);
    return n.dot(X_MK_.translation()) + n_K.dot(k);
  }

  void add_direction(const Vector3& n) {
    dirs_[n_dirs_] = n;
    h_[n_dirs_] = support(n);
    ++n_dirs_;
  }

  void set_best_direction(const Vector3& n) {
    dirs_[kFixed] = n;
    h_[kFixed] = support(n);
    n_dirs_ = kFixed + 1;
  }

  /// Lower bound on the distance from K to the oriented box (centre c, axes R, half extents e).
  /// Stops as soon as the bound reaches `enough` (the best distance so far: the node is pruned
  /// either way), before the costlier centre direction.
  double box_bound(const Vector3& c, const Matrix3& R, const Vector3& e, double enough) const {
    double lb = -kInf;
    // The best pair's normal prunes most, then the axis, both ways from one projection (the
    // box's extent along z and −z is the same).
    if (n_dirs_ > kFixed) {
      const Vector3& n = dirs_[kFixed];
      lb = n.dot(c) - (R.transpose() * n).cwiseAbs().dot(e) - h_[kFixed];
      if (lb >= enough) return lb;
    }
    const double zc = dirs_[0].dot(c);
    const double ze = (R.transpose() * dirs_[0]).cwiseAbs().dot(e);
    lb = std::max({lb, zc - ze - h_[0], -zc - ze - h_[1]});
    if (lb >= enough) return lb;
    Vector3 u = c - c_K_;
    const double len = u.norm();
    if (len > 0.0) {
      u /= len;
      lb = std::max(lb, u.dot(c) - (R.transpose() * u).cwiseAbs().dot(e) - support(u));
    }
    return lb;
  }

  double node_bound(const fcl::OBBRSSd& bv, double enough) const {
    return box_bound(bv.obb.To, bv.obb.axis, bv.obb.extent, enough);
  }
  double node_bound(const fcl::kIOSd& bv, double enough) const {
    return box_bound(bv.obb.To, bv.obb.axis, bv.obb.extent, enough);
  }
  double node_bound(const fcl::RSSd& bv, double enough) const {
    // The box around the rectangle swept by the sphere.
    const Vector3 e(0.5 * bv.l[0] + bv.r, 0.5 * bv.l[1] + bv.r, bv.r);
    return box_bound(bv.center(), bv.axis, e, enough);
  }

  double triangle_bound(const fcl::Vector3d* v, const fcl::Triangle& f, double enough) const {
    const Vector3& a = v[f[0]];
    const Vector3& b = v[f[1]];
    const Vector3& c = v[f[2]];
    double lb = -kInf;
    if (n_dirs_ > kFixed) {
      const Vector3& n = dirs_[kFixed];
      lb = std::min({n.dot(a), n.dot(b), n.dot(c)}) - h_[kFixed];
      if (lb >= enough) return lb;
    }
    const Vector3& z = dirs_[0];  // dirs_[1] = −z
    const double za = z.dot(a);
    const double zb = z.dot(b);
    const double zc = z.dot(c);
    lb = std::max({lb, std::min({za, zb, zc}) - h_[0], -std::max({za, zb, zc}) - h_[1]});
    if (lb >= enough) return lb;
    Vector3 u = (a + b + c) / 3.0 - c_K_;
    const double len = u.norm();
    if (len > 0.0) {
      u /= len;
      lb = std::max(lb, std::min({u.dot(a), u.dot(b), u.dot(c)}) - support(u));
    }
    return lb;
  }

  static constexpr int kFixed = 2;  // the axis directions; then the best pair's normal
  const fcl::ShapeBased* shape_ = nullptr;
  fcl::Transform3d X_MK_ = fcl::Transform3d::Identity();
  Vector3 c_K_ = Vector3::Zero();
  std::array<Vector3, kFixed + 1> dirs_{};
  std::array<double, kFixed + 1> h_{};
  int n_dirs_ = 0;
  std::vector<Entry> stack_;
  std::array<EndInM, 2> ends_{};
  int num_ends_ = 0;
  int frustum_sides_ = 0;
  bool cylinder_ = false;  // K is an fcl::Cylinderd of this radius and half length
  double cylinder_radius_ = 0.0;
  double cylinder_half_ = 0.0;
  long leaf_tests_ = 0;
};

/// The GJK solver of the mesh–primitive fast path (FCL's libccd one, as fcl::distance uses).
using FastSolver = fcl::detail::GJKSolver_libccd<double>;

/// Calls f(k) with K cast to its FCL convex primitive type (box, cylinder, cone, capsule,
/// convex polytope); false, without calling f, for any other geometry.
template <typename F>
bool visit_primitive(const fcl::CollisionGeometryd& K, F&& f) {
  switch (K.getNodeType()) {
    case fcl::GEOM_BOX:
      f(static_cast<const fcl::Boxd&>(K));
      return true;
    case fcl::GEOM_CYLINDER:
      f(static_cast<const fcl::Cylinderd&>(K));
      return true;
    case fcl::GEOM_CONE:
      f(static_cast<const fcl::Coned&>(K));
      return true;
    case fcl::GEOM_CAPSULE:
      f(static_cast<const fcl::Capsuled&>(K));
      return true;
    case fcl::GEOM_CONVEX:
      f(static_cast<const fcl::Convexd&>(K));
      return true;
    default:
      return false;
  }
}

template <typename BV>
bool run_fast(ShapeMeshDistance& smd, const fcl::BVHModel<BV>& mesh,
              const fcl::CollisionGeometryd& shape, const CollisionPiece& extras,
              const fcl::Transform3d& X_MK, double cutoff, int hint, const FastSolver& solver,
              ShapeMeshDistance::Result& out) {
  return visit_primitive(
      shape, [&](const auto& k) { out = smd.run(mesh, k, X_MK, cutoff, hint, solver, extras); });
}

/// The fast path for a triangle mesh M against a primitive K (both posed in Base), or against
/// `hull` (in K's frame) instead when given; false when the pair is not one it handles (then
/// FCL's own traversal runs).
bool shape_mesh_distance(ShapeMeshDistance& smd, const CollisionPiece& M, const Isometry3& X_BM,
                         const CollisionPiece& K, const Isometry3& X_BK, double cutoff, int hint,
                         const FastSolver& solver, ShapeMeshDistance::Result& out,
                         const fcl::Convexd* hull = nullptr) {
  static const CollisionPiece kPlain;  // a hull has no flat ends and is no frustum
  const fcl::CollisionGeometryd& shape = hull != nullptr ? *hull : *K.geometry;
  const CollisionPiece& k = hull != nullptr ? kPlain : K;
  const fcl::Transform3d X_MK = X_BM.inverse(Eigen::Isometry) * X_BK;
  switch (M.geometry->getNodeType()) {
    case fcl::BV_OBBRSS:
      return run_fast(smd, static_cast<const fcl::BVHModel<fcl::OBBRSSd>&>(*M.geometry), shape, k,
                      X_MK, cutoff, hint, solver, out);
    case fcl::BV_RSS:
      return run_fast(smd, static_cast<const fcl::BVHModel<fcl::RSSd>&>(*M.geometry), shape, k,
                      X_MK, cutoff, hint, solver, out);
    case fcl::BV_kIOS:
      return run_fast(smd, static_cast<const fcl::BVHModel<fcl::kIOSd>&>(*M.geometry), shape, k,
                      X_MK, cutoff, hint, solver, out);
    default:
      return false;
  }
}

/// A lower bound on the distance of pieces P (a link mesh with its bounding hull) and Q (one
/// too, or a primitive) from one GJK on the hulls, which contain the meshes, with its witness
/// points (in Base; Q's is a point of Q itself when Q is a primitive); false when there is no
/// hull pair or the hulls touch (no information).
bool hull_distance(const CollisionPiece& P, const Isometry3& X_P, const CollisionPiece& Q,
                   const Isometry3& X_Q, const FastSolver& solver, double& d, Vector3& p_P,
                   Vector3& p_Q) {
  if (!P.bound) return false;
  const fcl::Convexd& hp = *P.bound;
  bool separated = false;
  d = 0.0;
  if (Q.is_bvh) {
    if (!Q.bound) return false;
    separated = solver.shapeDistance(hp, X_P, *Q.bound, X_Q, &d, &p_P, &p_Q);
  } else if (!visit_primitive(*Q.geometry, [&](const auto& k) {
               separated = solver.shapeDistance(hp, X_P, k, X_Q, &d, &p_P, &p_Q);
             })) {
    return false;
  }
  return separated && d > 0.0 && std::isfinite(d);
}

/// How far from a mesh a point may be and still count as on it (m): round-off.
constexpr double kOnMesh = 1e-12;

/// Whether the oriented box (centre c, axes R, half extents e) is within kOnMesh of p.
bool box_near(const Vector3& c, const Matrix3& R, const Vector3& e, const Vector3& p) {
  const Vector3 out = ((R.transpose() * (p - c)).cwiseAbs() - e).cwiseMax(0.0);
  return out.squaredNorm() <= kOnMesh * kOnMesh;
}
bool node_near(const fcl::OBBRSSd& bv, const Vector3& p) {
  return box_near(bv.obb.To, bv.obb.axis, bv.obb.extent, p);
}
bool node_near(const fcl::kIOSd& bv, const Vector3& p) {
  return box_near(bv.obb.To, bv.obb.axis, bv.obb.extent, p);
}
bool node_near(const fcl::RSSd& bv, const Vector3& p) {
  return box_near(bv.center(), bv.axis, Vector3(0.5 * bv.l[0] + bv.r, 0.5 * bv.l[1] + bv.r, bv.r),
                  p);
}

/// The first triangle (in traversal order: deterministic) of mesh M within kOnMesh of p_M (in
/// M), by descending only the nodes whose volume is that near; −1 when there is none.
template <typename BV>
int triangle_at(const fcl::BVHModel<BV>& M, const Vector3& p_M, std::vector<int>& stack) {
  stack.clear();
  stack.push_back(0);
  while (!stack.empty()) {
    const int b = stack.back();
    stack.pop_back();
    const fcl::BVNode<BV>& node = M.getBV(b);
    if (!node_near(node.bv, p_M)) continue;
    if (node.isLeaf()) {
      const int tri = node.primitiveId();
      const fcl::Triangle& t = M.tri_indices[tri];
      Vector3 a;
      Vector3 c;
      // FCL's triangle–triangle distance, the second triangle being the point.
      const double d = fcl::detail::TriangleDistance<double>::triDistance(
          M.vertices[t[0]], M.vertices[t[1]], M.vertices[t[2]], p_M, p_M, p_M, a, c);
      if (d <= kOnMesh) return tri;
      continue;
    }
    stack.push_back(node.rightChild());
    stack.push_back(node.leftChild());
  }
  return -1;
}

/// triangle_at for piece M posed at X_BM, p in Base; −1 also for a piece that is not a mesh.
int triangle_at(const CollisionPiece& M, const Isometry3& X_BM, const Vector3& p_B,
                std::vector<int>& stack) {
  const Vector3 p_M = X_BM.inverse(Eigen::Isometry) * p_B;
  switch (M.geometry->getNodeType()) {
    case fcl::BV_OBBRSS:
      return triangle_at(static_cast<const fcl::BVHModel<fcl::OBBRSSd>&>(*M.geometry), p_M, stack);
    case fcl::BV_RSS:
      return triangle_at(static_cast<const fcl::BVHModel<fcl::RSSd>&>(*M.geometry), p_M, stack);
    case fcl::BV_kIOS:
      return triangle_at(static_cast<const fcl::BVHModel<fcl::kIOSd>&>(*M.geometry), p_M, stack);
    default:
      return -1;
  }
}

/// Per-query scratch of piece_distance.
struct FastPath {
  ShapeMeshDistance smd;
  FastSolver solver;
  std::vector<int> stack;  // triangle_at's
  bool enabled = true;
  FastPath() {
    solver.distance_tolerance = kGjkTolerance;
    solver.collision_tolerance = kGjkTolerance;
  }
};

/// The triangles a shape pair's last exact answer came from, tried first next time (consecutive
/// queries are near each other): `a` in the first mesh (P in piece_distance), `b` in the second
/// for mesh–mesh pairs; −1: none.
struct PieceHint {
  int a = -1;
  int b = -1;
  /// The witness points of the last exact answer at a positive distance, in the frames of the
  /// first and the second piece: points of the two geometries, so their distance at any q is an
  /// upper bound on the pieces' distance.
  bool has_points = false;
  Vector3 p_a = Vector3::Zero();
  Vector3 p_b = Vector3::Zero();
};

/// FCL's triangle–triangle distance (the leaf test of its mesh–mesh traversal) of triangle `ia`
/// of P and `ib` of Q, Q posed in P by X_PQ; the closest points in P. −1 for a bad index.
template <typename BV>
double triangle_pair_distance(const fcl::CollisionGeometryd& P, const fcl::CollisionGeometryd& Q,
                              const fcl::Transform3d& X_PQ, int ia, int ib, Vector3& p_P,
                              Vector3& q_P) {
  const auto& mp = static_cast<const fcl::BVHModel<BV>&>(P);
  const auto& mq = static_cast<const fcl::BVHModel<BV>&>(Q);
  if (ia < 0 || ia >= mp.num_tris || ib < 0 || ib >= mq.num_tris) return -1.0;
  const fcl::Triangle& s = mp.tri_indices[ia];
  const fcl::Triangle& t = mq.tri_indices[ib];
  return fcl::detail::TriangleDistance<double>::triDistance(
      mp.vertices[s[0]], mp.vertices[s[1]], mp.vertices[s[2]], mq.vertices[t[0]], mq.vertices[t[1]],
      mq.vertices[t[2]], X_PQ, p_P, q_P);
}

double triangle_pair_distance(const CollisionPiece& P, const CollisionPiece& Q,
                              const fcl::Transform3d& X_PQ, const PieceHint& h, Vector3& p_P,
                              Vector3& q_P) {
  if (P.geometry->getNodeType() != Q.geometry->getNodeType()) return -1.0;
  switch (P.geometry->getNodeType()) {
    case fcl::BV_OBBRSS:
      return triangle_pair_distance<fcl::OBBRSSd>(*P.geometry, *Q.geometry, X_PQ, h.a, h.b, p_P,
                                                  q_P);
    case fcl::BV_RSS:
      return triangle_pair_distance<fcl::RSSd>(*P.geometry, *Q.geometry, X_PQ, h.a, h.b, p_P, q_P);
    case fcl::BV_kIOS:
      return triangle_pair_distance<fcl::kIOSd>(*P.geometry, *Q.geometry, X_PQ, h.a, h.b, p_P, q_P);
    default:
      return -1.0;
  }
}

/// The answer for separated pieces P and Q at distance d with witness points p_P, p_Q (Base),
/// back in the caller's order (A, B) when piece_distance swapped them.
PieceResult separated_result(double d, const Vector3& p_P, const Vector3& p_Q, bool swap) {
  PieceResult r;
  const Vector3 v = p_Q - p_P;
  const Vector3 n = v.norm() > 0.0 ? Vector3(v.normalized()) : Vector3(Vector3::Zero());
  r.distance = d;
  r.p_a = swap ? p_Q : p_P;
  r.p_b = swap ? p_P : p_Q;
  r.n_ab = swap ? Vector3(-n) : n;
  return r;
}

/// Distance of two pieces. With a finite `cutoff` (m, ≥ 0) FCL starts from it as its best
/// distance so far and prunes every subtree that cannot come closer: the answer is exact when
/// below the cutoff, else `bounded` is set and the returned distance is a lower bound ≥ cutoff.
/// A cutoff of 0 asks only whether the pieces overlap: a non-overlapping pair is then bounded
/// with a bound > 0 (only node pairs at bound 0 are opened), an overlapping one measured.
/// `fast` (may be null) runs mesh–primitive pairs through ShapeMeshDistance; `hint` (in/out, may
/// be null) holds the triangles of that pair's last exact answer: tried first (mesh–primitive:
/// ShapeMeshDistance; mesh–mesh: its distance seeds FCL's traversal as the best so far, so the
/// traversal only opens node pairs that can beat it — the same minimum over the triangle pairs).
PieceResult piece_distance(const CollisionPiece& A, const Isometry3& X_BA, const CollisionPiece& B,
                           const Isometry3& X_BB, double cutoff, bool& bounded, FastPath* fast,
                           PieceHint* hint, bool need_depth = true) {
  bounded = false;
  PieceResult r;
  // FCL has BVH–shape distance but not shape–BVH: put the mesh first and swap back.
  const bool swap = B.is_bvh && !A.is_bvh;
  const CollisionPiece& P = swap ? B : A;
  const CollisionPiece& Q = swap ? A : B;
  const Isometry3& X_P = swap ? X_BB : X_BA;
  const Isometry3& X_Q = swap ? X_BA : X_BB;
  // Everything at a bound ≥ prune_at is pruned: for cutoff 0 the smallest positive double, so
  // that only overlaps (distance 0) are measured.
  const double prune_at = cutoff > 0.0 ? cutoff : std::numeric_limits<double>::denorm_min();
  // Link meshes: their hulls' distance first. Past the cutoff it prunes the pair at the cost of
  // one GJK (the UR housings 10-15 mm apart: a mesh–mesh traversal takes 50-200 us to prove as
  // much), and the bound it leaves is that distance, not just the cutoff.
  double hull_d = 0.0;
  Vector3 hull_p = Vector3::Zero();
  Vector3 hull_q = Vector3::Zero();
  if (fast != nullptr && P.is_bvh &&
      hull_distance(P, X_P, Q, X_Q, fast->solver, hull_d, hull_p, hull_q)) {
    if (hull_d >= prune_at) {
      bounded = true;
      r.distance = hull_d;
      return r;
    }
    // The hulls' distance is a lower bound on the meshes'; when the witness points are points
    // of the meshes too it is attained: the answer, to GJK's convergence. Around 90 % of the
    // UR5's near link pairs are such (convex housings), where FCL's traversal took 70-200 us.
    const int ta = triangle_at(P, X_P, hull_p, fast->stack);
    const int tb = Q.is_bvh ? triangle_at(Q, X_Q, hull_q, fast->stack) : -1;
    if (ta >= 0 && (tb >= 0 || !Q.is_bvh)) {
      if (hint != nullptr) {
        hint->a = ta;
        if (Q.is_bvh) hint->b = tb;
      }
      return separated_result(hull_d, hull_p, hull_q, swap);
    }
    // Two meshes, one witness off its mesh (a concave part of it faces the other): that mesh
    // exactly against the other's hull, a tighter lower bound, attained when the hull's witness
    // lies on its mesh. The traversal runs on one mesh with a convex K instead of FCL's on two.
    if (Q.is_bvh && (ta >= 0) != (tb >= 0) && fast->enabled) {
      const bool p_on = ta >= 0;
      const CollisionPiece& M = p_on ? Q : P;  // measured exactly
      const Isometry3& X_M = p_on ? X_Q : X_P;
      const CollisionPiece& H = p_on ? P : Q;  // stands in by its hull
      const Isometry3& X_H = p_on ? X_P : X_Q;
      ShapeMeshDistance::Result f;
      if (shape_mesh_distance(fast->smd, M, X_M, H, X_H, prune_at, -1, fast->solver, f,
                              H.bound.get())) {
        if (f.outcome == ShapeMeshDistance::Outcome::kBounded) {
          bounded = true;
          r.distance = std::max(f.distance, hull_d);
          return r;
        }
        if (f.outcome == ShapeMeshDistance::Outcome::kExact) {
          const Vector3 p_h = X_M * f.p_K;
          const Vector3 p_m = X_M * f.p_M;
          const int th = triangle_at(H, X_H, p_h, fast->stack);
          if (th >= 0) {
            const Vector3 p_p = p_on ? p_h : p_m;
            const Vector3 p_q = p_on ? p_m : p_h;
            if (hint != nullptr) {
              hint->a = p_on ? th : f.triangle;
              hint->b = p_on ? f.triangle : th;
            }
            return separated_result(f.distance, p_p, p_q, swap);
          }
        }
      }
    }
  }
  ShapeMeshDistance::Result f;
  if (fast != nullptr && fast->enabled && P.is_bvh && !Q.is_bvh &&
      shape_mesh_distance(fast->smd, P, X_P, Q, X_Q, prune_at, hint != nullptr ? hint->a : -1,
                          fast->solver, f)) {
    if (f.outcome == ShapeMeshDistance::Outcome::kBounded) {
      bounded = true;
      r.distance = f.distance;  // ≥ prune_at
      return r;
    }
    if (f.outcome == ShapeMeshDistance::Outcome::kExact) {
      if (hint != nullptr) hint->a = f.triangle;
      return separated_result(f.distance, X_P * f.p_M, X_P * f.p_K, swap);
    }
    // Touching or overlapping: FCL's traversal and collide() below measure the depth.
  }
  fcl::DistanceRequestd request(true, true, 0.0, 0.0, kGjkTolerance, kGjkSolver);
  fcl::DistanceResultd result;
  const bool use_cutoff = prune_at < kInf;
  // A mesh traversal starts from the cutoff as its best distance (FCL's distance() does not
  // reset the result) and prunes what cannot come closer; two primitives are one GJK either
  // way, and their distance above the cutoff is kept as the (tighter) bound.
  if (use_cutoff && P.is_bvh) result.min_distance = prune_at;
  // Mesh–mesh: the last answer's triangle pair, when closer, is the best so far instead.
  double seed = kInf;
  Vector3 seed_p = Vector3::Zero();
  Vector3 seed_q = Vector3::Zero();
  if (hint != nullptr && P.is_bvh && Q.is_bvh && hint->a >= 0) {
    const fcl::Transform3d X_PQ = X_P.inverse(Eigen::Isometry) * X_Q;
    const double d = triangle_pair_distance(P, Q, X_PQ, *hint, seed_p, seed_q);
    if (d > 0.0 && d < prune_at && d < result.min_distance) {
      seed = d;
      result.min_distance = d;
    }
  }
  fcl::distance(P.geometry.get(), X_P, Q.geometry.get(), X_Q, request, result);
  if (result.min_distance == std::numeric_limits<double>::max()) {
    r.ok = false;
    return r;
  }
  if (use_cutoff && result.min_distance >= prune_at) {
    bounded = true;
    r.distance = result.min_distance;  // ≥ prune_at
    return r;
  }
  Vector3 p_p = result.nearest_points[0];
  Vector3 p_q = result.nearest_points[1];
  double d = result.min_distance;
  if (seed < kInf) {
    if (d < seed) {  // FCL found a closer triangle pair (its points are in Base)
      hint->a = result.b1;
      hint->b = result.b2;
    } else {  // nothing beats the seed: it is the answer
      d = seed;
      p_p = X_P * seed_p;
      p_q = X_P * seed_q;
    }
  } else if (hint != nullptr && P.is_bvh && Q.is_bvh && d > 0.0) {
    hint->a = result.b1;
    hint->b = result.b2;
  }
  Vector3 n = Vector3::Zero();
  if (d > 0.0) {
    const Vector3 v = p_q - p_p;
    if (v.norm() > 0.0) n = v.normalized();
  } else if (!P.is_bvh && !Q.is_bvh) {
    // Two primitives: libccd's EPA gives the signed distance; the points are the deepest points
    // of each body inside the other, so P → Q's normal is p_p − p_q.
    const Vector3 v = p_p - p_q;
    if (v.norm() > 0.0) n = v.normalized();
    r.depth = -d;
  } else {
    // A mesh is involved: FCL's distance is 0 (or a placeholder) on overlap; ask collide() for
    // the contacts and take the deepest. Without `need_depth` (is_clear) only whether they
    // overlap: the first contact, no contact data; an overlap is then the smallest negative
    // distance, its depth 0 (not measured).
    fcl::CollisionRequestd creq(need_depth ? kMaxContacts : 1, need_depth, 1, false, true,
                                kGjkSolver, kGjkTolerance);
    fcl::CollisionResultd cres;
    fcl::collide(P.geometry.get(), X_P, Q.geometry.get(), X_Q, creq, cres);
    if (!cres.isCollision()) {
      d = 0.0;  // touching
    } else {
      double depth = 0.0;
      std::size_t best = 0;
      for (std::size_t i = 0; i < cres.numContacts(); ++i) {
        const double pd = cres.getContact(i).penetration_depth;
        if (i == 0 || pd > depth) {
          depth = pd;
          best = i;
        }
      }
      if (cres.numContacts() > 0) {
        const fcl::Contactd& c = cres.getContact(best);
        p_p = c.pos;
        p_q = c.pos;
        // FCL: the contact normal points from o1 to o2.
        if (c.normal.norm() > 0.0) n = c.normal.normalized();
      }
      d = need_depth ? -std::max(depth, 0.0) : -std::numeric_limits<double>::min();
      r.depth = std::max(depth, 0.0);
    }
  }
  r.distance = d;
  if (swap) {
    r.p_a = p_q;
    r.p_b = p_p;
    r.n_ab = -n;
  } else {
    r.p_a = p_p;
    r.p_b = p_q;
    r.n_ab = n;
  }
  return r;
}

}  // namespace

struct CollisionQuery::State {
  const CollisionScene::Impl* scene = nullptr;
  ChainWorkspace ws;
  std::vector<Isometry3> X_B;   // per piece: world pose
  std::vector<Vector3> aabb_c;  // per piece: world AABB centre
  std::vector<Vector3> aabb_h;  // per piece: world AABB half extents
  std::vector<unsigned> stamp;  // per body: configuration stamp of its pieces' poses
  FastPath fast;
  /// Per shape pair (ia · pieces + ib): the triangles of the last exact answer, tried first
  /// next time (consecutive queries are near each other).
  std::vector<PieceHint> hint;
  /// Per pair: the configuration of its last evaluation and a lower bound on its distance there
  /// (exact, or the bound that pruned it; −inf: none). At q, less relative_motion from there, it
  /// is a lower bound at q too: query() skips the pair when that exceeds the smallest margin.
  std::vector<JointVector> last_q;
  std::vector<double> last_bound;
  /// A lower bound on the distance of pair `pair` at the current q from its last evaluation.
  double cached_lower_bound(int pair) const {
    const auto k = static_cast<std::size_t>(pair);
    if (!(last_bound[k] > -kInf)) return -kInf;
    return last_bound[k] - relative_motion(pair, q - last_q[k]);
  }
  /// query(): pair order and bounds, reused.
  struct Order {
    double gap_margin;  // bounding-box gap − required (a lower bound on the margin)
    double gap;
    int pair;
    double key;  // sort key
  };
  std::vector<Order> order;
  unsigned current = 1;
  /// is_clear(): the pair that missed its margin last (−1: none).
  int last_miss = -1;
  JointVector q = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());

  /// evaluate()'s per-waypoint cache: at configuration q a lower bound on every pair's
  /// distance (exact, or the bound that pruned it). At a nearby q' a pair whose bound less the
  /// motion bound of its bodies from q to q' (as in the segment check) is still ≥ the activation
  /// distance cannot be closer than the activation at q' and is skipped: the answer is the same
  /// as without the cache. Entries are matched by configuration (the solver asks for the same
  /// waypoints in the same order at every iterate), the next entry after the last one used first.
  struct HookEntry {
    JointVector q;
    std::vector<double> bound;  // per pair (m)
    int row_pair = -1;          // the pair that decided evaluate_row() here last (−1: none)
  };
  std::vector<HookEntry> hook;
  std::vector<HookEntry> keyed;  // evaluate_row()'s entries by key
  /// margin_at(): a keyed entry's bounds at exactly the queried q, for query() (null: none).
  const std::vector<double>* query_bounds = nullptr;
  std::size_t hook_next = 0;
  double hook_activation = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> hook_bound;  // scratch

  /// The cache entry to start from at q; `fresh` is set when it holds no bounds yet. The
  /// expected entry (after the last one used; at the end of the list: the first, a new pass) or
  /// the last one used (the same waypoint again), the nearer; at the end of the list, when the
  /// last one used is nearer than the first, a copy of it is appended instead (the next
  /// waypoint of the first pass gets its own entry). Else the nearest within kHookRadius, else
  /// a new entry.
  HookEntry& hook_entry(const JointVector& q_new, bool& fresh, int key = -1) {
    fresh = false;
    // A key names the waypoint: its own entry, whatever the distance (the motion bound holds
    // between any two configurations). Matching by proximity instead took the previous
    // waypoint's entry for ~90 % of BM_SolvePath's calls (the waypoints are closer to each
    // other than a stale entry to its own), with a 10x larger motion bound.
    if (key >= 0 && static_cast<std::size_t>(key) < kHookEntries) {
      const auto u = static_cast<std::size_t>(key);
      if (keyed.size() <= u) keyed.resize(u + 1);
      HookEntry& e = keyed[u];
      fresh = e.bound.empty();
      if (fresh) e.q = q_new;
      return e;
    }
    auto dist = [&](std::size_t i) { return (hook[i].q - q_new).cwiseAbs().maxCoeff(); };
    if (!hook.empty()) {
      const std::size_t last = (hook_next + hook.size() - 1) % hook.size();
      const bool at_end = hook_next >= hook.size();
      const std::size_t guess = at_end ? 0 : hook_next;
      const double d_last = dist(last);
      const double d_guess = dist(guess);
      if (std::min(d_guess, d_last) <= kHookRadius) {
        if (d_guess < d_last || (!at_end && d_guess <= d_last)) {
          hook_next = guess + 1;
          return hook[guess];
        }
        if (!at_end || hook.size() >= kHookEntries) {
          hook_next = last + 1;
          return hook[last];
        }
        hook.push_back(hook[last]);  // its bounds hold at q_new less the motion from there
        hook_next = hook.size();
        return hook.back();
      }
      std::size_t best = hook.size();
      double best_d = kHookRadius;
      for (std::size_t i = 0; i < hook.size(); ++i) {
        const double d = dist(i);
        if (d <= best_d) {
          best_d = d;
          best = i;
        }
      }
      if (best < hook.size()) {
        hook_next = best + 1;
        return hook[best];
      }
    }
    fresh = true;
    if (hook.size() < kHookEntries) {
      hook.push_back({q_new, {}, -1});
      hook_next = hook.size();
      return hook.back();
    }
    const std::size_t slot = hook_next % hook.size();
    hook_next = slot + 1;
    return hook[slot];
  }

  /// evaluate()'s and evaluate_row()'s start: q set, the cache emptied when the activation
  /// changed (its bounds are only reused for one), this call's entry (`fresh`: no bounds yet),
  /// hook_bound reset.
  HookEntry& begin_hook(const JointVector& q_new, double activation, bool& fresh, int key) {
    set_q(q_new);
    if (!(activation == hook_activation)) {
      hook.clear();
      keyed.clear();
      hook_next = 0;
      hook_activation = activation;
    }
    HookEntry& e = hook_entry(q_new, fresh, key);
    hook_bound.assign(scene->pair_info.size(), -kInf);
    return e;
  }

  /// Configurations farther apart than this (rad, any joint) do not share a cache entry: the
  /// motion bound would be too large to skip anything.
  static constexpr double kHookRadius = 0.05;
  /// Cache entries (waypoints) kept; then the oldest are recycled.
  static constexpr std::size_t kHookEntries = 1 << 15;

  /// Sets the configuration (FK only; piece poses are updated lazily per body).
  void set_q(const JointVector& q_new) {
    if (q_new == q) return;
    q = q_new;
    scene->chain.forward(q, ws);
    ++current;
  }

  void update_body(int b) {
    const CollisionBody& body = scene->bodies[b];
    if (body.info.frame < 0 || stamp[b] == current) return;
    stamp[b] = current;
    const Isometry3& X_BF = ws.X_BL[body.info.frame];
    for (int i : body.pieces) {
      const CollisionPiece& p = scene->pieces[i];
      X_B[i] = X_BF * p.X_FS;
      aabb_c[i] = X_B[i] * p.aabb_center;
      aabb_h[i] = X_B[i].linear().cwiseAbs() * p.aabb_half;
    }
  }

  /// Lower bound on the distance of body pair `pair` at the current q: the smallest gap of
  /// the world bounding boxes of its shape pairs (m).
  double pair_gap(int pair) {
    const CollisionPairInfo& pi = scene->pair_info[pair];
    update_body(pi.a);
    update_body(pi.b);
    double gap = kInf;
    for (int ia : scene->bodies[pi.a].pieces) {
      for (int ib : scene->bodies[pi.b].pieces) {
        gap = std::min(gap, aabb_gap(aabb_c[ia], aabb_h[ia], aabb_c[ib], aabb_h[ib]));
      }
    }
    return gap;
  }

  /// An upper bound on the distance of body pair `pair` at the current q from the hints' witness
  /// points alone (+inf when none of its shape pairs has them): query() measures the probably
  /// closest pair first, so that its margin prunes the others from the start.
  double pair_hint_bound(int pair) {
    const CollisionPairInfo& pi = scene->pair_info[pair];
    update_body(pi.a);
    update_body(pi.b);
    double ub = kInf;
    for (int ia : scene->bodies[pi.a].pieces) {
      for (int ib : scene->bodies[pi.b].pieces) {
        const PieceHint& h = hint[static_cast<std::size_t>(ia) * scene->pieces.size() +
                                  static_cast<std::size_t>(ib)];
        if (h.has_points) ub = std::min(ub, (X_B[ia] * h.p_a - X_B[ib] * h.p_b).norm());
      }
    }
    return ub;
  }

  /// Distance of body pair `pair` at the current q, reduced over shape pairs. Shape pairs whose
  /// bounding boxes are at least `cutoff` apart are skipped; the returned distance is then a
  /// lower bound ≥ cutoff (exact whenever it is below cutoff). `evaluations` counts FCL calls.
  PieceResult pair_distance(int pair, double cutoff, int& evaluations, bool& error,
                            std::string& message, bool need_depth = true) {
    const CollisionPairInfo& pi = scene->pair_info[pair];
    update_body(pi.a);
    update_body(pi.b);
    PieceResult best;
    double bound = kInf;
    for (int ia : scene->bodies[pi.a].pieces) {
      for (int ib : scene->bodies[pi.b].pieces) {
        const double gap = aabb_gap(aabb_c[ia], aabb_h[ia], aabb_c[ib], aabb_h[ib]);
        // gap 0 (boxes overlap) is always measured: a cutoff of 0 asks for overlaps.
        if (gap > 0.0 && gap >= std::min(cutoff, best.distance)) {
          bound = std::min(bound, gap);
          continue;
        }
        ++evaluations;
        const double piece_cutoff = std::min(cutoff, best.distance);
        bool bounded = false;
        const std::size_t slot =
            static_cast<std::size_t>(ia) * scene->pieces.size() + static_cast<std::size_t>(ib);
        PieceResult r = piece_distance(scene->pieces[ia], X_B[ia], scene->pieces[ib], X_B[ib],
                                       piece_cutoff, bounded, &fast, &hint[slot], need_depth);
        if (bounded) {
          bound = std::min(bound, r.distance);
          continue;
        }
        if (!r.ok) {
          error = true;
          message = "no FCL distance algorithm for " + scene->bodies[pi.a].info.name + " vs " +
                    scene->bodies[pi.b].info.name;
          PieceResult bad;
          bad.ok = false;
          return bad;
        }
        if (r.distance > 0.0) {
          PieceHint& h = hint[slot];
          h.has_points = true;
          h.p_a = X_B[ia].inverse(Eigen::Isometry) * r.p_a;
          h.p_b = X_B[ib].inverse(Eigen::Isometry) * r.p_b;
        }
        if (r.distance < best.distance) best = r;
      }
    }
    if (best.distance > bound || !std::isfinite(best.distance)) {
      best.distance = std::min(best.distance, bound);  // only a lower bound is known
      best.n_ab.setZero();
      best.bound_only = true;
    }
    const auto k = static_cast<std::size_t>(pair);
    last_q[k] = q;
    last_bound[k] = best.distance;
    return best;
  }

  ClearanceWitness witness(int pair, const PieceResult& r) {
    const CollisionPairInfo& pi = scene->pair_info[pair];
    const CollisionBody& A = scene->bodies[pi.a];
    const CollisionBody& B = scene->bodies[pi.b];
    ClearanceWitness w;
    w.distance = r.distance;
    w.p_B_a = r.p_a;
    w.p_B_b = r.p_b;
    w.body_a = A.info.name;
    w.body_b = B.info.name;
    w.required = pi.required;
    Eigen::Matrix<double, 3, kNumJoints> J_a;
    Eigen::Matrix<double, 3, kNumJoints> J_b;
    scene->chain.point_jacobian(ws, A.info.frame, r.p_a, J_a);
    scene->chain.point_jacobian(ws, B.info.frame, r.p_b, J_b);
    w.gradient_q = ((J_b - J_a).transpose() * r.n_ab);
    return w;
  }

  /// Bound on how much the distance of pair `pair` changes along the joint-linear motion
  /// q → q + dq (m). The distance depends only on the pose of body a (on the later frame) in
  /// the frame of body b, which only the joints between the two frames move: a point of a moves
  /// in b's frame at most Σ_j |dq_j| reach_a[j] over those joints (reach: the bound on its
  /// distance from joint j's axis, in every configuration).
  double relative_motion(int pair, const JointVector& dq) const {
    const CollisionPairInfo& pi = scene->pair_info[pair];
    const CollisionBody& a = scene->bodies[pi.a];
    const int first = scene->bodies[pi.b].info.frame + 1;  // 0 for a static body b
    double m = 0.0;
    for (int j = std::max(first, 0); j <= a.info.frame; ++j) m += std::abs(dq[j]) * a.reach[j];
    return m;
  }
};

CollisionQuery::CollisionQuery(std::shared_ptr<const CollisionScene> scene)
    : scene_(std::move(scene)), state_(std::make_unique<State>()) {
  if (!scene_) throw std::invalid_argument("CollisionQuery: expected a scene, got null");
  State& s = *state_;
  s.scene = &scene_->impl();
  const std::size_t n = s.scene->pieces.size();
  s.X_B.assign(n, Isometry3::Identity());
  s.aabb_c.assign(n, Vector3::Zero());
  s.aabb_h.assign(n, Vector3::Zero());
  s.stamp.assign(s.scene->bodies.size(), 0U);
  s.hint.assign(n * n, PieceHint{});
  s.order.reserve(s.scene->pair_info.size());
  s.last_q.assign(s.scene->pair_info.size(), JointVector::Zero());
  s.last_bound.assign(s.scene->pair_info.size(), -kInf);
  // Static pieces: posed once.
  for (std::size_t i = 0; i < n; ++i) {
    const CollisionPiece& p = s.scene->pieces[i];
    if (s.scene->bodies[p.body].info.frame >= 0) continue;
    s.X_B[i] = p.X_FS;
    s.aabb_c[i] = p.X_FS * p.aabb_center;
    s.aabb_h[i] = p.X_FS.linear().cwiseAbs() * p.aabb_half;
  }
}

CollisionQuery::~CollisionQuery() = default;

bool CollisionQuery::evaluate(const JointVector& q, double activation,
                              std::vector<ClearanceWitness>& out) {
  State& s = *state_;
  const int n_pairs = static_cast<int>(s.scene->pair_info.size());
  bool fresh = false;
  State::HookEntry& entry = s.begin_hook(q, activation, fresh, -1);
  const JointVector dq = q - entry.q;
  bool all_ok = true;
  int evaluations = 0;
  for (int p = 0; p < n_pairs; ++p) {
    const auto k = static_cast<std::size_t>(p);
    const double act = std::min(activation, s.scene->pair_info[k].activation_cap);
    if (!fresh) {
      const double moved = entry.bound[k] - s.relative_motion(p, dq);
      if (moved >= act) {  // still provably not within the activation distance
        s.hook_bound[k] = moved;
        continue;
      }
    }
    bool error = false;
    std::string message;
    const PieceResult r = s.pair_distance(p, act, evaluations, error, message);
    if (error) {
      all_ok = false;
      continue;
    }
    s.hook_bound[k] = r.distance;
    if (r.distance < act) {
      out.push_back(s.witness(p, r));
      out.back().activation = act;
    }
  }
  entry.q = q;
  entry.bound.swap(s.hook_bound);
  return all_ok;
}

bool CollisionQuery::evaluate_row(const JointVector& q, double activation, double& value,
                                  JointVector& gradient, int key) {
  State& s = *state_;
  const int n_pairs = static_cast<int>(s.scene->pair_info.size());
  bool fresh = false;
  State::HookEntry& entry = s.begin_hook(q, activation, fresh, key);
  const JointVector dq = q - entry.q;
  value = activation;
  gradient.setZero();
  bool all_ok = true;
  int evaluations = 0;
  int best_pair = -1;
  double best_scale = 1.0;
  PieceResult best;
  const int first = entry.row_pair >= 0 && entry.row_pair < n_pairs ? entry.row_pair : 0;
  for (int t = 0; t < n_pairs; ++t) {
    const int p = (first + t) % n_pairs;
    const auto k = static_cast<std::size_t>(p);
    const CollisionPairInfo& pi = s.scene->pair_info[k];
    const double act = std::min(activation, pi.activation_cap);
    const double scale = clearance_row_scale(pi.required, act, activation);
    // The pair enters below `value` only closer than this (m).
    const double cut = std::min(act, pi.required + value / scale);
    if (!fresh) {
      // Only a bound that proves the pair apart (> 0) carries over: the distance is
      // 1-Lipschitz in the motion while the pair is apart, a penetration depth (a per-triangle
      // estimate) is not.
      const double moved = entry.bound[k] - s.relative_motion(p, dq);
      if (moved >= cut && moved > 0.0) {
        s.hook_bound[k] = moved;
        continue;
      }
    }
    bool error = false;
    std::string message;
    const PieceResult r = s.pair_distance(p, std::max(cut, 0.0), evaluations, error, message);
    if (error) {
      all_ok = false;
      continue;
    }
    s.hook_bound[k] = r.distance;
    if (r.distance < cut) {
      const double v = scale * (r.distance - pi.required);
      if (v < value) {
        value = v;
        best_pair = p;
        best_scale = scale;
        best = r;
      }
    }
  }
  if (best_pair >= 0) {
    gradient = best_scale * s.witness(best_pair, best).gradient_q;
    entry.row_pair = best_pair;
  }
  entry.q = q;
  entry.bound.swap(s.hook_bound);
  return all_ok;
}

ClearanceEvaluator* CollisionQuery::worker(int i) {
  if (i < 1) {
    throw std::invalid_argument("CollisionQuery::worker: expected i >= 1, got " +
                                std::to_string(i));
  }
  const auto k = static_cast<std::size_t>(i - 1);
  if (workers_.size() <= k) workers_.resize(k + 1);
  if (!workers_[k]) workers_[k] = std::make_unique<CollisionQuery>(scene_);
  return workers_[k].get();
}

double CollisionQuery::margin_at(const JointVector& q, int key) {
  State& s = *state_;
  const auto u = static_cast<std::size_t>(key);
  if (key >= 0 && u < s.keyed.size() && s.keyed[u].q == q &&
      s.keyed[u].bound.size() == s.scene->pair_info.size()) {
    s.query_bounds = &s.keyed[u].bound;
  }
  const CellClearance c = query(q);
  s.query_bounds = nullptr;
  return c.ok ? c.min_margin : -kInf;
}

double CollisionQuery::min_margin(const JointVector& q, ClearanceWitness* worst) {
  const CellClearance c = query(q);
  if (!c.ok) return -kInf;
  if (worst != nullptr) *worst = c.worst;
  return c.min_margin;
}

bool CollisionQuery::is_clear(const JointVector& q) {
  State& s = *state_;
  s.set_q(q);
  int evaluations = 0;
  const int pairs = static_cast<int>(s.scene->pair_info.size());
  // The pair that missed last is asked first: rejected candidates of one waypoint (stage 1)
  // mostly miss on the same pair. The answer does not depend on the order.
  const int first = s.last_miss >= 0 && s.last_miss < pairs ? s.last_miss : 0;
  for (int t = 0; t < pairs; ++t) {
    const int p = (first + t) % pairs;
    const double required = s.scene->pair_info[static_cast<std::size_t>(p)].required;
    bool error = false;
    std::string message;
    const PieceResult r = s.pair_distance(p, required, evaluations, error, message, false);
    if (error || !(r.distance >= required)) {
      s.last_miss = p;
      return false;
    }
  }
  return true;
}

CellClearance CollisionQuery::query(const JointVector& q) {
  State& s = *state_;
  s.set_q(q);
  CellClearance c;
  c.min_margin = kInf;
  int best_pair = -1;
  PieceResult best;
  // Closest pairs first, so that the smallest margin is known early and prunes the rest; the
  // result does not depend on the order. The order: the margin the hints prove reachable (an
  // upper bound) where known, else the lower bound on the margin. Hints are only evaluated
  // while a pair's lower bound is below the smallest upper bound so far.
  s.order.clear();
  for (int p = 0; p < static_cast<int>(s.scene->pair_info.size()); ++p) {
    // The box gap, the last evaluation less the motion since, margin_at's bound at this very
    // q: all lower bounds.
    double gap = std::max(s.pair_gap(p), s.cached_lower_bound(p));
    if (s.query_bounds != nullptr) {
      gap = std::max(gap, (*s.query_bounds)[static_cast<std::size_t>(p)]);
    }
    s.order.push_back({gap - s.scene->pair_info[p].required, gap, p, 0.0});
  }
  std::sort(s.order.begin(), s.order.end(), [](const State::Order& x, const State::Order& y) {
    return x.gap_margin < y.gap_margin || (x.gap_margin == y.gap_margin && x.pair < y.pair);
  });
  double upper = kInf;
  for (State::Order& o : s.order) {
    o.key = o.gap_margin;
    if (!(o.gap_margin < upper)) continue;
    const double ub = s.pair_hint_bound(o.pair) - s.scene->pair_info[o.pair].required;
    if (ub < kInf) o.key = ub;
    upper = std::min(upper, ub);
  }
  std::stable_sort(s.order.begin(), s.order.end(),
                   [](const State::Order& x, const State::Order& y) { return x.key < y.key; });
  for (const State::Order& o : s.order) {
    const double gap_margin = o.gap_margin;
    const double gap = o.gap;
    const int p = o.pair;
    // Provably farther than the smallest margin so far and not touching: skip.
    if (gap_margin > c.min_margin && gap > 0.0) continue;
    const double required = s.scene->pair_info[p].required;
    // Overlaps must always be measured (collision flag, depth): never cut below 0.
    const double cutoff = std::max(c.min_margin + required, 0.0);
    bool error = false;
    const PieceResult r = s.pair_distance(p, cutoff, c.fcl_queries, error, c.message);
    if (error) {
      c.ok = false;
      return c;
    }
    if (r.distance <= 0.0) {
      c.collision = true;
      c.penetration_depth = std::max(c.penetration_depth, r.depth);
    }
    const double m = r.distance - required;
    if (!r.bound_only && (m < c.min_margin || (m == c.min_margin && p < best_pair))) {
      c.min_margin = m;
      best_pair = p;
      best = r;
    }
  }
  if (best_pair >= 0) c.worst = s.witness(best_pair, best);
  return c;
}

PairDistance CollisionQuery::pair_distance(const JointVector& q, int pair, double cutoff) {
  State& s = *state_;
  if (pair < 0 || pair >= static_cast<int>(s.scene->pair_info.size())) {
    throw std::out_of_range("pair_distance: expected a pair index in [0, " +
                            std::to_string(s.scene->pair_info.size()) + "), got " +
                            std::to_string(pair));
  }
  if (!(cutoff >= 0.0)) {
    throw std::invalid_argument("pair_distance: expected a cutoff >= 0 m, got " +
                                std::to_string(cutoff));
  }
  s.set_q(q);
  PairDistance out;
  int evaluations = 0;
  bool error = false;
  const PieceResult r = s.pair_distance(pair, cutoff, evaluations, error, out.message);
  if (error) {
    out.ok = false;
    return out;
  }
  out.exact = !r.bound_only;
  if (out.exact) {
    out.witness = s.witness(pair, r);
  } else {
    const CollisionPairInfo& pi = s.scene->pair_info[pair];
    out.witness.distance = r.distance;
    out.witness.body_a = s.scene->bodies[pi.a].info.name;
    out.witness.body_b = s.scene->bodies[pi.b].info.name;
    out.witness.required = pi.required;
  }
  return out;
}

SegmentClearance CollisionQuery::check_segment(const JointVector& q0, const JointVector& q1,
                                               const SegmentCheckOptions& options) {
  if (!(options.tolerance > 0.0) || options.max_depth < 0 || options.max_depth > 60) {
    throw std::invalid_argument(
        "check_segment: expected tolerance > 0 and max_depth in [0, 60], got " +
        std::to_string(options.tolerance) + " and " + std::to_string(options.max_depth));
  }
  State& s = *state_;
  SegmentClearance out;
  out.min_margin = kInf;
  const JointVector dq = q1 - q0;
  const double tol = options.tolerance;
  struct Interval {
    double s0, m0, s1, m1;
    int depth;
  };
  std::vector<Interval> stack;
  std::vector<ClearanceWitness> found;
  const int n_pairs = static_cast<int>(s.scene->pair_info.size());
  for (int p = 0; p < n_pairs; ++p) {
    const CollisionPairInfo& pi = s.scene->pair_info[p];
    const double M = s.relative_motion(p, dq);
    bool error = false;
    // Margin (distance − required) at s; a lower bound when ≥ the cutoff.
    bool violated = false;
    auto margin_at = [&](double t, double cutoff_margin) {
      s.set_q(q0 + t * dq);
      const PieceResult r =
          s.pair_distance(p, cutoff_margin + pi.required, out.evaluations, error, out.message);
      const double m = r.distance - pi.required;
      if (!error && m < out.min_margin) {
        out.min_margin = m;
        out.s = t;
        out.worst = s.witness(p, r);
      }
      if (!error && m < 0.0) violated = true;
      return m;
    };
    const double m0 = margin_at(0.0, M + tol);
    const double m1 = error || violated ? 0.0 : margin_at(1.0, M + tol);
    if (error) {
      out.status = SegmentStatus::kError;
      return out;
    }
    if (violated) {
      out.status = SegmentStatus::kViolation;
      continue;
    }
    stack.clear();
    stack.push_back({0.0, m0, 1.0, m1, 0});
    while (!stack.empty() && !violated) {
      const Interval iv = stack.back();
      stack.pop_back();
      const double reach = M * (iv.s1 - iv.s0);
      // min over the interval ≥ (m0 + m1 − reach) / 2 ≥ −tol.
      if (iv.m0 + iv.m1 + 2.0 * tol >= reach) continue;
      if (iv.depth >= options.max_depth) {
        if (out.status == SegmentStatus::kClear) {
          out.status = SegmentStatus::kUncertain;
          out.message = s.scene->bodies[pi.a].info.name + " vs " + s.scene->bodies[pi.b].info.name +
                        ": not certified at s = " + std::to_string(iv.s0) + ".." +
                        std::to_string(iv.s1);
        }
        continue;
      }
      const double mid = 0.5 * (iv.s0 + iv.s1);
      const double mm = margin_at(mid, 0.5 * reach + tol);
      if (error) {
        out.status = SegmentStatus::kError;
        return out;
      }
      // Depth-first towards s = 0 first (pushed last), so the earliest problem is found first.
      stack.push_back({mid, mm, iv.s1, iv.m1, iv.depth + 1});
      stack.push_back({iv.s0, iv.m0, mid, mm, iv.depth + 1});
    }
    if (violated) out.status = SegmentStatus::kViolation;
  }
  if (out.status == SegmentStatus::kViolation) out.message.clear();
  return out;
}

}  // namespace urcam::solvers
