#pragma once
/// @file
/// The cell-model flags shared by `urcam collide` and `urcam solve`: tool geometry, tip
/// allowance, part, table, obstacles, allowed pairs and margin, and building the
/// urcam::solvers::CollisionScene from them. See docs/collision.md.

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "urcam/core/robot_model.hpp"
#include "urcam/solvers/collision.hpp"

namespace urcam::cli {

/// Values of the collision flags as typed by the user.
struct CollisionFlags {
  std::vector<std::string> tools;       ///< --tool SPEC (repeatable), flange coordinates
  std::string tool_units = "m";         ///< --tool-units for mesh:FILE tools
  std::string tip_allowance = "0";      ///< --tip-allowance LENGTH
  std::string part;                     ///< --part FILE.stl
  std::string part_units = "mm";        ///< --part-units
  std::string part_pose;                ///< --part-pose x,y,z,rx,ry,rz (empty: identity)
  std::vector<std::string> obstacles;   ///< --obstacle SPEC (repeatable), Base coordinates
  std::string obstacle_units = "mm";    ///< --obstacle-units for mesh:FILE obstacles
  std::string table;                    ///< --table Z (empty: no table)
  std::vector<std::string> allow;       ///< --allow A:B (repeatable)
  std::string margin = "0";             ///< --margin LENGTH
  std::string self_margin = "0";        ///< --self-margin LENGTH (link–link pairs)
  std::string self_activation = "5mm";  ///< --self-activation LENGTH (link–link pairs, solver)
  bool no_self_collision = false;       ///< --no-self-collision
  std::string bvh = "obbrss";           ///< --bvh obbrss|rss|kios
  std::string link_geometry = "mesh";   ///< --link-geometry mesh|hull
};

/// Adds the collision flags to `command`.
void add_collision_options(CLI::App* command, CollisionFlags& flags);

/// True when any flag asks for a cell model (a tool, part, obstacle or table).
[[nodiscard]] bool collision_requested(const CollisionFlags& flags);

/// Parses one `--tool` spec into a shape in flange coordinates: `cylinder:R,L` (z from 0 to L),
/// `cone:R1,R2,L` (radius R1 at z = 0, R2 at z = L), `capsule:R,L` (overall z from 0 to L,
/// L ≥ 2R), `box:SX,SY,SZ` (centred on the z axis, z from 0 to SZ), `sphere:R[,Z]` (centre on
/// the axis at z = Z, default R), `mesh:FILE` (units `mesh_units`). Lengths accept units.
/// Throws UsageError naming `--tool` and the spec.
[[nodiscard]] solvers::ShapeSpec parse_tool_spec(const std::string& text,
                                                 const std::string& mesh_units);

/// Parses one `--obstacle` spec in Base coordinates: `box:CX,CY,CZ,SX,SY,SZ[,RX,RY,RZ]` (centre,
/// edge lengths, rotation vector) or `mesh:FILE` (units `mesh_units`). Throws UsageError naming
/// `--obstacle` and the spec.
[[nodiscard]] solvers::ShapeSpec parse_obstacle_spec(const std::string& text,
                                                     const std::string& mesh_units);

/// Builds the scene for `robot` with the TCP at X_TC (flange frame). Throws UsageError naming
/// the flag for bad values, missing or malformed files (the file is named) and unknown body
/// names in --allow.
[[nodiscard]] std::shared_ptr<const solvers::CollisionScene> build_collision_scene(
    const RobotModel& robot, const CollisionFlags& flags, const Isometry3& X_TC);

}  // namespace urcam::cli
