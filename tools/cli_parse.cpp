#include "cli_parse.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>

namespace urcam::cli {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

}  // namespace

double parse_scalar(std::string_view flag, std::string_view text, Quantity kind) {
  try {
    return parse_quantity(text, kind);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(flag) + ": '" + std::string(trim(text)) + "' " + e.what());
  }
}

double parse_speed(std::string_view flag, std::string_view text) {
  try {
    return parse_quantity(text, Quantity::kSpeed);
  } catch (const std::invalid_argument&) {
    try {
      return parse_quantity(text, Quantity::kLength);  // length per second
    } catch (const std::invalid_argument&) {
      throw UsageError(std::string(flag) + ": '" + std::string(trim(text)) +
                       "': expected a speed (e.g. 50mm/s, 0.05m/s, 3m/min)");
    }
  }
}

std::vector<double> parse_list(std::string_view flag, std::string_view text,
                               std::span<const Quantity> kinds) {
  std::string_view s = trim(text);
  if (s.ends_with(']')) {
    if (s.starts_with("p[")) {
      s = trim(s.substr(2, s.size() - 3));
    } else if (s.starts_with('[')) {
      s = trim(s.substr(1, s.size() - 2));
    }
  }
  std::vector<std::string_view> items;
  if (!s.empty()) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = s.find(',', start);
      if (comma == std::string_view::npos) {
        items.push_back(s.substr(start));
        break;
      }
      items.push_back(s.substr(start, comma - start));
      start = comma + 1;
    }
  }
  if (items.size() != kinds.size()) {
    throw UsageError(std::string(flag) + ": expected " + std::to_string(kinds.size()) +
                     " values, got " + std::to_string(items.size()));
  }
  std::vector<double> values(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    try {
      values[i] = parse_quantity(items[i], kinds[i]);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string(flag) + ": value " + std::to_string(i + 1) + " '" +
                       std::string(trim(items[i])) + "' " + e.what());
    }
  }
  return values;
}

JointVector parse_joints(std::string_view flag, std::string_view text) {
  static constexpr std::array<Quantity, kNumJoints> kKinds = {Quantity::kAngle, Quantity::kAngle,
                                                              Quantity::kAngle, Quantity::kAngle,
                                                              Quantity::kAngle, Quantity::kAngle};
  const std::vector<double> v = parse_list(flag, text, kKinds);
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i) q[i] = v[static_cast<std::size_t>(i)];
  return q;
}

Vector6 parse_pose(std::string_view flag, std::string_view text) {
  static constexpr std::array<Quantity, 6> kKinds = {Quantity::kLength, Quantity::kLength,
                                                     Quantity::kLength, Quantity::kAngle,
                                                     Quantity::kAngle,  Quantity::kAngle};
  const std::vector<double> v = parse_list(flag, text, kKinds);
  Vector6 p;
  for (int i = 0; i < 6; ++i) p[i] = v[static_cast<std::size_t>(i)];
  return p;
}

LengthUnit parse_length_unit(std::string_view flag, const std::string& text) {
  if (const std::optional<LengthUnit> unit = length_unit_from_name(text)) return *unit;
  std::string m(flag);
  m.append(": expected mm, cm, m or in, got '").append(text).append("'");
  throw UsageError(m);
}

UpAxis parse_up_axis(std::string_view flag, const std::string& text) {
  const std::string lower = text == "Z" ? "z" : text == "Y" ? "y" : text;
  if (const std::optional<UpAxis> up = up_axis_from_name(lower)) return *up;
  std::string m(flag);
  m.append(": expected z or y, got '").append(text).append("'");
  throw UsageError(m);
}

std::string format_fixed(double value, int decimals) {
  decimals = std::clamp(decimals, 0, 17);
  std::array<char, 400> buf{};
  const auto [ptr, ec] =
      std::to_chars(buf.data(), buf.data() + buf.size(), value, std::chars_format::fixed, decimals);
  if (ec != std::errc()) return std::isnan(value) ? "nan" : (value < 0 ? "-inf" : "inf");
  std::string out(buf.data(), ptr);
  if (out.starts_with('-') && out.find_first_not_of("0.", 1) == std::string::npos) {
    out.erase(0, 1);
  }
  return out;
}

}  // namespace urcam::cli
