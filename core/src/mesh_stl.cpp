// STL reading: binary and ASCII, detected by content; units and up axis; errors with places.
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "mesh_internal.hpp"
#include "urcam/core/mesh.hpp"

namespace urcam {

namespace {

constexpr std::size_t kHeaderBytes = 84;
constexpr std::size_t kTriangleBytes = 50;
/// How far into a file starting with "solid" a NUL byte marks it as binary after all.
constexpr std::size_t kTextProbeBytes = 512;

float read_f32(const char* p);

/// A raw triangle soup (ASCII), in file units and axes, 3 corners per triangle.
struct Soup {
  std::vector<Vector3> vertices;
};

/// File coordinates → P: units, then the up-axis rotation.
Vector3 to_part_frame(const Vector3& v, double scale, UpAxis up) {
  const Vector3 s = v * scale;
  return up == UpAxis::kY ? Vector3(s.x(), -s.z(), s.y()) : s;
}

/// The corner c (0..2) of binary triangle record `p` in P.
Vector3 binary_corner(const char* p, int c, double scale, UpAxis up) {
  const char* q = p + 12 + 12 * c;
  return to_part_frame(Vector3(read_f32(q), read_f32(q + 4), read_f32(q + 8)), scale, up);
}

MeshLoadResult failure(MeshLoadStatus status, std::string_view source, const std::string& what,
                       StlFormat format) {
  MeshLoadResult r;
  r.status = status;
  r.format = format;
  r.message.append(source).append(": ").append(what);
  return r;
}

std::string too_many(std::uint64_t n, std::uint64_t cap) {
  std::string s = std::to_string(n);
  s.append(" triangles, more than the limit of ").append(std::to_string(cap));
  return s;
}

float read_f32(const char* p) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, p, 4);
  if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap32(bits);
  return std::bit_cast<float>(bits);
}

std::uint32_t read_u32(const char* p) {
  std::uint32_t v = 0;
  std::memcpy(&v, p, 4);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
  return v;
}

bool starts_with_solid(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  if (bytes.size() - i < 5) return false;
  for (std::size_t k = 0; k < 5; ++k) {
    if (std::tolower(static_cast<unsigned char>(bytes[i + k])) != "solid"[k]) return false;
  }
  return true;
}

/// Reads a binary STL into `soup`; returns a failure result or nothing (status kOk).
MeshLoadResult read_binary(std::string_view bytes, std::string_view source,
                           const MeshLoadOptions& options, std::size_t& count) {
  if (bytes.size() < kHeaderBytes) {
    std::string what = "truncated binary STL: ";
    what.append(std::to_string(bytes.size()))
        .append(" bytes, expected at least 84 (80-byte header and a 4-byte triangle count)");
    return failure(MeshLoadStatus::kTruncated, source, what, StlFormat::kBinary);
  }
  const std::uint64_t n = read_u32(bytes.data() + 80);
  const std::uint64_t body = bytes.size() - kHeaderBytes;
  const std::uint64_t held = body / kTriangleBytes;
  // Both checks come before any allocation: a header may claim 2^32 - 1 triangles.
  if (n > options.max_triangles) {
    return failure(MeshLoadStatus::kTooManyTriangles, source,
                   "header announces " + too_many(n, options.max_triangles), StlFormat::kBinary);
  }
  if (n > held) {
    std::string what;
    if (body % kTriangleBytes != 0) {
      what.append("truncated binary STL: triangle ")
          .append(std::to_string(held))
          .append(" is cut off after ")
          .append(std::to_string(body % kTriangleBytes))
          .append(" of 50 bytes (header announces ")
          .append(std::to_string(n))
          .append(" triangles, the file holds ")
          .append(std::to_string(held))
          .append(")");
      return failure(MeshLoadStatus::kTruncated, source, what, StlFormat::kBinary);
    }
    what.append("header announces ")
        .append(std::to_string(n))
        .append(" triangles (")
        .append(std::to_string(kHeaderBytes + kTriangleBytes * n))
        .append(" bytes), expected at most ")
        .append(std::to_string(held))
        .append(" for a file of ")
        .append(std::to_string(bytes.size()))
        .append(" bytes");
    return failure(MeshLoadStatus::kCountExceedsFile, source, what, StlFormat::kBinary);
  }
  // First pass, no allocation: every coordinate finite (the first bad one is reported).
  const char* p = bytes.data() + kHeaderBytes;
  for (std::uint64_t t = 0; t < n; ++t, p += kTriangleBytes) {
    for (int c = 0; c < 3; ++c) {
      for (int a = 0; a < 3; ++a) {
        const float x = read_f32(p + 12 + 12 * c + 4 * a);
        if (!std::isfinite(x)) {
          std::string what = "triangle ";
          what.append(std::to_string(t))
              .append(": vertex ")
              .append(std::to_string(c + 1))
              .append(" coordinate ")
              .append(1, "xyz"[a])
              .append(" is ")
              .append(std::isnan(x) ? "NaN" : "infinite")
              .append(", expected a finite number");
          return failure(MeshLoadStatus::kNonFinite, source, what, StlFormat::kBinary);
        }
      }
    }
  }
  count = static_cast<std::size_t>(n);
  MeshLoadResult ok;
  ok.format = StlFormat::kBinary;
  ok.trailing_bytes = static_cast<std::size_t>(body - kTriangleBytes * n);
  return ok;
}

/// Whitespace tokenizer over ASCII STL that tracks line numbers.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text) {}
  /// Next token, or empty at the end; `line()` is then the token's line (at the end: the line
  /// of the last token, where the text stops short).
  std::string_view next() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ < text_.size()) token_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  /// Skips the rest of the current line (the solid's name).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  [[nodiscard]] std::size_t line() const { return token_line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t token_line_ = 1;
};

bool keyword_is(std::string_view token, std::string_view keyword) {
  if (token.size() != keyword.size()) return false;
  for (std::size_t i = 0; i < token.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(token[i])) != keyword[i]) return false;
  }
  return true;
}

std::string quoted(std::string_view token) {
  if (token.empty()) return "the end of the file";
  std::string s = "'";
  s.append(token.substr(0, 40)).append("'");
  return s;
}

MeshLoadResult read_ascii(std::string_view bytes, std::string_view source,
                          const MeshLoadOptions& options, Soup& soup) {
  Tokens tok(bytes);
  auto at_line = [&](std::size_t line, const std::string& what) {
    std::string s = "line ";
    s.append(std::to_string(line)).append(": ").append(what);
    return failure(MeshLoadStatus::kMalformed, source, s, StlFormat::kAscii);
  };
  auto expected = [&](std::string_view want, std::string_view got) {
    std::string s = "expected ";
    s.append(want).append(", got ").append(quoted(got));
    return at_line(tok.line(), s);
  };
  // Parses a number token; `finite_required` for vertices (normals may be NaN in some exports).
  auto number = [&](std::string_view t, double& out) {
    const char* b = t.data();
    const char* e = t.data() + t.size();
    if (!t.empty() && *b == '+') ++b;  // from_chars rejects a leading '+'
    const auto [ptr, ec] = std::from_chars(b, e, out);
    return ec == std::errc() && ptr == e && !t.empty();
  };

  std::string_view t = tok.next();
  if (!keyword_is(t, "solid")) return expected("'solid'", t);
  tok.skip_line();
  for (;;) {
    t = tok.next();
    if (keyword_is(t, "endsolid")) {
      tok.skip_line();
      t = tok.next();
      if (t.empty()) break;
      if (!keyword_is(t, "solid")) return expected("'solid' or the end of the file", t);
      tok.skip_line();  // several solids in one file: read them all
      continue;
    }
    if (t.empty()) break;  // a missing "endsolid" is tolerated (common in hand-cut files)
    if (!keyword_is(t, "facet")) return expected("'facet' or 'endsolid'", t);
    const std::size_t facet_line = tok.line();
    if (!keyword_is(t = tok.next(), "normal")) return expected("'normal'", t);
    for (int a = 0; a < 3; ++a) {
      double ignored = 0.0;
      t = tok.next();
      if (!number(t, ignored)) return expected("a normal component (number)", t);
    }
    if (!keyword_is(t = tok.next(), "outer")) return expected("'outer'", t);
    if (!keyword_is(t = tok.next(), "loop")) return expected("'loop'", t);
    for (int c = 0; c < 3; ++c) {
      t = tok.next();
      if (!keyword_is(t, "vertex")) {
        std::string want = "'vertex' (";
        want.append(std::to_string(c + 1)).append(" of 3 of the facet on line ");
        want.append(std::to_string(facet_line)).append(")");
        return expected(want, t);
      }
      Vector3 v;
      for (int a = 0; a < 3; ++a) {
        t = tok.next();
        if (!number(t, v[a])) return expected("a vertex coordinate (number)", t);
        if (!std::isfinite(v[a])) {
          std::string s = "line ";
          s.append(std::to_string(tok.line()))
              .append(": vertex coordinate ")
              .append(quoted(t))
              .append(" is not finite, expected a finite number");
          return failure(MeshLoadStatus::kNonFinite, source, s, StlFormat::kAscii);
        }
      }
      if (soup.vertices.size() / 3 >= options.max_triangles) {
        std::string s = "line ";
        s.append(std::to_string(tok.line()))
            .append(": ")
            .append(too_many(soup.vertices.size() / 3 + 1, options.max_triangles));
        return failure(MeshLoadStatus::kTooManyTriangles, source, s, StlFormat::kAscii);
      }
      soup.vertices.push_back(v);
    }
    t = tok.next();
    if (!keyword_is(t, "endloop")) {
      return expected("'endloop' (a facet has exactly 3 vertices)", t);
    }
    if (!keyword_is(t = tok.next(), "endfacet")) return expected("'endfacet'", t);
  }
  MeshLoadResult ok;
  ok.format = StlFormat::kAscii;
  return ok;
}

}  // namespace

std::optional<LengthUnit> length_unit_from_name(std::string_view name) {
  if (name == "mm") return LengthUnit::kMillimetre;
  if (name == "cm") return LengthUnit::kCentimetre;
  if (name == "m") return LengthUnit::kMetre;
  if (name == "in") return LengthUnit::kInch;
  return std::nullopt;
}

std::optional<UpAxis> up_axis_from_name(std::string_view name) {
  if (name == "z") return UpAxis::kZ;
  if (name == "y") return UpAxis::kY;
  return std::nullopt;
}

double metres_per_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMillimetre:
      return 1e-3;
    case LengthUnit::kCentimetre:
      return 1e-2;
    case LengthUnit::kMetre:
      return 1.0;
    case LengthUnit::kInch:
      return 0.0254;
  }
  throw std::invalid_argument("metres_per_unit: expected a LengthUnit, got an out-of-range value");
}

std::string_view to_string(MeshLoadStatus status) {
  switch (status) {
    case MeshLoadStatus::kOk:
      return "ok";
    case MeshLoadStatus::kCannotRead:
      return "cannot read";
    case MeshLoadStatus::kEmpty:
      return "empty";
    case MeshLoadStatus::kTruncated:
      return "truncated";
    case MeshLoadStatus::kCountExceedsFile:
      return "count exceeds file";
    case MeshLoadStatus::kTooManyTriangles:
      return "too many triangles";
    case MeshLoadStatus::kNonFinite:
      return "non-finite vertex";
    case MeshLoadStatus::kMalformed:
      return "malformed";
    case MeshLoadStatus::kNoTriangles:
      return "no triangles";
  }
  return "?";
}

MeshLoadResult parse_stl(std::string_view bytes, std::string_view source,
                         const MeshLoadOptions& options) {
  const double scale = metres_per_unit(options.units);
  if (options.up != UpAxis::kZ && options.up != UpAxis::kY) {
    throw std::invalid_argument("parse_stl: expected up = kZ or kY, got an out-of-range value");
  }
  if (options.max_triangles < 1) {
    throw std::invalid_argument("parse_stl: expected max_triangles >= 1, got 0");
  }
  // Misuse is reported whatever the bytes: the builder checks the options (an empty build).
  (void)build_triangle_mesh({}, {}, options.build);
  if (bytes.empty()) {
    return failure(MeshLoadStatus::kEmpty, source, "empty file (0 bytes), expected an STL mesh",
                   StlFormat::kUnknown);
  }
  // Detection: the exact binary size wins over a "solid" header (some exporters write one).
  bool binary = true;
  if (bytes.size() >= kHeaderBytes &&
      bytes.size() == kHeaderBytes + kTriangleBytes * std::uint64_t{read_u32(bytes.data() + 80)}) {
    binary = true;
  } else if (starts_with_solid(bytes)) {
    const std::string_view probe = bytes.substr(0, kTextProbeBytes);
    binary = probe.find('\0') != std::string_view::npos;
  }
  Soup soup;
  std::size_t binary_count = 0;
  MeshLoadResult r = binary ? read_binary(bytes, source, options, binary_count)
                            : read_ascii(bytes, source, options, soup);
  if (!r.ok()) return r;
  if (binary_count == 0 && soup.vertices.empty()) {
    return failure(MeshLoadStatus::kNoTriangles, source, "no triangles, expected at least one",
                   r.format);
  }
  MeshBuildResult built;
  if (binary) {
    // Binary files are welded while they are read: no soup of 3·n corners is ever stored.
    const char* const first = bytes.data() + kHeaderBytes;
    Vector3 lo = Vector3::Constant(std::numeric_limits<double>::infinity());
    Vector3 hi = -lo;
    for (std::size_t t = 0; t < binary_count; ++t) {
      for (int c = 0; c < 3; ++c) {
        const Vector3 v = binary_corner(first + kTriangleBytes * t, c, scale, options.up);
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
    }
    MeshReport seed;
    seed.triangles_read = binary_count;
    seed.vertices_read = 3 * binary_count;
    seed.weld_distance = options.build.weld_tolerance * (hi - lo).norm();
    const double extent = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
    mesh_detail::VertexWelder welder(seed.weld_distance, extent, binary_count / 2 + 16);
    std::vector<Triangle> triangles(binary_count);
    for (std::size_t t = 0; t < binary_count; ++t) {
      for (int c = 0; c < 3; ++c) {
        triangles[t][c] =
            welder.add(binary_corner(first + kTriangleBytes * t, c, scale, options.up));
      }
    }
    built =
        mesh_detail::build_welded(welder.take_points(), std::move(triangles), options.build, seed);
  } else {
    for (Vector3& v : soup.vertices) v = to_part_frame(v, scale, options.up);
    std::vector<Triangle> triangles(soup.vertices.size() / 3);
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const auto i = static_cast<std::uint32_t>(3 * t);
      triangles[t] = {i, i + 1, i + 2};
    }
    built = build_triangle_mesh(std::move(soup.vertices), triangles, options.build);
  }
  r.report = built.report;
  if (built.mesh.triangles().empty()) {
    std::string what = "no triangle left after removing ";
    what.append(std::to_string(r.report.degenerate_removed + r.report.zero_area_removed))
        .append(" degenerate ones, expected at least one with a non-zero area");
    MeshLoadResult bad = failure(MeshLoadStatus::kNoTriangles, source, what, r.format);
    bad.report = r.report;
    return bad;
  }
  r.mesh = std::move(built.mesh);
  return r;
}

MeshLoadResult load_stl(const std::filesystem::path& path, const MeshLoadOptions& options) {
  const std::string source = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    const bool exists = std::filesystem::exists(path, ec);
    return failure(MeshLoadStatus::kCannotRead, source,
                   exists ? "is not a regular file, expected an STL file" : "no such file",
                   StlFormat::kUnknown);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return failure(MeshLoadStatus::kCannotRead, source, "cannot open the file for reading",
                   StlFormat::kUnknown);
  }
  const auto size = std::filesystem::file_size(path, ec);
  std::string bytes;
  if (!ec) bytes.resize(static_cast<std::size_t>(size));
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::size_t>(in.gcount()) != bytes.size()) {
    return failure(MeshLoadStatus::kCannotRead, source, "read failed", StlFormat::kUnknown);
  }
  return parse_stl(bytes, source, options);
}

}  // namespace urcam
