// Mesh input, issue 4's target: load + weld + normals + index for a 1 000 000-triangle binary STL
// <= 1.5 s. The file (a finely tessellated torus, R = 100 mm, r = 30 mm, 1000 × 500 quads, every
// corner written once per triangle as STL does: 3 000 000 corners for 500 000 distinct
// vertices, 50 MB) is generated once in the temp directory and removed at exit. Phases:
//   BM_StlRead1M                file -> bytes (what load_stl does before parsing)
//   BM_StlWeld1M                bytes -> welded vertex indices (float decode + hash-grid weld)
//   BM_StlParseWeldNormals1M    bytes -> TriangleMesh: parse, weld, clean-up, edges,
//                               components, orientation, face and vertex normals (parse_stl)
//   BM_IndexBuild1M             TriangleMesh -> MeshClosestPointIndex (FCL AABB tree)
//   BM_LoadWeldNormalsIndex1M   the target itself: load_stl(path) + MeshClosestPointIndex
// Run (medians are what the notes report; CPU time as well as wall time):
//   build/benchmarks/bench_mesh --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../core/src/mesh_internal.hpp"  // the weld phase alone (VertexWelder)
#include "urcam/core/mesh.hpp"
#include "urcam/solvers/mesh_query.hpp"

namespace {

namespace fs = std::filesystem;

/// Binary STL of a torus (R = 100 mm, r = 30 mm) with 2·nu·nv triangles, in mm.
std::string torus_stl(int nu, int nv) {
  auto point = [&](int i, int j) {
    const double u = 2.0 * M_PI * (i % nu) / nu;
    const double v = 2.0 * M_PI * (j % nv) / nv;
    return urcam::Vector3((100.0 + 30.0 * std::cos(v)) * std::cos(u),
                          (100.0 + 30.0 * std::cos(v)) * std::sin(u), 30.0 * std::sin(v));
  };
  const std::uint32_t n = 2u * static_cast<std::uint32_t>(nu) * static_cast<std::uint32_t>(nv);
  std::string s(80, ' ');
  s.resize(84 + 50 * static_cast<std::size_t>(n));
  std::memcpy(s.data() + 80, &n, 4);
  char* p = s.data() + 84;
  auto put = [&](const urcam::Vector3& a, const urcam::Vector3& b, const urcam::Vector3& c) {
    float f[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      f[3 + k] = static_cast<float>(a[k]);
      f[6 + k] = static_cast<float>(b[k]);
      f[9 + k] = static_cast<float>(c[k]);
    }
    std::memcpy(p, f, 48);
    p[48] = p[49] = 0;
    p += 50;
  };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      put(point(i, j), point(i + 1, j), point(i + 1, j + 1));
      put(point(i, j), point(i + 1, j + 1), point(i, j + 1));
    }
  }
  return s;
}

/// The generated file, written on first use, removed when the program ends.
struct TorusFile {
  fs::path path;
  TorusFile() {
    path = fs::temp_directory_path() /
           ("urcam_bench_torus_1M_" + std::to_string(static_cast<long>(::getpid())) + ".stl");
    const std::string bytes = torus_stl(1000, 500);  // 1 000 000 triangles, 50 MB
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + path.string());
  }
  ~TorusFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
  TorusFile(const TorusFile&) = delete;
  TorusFile& operator=(const TorusFile&) = delete;
};

const fs::path& torus_file() {
  static const TorusFile file;
  return file.path;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes(static_cast<std::size_t>(fs::file_size(path)), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}

const std::string& torus_bytes() {
  static const std::string bytes = read_bytes(torus_file());
  return bytes;
}

bool is_torus(const urcam::MeshLoadResult& r) {
  return r.ok() && r.mesh.triangles().size() == 1'000'000 && r.mesh.vertices().size() == 500'000 &&
         r.mesh.closed();
}

const urcam::TriangleMesh& torus_mesh() {
  static const urcam::TriangleMesh mesh = [] {
    urcam::MeshLoadResult r = urcam::parse_stl(torus_bytes(), "torus.stl");
    if (!is_torus(r)) throw std::runtime_error("torus did not load as a closed 1M-triangle mesh");
    return std::move(r.mesh);
  }();
  return mesh;
}

void BM_StlRead1M(benchmark::State& state) {
  const fs::path& path = torus_file();
  for (auto _ : state) {
    const std::string bytes = read_bytes(path);
    benchmark::DoNotOptimize(bytes.data());
  }
}
BENCHMARK(BM_StlRead1M)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_StlWeld1M(benchmark::State& state) {
  const std::string& bytes = torus_bytes();
  std::size_t distinct = 0;
  for (auto _ : state) {
    // As parse_stl does for binary files: weld distance 1e-9 × the bounding-box diagonal.
    urcam::mesh_detail::VertexWelder welder(1e-9 * std::sqrt(0.26 * 0.26 * 2 + 0.06 * 0.06), 0.13,
                                            500'016);
    std::vector<urcam::Triangle> tris(1'000'000);
    const char* p = bytes.data() + 84;
    for (std::size_t t = 0; t < tris.size(); ++t, p += 50) {
      for (int c = 0; c < 3; ++c) {
        float f[3];
        std::memcpy(f, p + 12 + 12 * c, 12);
        tris[t][c] = welder.add(urcam::Vector3(f[0], f[1], f[2]) * 1e-3);
      }
    }
    distinct = welder.take_points().size();
    benchmark::DoNotOptimize(tris.data());
  }
  if (distinct != 500'000) state.SkipWithError("the weld did not find 500 000 vertices");
  state.counters["vertices"] = static_cast<double>(distinct);
}
BENCHMARK(BM_StlWeld1M)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_StlParseWeldNormals1M(benchmark::State& state) {
  const std::string& bytes = torus_bytes();
  for (auto _ : state) {
    urcam::MeshLoadResult r = urcam::parse_stl(bytes, "torus.stl");
    if (!is_torus(r)) {
      state.SkipWithError("torus did not load as a closed 1M-triangle mesh");
      break;
    }
    benchmark::DoNotOptimize(r.mesh.normals().data());
  }
  state.counters["triangles"] = 1e6;
}
BENCHMARK(BM_StlParseWeldNormals1M)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_IndexBuild1M(benchmark::State& state) {
  const urcam::TriangleMesh& mesh = torus_mesh();
  for (auto _ : state) {
    const urcam::MeshClosestPointIndex index(mesh);
    benchmark::DoNotOptimize(index.triangle_count());
  }
}
BENCHMARK(BM_IndexBuild1M)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_LoadWeldNormalsIndex1M(benchmark::State& state) {
  const fs::path& path = torus_file();
  for (auto _ : state) {
    urcam::MeshLoadResult r = urcam::load_stl(path);
    if (!is_torus(r)) {
      state.SkipWithError("torus did not load as a closed 1M-triangle mesh");
      break;
    }
    // The mesh is handed over (shared), as `urcam surface` and the collision scene do.
    const urcam::MeshClosestPointIndex index(
        std::make_shared<const urcam::TriangleMesh>(std::move(r.mesh)));
    benchmark::DoNotOptimize(index.triangle_count());
  }
  state.counters["triangles"] = 1e6;
}
BENCHMARK(BM_LoadWeldNormalsIndex1M)->Unit(benchmark::kMillisecond)->Iterations(1);

/// One closest-point query on the 1M-triangle torus (points around it, fixed sequence).
void BM_ClosestPoint1M(benchmark::State& state) {
  static const urcam::MeshClosestPointIndex index(torus_mesh());
  double t = 0.0;
  for (auto _ : state) {
    t += 0.618;
    const urcam::Vector3 q(0.15 * std::cos(t), 0.15 * std::sin(t), 0.04 * std::sin(3.0 * t));
    benchmark::DoNotOptimize(index.closest_point(q).distance);
  }
}
BENCHMARK(BM_ClosestPoint1M)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
