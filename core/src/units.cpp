#include "urcam/core/units.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <system_error>

namespace urcam {
namespace {

struct Unit {
  std::string_view name;  // lower case
  Quantity kind;
  double scale;  // SI value of one unit
};

constexpr double kDeg = std::numbers::pi / 180.0;

// deg is handled separately (v / 180 * pi keeps 90deg, 45deg exact multiples of pi).
constexpr std::array<Unit, 21> kUnits = {{
    {"m", Quantity::kLength, 1.0},
    {"mm", Quantity::kLength, 1e-3},
    {"cm", Quantity::kLength, 1e-2},
    {"in", Quantity::kLength, 0.0254},
    {"rad", Quantity::kAngle, 1.0},
    {"deg", Quantity::kAngle, kDeg},
    {"m/s", Quantity::kSpeed, 1.0},
    {"mm/s", Quantity::kSpeed, 1e-3},
    {"cm/s", Quantity::kSpeed, 1e-2},
    {"m/min", Quantity::kSpeed, 1.0 / 60.0},
    {"mm/min", Quantity::kSpeed, 1e-3 / 60.0},
    {"in/s", Quantity::kSpeed, 0.0254},
    {"rad/s", Quantity::kAngularSpeed, 1.0},
    {"deg/s", Quantity::kAngularSpeed, kDeg},
    {"rad/s^2", Quantity::kAngularAcceleration, 1.0},
    {"deg/s^2", Quantity::kAngularAcceleration, kDeg},
    {"rad/s^3", Quantity::kAngularJerk, 1.0},
    {"deg/s^3", Quantity::kAngularJerk, kDeg},
    {"s", Quantity::kTime, 1.0},
    {"ms", Quantity::kTime, 1e-3},
    {"min", Quantity::kTime, 60.0},
}};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_unit_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '/' || c == '^' || c == '2' ||
         c == '3';
}
char to_lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

double apply_unit(double v, std::string_view unit_text, Quantity kind) {
  std::string unit(unit_text);
  std::transform(unit.begin(), unit.end(), unit.begin(), to_lower);
  const auto it =
      std::find_if(kUnits.begin(), kUnits.end(), [&](const Unit& u) { return u.name == unit; });
  if (it != kUnits.end() && it->kind == kind) {
    if (unit == "deg") return v / 180.0 * std::numbers::pi;
    return v * it->scale;
  }
  std::string reason = "has ";
  if (it != kUnits.end()) {
    reason.append("unit '").append(unit_text).append("', ");
    // Only the kind's name ("a length"), not its unit list.
    const std::string_view kind_text = describe_units(it->kind);
    reason.append(kind_text.substr(0, kind_text.find(" (")));
  } else {
    reason.append("unknown unit '").append(unit_text).append("'");
  }
  reason.append("; expected ").append(describe_units(kind));
  throw std::invalid_argument(reason);
}

}  // namespace

const char* describe_units(Quantity kind) {
  switch (kind) {
    case Quantity::kLength:
      return "a length (m, mm, cm, in)";
    case Quantity::kAngle:
      return "an angle (rad, deg)";
    case Quantity::kSpeed:
      return "a speed (m/s, mm/s, cm/s, m/min, mm/min, in/s)";
    case Quantity::kAngularSpeed:
      return "an angular speed (rad/s, deg/s)";
    case Quantity::kAngularAcceleration:
      return "an angular acceleration (rad/s^2, deg/s^2)";
    case Quantity::kAngularJerk:
      return "an angular jerk (rad/s^3, deg/s^3)";
    case Quantity::kTime:
      return "a time (s, ms, min)";
    case Quantity::kNumber:
      break;
  }
  return "a plain number without unit";
}

double parse_quantity(std::string_view text, Quantity kind) {
  const std::string_view s = trim(text);
  if (s.empty()) throw std::invalid_argument("is empty");
  std::string_view num = s;
  if (num.front() == '+') {
    num.remove_prefix(1);
    if (!num.empty() && (num.front() == '+' || num.front() == '-')) {
      throw std::invalid_argument("is not a number");
    }
  }
  double v = 0.0;
  const char* const end = num.data() + num.size();
  const auto [ptr, ec] = std::from_chars(num.data(), end, v);
  if (ec == std::errc::invalid_argument) throw std::invalid_argument("is not a number");
  if (ec == std::errc::result_out_of_range) throw std::invalid_argument("is out of range");
  if (!std::isfinite(v)) throw std::invalid_argument("is not finite");
  const std::string_view unit_text =
      trim(std::string_view(ptr, static_cast<std::size_t>(end - ptr)));
  if (!std::all_of(unit_text.begin(), unit_text.end(), is_unit_char) ||
      (!unit_text.empty() && !std::isalpha(static_cast<unsigned char>(unit_text.front())))) {
    throw std::invalid_argument("is not a number");
  }
  const double si = unit_text.empty() ? v : apply_unit(v, unit_text, kind);
  // Lengths and angles far beyond any robot cell only lose precision or overflow downstream
  // (a rotation vector of 1e200 rad has no finite norm): reject them here.
  if (kind == Quantity::kLength && !(std::abs(si) <= kMaxLength)) {
    throw std::invalid_argument("is out of range (limit +-1e6 m)");
  }
  if (kind == Quantity::kAngle && !(std::abs(si) <= kMaxAngle)) {
    throw std::invalid_argument("is out of range (limit +-1e6 rad)");
  }
  if (!std::isfinite(si)) throw std::invalid_argument("is out of range");
  return si;
}

}  // namespace urcam
