#include "cli_job.hpp"

#include <filesystem>
#include <string>
#include <utility>

#include "cli_collision.hpp"
#include "cli_parse.hpp"
#include "urcam/core/mesh.hpp"
#include "urcam/core/pose.hpp"

namespace urcam::cli {

namespace fs = std::filesystem;

std::shared_ptr<const solvers::CollisionScene> job_scene(const JobConfig& job,
                                                         const RobotModel& robot) {
  if (job.tool.geometry.empty()) return nullptr;
  solvers::CollisionSceneSpec spec;
  std::string geometry = job.tool.geometry;
  // A tool mesh is relative to the job file, like every path in it.
  if (geometry.starts_with("mesh:") && !fs::path(geometry.substr(5)).is_absolute()) {
    geometry = "mesh:" + (job.file.parent_path() / geometry.substr(5)).string();
  }
  try {
    spec.tool.shapes.push_back(parse_tool_spec(geometry, "mm"));
  } catch (const UsageError& e) {
    std::string why = e.what();
    if (why.starts_with("--tool: ")) why.erase(0, 8);
    throw UsageError(job.where("tool.geometry") + "tool.geometry: " + why);
  }
  spec.tool.X_TC = pose_from_vector(job.tool.tcp);
  spec.tool.tip_allowance = job.tool.tip_allowance;
  spec.margin = job.planner.collision_margin;
  if (!job.part.mesh.empty()) {
    const MeshLoadOptions lo = mesh_load_options(job.part);
    MeshLoadResult mesh = load_stl(job.part.mesh, lo);
    if (!mesh.ok()) throw UsageError(job.where("part.mesh") + "part.mesh: " + mesh.message);
    spec.part = std::make_shared<const TriangleMesh>(std::move(mesh.mesh));
    spec.X_BP = pose_from_vector(job.part.pose);
  }
  try {
    return solvers::CollisionScene::build(robot, spec);
  } catch (const solvers::CollisionSceneError& e) {
    throw UsageError(job.where("tool.geometry") + e.what());
  }
}

}  // namespace urcam::cli
