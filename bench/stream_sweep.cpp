// The streamed sweep against the in-memory one (docs/BENCHMARKS.md "Streaming"): an nx × ny quad
// grid projected onto a larger square and extruded over L layers, written to binary MSH 4.1, with
// the time, the peak memory (getrusage) and the resident memory as the layers go by. One mode per
// process, since a process's peak memory only grows; bench/stream_sweep.sh runs both side by side.
// ELEMENT (hex8 by default, or hex20 / hex27) makes second-order hexes, their mid nodes placed and
// checked at the Gauss points layer by layer when streamed, over the whole mesh in memory.
//   bench_stream_sweep stream|memory NX NY LAYERS OUT_DIR [ELEMENT]
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <rigidsweep/io/hex_stream_writer.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/high_order.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <string>

#include "util/peak_memory.hpp"

using namespace rigidsweep;

namespace {

double rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0.0;
}

/// Passes everything on, and notes the resident memory every tenth of the layers.
struct Watch final : HexLayerSink {
  HexLayerSink& to;
  Index every = 1;
  explicit Watch(HexLayerSink& s) : to(s) {}
  void begin(const HexStreamLayout& l) override {
    every = std::max<Index>(1, l.hex_layers / 10);
    to.begin(l);
  }
  void nodes(Index k, std::span<const Vec3> x) override { to.nodes(k, x); }
  void hexes(const HexLayerBlock& b) override {
    to.hexes(b);
    if (b.layer % every == 0) fmt::print("    layer {:>6}: resident {:8.1f} MiB\n", b.layer, rss_mib());
  }
  void end() override { to.end(); }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6 && argc != 7) {
    fmt::print(stderr, "usage: bench_stream_sweep stream|memory NX NY LAYERS OUT_DIR [hex8|hex20|hex27]\n");
    return 1;
  }
  const std::string mode = argv[1];
  const Index nx = std::atoi(argv[2]), ny = std::atoi(argv[3]), layers = std::atoi(argv[4]);
  const std::filesystem::path out = std::filesystem::path(argv[5]) / fmt::format("bench_stream_{}.msh", mode);
  SweepSpec spec;
  spec.source.mesh = make_grid(nx, ny, Vec2(0.0, 0.0), Vec2(1.0, 1.0));
  spec.target.loops = {{Vec2(-0.1, -0.1), Vec2(1.1, -0.1), Vec2(1.1, 1.1), Vec2(-0.1, 1.1)}};
  spec.path.length = 5.0;
  spec.path.layers = layers;
  spec.layers_method = LayersMethod::linear;
  spec.element = argc == 7 ? parse_hex_element(argv[6]) : HexElement::hex8;
  MeshWriteOptions o;
  o.binary = true;
  const auto t0 = std::chrono::steady_clock::now();
  Sweeper sweeper(spec);
  sweeper.projection();
  const double before = util::peak_rss_mib();
  SweepResult r;
  QualityReport q;
  double write = 0.0;
  if (mode == "stream") {
    HexStreamWriter w(out, o);
    Watch watch(w);
    r = sweeper.run(watch, &q);
    write = r.times.write;
  } else {
    r = sweeper.run();
    q = hex_quality_report(r.mesh);
    const auto w0 = std::chrono::steady_clock::now();
    write_hex_mesh(out, r.mesh, o);
    write = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto bytes = std::filesystem::file_size(out);
  std::filesystem::remove(out);
  fmt::print(
      "{:<6} {} {:>7} quads x {:>5} layers = {:>10} hexes, {:>10} nodes: wall {:7.1f} s (project {:.1f}, "
      "layers {:.1f}, hexes "
      "{:.1f}, check {:.1f}, write {:.1f}), file {:.2f} GiB, peak {:.0f} MiB (after the projection {:.0f}), "
      "min SJ {:.4f}\n",
      mode, hex_element_name(spec.element), nx * ny, layers, r.n_hexes, r.n_nodes, wall, r.times.projection,
      r.times.layers, r.times.assembly, r.times.check, write,
      static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0), util::peak_rss_mib(), before,
      q.scaled_jacobian.min);
}
