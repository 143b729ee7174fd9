// The streamed sweep (issue 18, docs/SWEEP.md "Streaming") against the in-memory one: the same file
// bytes (binary MSH 4.1, VTU appended, Exodus II), linear and second-order (hex20, hex27), the same
// result, quality report and JSON report but for the times, and nothing written when a hex is
// inverted mid-stream or the output cannot stream.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/hex_stream_writer.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace rigidsweep {
namespace {

namespace fs = std::filesystem;

const fs::path kExamples = fs::path(RIGIDSWEEP_SOURCE_DIR) / "examples";

fs::path scratch_dir() {
  const fs::path d = fs::temp_directory_path() / ("rigidsweep_stream_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

SweepSpec example(const std::string& name, Index layers, std::optional<LayersMethod> method = std::nullopt) {
  SweepSpec spec = read_sweep_spec(kExamples / (name + ".json"));
  if (layers > 0) {
    spec.path.layers = layers;
    spec.path.layer_weights.clear();
  }
  if (method) spec.layers_method = *method;
  return spec;
}

MeshWriteOptions options_for(const fs::path& p) {
  MeshWriteOptions o;
  o.binary = true;
  o.vtu_encoding = VtuEncoding::appended;
  if (p.extension() == ".vtu") o.binary = false;
  return o;
}

void expect_same_check(const HexCheck& a, const HexCheck& b) {
  EXPECT_EQ(a.done, b.done);
  EXPECT_EQ(a.n_inverted, b.n_inverted);
  EXPECT_EQ(a.min_scaled_jacobian, b.min_scaled_jacobian);
  EXPECT_EQ(a.worst_hex, b.worst_hex);
  EXPECT_EQ(a.worst_layer, b.worst_layer);
  EXPECT_EQ(a.worst_centroid, b.worst_centroid);
  EXPECT_EQ(a.per_layer_min_sj, b.per_layer_min_sj);
  EXPECT_EQ(a.per_layer_mean_sj, b.per_layer_mean_sj);
  EXPECT_EQ(a.interior_layers_ok, b.interior_layers_ok);
  EXPECT_EQ(a.worst_interior_layer, b.worst_interior_layer);
  EXPECT_EQ(a.blend_skew, b.blend_skew);
  EXPECT_EQ(a.source_face_min_planar_sj, b.source_face_min_planar_sj);
  EXPECT_EQ(a.end_face_min_planar_sj, b.end_face_min_planar_sj);
}

void expect_same_quality(const QualityReport& a, const QualityReport& b) {
  EXPECT_EQ(a.n_elements, b.n_elements);
  EXPECT_EQ(a.n_inverted, b.n_inverted);
  for (Metric m : all_metrics) {
    EXPECT_EQ(a.stats(m).min, b.stats(m).min) << metric_name(m);
    EXPECT_EQ(a.stats(m).mean, b.stats(m).mean) << metric_name(m);
    EXPECT_EQ(a.stats(m).max, b.stats(m).max) << metric_name(m);
    EXPECT_EQ(a.stats(m).argmin, b.stats(m).argmin) << metric_name(m);
  }
  EXPECT_EQ(a.histogram.counts, b.histogram.counts);
  ASSERT_EQ(a.below.size(), b.below.size());
  for (std::size_t i = 0; i < a.below.size(); ++i) EXPECT_EQ(a.below[i].count, b.below[i].count);
  ASSERT_EQ(a.worst.size(), b.worst.size());
  for (std::size_t i = 0; i < a.worst.size(); ++i) {
    EXPECT_EQ(a.worst[i].id, b.worst[i].id);
    EXPECT_EQ(a.worst[i].layer, b.worst[i].layer);
    EXPECT_EQ(a.worst[i].centroid, b.worst[i].centroid);
    EXPECT_EQ(a.worst[i].sample, b.worst[i].sample);
  }
  ASSERT_EQ(a.layers.size(), b.layers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    EXPECT_EQ(a.layers[i].min_scaled_jacobian, b.layers[i].min_scaled_jacobian);
    EXPECT_EQ(a.layers[i].mean_scaled_jacobian, b.layers[i].mean_scaled_jacobian);
    EXPECT_EQ(a.layers[i].worst, b.layers[i].worst);
  }
  // Second order: the curved Jacobian at the Gauss points.
  EXPECT_EQ(a.curved.nodes_per_hex, b.curved.nodes_per_hex);
  if (a.curved.nodes_per_hex == 8) return;  // nothing measured (NaN)
  EXPECT_EQ(a.curved.ratio.count, b.curved.ratio.count);
  EXPECT_EQ(a.curved.ratio.min, b.curved.ratio.min);
  EXPECT_EQ(a.curved.ratio.mean, b.curved.ratio.mean);
  EXPECT_EQ(a.curved.ratio.max, b.curved.ratio.max);
  EXPECT_EQ(a.curved.ratio.argmin, b.curved.ratio.argmin);
  EXPECT_EQ(a.curved.ratio.argmax, b.curved.ratio.argmax);
  EXPECT_EQ(a.curved.n_nonpositive, b.curved.n_nonpositive);
  EXPECT_EQ(a.curved.nonpositive, b.curved.nonpositive);
}

void expect_same_high_order(const HighOrderReport& a, const HighOrderReport& b) {
  EXPECT_EQ(a.element, b.element);
  EXPECT_EQ(a.mid_edge_nodes, b.mid_edge_nodes);
  EXPECT_EQ(a.curved_edges, b.curved_edges);
  EXPECT_EQ(a.curved_faces, b.curved_faces);
  EXPECT_EQ(a.straightened_hexes, b.straightened_hexes);
  EXPECT_EQ(a.nonpositive_hexes, b.nonpositive_hexes);
  EXPECT_EQ(a.min_jacobian_ratio, b.min_jacobian_ratio);
}

/// Drops what two runs of one sweep do not share: the times.
void drop_times(nlohmann::json& j) {
  if (j.is_array())
    for (auto& v : j) drop_times(v);
  if (!j.is_object()) return;
  for (auto it = j.begin(); it != j.end();) {
    const std::string key = it.key();
    if (key == "times" || key == "seconds" || key.ends_with("_seconds")) {
      it = j.erase(it);
    } else {
      drop_times(*it);
      ++it;
    }
  }
}

/// The CLI's --report of a sweep, times left out.
std::string report_without_times(const SweepSpec& spec, const SweepResult& r, const QualityReport& q) {
  SweepReportContext context;
  context.quality = &q;
  nlohmann::json j = nlohmann::json::parse(sweep_report_json(spec, r, context));
  drop_times(j);
  return j.dump(1);
}

struct Case {
  std::string spec;
  Index layers;
  std::optional<LayersMethod> method;
  HexElement element = HexElement::hex8;
};

std::string label(const Case& c) {
  return fmt::format("{} with {} layers ({}), {}", c.spec, c.layers,
                     c.method ? std::string(to_string(*c.method)) : std::string("spec's method"),
                     hex_element_name(c.element));
}

/// Hands one streamed mesh on to several sinks (one sweep, every format).
struct Tee final : HexLayerSink {
  std::vector<HexLayerSink*> to;
  void begin(const HexStreamLayout& l) override {
    for (HexLayerSink* s : to) s->begin(l);
  }
  void nodes(Index k, std::span<const Vec3> x) override {
    for (HexLayerSink* s : to) s->nodes(k, x);
  }
  void hexes(const HexLayerBlock& b) override {
    for (HexLayerSink* s : to) s->hexes(b);
  }
  void end() override {
    for (HexLayerSink* s : to) s->end();
  }
};

// Streams `c` once to every streamed format and compares with the in-memory sweep written by
// write_hex_mesh(); `in_memory` gets the in-memory result.
void check_case(const Case& c, SweepResult* in_memory = nullptr) {
  SCOPED_TRACE(label(c));
  const fs::path dir = scratch_dir();
  SweepSpec spec = example(c.spec, c.layers, c.method);
  spec.element = c.element;
  const SweepResult mem = sweep(spec);
  const QualityReport mem_q = hex_quality_report(mem.mesh);
  std::vector<std::string> exts{".msh", ".vtu"};
  if (has_exodus_support()) exts.push_back(".exo");
  QualityReport q;
  SweepResult r;
  {
    std::vector<std::unique_ptr<HexStreamWriter>> writers;
    Tee tee;
    for (const std::string& ext : exts) {
      const fs::path ps = dir / ("str" + ext);
      writers.push_back(std::make_unique<HexStreamWriter>(ps, options_for(ps)));
      tee.to.push_back(writers.back().get());
    }
    r = Sweeper(spec).run(tee, &q);
    for (std::size_t i = 0; i < exts.size(); ++i)
      EXPECT_EQ(writers[i]->size(), fs::file_size(dir / ("str" + exts[i]))) << exts[i];
  }
  for (const std::string& ext : exts) {
    SCOPED_TRACE(ext);
    const fs::path pm = dir / ("mem" + ext), ps = dir / ("str" + ext);
    write_hex_mesh(pm, mem.mesh, options_for(pm));
    const std::string a = slurp(pm), b = slurp(ps);
    EXPECT_GT(a.size(), 1000u);
    EXPECT_TRUE(a == b) << "the streamed file differs (" << b.size() << " bytes against " << a.size() << ")";
    fs::remove(pm);
    fs::remove(ps);
  }
  EXPECT_TRUE(r.streamed);
  EXPECT_EQ(r.mesh.n_hexes(), 0);  // nothing of the mesh held
  EXPECT_EQ(r.n_hexes, mem.mesh.n_hexes());
  EXPECT_EQ(r.n_nodes, mem.mesh.n_nodes());
  EXPECT_EQ(r.layers_method, mem.layers_method);
  EXPECT_EQ(r.layers_tried, mem.layers_tried);
  ASSERT_EQ(r.layers.size(), mem.layers.size());
  for (std::size_t k = 0; k < r.layers.size(); ++k) {
    EXPECT_EQ(r.layers[k].stage.inverted_before, mem.layers[k].stage.inverted_before);
    EXPECT_EQ(r.layers[k].stage.min_quality, mem.layers[k].stage.min_quality);
    EXPECT_EQ(r.layers[k].stage.untangled, mem.layers[k].stage.untangled);
  }
  EXPECT_EQ(r.notes, mem.notes);
  EXPECT_EQ(r.ceiling.min_hex_sj, mem.ceiling.min_hex_sj);
  expect_same_check(r.hexes, mem.hexes);
  expect_same_quality(q, mem_q);
  expect_same_high_order(r.high_order, mem.high_order);
  EXPECT_EQ(report_without_times(spec, r, q), report_without_times(spec, mem, mem_q));
  fs::remove_all(dir);
  if (in_memory) *in_memory = mem;
}

TEST(Stream, SameBytesAsInMemoryOverTheExamples) {
  // Layer counts 1 (no interior layer), 2 (no interior hex layer) and more; every path type.
  for (const char* spec : {"sweep_circle_to_square", "sweep_revolve", "sweep_guide", "sweep_ring_to_square"})
    for (Index layers : {1, 2, 9}) check_case({spec, layers, std::nullopt});
}

TEST(Stream, SameBytesAsInMemoryForEveryLayersMethod) {
  // The twisted sweep folds the linear blend (automatic then takes the affine blend); the deform
  // layers are solved a second time by the stream, which must give the same bits.
  for (LayersMethod m :
       {LayersMethod::automatic, LayersMethod::linear, LayersMethod::affine_blend, LayersMethod::deform})
    check_case({"sweep_twist180", 6, m});
  check_case({"sweep_deep_star", 0, std::nullopt});
}

TEST(Stream, SecondOrderSameBytesAsInMemoryOverTheExamples) {
  // The mid nodes' numbering repeats layer by layer only from layer 1 on, and layer 1 is the first
  // to take its bottom plane from the layer below: 1, 2 and 9 layers cover each start and end.
  for (HexElement e : {HexElement::hex20, HexElement::hex27})
    for (const char* spec :
         {"sweep_circle_to_square", "sweep_revolve", "sweep_guide", "sweep_ring_to_square"})
      for (Index layers : {1, 2, 9}) {
        SweepResult mem;
        check_case({spec, layers, std::nullopt, e}, &mem);
        EXPECT_EQ(mem.mesh.nodes_per_hex, hex_element_nodes(e));  // the case is second order
      }
}

TEST(Stream, SecondOrderStraightenedAsInMemory) {
  // A revolve of 270° in one layer: the mid nodes on the arcs fold 250 of the 256 hexes at a Gauss
  // point, which go back to straight edges (their side faces and centres with them), as in memory.
  for (HexElement e : {HexElement::hex20, HexElement::hex27}) {
    SweepResult mem;
    check_case({"sweep_revolve", 1, std::nullopt, e}, &mem);
    EXPECT_GT(mem.high_order.straightened_hexes, 0u) << "the case straightens nothing";
    EXPECT_LT(mem.high_order.straightened_hexes, static_cast<std::size_t>(mem.mesh.n_hexes()));
    EXPECT_TRUE(std::any_of(mem.notes.begin(), mem.notes.end(), [](const std::string& n) {
      return n.find("kept straight") != std::string::npos;
    }));
  }
}

TEST(Stream, TheStreamedFileReadsBackAsTheMesh) {
  const fs::path dir = scratch_dir();
  const SweepSpec spec = example("sweep_circle_to_square", 5);
  const SweepResult mem = sweep(spec);
  for (const char* ext : {".msh", ".vtu"}) {
    const fs::path p = dir / (std::string("back") + ext);
    {
      HexStreamWriter w(p, options_for(p));
      Sweeper(spec).run(w);
    }
    const HexMesh back = read_hex_mesh(p);
    EXPECT_EQ(back.nodes, mem.mesh.nodes) << ext;
    EXPECT_EQ(back.hexes, mem.mesh.hexes) << ext;
    ASSERT_EQ(back.surfaces.size(), 3u) << ext;
    for (std::size_t g = 0; g < 3; ++g) {
      EXPECT_EQ(back.surfaces[g].name, mem.mesh.surfaces[g].name) << ext;
      EXPECT_EQ(back.surfaces[g].quads, mem.mesh.surfaces[g].quads) << ext;
    }
    EXPECT_EQ(back.layer, mem.mesh.layer) << ext;
  }
  fs::remove_all(dir);
}

TEST(Stream, ExodusByBlocksOfLayersHoldsTheSameMesh) {
  if (!has_exodus_support()) GTEST_SKIP() << "this build has no Exodus II support";
  const fs::path dir = scratch_dir();
  for (const char* name : {"sweep_circle_to_square", "sweep_ring_to_square"}) {
    SCOPED_TRACE(name);
    const SweepSpec spec = example(name, 4);
    const SweepResult mem = sweep(spec);
    write_hex_mesh(dir / "mem.exo", mem.mesh);
    {
      HexStreamWriter w(dir / "str.exo");
      Sweeper(spec).run(w);
    }
    // netCDF lays every variable at an offset fixed by the header, and the definitions are made in
    // the same order: the partial writes land where the whole ones did.
    EXPECT_TRUE(slurp(dir / "mem.exo") == slurp(dir / "str.exo"));
  }
  fs::remove_all(dir);
}

// A guide with a sharp bend: every layer is valid in its plane, but the hexes of the bend (layer 6
// of 12) fold, after six layers have been streamed.
SweepSpec folding_spec() {
  const std::string text = fmt::format(
      R"({{"source": {{"mesh": "{}"}}, "target": {{"loops": [[[-1,-1],[1,-1],[1,1],[-1,1]]]}},
          "path": {{"type": "guide", "points": [[0,0,0],[0,0,3],[0.3,0,3.05],[3,0,3.05]], "layers": 12}}}})",
      (kExamples / "disk_ogrid.msh").string());
  return parse_sweep_spec(text, "fold.json", kExamples);
}

TEST(Stream, AnInvertedHexMidStreamLeavesNoFileAndTheSameError) {
  const fs::path dir = scratch_dir();
  const SweepSpec spec = folding_spec();
  std::string in_memory;
  try {
    sweep(spec);
    FAIL() << "the folding sweep did not fail in memory";
  } catch (const NoValidResultError& e) {
    in_memory = e.what();
  }
  EXPECT_NE(in_memory.find("layer 6"), std::string::npos) << in_memory;
  for (const char* ext : {".msh", ".vtu"}) {
    const fs::path p = dir / (std::string("fold") + ext);
    try {
      HexStreamWriter w(p, options_for(p));
      Sweeper(spec).run(w);
      FAIL() << "the folding sweep did not fail streamed";
    } catch (const NoValidResultError& e) {
      EXPECT_EQ(std::string(e.what()), in_memory);
    }
    EXPECT_FALSE(fs::exists(p)) << ext;
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "a temporary was left behind";
  fs::remove_all(dir);
}

TEST(Stream, StoppedBetweenLayersItLeavesNoFile) {
  const fs::path dir = scratch_dir();
  SweepOptions o;
  int asked = 0;
  o.should_continue = [&asked] { return ++asked <= 3; };  // Ctrl-C during hex layer 2
  try {
    HexStreamWriter w(dir / "stop.msh", options_for(dir / "stop.msh"));
    Sweeper(example("sweep_circle_to_square", 8), o).run(w);
    FAIL() << "the stream did not stop";
  } catch (const NoValidResultError& e) {
    EXPECT_NE(std::string(e.what()).find("hex layer 3 of 8"), std::string::npos) << e.what();
  }
  EXPECT_EQ(asked, 4);
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(Stream, WhatCannotStreamIsRefusedBeforeAnythingIsWritten) {
  const fs::path dir = scratch_dir();
  MeshWriteOptions ascii;
  for (const char* name : {"a.vtk", "a.inp"}) {
    EXPECT_FALSE(hex_stream_refusal(dir / name, options_for(dir / name)).empty()) << name;
    EXPECT_THROW(HexStreamWriter(dir / name, options_for(dir / name)), InvalidInputError) << name;
  }
  EXPECT_EQ(hex_stream_refusal(dir / "a.exo", {}).empty(), has_exodus_support());
  EXPECT_THROW(HexStreamWriter(dir / "a.msh", ascii), InvalidInputError);
  MeshWriteOptions v22 = options_for(dir / "a.msh");
  v22.msh_version = 22;
  EXPECT_THROW(HexStreamWriter(dir / "a.msh", v22), InvalidInputError);
  MeshWriteOptions zipped = options_for(dir / "a.vtu");
  zipped.compress = true;
  EXPECT_THROW(HexStreamWriter(dir / "a.vtu", zipped), InvalidInputError);
  EXPECT_TRUE(hex_stream_refusal(dir / "a.msh", options_for(dir / "a.msh")).empty());
  EXPECT_TRUE(hex_stream_refusal(dir / "a.vtu", options_for(dir / "a.vtu")).empty());
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(Stream, TheWriterRefusesLayersOutOfOrder) {
  const fs::path dir = scratch_dir();
  {
    HexStreamWriter w(dir / "x.msh", options_for(dir / "x.msh"));
    HexStreamLayout l;
    l.nodes_per_layer = 4;
    l.hex_layers = 2;
    l.hexes_per_layer = 1;
    w.begin(l);
    const std::vector<Vec3> x(4, Vec3::Zero());
    EXPECT_THROW(w.nodes(1, x), InvalidInputError);  // layer 0 first
    w.nodes(0, x);
    EXPECT_THROW(w.end(), InvalidInputError);  // layers missing
    std::vector<Vec3> bad(4, Vec3::Zero());
    bad[2].x() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(w.nodes(1, bad), InvalidMeshError);
  }
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rigidsweep
