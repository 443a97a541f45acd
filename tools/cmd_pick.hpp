#pragma once
/// @file
/// `urcam pick`: the interactive surface-path picker (seed paper section 2.3.2) in the browser,
/// served on 127.0.0.1 by cpp-httplib. See docs/viewer.md.

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace urcam::cli {

/// Registers `urcam pick PART.stl [--units mm] [--up z] [--part-pose x,y,z,rx,ry,rz] [--out DIR]
/// [--method geodesic|plane] [--step 2mm] [--port 0]`. Serves the picker page on 127.0.0.1 and
/// prints its URL; POST /api/path answers the surface path of the picks (urcam/core/
/// surface_path.hpp), /api/save writes DIR/picks.csv and DIR/job-snippet.yaml (nothing else, never
/// outside DIR), /api/quit stops the server. Bad requests get 400 with {"error": message}. Exit
/// codes: 0 stopped by Quit, 2 bad flags or part, 1 unexpected failure or a urcam built without
/// cpp-httplib or the page's JavaScript.
CommandRunner add_pick_command(CLI::App& app);

}  // namespace urcam::cli
