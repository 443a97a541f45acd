#pragma once
/// @file
/// Numbers with unit suffixes at the user-facing edge (command line, job files). Everything
/// inside urcam is SI (m, rad, s); users may write a unit after a value, optionally after a
/// space, case-insensitive:
///
/// | Quantity            | SI      | also accepted                 |
/// |---------------------|---------|-------------------------------|
/// | kLength             | m       | mm, cm, in                    |
/// | kAngle              | rad     | deg                           |
/// | kSpeed              | m/s     | mm/s, cm/s, m/min, mm/min, in/s |
/// | kAngularSpeed       | rad/s   | deg/s                         |
/// | kAngularAcceleration| rad/s^2 | deg/s^2                       |
/// | kTime               | s       | ms, min                       |
/// | kNumber             | —       | no unit                       |
///
/// Parsing uses std::from_chars, so the decimal point is '.' whatever the locale.

#include <string_view>

namespace urcam {

/// Largest magnitude of a length accepted from the user (m).
inline constexpr double kMaxLength = 1e6;
/// Largest magnitude of an angle accepted from the user (rad).
inline constexpr double kMaxAngle = 1e6;

/// What a value measures, which decides the accepted unit suffixes and range.
enum class Quantity {
  kLength,               ///< m (default), mm, cm, in
  kAngle,                ///< rad (default), deg
  kNumber,               ///< dimensionless, no suffix accepted
  kSpeed,                ///< m/s (default), mm/s, cm/s, m/min, mm/min, in/s
  kAngularSpeed,         ///< rad/s (default), deg/s
  kAngularAcceleration,  ///< rad/s^2 (default), deg/s^2
  kAngularJerk,          ///< rad/s^3 (default), deg/s^3
  kTime,                 ///< s (default), ms, min
};

/// What `kind` accepts, phrased for messages: "a length (m, mm, cm, in)".
[[nodiscard]] const char* describe_units(Quantity kind);

/// Parses one value such as "150mm", "-90deg", "0.2", "+1e-3 m", "50 mm/s" into SI units.
/// Rejects empty text, NaN, Inf, numbers out of the double range, lengths beyond kMaxLength and
/// angles beyond kMaxAngle (after conversion to SI), unknown units and units of the wrong kind.
/// Throws std::invalid_argument whose what() is the reason only, phrased to follow the value
/// (e.g. "is not a number", "has unknown unit 'mn'; expected a length (m, mm, cm, in)").
[[nodiscard]] double parse_quantity(std::string_view text, Quantity kind);

}  // namespace urcam
