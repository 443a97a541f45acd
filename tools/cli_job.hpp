#pragma once
/// @file
/// Library inputs built from a validated job file, shared by `urcam plan` and `urcam bench`.

#include <memory>

#include "urcam/core/job_file.hpp"
#include "urcam/core/robot_model.hpp"
#include "urcam/solvers/collision.hpp"

namespace urcam::cli {

/// The collision cell of a job: the robot's links, the tool (tool.geometry in the flange frame,
/// a mesh relative to the job file; TCP tool.tcp; tool.tip_allowance), the part (part.mesh at
/// part.pose) and planner.collision_margin. Null when tool.geometry is empty (no checks).
/// Throws UsageError naming the job file's place of the offending key.
[[nodiscard]] std::shared_ptr<const solvers::CollisionScene> job_scene(const JobConfig& job,
                                                                       const RobotModel& robot);

}  // namespace urcam::cli
