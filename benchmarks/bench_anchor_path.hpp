#pragma once
/// @file
/// The TOPP-RA anchor path of ../shared/data/retime for the retiming benchmarks (bench_retime,
/// bench_retime_jerk). The including target defines URCAM_SHARED_DATA_DIR.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "urcam/core/trajectory.hpp"

#ifndef URCAM_SHARED_DATA_DIR
#define URCAM_SHARED_DATA_DIR ""
#endif

namespace urcam::bench {

/// The anchor path's 10 waypoints as moveJ joint rows (empty when the shared data is absent).
inline Trajectory anchor_path() {
  Trajectory t;
  std::ifstream in(std::filesystem::path(URCAM_SHARED_DATA_DIR) / "retime" /
                   "toppra_path_waypoints.csv");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');  // s
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) {
      std::getline(ss, cell, ',');
      q[j] = std::stod(cell);
    }
    Waypoint w;
    w.move = MoveType::kMoveJ;
    w.q = q;
    t.waypoints.push_back(w);
  }
  return t;
}

}  // namespace urcam::bench
