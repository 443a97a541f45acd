#pragma once
/// @file
/// Parsing and formatting at the user-facing edge of the `urcam` command line: numbers with unit
/// suffixes, comma-separated lists of them, and locale-independent fixed-point output.
///
/// Everything inside urcam is SI (m, rad, s). Users may write a unit after each value:
/// lengths `mm`, `cm`, `m`, `in`; angles `deg`, `rad` (case-insensitive, optionally after a
/// space). A value without a suffix is SI. Parsing uses std::from_chars and formatting
/// std::to_chars, so the decimal point is always '.', whatever the locale.

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "urcam/core/mesh.hpp"
#include "urcam/core/types.hpp"
#include "urcam/core/units.hpp"

namespace urcam::cli {

/// Process exit codes of `urcam`.
inline constexpr int kExitOk = 0;
/// Unexpected failure (a bug or an environment problem).
inline constexpr int kExitFailure = 1;
/// Bad command line or bad input (flags, values, robot description files).
inline constexpr int kExitUsage = 2;
/// The request is valid but has no solution (e.g. an unreachable pose).
inline constexpr int kExitUnreachable = 3;

/// Bad user input. `what()` names the flag and the position, e.g.
/// "--joints: value 3 'abc' is not a number". Maps to kExitUsage.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The unit parser lives in urcam::core (job files use it too); these names keep the command
// line's spelling.
using Quantity = ::urcam::Quantity;
using ::urcam::kMaxAngle;
using ::urcam::kMaxLength;
using ::urcam::parse_quantity;

/// One value given to `flag`. Throws UsageError "FLAG: 'TEXT' is not a number" etc.
[[nodiscard]] double parse_scalar(std::string_view flag, std::string_view text, Quantity kind);

/// A TCP speed (m/s): a speed ("50mm/s", "3m/min") or, as the flags first took it, a length
/// per second ("50mm", "0.05"). Throws UsageError naming the flag for anything else.
[[nodiscard]] double parse_speed(std::string_view flag, std::string_view text);

/// Parses the comma-separated list `text` given to `flag`, one Quantity per expected value. An
/// optional enclosing "[...]" or "p[...]" (as printed by urcam) is accepted. Throws UsageError
/// "FLAG: expected N values, got M" or "FLAG: value I 'TEXT' is not a number" etc. (I counts
/// from 1).
[[nodiscard]] std::vector<double> parse_list(std::string_view flag, std::string_view text,
                                             std::span<const Quantity> kinds);

/// Six joint angles (rad; `deg` accepted), joint 1 first.
[[nodiscard]] JointVector parse_joints(std::string_view flag, std::string_view text);

/// A URScript pose x, y, z (lengths), rx, ry, rz (rotation vector, angles).
[[nodiscard]] Vector6 parse_pose(std::string_view flag, std::string_view text);

/// The unit of a mesh file named by `flag`: mm, cm, m or in. Throws UsageError
/// "FLAG: expected mm, cm, m or in, got 'TEXT'".
[[nodiscard]] LengthUnit parse_length_unit(std::string_view flag, const std::string& text);

/// The up axis of a mesh file named by `flag`: z or y (either case). Throws UsageError
/// "FLAG: expected z or y, got 'TEXT'".
[[nodiscard]] UpAxis parse_up_axis(std::string_view flag, const std::string& text);

/// `value` in fixed-point notation with `decimals` (0..17) digits after '.', locale-independent,
/// never an exponent; a result that rounds to zero is printed without a minus sign.
[[nodiscard]] std::string format_fixed(double value, int decimals = 6);

}  // namespace urcam::cli
