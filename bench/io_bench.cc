// Reading and writing a 640 × 480 organised xyz + rgb cloud (a rope on a table, with
// NaN holes) in every encoding, in bytes of file per second, beside reading the same
// file into memory (what `cat FILE > /dev/null` does) as the machine's ceiling.
// The bar (PCL 1.13's readers on such a cloud, median of 7, page cache warm): binary
// PCD 6.3 ms, binary_compressed PCD 13 ms, ASCII PCD 161 ms, binary PLY 52 ms.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <set>

#include "rope_scene.h"
#include "tangled/core/atomic_file.h"
#include "tangled/io/depth_image.h"
#include "tangled/io/point_cloud.h"

namespace tangled::io {
namespace {

namespace fs = std::filesystem;

const PointCloud& BenchCloud() {
  static const PointCloud cloud = [] {
    const testing::RopeScene scene = testing::MakeRopeScene(640, 480, 1);
    return CloudFromDepth(scene.depth, scene.camera, &scene.rgb);
  }();
  return cloud;
}

fs::path BenchDir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / "tangled_io_bench";
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// The file of `encoding`, e.g. /tmp/tangled_io_bench/binary.pcd, written once per run.
fs::path BenchFile(const std::string& extension, Encoding encoding) {
  static std::set<fs::path> written;
  const fs::path path = BenchDir() / (ToString(encoding) + extension);
  if (written.insert(path).second) WriteCloud(path, BenchCloud(), encoding);
  return path;
}

void BM_ReadIntoMemory(benchmark::State& state, std::string extension, Encoding encoding) {
  const fs::path path = BenchFile(extension, encoding);
  for (auto _ : state) benchmark::DoNotOptimize(ReadFile(path));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(path)));
}

void BM_Read(benchmark::State& state, std::string extension, Encoding encoding) {
  const fs::path path = BenchFile(extension, encoding);
  for (auto _ : state) {
    const PointCloud cloud = ReadCloud(path);
    if (cloud.size() != BenchCloud().size()) state.SkipWithError("wrong point count");
    benchmark::DoNotOptimize(cloud.xyz.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(path)));
}

void BM_Write(benchmark::State& state, std::string extension, Encoding encoding) {
  const fs::path reference = BenchFile(extension, encoding);
  const fs::path path = BenchDir() / ("written_" + reference.filename().string());
  for (auto _ : state) WriteCloud(path, BenchCloud(), encoding);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(path)));
}

#define TANGLED_IO_BENCH(name, ext, encoding)                                                          \
  BENCHMARK_CAPTURE(BM_ReadIntoMemory, name, ext, encoding)->Unit(benchmark::kMillisecond);         \
  BENCHMARK_CAPTURE(BM_Read, name, ext, encoding)->Unit(benchmark::kMillisecond);                   \
  BENCHMARK_CAPTURE(BM_Write, name, ext, encoding)->Unit(benchmark::kMillisecond)

TANGLED_IO_BENCH(pcd_binary, ".pcd", Encoding::kBinary);
TANGLED_IO_BENCH(pcd_binary_compressed, ".pcd", Encoding::kBinaryCompressed);
TANGLED_IO_BENCH(pcd_ascii, ".pcd", Encoding::kAscii);
TANGLED_IO_BENCH(ply_binary, ".ply", Encoding::kBinary);
TANGLED_IO_BENCH(ply_binary_big_endian, ".ply", Encoding::kBinaryBigEndian);
TANGLED_IO_BENCH(ply_ascii, ".ply", Encoding::kAscii);

}  // namespace
}  // namespace tangled::io
