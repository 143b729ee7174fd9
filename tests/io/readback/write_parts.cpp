// Writes partitioned samples (.pvtu, partitioned MSH 4.1, Exodus Nemesis) of one mesh split into
// parts, the unpartitioned mesh, and parts.json describing what each part holds (split_mesh's view),
// for tests/io/readback_parts.py (VTK's, Gmsh's, meshio's and netCDF4's own readers).
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/io/partitioned.hpp>

#include "../io_samples.hpp"

using namespace rigidsweep;
namespace fs = std::filesystem;

namespace {

template <class V>
std::string list(const V& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{}", i ? ", " : "", v[i]);
  return s + "]";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_FOLDER\n", argv[0]);
    return 2;
  }
  const fs::path dir = argv[1];
  fs::remove_all(dir);
  fs::create_directories(dir);
  try {
    const int n_parts = 3;
    const HexMesh mesh = rstest::two_block_box(6, 4, 3);
    // Parts by columns of hexes (i = e mod 6 in 0-1, 2-3, 4-5), so each part touches its neighbours.
    std::vector<int> part_of(mesh.hexes.size());
    for (std::size_t e = 0; e < part_of.size(); ++e) part_of[e] = static_cast<int>(e % 6) / 2;
    const std::vector<MeshPart> parts = split_mesh(mesh, part_of, n_parts);
    write_hex_mesh(dir / "full.msh", mesh);
    MeshWriteOptions appended;
    appended.vtu_encoding = VtuEncoding::appended;
    appended.compress = true;
    MeshWriteOptions binary;
    binary.binary = true;
    write_partitioned(dir / "parts.pvtu", parts);
    write_partitioned(dir / "parts_appended.pvtu", parts, appended);
    write_partitioned(dir / "parts.msh", parts);
    write_partitioned(dir / "parts_binary.msh", parts, binary);
    const bool exo = has_exodus_support();
    if (exo) write_partitioned(dir / "parts.exo", parts);
    std::ofstream js(dir / "parts.json");
    js << "{\n";
    js << fmt::format(" \"n_parts\": {}, \"n_nodes\": {}, \"n_hexes\": {}, \"exodus\": {},\n", n_parts,
                      mesh.nodes.size(), mesh.hexes.size(), exo ? "true" : "false");
    js << " \"groups\": [";
    for (std::size_t g = 0; g < mesh.surfaces.size(); ++g)
      js << fmt::format("{}[\"{}\", {}]", g ? ", " : "", mesh.surfaces[g].name,
                        mesh.surfaces[g].quads.size());
    js << "],\n \"blocks\": " << fmt::format("[\"{}\", \"{}\"]", mesh.block_names[0], mesh.block_names[1])
       << ",\n \"parts\": [\n";
    for (const MeshPart& p : parts) {
      std::vector<std::size_t> quads;
      for (const FaceGroup& g : p.mesh.surfaces) quads.push_back(g.quads.size());
      std::vector<std::string> shared;
      for (const auto& [v, o] : p.shared_nodes) shared.push_back(fmt::format("[{}, {}]", v, o));
      std::vector<std::size_t> block_hexes(2, 0);
      for (Index b : p.mesh.block) ++block_hexes[static_cast<std::size_t>(b)];
      js << fmt::format(
          "  {{\"files\": {{\"pvtu\": \"{}\", \"msh\": \"{}\", \"exo\": \"{}\"}}, \"nodes\": {}, \"hexes\": "
          "{}, "
          "\"quads\": {}, \"block_hexes\": {}, \"global_node\": {}, \"global_hex\": {}, \"shared\": "
          "[{}]}}{}\n",
          part_paths(dir / "parts.pvtu", p.part, n_parts)[0].filename().string(),
          part_paths(dir / "parts.msh", p.part, n_parts)[0].filename().string(),
          part_paths(dir / "parts.exo", p.part, n_parts)[0].filename().string(), p.mesh.nodes.size(),
          p.mesh.hexes.size(), list(quads), list(block_hexes), list(p.global_node), list(p.global_hex),
          fmt::join(shared, ", "), p.part + 1 < n_parts ? "," : "");
    }
    js << " ]\n}\n";
  } catch (const Error& e) {
    std::fprintf(stderr, "write_parts: %s\n", e.what());
    return 1;
  }
  return 0;
}
