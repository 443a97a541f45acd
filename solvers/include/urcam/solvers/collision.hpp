#pragma once
/// @file
/// The collision model of a robot cell (issue 7): robot links, a tool on the flange, the part, a
/// table and obstacles, checked with FCL 0.7. See docs/collision.md for the cell model, the
/// defaults, the allowed pairs and the guarantees.
///
/// `CollisionScene` is immutable (built once, shared read-only between threads); each thread
/// queries it through its own `CollisionQuery`, which implements the solver's
/// `urcam::ClearanceEvaluator` hook. No FCL type appears in this header.
///
/// Frames: B = robot Base (as `RobotModel`), T = flange (chain tip, tool0), C = TCP, P = part.
/// Units: metres, radians.

#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "urcam/core/clearance.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/core/types.hpp"

namespace urcam::solvers {

/// A scene that cannot be built (a missing or unreadable link mesh, an unknown body name in an
/// allowed pair, a bad shape). `what()` names the file or the item and the reason.
class CollisionSceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One convex primitive or triangle mesh rigidly attached to a frame F (the flange for the tool,
/// Base for obstacles).
struct ShapeSpec {
  enum class Kind {
    kSphere,    ///< `radius`, centred at the shape origin
    kBox,       ///< edge lengths `size`, centred at the shape origin
    kCylinder,  ///< `radius`, `length` along the shape's z, centred (as URDF and FCL)
    kCone,      ///< truncated cone: `radius` at z = −length/2, `radius_top` at z = +length/2
    kCapsule,   ///< `radius` around the segment z ∈ [−length/2, length/2] (total length + 2r)
    kMesh,      ///< `mesh` (vertices in the shape frame, m)
  };
  Kind kind = Kind::kSphere;
  double radius = 0.0;                       ///< m, see Kind
  double radius_top = 0.0;                   ///< m, kCone only
  double length = 0.0;                       ///< m, see Kind
  Vector3 size = Vector3::Zero();            ///< m, kBox
  std::shared_ptr<const TriangleMesh> mesh;  ///< kMesh
  Isometry3 X_FS = Isometry3::Identity();    ///< pose of the shape in F
  /// What the user wrote (e.g. "--tool cylinder:10mm,120mm"), for messages.
  std::string source;
};

/// The tool on the flange: its geometry, its TCP and the part of it that may touch the part.
struct ToolSpec {
  /// Shapes in the flange frame T. Empty: no tool body.
  std::vector<ShapeSpec> shapes;
  /// Pose of the TCP C in the flange frame T; independent of the geometry.
  Isometry3 X_TC = Isometry3::Identity();
  /// Length (m, ≥ 0) near the TCP that may touch the part: every tool shape, or the piece of a
  /// cylinder / box / cone cut at the flange-z plane z_C − tip_allowance, that lies in
  /// z ≥ z_C − tip_allowance (z_C = TCP z in T) forms the body "tool_tip", which is not checked
  /// against the part (it is against everything else). Spheres, capsules and meshes that cross
  /// the plane stay whole in "tool" (conservative). Default 0: the whole tool keeps the margin.
  double tip_allowance = 0.0;
};

/// A fixed obstacle of the cell.
struct ObstacleSpec {
  std::string name;  ///< body name, e.g. "obstacle_1"; unique in the scene
  ShapeSpec shape;   ///< X_FS = pose in Base
};

/// Bounding-volume type of the FCL meshes (links, tool and obstacle meshes, the part).
enum class BvhKind {
  kObbRss,  ///< OBB + RSS (default: fastest in bench_collision, see docs/collision.md)
  kRss,     ///< rectangle swept spheres
  kKios,    ///< kIOS
};

/// How robot links with mesh collision geometry (the UR5/UR5e meshes) are modelled.
enum class LinkGeometry {
  /// The convex hull of each link mesh (qhull, an FCL convex polytope: GJK/EPA, microseconds per
  /// pair). The hull contains the mesh, so its distances are never larger than the mesh's
  /// (conservative); they are smaller where the closest point falls into a concavity of the
  /// housing (up to ~40 mm for the UR5's upper arm and forearm), which can reject clear
  /// configurations: the fillet-weld example plans with meshes but not with hulls at 100+
  /// waypoints. ~20x faster (see docs/collision.md "Numbers").
  kHull,
  /// The triangle mesh itself (a BVH): exact distances, FCL's mesh–mesh traversal. Default.
  kMesh,
};

/// How far before its required margin a pair enters the joint-path NLP's clearance row (m): the
/// solver's activation distance is the cell's margin plus this wherever urcam builds a
/// collision-aware solve (`urcam solve`, `urcam plan`, `urcam bench`). The row is continuous
/// at the activation either way; the lead only decides how early a pair's gradient shows. 10
/// mm against the earlier 20 mm (docs/collision.md "Threads"): the same plans, fewer exact
/// tool–part answers.
inline constexpr double kClearanceLead = 0.01;

/// Everything in a cell besides the robot.
struct CollisionSceneSpec {
  ToolSpec tool;
  /// The part (vertices in P, m); null: no part.
  std::shared_ptr<const TriangleMesh> part;
  /// Pose of the part frame P in Base.
  Isometry3 X_BP = Isometry3::Identity();
  /// Table: the half space z ≤ table_z of Base, modelled as a 20 m × 20 m × 1 m box centred
  /// under the Base origin with its top face at table_z. Empty (default): no table.
  std::optional<double> table_z;
  std::vector<ObstacleSpec> obstacles;
  /// Extra pairs never checked, by body name (order irrelevant), e.g. {"tool", "table"}. The
  /// defaults always apply: bodies on the same rigid frame, adjacent links (frames i and i+1,
  /// Base and the first link), the tool with the last link, "tool_tip" with "part", and all
  /// static pairs (part, table, obstacles, links on Base). Unknown names are an error.
  std::vector<std::pair<std::string, std::string>> allowed_pairs;
  /// Clearance every checked pair must keep (m, ≥ 0). Default 0: only contact is a violation.
  double margin = 0.0;
  /// Clearance link–link pairs must keep (m, ≥ 0). Default 0: the UR arms' own housings pass
  /// within ~11 mm of each other in ordinary poses (upper arm and base), so the global margin
  /// would flag them everywhere; the tool against the links keeps `margin`.
  double self_margin = 0.0;
  /// Activation band of link–link pairs in the solver hook (m, > 0): `evaluate` reports such a
  /// pair only when it is closer than self_margin + self_activation (or the caller's
  /// activation, if that is smaller), and gives that distance in ClearanceWitness::activation.
  /// Default 5 mm. The UR housings sit 10–15 mm apart in ordinary poses; inside the solver's
  /// usual activation (margin + 20 mm) every such pair would be measured exactly, mesh against
  /// mesh, at every NLP point: 21.7 s instead of 5.6 s for the 2 400-waypoint benchmark solve
  /// (docs/collision.md). `query`, `min_margin` and the segment check are not affected.
  double self_activation = 0.005;
  /// Check non-adjacent robot links (and the tool) against each other. Default true.
  bool self_collision = true;
  BvhKind bvh = BvhKind::kObbRss;
  /// Robot link meshes: the meshes (default, exact) or their convex hulls (fast,
  /// conservative). Primitive link shapes and the tool, part and obstacle meshes are never
  /// replaced.
  LinkGeometry link_geometry = LinkGeometry::kMesh;
};

/// One body of the scene as seen from outside.
struct BodyInfo {
  std::string name;  ///< link name, "tool", "tool_tip", "part", "table" or the obstacle name
  /// Chain frame it moves with: −1 static (Base), 0..5 link frames L1..L6 (the tool: 5).
  int frame = -1;
  int shapes = 0;  ///< FCL objects it consists of
  /// Triangles of its meshes (of its hulls' triangulated boundaries for hull links).
  std::size_t triangles = 0;
  /// Bounding radius about its frame origin (m): no point of the body is farther.
  double radius = 0.0;
};

/// The immutable collision model. Build with `CollisionScene::build`; query with
/// `CollisionQuery` (one per thread). Holds FCL geometry behind an opaque pointer.
class CollisionScene {
 public:
  /// Builds the scene: the robot's collision geometry (`RobotModel::collision`, meshes read as
  /// metres STL with the URDF scale), the tool, part, table and obstacles, and the checked pairs.
  /// Throws CollisionSceneError naming the file for a missing / unreadable link mesh, naming the
  /// pair for unknown body names in `allowed_pairs`, naming the shape's `source` for bad
  /// dimensions (not finite or ≤ 0) or empty meshes, and for a negative margin or tip allowance.
  [[nodiscard]] static std::shared_ptr<const CollisionScene> build(const RobotModel& robot,
                                                                   const CollisionSceneSpec& spec);

  ~CollisionScene();
  CollisionScene(const CollisionScene&) = delete;
  CollisionScene& operator=(const CollisionScene&) = delete;

  /// The bodies, in a fixed order (links in URDF order, tool, tool_tip, part, table, obstacles).
  [[nodiscard]] const std::vector<BodyInfo>& bodies() const;
  /// The checked pairs as (index a, index b) into `bodies()`; a is the moving body (the one on
  /// the later chain frame), b the other. Fixed order.
  [[nodiscard]] const std::vector<std::pair<int, int>>& pairs() const;
  /// The global margin (m).
  [[nodiscard]] double margin() const;
  /// The robot's kinematic chain (a copy; the scene does not refer to the RobotModel).
  [[nodiscard]] const KinematicChain& chain() const;
  /// The convex hulls that stand in for body `body`'s link meshes (LinkGeometry::kHull), one per
  /// mesh, in the body's frame (`BodyInfo::frame`); empty for other bodies. Their vertices are
  /// vertices of the meshes. Throws std::out_of_range for a bad index.
  [[nodiscard]] std::vector<TriangleMesh> hulls(int body) const;

  struct Impl;
  /// Internal representation, for CollisionQuery.
  [[nodiscard]] const Impl& impl() const { return *impl_; }

 private:
  explicit CollisionScene(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The whole-cell result at one configuration.
struct CellClearance {
  /// False when a pair could not be evaluated (FCL has no algorithm for it); `message` says
  /// which. Never read as "no collision".
  bool ok = true;
  std::string message;
  /// Some pair's bodies touch or overlap (distance ≤ 0).
  bool collision = false;
  /// Smallest (distance − required) over all pairs (m); +infinity when there are no pairs.
  double min_margin = 0.0;
  /// The pair attaining min_margin, with witness points and gradient.
  ClearanceWitness worst;
  /// Largest penetration depth over the overlapping pairs (m, ≥ 0): exact (EPA) for two
  /// primitives, FCL's largest per-contact depth when a mesh is involved.
  double penetration_depth = 0.0;
  /// Pairs evaluated with FCL (after the bounding-box pre-filter).
  int fcl_queries = 0;
};

/// Options of the segment (motion) check.
struct SegmentCheckOptions {
  /// Certification slack (m, > 0): a segment is certified when every pair provably keeps
  /// (required − tolerance) everywhere on it. Default 1e-4 m.
  double tolerance = 1e-4;
  /// Bisection depth limit: segments are split at most this many times (2^depth pieces) per
  /// pair before the check gives up and reports kUncertain. Default 30.
  int max_depth = 30;
};

/// Outcome of a segment check.
enum class SegmentStatus {
  kClear,      ///< every pair keeps ≥ required − tolerance along the whole segment (proven)
  kViolation,  ///< a configuration on the segment violates a pair's margin (found by sampling)
  kUncertain,  ///< neither proven nor refuted within max_depth (treat as a violation)
  kError,      ///< a pair could not be evaluated
};

/// The joint-linear motion q(s) = q0 + s (q1 − q0), s ∈ [0, 1], checked by conservative
/// advancement (see docs/collision.md).
struct SegmentClearance {
  SegmentStatus status = SegmentStatus::kClear;
  std::string message;
  /// Where the worst sampled configuration was (s in [0, 1]) and its witness (the violating one
  /// for kViolation).
  double s = 0.0;
  double min_margin = 0.0;
  ClearanceWitness worst;
  int evaluations = 0;  ///< pair distance evaluations spent
};

/// One pair's distance under a cutoff (see CollisionQuery::pair_distance).
struct PairDistance {
  /// False when the pair could not be evaluated (FCL has no algorithm for it); see `message`.
  bool ok = true;
  std::string message;
  /// True: `witness` is exact (distance below the cutoff, or overlapping), with witness points
  /// and gradient. False: the pair was pruned: `witness.distance` is a lower bound ≥ the cutoff
  /// (the true distance is at least that), the points and gradient are zero.
  bool exact = false;
  ClearanceWitness witness;
};

/// Per-thread query state over one scene. Not thread-safe; cheap to create (copies FCL object
/// handles, not geometry). `evaluate`/`min_margin` implement urcam::ClearanceEvaluator.
class CollisionQuery final : public ClearanceEvaluator {
 public:
  explicit CollisionQuery(std::shared_ptr<const CollisionScene> scene);
  ~CollisionQuery() override;
  CollisionQuery(const CollisionQuery&) = delete;
  CollisionQuery& operator=(const CollisionQuery&) = delete;

  /// Appends one witness per checked pair whose distance is below its activation (m):
  /// `activation`, or for link–link pairs min(activation, self_margin + self_activation), given
  /// in the witness's `activation`. Body pairs are reduced to their closest shape pair, with
  /// gradient_q = n·(J_b(p_b) − J_a(p_a)) from the witness points (n: unit normal from a to b).
  /// Returns false (and appends nothing for that pair) when a pair cannot be evaluated.
  /// Deterministic order (scene pair order). Keeps lower bounds on the pair distances at the
  /// configurations it was asked about and skips the pairs they still prove farther than their
  /// activation after the motion since (the answer is the one without them; see
  /// docs/collision.md "Solver-hook cache").
  bool evaluate(const JointVector& q, double activation,
                std::vector<ClearanceWitness>& out) override;

  /// The solver's clearance row (see ClearanceEvaluator::evaluate_row) without measuring what
  /// cannot attain it: the pair that decided this waypoint's row last time first, then each
  /// pair only until a bound proves it cannot come below the least value so far (its cutoff is
  /// required + value / scale, not the activation). Shares evaluate()'s per-waypoint bounds.
  /// Of tied pairs the first measured is kept. One witness Jacobian per call.
  bool evaluate_row(const JointVector& q, double activation, double& value, JointVector& gradient,
                    int key) override;

  /// A CollisionQuery over the same scene for worker thread i ≥ 1 (created on first use, kept
  /// with its caches). Throws std::invalid_argument for i < 1.
  ClearanceEvaluator* worker(int i) override;

  /// Smallest (distance − required) at q (m); `worst` receives the pair. Returns −infinity when
  /// a pair cannot be evaluated (so a caller can never read it as clear).
  double min_margin(const JointVector& q, ClearanceWitness* worst) override;

  /// min_margin(q, nullptr) that, when evaluate_row's entry under `key` was recorded at exactly
  /// q, takes its per-pair bounds as lower bounds too (the solver's final margins after its
  /// last pass): the same value, fewer pairs measured.
  double margin_at(const JointVector& q, int key) override;

  /// Whether every pair keeps its required margin at q: each pair only until a bound proves it
  /// farther than its margin (cutoff = required: bounding boxes, hull bounds, the traversals),
  /// stopping at the first that does not. The same verdict as min_margin(q) >= 0 (false when
  /// a pair cannot be evaluated), for a fraction of its cost with link meshes.
  bool is_clear(const JointVector& q) override;

  /// Everything about configuration q: min margin, worst pair, collision, penetration depth.
  /// Keeps per-pair bounds and the witnesses of the last answers, to measure the likely closest
  /// pair first and skip the pairs proven farther (the answer is the one of a fresh query).
  [[nodiscard]] CellClearance query(const JointVector& q);

  /// Distance of checked pair `pair` (index into `scene().pairs()`) at q. Below `cutoff` (m,
  /// ≥ 0; default +infinity) the distance is exact; otherwise the pair is pruned as soon as a
  /// bound proves it is at least `cutoff` away (bounding boxes, then the mesh traversal), and
  /// that bound is returned with `exact = false`. This is the culling `evaluate` applies with
  /// cutoff = activation. A cutoff of 0 asks only whether the pair overlaps: a clear pair comes
  /// back pruned with a bound > 0, an overlapping one exact (with depth where FCL gives it).
  /// Throws std::out_of_range for a bad pair index.
  [[nodiscard]] PairDistance pair_distance(const JointVector& q, int pair,
                                           double cutoff = std::numeric_limits<double>::infinity());

  /// Checks the joint-linear segment q0 → q1 (both ends included).
  [[nodiscard]] SegmentClearance check_segment(const JointVector& q0, const JointVector& q1,
                                               const SegmentCheckOptions& options = {});

  [[nodiscard]] const CollisionScene& scene() const { return *scene_; }

  struct State;

 private:
  std::shared_ptr<const CollisionScene> scene_;
  std::unique_ptr<State> state_;
  std::vector<std::unique_ptr<CollisionQuery>> workers_;  // worker(i) at i − 1
};

}  // namespace urcam::solvers
