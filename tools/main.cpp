// urcam command line: parses flags, calls the library, prints. See README.md for usage.
#include <algorithm>
#include <exception>
#include <iostream>
#include <locale>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli_parse.hpp"
#include "cmd_bench.hpp"
#include "cmd_check.hpp"
#include "cmd_collide.hpp"
#include "cmd_image.hpp"
#include "cmd_retime.hpp"
#include "cmd_mesh.hpp"
#include "cmd_plan.hpp"
#include "cmd_surface.hpp"
#include "cmd_script.hpp"
#include "cmd_solve.hpp"
#include "cmd_view.hpp"
#include "cmd_pick.hpp"
#include "commands.hpp"

#ifndef URCAM_VERSION
#define URCAM_VERSION "unknown"
#endif

namespace {

int run(int argc, char** argv) {
  // Nothing here calls setlocale(), so the C locale (and '.') is in effect; make the C++ streams
  // explicit about it too.
  std::cout.imbue(std::locale::classic());
  std::cerr.imbue(std::locale::classic());

  CLI::App app{"urcam: CAM trajectory generator for Universal Robots cobots", "urcam"};
  app.set_version_flag("--version", std::string("urcam ") + URCAM_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Numbers are SI (m, rad). A unit may follow each value: mm, cm, m, in; deg, rad.\n"
      "Exit codes: 0 ok, 1 unexpected failure, 2 bad input, 3 unreachable, 4 check found "
      "errors.");

  std::vector<std::pair<std::string, urcam::cli::CommandRunner>> commands;
  commands.emplace_back("fk", urcam::cli::add_fk_command(app));
  commands.emplace_back("ik", urcam::cli::add_ik_command(app));
  commands.emplace_back("robots", urcam::cli::add_robots_command(app));
  commands.emplace_back("image", urcam::cli::add_image_command(app));
  commands.emplace_back("script", urcam::cli::add_script_command(app));
  commands.emplace_back("check", urcam::cli::add_check_command(app));
  commands.emplace_back("retime", urcam::cli::add_retime_command(app));
  commands.emplace_back("mesh-info", urcam::cli::add_mesh_command(app));
  commands.emplace_back("surface", urcam::cli::add_surface_command(app));
  commands.emplace_back("solve", urcam::cli::add_solve_command(app));
  commands.emplace_back("plan", urcam::cli::add_plan_command(app));
  commands.emplace_back("collide", urcam::cli::add_collide_command(app));
  commands.emplace_back("view", urcam::cli::add_view_command(app));
  commands.emplace_back("pick", urcam::cli::add_pick_command(app));
  commands.emplace_back("bench", urcam::cli::add_bench_command(app));

  // CLI11 would only say "A subcommand is required" for a mistyped command: name it.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string first = argv[1];
    const bool known = std::any_of(commands.begin(), commands.end(),
                                   [&](const auto& c) { return c.first == first; });
    if (!known) {
      std::string names;
      for (const auto& c : commands) names += (names.empty() ? "" : ", ") + c.first;
      std::cerr << "urcam: unknown command '" << first << "' (commands: " << names
                << "; run urcam --help)\n";
      return urcam::cli::kExitUsage;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version to stdout, errors to stderr
    if (code == 0) return urcam::cli::kExitOk;
    // `urcam plan` documents its own codes (usage 1, bad input 2, ...).
    const bool plan = argc > 1 && std::string(argv[1]) == "plan";
    return plan ? urcam::cli::kPlanExitUsage : urcam::cli::kExitUsage;
  }

  for (const auto& [name, runner] : commands) {
    if (!app.get_subcommand(name)->parsed()) continue;
    const std::string prefix = "urcam " + name + ": ";
    try {
      return runner(std::cout);
    } catch (const urcam::cli::UsageError& e) {
      std::cerr << prefix << e.what() << '\n';
      return urcam::cli::kExitUsage;
    } catch (const urcam::cli::Unreachable& e) {
      std::cerr << prefix << e.what() << '\n';
      return urcam::cli::kExitUnreachable;
    } catch (const std::exception& e) {
      std::cerr << prefix << "error: " << e.what() << '\n';
      return urcam::cli::kExitFailure;
    }
  }
  std::cerr << "urcam: no subcommand given (run urcam --help)\n";
  return urcam::cli::kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "urcam: error: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "urcam: unknown error\n";
  }
  return urcam::cli::kExitFailure;
}
