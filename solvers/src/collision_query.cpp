// Per-thread clearance queries over a CollisionScene: distances, witnesses, gradients, and the
// conservative-advancement segment check.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "collision_internal.hpp"

namespace urcam::solvers {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// GJK/EPA tolerance handed to FCL (m). FCL's default 1e-6 leaves errors of that order in
/// primitive distances; 1e-10 makes them round-off sized at a few more iterations.
constexpr double kGjkTolerance = 1e-10;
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
};

/// Lower bound on the distance between two world AABBs (centre, half extents).
double aabb_gap(const Vector3& ca, const Vector3& ha, const Vector3& cb, const Vector3& hb) {
  const Vector3 gap = ((ca - cb).cwiseAbs() - ha - hb).cwiseMax(0.0);
  return gap.norm();
}

/// Distance of two pieces. With a finite `cutoff` (m, > 0) FCL starts from it as its best
/// distance so far and prunes every subtree that cannot come closer: the answer is exact when
/// below the cutoff, else `bounded` is set and the distance is only known to be ≥ cutoff.
PieceResult piece_distance(const CollisionPiece& A, const Isometry3& X_BA, const CollisionPiece& B,
                           const Isometry3& X_BB, double cutoff, bool& bounded) {
  bounded = false;
  PieceResult r;
  // FCL has BVH–shape distance but not shape–BVH: put the mesh first and swap back.
  const bool swap = B.is_bvh && !A.is_bvh;
  const CollisionPiece& P = swap ? B : A;
  const CollisionPiece& Q = swap ? A : B;
  const Isometry3& X_P = swap ? X_BB : X_BA;
  const Isometry3& X_Q = swap ? X_BA : X_BB;
  fcl::DistanceRequestd request(true, true, 0.0, 0.0, kGjkTolerance, kGjkSolver);
  fcl::DistanceResultd result;
  const bool use_cutoff = cutoff > 0.0 && cutoff < kInf;
  if (use_cutoff) result.min_distance = cutoff;  // FCL's distance() does not reset the result
  fcl::distance(P.geometry.get(), X_P, Q.geometry.get(), X_Q, request, result);
  if (result.min_distance == std::numeric_limits<double>::max()) {
    r.ok = false;
    return r;
  }
  if (use_cutoff && result.min_distance >= cutoff) {
    bounded = true;
    r.distance = cutoff;
    return r;
  }
  Vector3 p_p = result.nearest_points[0];
  Vector3 p_q = result.nearest_points[1];
  double d = result.min_distance;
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
    // the contacts and take the deepest.
    fcl::CollisionRequestd creq(kMaxContacts, true, 1, false, true, kGjkSolver, kGjkTolerance);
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
      d = -std::max(depth, 0.0);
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
  unsigned current = 1;
  JointVector q = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());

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

  /// Distance of body pair `pair` at the current q, reduced over shape pairs. Shape pairs whose
  /// bounding boxes are at least `cutoff` apart are skipped; the returned distance is then a
  /// lower bound ≥ cutoff (exact whenever it is below cutoff). `evaluations` counts FCL calls.
  PieceResult pair_distance(int pair, double cutoff, int& evaluations, bool& error,
                            std::string& message) {
    const CollisionPairInfo& pi = scene->pair_info[pair];
    update_body(pi.a);
    update_body(pi.b);
    PieceResult best;
    double bound = kInf;
    for (int ia : scene->bodies[pi.a].pieces) {
      for (int ib : scene->bodies[pi.b].pieces) {
        const double gap = aabb_gap(aabb_c[ia], aabb_h[ia], aabb_c[ib], aabb_h[ib]);
        if (gap >= std::min(cutoff, best.distance)) {
          bound = std::min(bound, gap);
          continue;
        }
        ++evaluations;
        const double piece_cutoff = std::min(cutoff, best.distance);
        bool bounded = false;
        PieceResult r = piece_distance(scene->pieces[ia], X_B[ia], scene->pieces[ib], X_B[ib],
                                       piece_cutoff, bounded);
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
        if (r.distance < best.distance) best = r;
      }
    }
    if (best.distance > bound) {
      best.distance = bound;  // only a lower bound is known
      best.n_ab.setZero();
    }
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

  /// Bound on how far any point of a body moves along q0 → q1 (m).
  double motion(int body, const JointVector& dq) const {
    const CollisionBody& b = scene->bodies[body];
    double m = 0.0;
    for (int j = 0; j < kNumJoints; ++j) m += std::abs(dq[j]) * b.reach[j];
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
  s.set_q(q);
  bool all_ok = true;
  int evaluations = 0;
  for (int p = 0; p < static_cast<int>(s.scene->pair_info.size()); ++p) {
    bool error = false;
    std::string message;
    const PieceResult r = s.pair_distance(p, activation, evaluations, error, message);
    if (error) {
      all_ok = false;
      continue;
    }
    if (r.distance < activation) out.push_back(s.witness(p, r));
  }
  return all_ok;
}

double CollisionQuery::min_margin(const JointVector& q, ClearanceWitness* worst) {
  const CellClearance c = query(q);
  if (!c.ok) return -kInf;
  if (worst != nullptr) *worst = c.worst;
  return c.min_margin;
}

CellClearance CollisionQuery::query(const JointVector& q) {
  State& s = *state_;
  s.set_q(q);
  CellClearance c;
  c.min_margin = kInf;
  int best_pair = -1;
  PieceResult best;
  for (int p = 0; p < static_cast<int>(s.scene->pair_info.size()); ++p) {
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
    if (r.distance - required < c.min_margin) {
      c.min_margin = r.distance - required;
      best_pair = p;
      best = r;
    }
  }
  if (best_pair >= 0) c.worst = s.witness(best_pair, best);
  return c;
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
    const double M = s.motion(pi.a, dq) + s.motion(pi.b, dq);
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
