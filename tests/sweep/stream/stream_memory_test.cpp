// A streamed 20M-hex sweep (issue 18): a 20,020-quad grid over 1000 layers to binary MSH through the
// CLI, its peak memory measured (wait4's ru_maxrss of the child) against the same sweep over 200
// layers. Streamed, the peak does not grow with the layers; in memory 20M hexes take over 2 GiB.
// The same for second-order hexes (hex20): a smaller grid over 60 and 300 layers, whose mid nodes
// are placed and checked layer by layer.
// Labelled `heavy` (about 30 s and 2.6 GB of disk for a moment): the asan stage skips it.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <string>
#include <vector>

extern char** environ;

namespace rigidsweep {
namespace {

namespace fs = std::filesystem;

struct ChildRun {
  int exit_code = -1;
  double peak_mib = 0.0;
};

ChildRun run_cli(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return {};
  int status = 0;
  rusage u{};
  if (wait4(pid, &status, 0, &u) != pid) return {};
  ChildRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peak_mib = static_cast<double>(u.ru_maxrss) / 1024.0;
  return r;
}

TEST(StreamMemory, TwentyMillionHexesInAFewLayersOfMemory) {
  const fs::path dir = fs::temp_directory_path() / ("rigidsweep_stream_memory_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Index nx = 140, ny = 143;  // 20,020 quads, 20,304 nodes
  write_poly_mesh(dir / "grid.msh", make_grid(nx, ny));
  ChildRun runs[2];
  const Index layer_counts[2] = {200, 1000};
  for (int i = 0; i < 2; ++i) {
    const fs::path spec = dir / fmt::format("spec{}.json", layer_counts[i]);
    std::ofstream(spec) << fmt::format(
        R"({{"source": {{"mesh": "grid.msh"}}, "target": {{"loops": [[[-0.1,-0.1],[1.1,-0.1],[1.1,1.1],[-0.1,1.1]]]}},
            "path": {{"type": "extrude", "direction": [0,0,1], "length": 5.0, "layers": {}}},
            "projection": "affine", "layers_method": "linear"}})",
        layer_counts[i]);
    const fs::path out = dir / "out.msh";
    runs[i] = run_cli({RIGIDSWEEP_CLI, "sweep", spec.string(), "-o", out.string(), "--stream", "-q"});
    ASSERT_EQ(runs[i].exit_code, 0) << layer_counts[i] << " layers";
    // Binary MSH 4.1: 32 bytes a node, 72 a hex, 40 a face quad, 12 per element per cell array.
    const std::uintmax_t hexes = static_cast<std::uintmax_t>(nx * ny * layer_counts[i]);
    EXPECT_GT(fs::file_size(out), hexes * (72 + 24));
    fs::remove(out);
  }
  RecordProperty("peak_mib_200_layers", std::to_string(runs[0].peak_mib));
  RecordProperty("peak_mib_1000_layers", std::to_string(runs[1].peak_mib));
  // Five times the layers, the same few layers in memory: within a few MiB (allocator noise).
  EXPECT_LT(runs[1].peak_mib, runs[0].peak_mib + 8.0)
      << "peak " << runs[0].peak_mib << " MiB at 200 layers, " << runs[1].peak_mib << " MiB at 1000";
  // The source face and a few layers: far below the 20M hexes' own 1.2 GiB of connectivity.
  EXPECT_LT(runs[1].peak_mib, 256.0);
  fs::remove_all(dir);
}

TEST(StreamMemory, SecondOrderHexesDoNotGrowWithTheLayers) {
  const fs::path dir =
      fs::temp_directory_path() / ("rigidsweep_stream_memory2_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Index nx = 40, ny = 50;  // 2,000 quads: 120,000 and 600,000 hex20
  write_poly_mesh(dir / "grid.msh", make_grid(nx, ny));
  ChildRun runs[2];
  const Index layer_counts[2] = {60, 300};
  for (int i = 0; i < 2; ++i) {
    const fs::path spec = dir / fmt::format("spec{}.json", layer_counts[i]);
    std::ofstream(spec) << fmt::format(
        R"({{"source": {{"mesh": "grid.msh"}}, "target": {{"loops": [[[-0.1,-0.1],[1.1,-0.1],[1.1,1.1],[-0.1,1.1]]]}},
            "path": {{"type": "revolve", "axis_point": [-1,0,0], "axis_direction": [0,1,0], "angle_deg": 90,
                      "layers": {}}},
            "projection": "affine", "layers_method": "linear", "element": "hex20"}})",
        layer_counts[i]);
    const fs::path out = dir / "out.msh";
    runs[i] = run_cli({RIGIDSWEEP_CLI, "sweep", spec.string(), "-o", out.string(), "--stream", "-q"});
    ASSERT_EQ(runs[i].exit_code, 0) << layer_counts[i] << " layers";
    // hex20: a record of 21 tags, and about 4 nodes (32 bytes each) per hex.
    const std::uintmax_t hexes = static_cast<std::uintmax_t>(nx * ny * layer_counts[i]);
    EXPECT_GT(fs::file_size(out), hexes * (168 + 4 * 32));
    fs::remove(out);
  }
  RecordProperty("peak_mib_60_layers", std::to_string(runs[0].peak_mib));
  RecordProperty("peak_mib_300_layers", std::to_string(runs[1].peak_mib));
  EXPECT_LT(runs[1].peak_mib, runs[0].peak_mib + 8.0)
      << "peak " << runs[0].peak_mib << " MiB at 60 layers, " << runs[1].peak_mib << " MiB at 300";
  // In memory the 600k hex20 would hold 2.5M nodes and 27 indices a hex: several hundred MiB.
  EXPECT_LT(runs[1].peak_mib, 128.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rigidsweep
