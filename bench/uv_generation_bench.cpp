// UV generation throughput (UvGenerator::generate) on UV spheres of 1k to 1M triangles, with and
// without back-face culling, and the direction error of the buffers it makes (docs/DESIGN.md §2) over
// the output triangles that face the eye.
//
//   ./build/bench/uv_generation_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// One thread, the default eye looking at a unit sphere at the origin, a face size of 512. The
// generator and its output buffer live across iterations, as in the daemon, so the timed loop
// measures the steady state with warm scratch memory rather than first-call allocation.
#include <benchmark/benchmark.h>

#include <array>
#include <cstddef>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "geometry/cube_clip.h"
#include "geometry/cube_face.h"
#include "geometry/direction_error.h"
#include "geometry/mesh_builtin.h"
#include "geometry/mesh_clusters.h"
#include "geometry/reflection.h"
#include "geometry/uv_generator.h"

namespace envmap {
namespace {

constexpr glm::vec3 kEye{0.6f, 1.2f, 3.2f};
constexpr int kFaceSize = 512;

// Meshes and error measurements are cached: the library calls a benchmark function once per
// repetition (and more to pick the iteration count), and building a 1M-triangle sphere or measuring
// its 10M error samples takes far longer than the thing being timed.
const Mesh* sphere(size_t triangles) {
  static std::map<size_t, Mesh> cache;
  auto it = cache.find(triangles);
  if (it == cache.end()) {
    Result<Mesh> mesh = make_uv_sphere_with_triangles(triangles);
    if (!mesh) return nullptr;
    it = cache.emplace(triangles, std::move(mesh).value()).first;
  }
  return &it->second;
}

const DirectionError* direction_error(size_t triangles, bool cull, const UvBuffer& buffer) {
  static std::map<std::pair<size_t, bool>, DirectionError> cache;
  const std::pair key{triangles, cull};
  auto it = cache.find(key);
  if (it == cache.end()) {
    // Over the triangles facing the eye, so the culling-off row describes what a viewer sees, as the
    // culling-on row does, not the back faces it also carries.
    DirectionErrorOptions visible;
    visible.visible_only = true;
    Result<DirectionError> e = measure_direction_error(buffer, kEye, std::nullopt, visible);
    if (!e) return nullptr;
    it = cache.emplace(key, e.value()).first;
  }
  return &it->second;
}

UvOptions options(bool cull) {
  UvOptions o;
  o.layout.face_size = kFaceSize;
  o.cull_backfaces = cull;
  return o;
}

const MeshClusters* clusters_of(size_t triangles) {
  static std::map<size_t, MeshClusters> cache;
  auto it = cache.find(triangles);
  if (it == cache.end()) {
    Result<MeshClusters> c = MeshClusters::build(*sphere(triangles));
    if (!c) return nullptr;
    it = cache.emplace(triangles, std::move(c).value()).first;
  }
  return &it->second;
}

// clusters:0 is the generator without MeshClusters (every triangle tested, normals normalised and
// positions checked per frame), simd:0 its scalar per-vertex pass: clusters:0/simd:0, the generator
// with neither, is the baseline of the others (the same buffers, bit for bit).
void BM_UvGeneration(benchmark::State& state) {
  const size_t requested = static_cast<size_t>(state.range(0));
  const bool cull = state.range(1) != 0;
  const Mesh* mesh = sphere(requested);
  if (!mesh) {
    state.SkipWithError("could not build the sphere");
    return;
  }
  const MeshClusters* clusters = state.range(2) != 0 ? clusters_of(requested) : nullptr;
  const UvOptions opt = options(cull);
  UvGenerator generator;
  generator.use_simd(state.range(3) != 0);
  UvBuffer buffer;
  // Warm-up outside the timed loop: sizes the generator's scratch and the buffer once.
  if (!generator.generate(*mesh, ObjectTransform(), kEye, opt, buffer, {}, clusters)) {
    state.SkipWithError("generate failed");
    return;
  }
  for (auto _ : state) {
    const Status s = generator.generate(*mesh, ObjectTransform(), kEye, opt, buffer, {}, clusters);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(buffer.indices.data());
    benchmark::ClobberMemory();
  }

  const double in = static_cast<double>(mesh->triangle_count());
  const double iterations = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(mesh->triangle_count()));
  state.counters["in_tris_per_s"] = benchmark::Counter(in * iterations, benchmark::Counter::kIsRate);
  const UvStats& st = buffer.stats;
  const double kept = static_cast<double>(st.triangles_in - st.culled);
  state.counters["in_tris"] = in;
  state.counters["out_tris"] = static_cast<double>(st.triangles_out);
  state.counters["culled_frac"] = static_cast<double>(st.culled) / in;
  state.counters["clusters_skipped_frac"] =
      st.clusters > 0 ? static_cast<double>(st.clusters_skipped) / static_cast<double>(st.clusters) : 0.0;
  // Of the triangles that survived culling: how many straddled faces and went through the clipper.
  state.counters["clipped_frac"] = kept > 0.0 ? static_cast<double>(st.clipped) / kept : 0.0;

  const DirectionError* e = direction_error(requested, cull, buffer);
  if (!e) {
    state.SkipWithError("direction error failed");
    return;
  }
  state.counters["dir_err_affine_mean_texels"] = e->affine.mean_texels;
  state.counters["dir_err_affine_max_texels"] = e->affine.max_texels;
  state.counters["dir_err_proj_mean_texels"] = e->projective.mean_texels;
  state.counters["dir_err_proj_max_texels"] = e->projective.max_texels;
}

// Error-bounded refinement against none, in one run: the daemon's configuration (culling,
// clusters, SIMD) with max_direction_error = bound/100 texels of a face of `face` texels (0: off).
// On a mesh fine enough for the bound, the clusters' bound (uv_refine_bound.h) lets refinement split
// nothing and test nothing: compare the medians of bound:0 and bound:25.
//
//   ./build/bench/uv_generation_bench --benchmark_filter=BM_UvRefinement --benchmark_repetitions=7
//       --benchmark_report_aggregates_only=true   (one command line)
void BM_UvRefinement(benchmark::State& state) {
  const size_t requested = static_cast<size_t>(state.range(0));
  const Mesh* mesh = sphere(requested);
  const MeshClusters* clusters = mesh ? clusters_of(requested) : nullptr;
  if (!clusters) {
    state.SkipWithError("could not build the sphere");
    return;
  }
  UvOptions opt = options(true);
  opt.max_direction_error = static_cast<float>(state.range(1)) / 100.0f;
  opt.layout.face_size = static_cast<int>(state.range(2));
  UvGenerator generator;
  UvBuffer buffer;
  if (!generator.generate(*mesh, ObjectTransform(), kEye, opt, buffer, {}, clusters)) {
    state.SkipWithError("generate failed");
    return;
  }
  for (auto _ : state) {
    const Status s = generator.generate(*mesh, ObjectTransform(), kEye, opt, buffer, {}, clusters);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(buffer.indices.data());
    benchmark::ClobberMemory();
  }
  const UvStats& st = buffer.stats;
  state.counters["out_tris"] = static_cast<double>(st.triangles_out);
  state.counters["refined_tris"] = static_cast<double>(st.refined);
  state.counters["proven_frac"] =
      st.refined > 0 ? static_cast<double>(st.refine_proven) / static_cast<double>(st.triangles_in - st.culled) : 0.0;
}

// The reflection part alone: one lookup direction and face per vertex, what generate() does in its
// third pass. The gap to BM_UvGeneration is culling, clipping and the buffer writes.
void BM_ReflectionPass(benchmark::State& state) {
  const Mesh* mesh = sphere(static_cast<size_t>(state.range(0)));
  if (!mesh) {
    state.SkipWithError("could not build the sphere");
    return;
  }
  const size_t n = mesh->vertex_count();
  for (auto _ : state) {
    int faces = 0;
    for (size_t v = 0; v < n; ++v) {
      glm::vec3 r;
      if (lookup_direction(mesh->positions[v], mesh->normals[v], kEye, nullptr, r)) faces += face_index(select_face(r));
    }
    benchmark::DoNotOptimize(faces);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(n));
  state.counters["vertices"] = static_cast<double>(n);
}

// The memory-streaming bound: reading the mesh's indices and positions once, as a generator that
// had to look at every triangle would at least. UV generation per input triangle against this shows
// how far it is from the memory limit.
void BM_StreamIndicesAndPositions(benchmark::State& state) {
  const Mesh* mesh = sphere(static_cast<size_t>(state.range(0)));
  if (!mesh) {
    state.SkipWithError("could not build the sphere");
    return;
  }
  for (auto _ : state) {
    uint32_t index_sum = 0;
    for (uint32_t i : mesh->indices) index_sum += i;
    glm::vec3 position_sum(0.0f);
    for (const glm::vec3& p : mesh->positions) position_sum += p;
    benchmark::DoNotOptimize(index_sum);
    benchmark::DoNotOptimize(position_sum);
  }
  const double in = static_cast<double>(mesh->triangle_count());
  state.counters["in_tris_per_s"] =
      benchmark::Counter(in * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bytes"] = static_cast<double>(mesh->indices.size() * 4 + mesh->positions.size() * 12);
}

// The clipper alone on what a fine mesh sends it: small triangles (corner directions 0.003 apart)
// whose corners fall on two or three faces, 20 000 of them, seeded; the cost per clipped triangle
// that the generator's clipped count multiplies.
void BM_ClipStraddlingTriangle(benchmark::State& state) {
  static const std::vector<std::array<ClipCorner<float>, 3>> triangles = [] {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<std::array<ClipCorner<float>, 3>> out;
    while (out.size() < 20000) {
      const glm::vec3 c(u(rng), u(rng), u(rng));
      if (glm::length(c) < 0.2f) continue;
      std::array<ClipCorner<float>, 3> t;
      for (ClipCorner<float>& k : t) {
        const glm::vec3 d = glm::normalize(glm::normalize(c) + 0.003f * glm::vec3(u(rng), u(rng), u(rng)));
        k = {d, d, d};
      }
      const CubeFace f = select_face(t[0].direction);
      if (select_face(t[1].direction) != f || select_face(t[2].direction) != f) out.push_back(t);
    }
    return out;
  }();
  ClipResult<float> result;
  size_t i = 0, pieces = 0;
  for (auto _ : state) {
    clip_triangle(triangles[i], result);
    pieces += static_cast<size_t>(result.piece_count);
    i = i + 1 == triangles.size() ? 0 : i + 1;
    benchmark::DoNotOptimize(result.pieces.data());
  }
  state.counters["pieces_per_triangle"] = static_cast<double>(pieces) / static_cast<double>(state.iterations());
}

BENCHMARK(BM_UvGeneration)
    ->ArgNames({"tris", "cull", "clusters", "simd"})
    ->ArgsProduct({{1'000, 10'000, 100'000, 1'000'000, 10'000'000}, {0, 1}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

// The default sphere (4030 triangles) at the daemon's face size, and the fine spheres at the bench's.
BENCHMARK(BM_UvRefinement)
    ->ArgNames({"tris", "bound", "face"})
    ->ArgsProduct({{4'000}, {0, 5, 10, 25, 50, 100}, {256}})
    ->ArgsProduct({{100'000, 1'000'000}, {0, 10, 25}, {kFaceSize}})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_StreamIndicesAndPositions)
    ->ArgNames({"tris"})
    ->ArgsProduct({{100'000, 1'000'000, 10'000'000}})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_ReflectionPass)
    ->ArgNames({"tris"})
    ->ArgsProduct({{1'000, 10'000, 100'000, 1'000'000}})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_ClipStraddlingTriangle)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace envmap

BENCHMARK_MAIN();
