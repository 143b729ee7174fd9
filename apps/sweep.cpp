// `rigidsweep sweep SPEC.json -o OUT [--report R.json]` (docs/SWEEP.md, docs/CLI.md): builds an
// all-hex mesh by sweeping a source face onto a target outline along a path.
#include <fmt/format.h>

#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/hex_stream_writer.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#ifdef RIGIDSWEEP_HAVE_GMSH
#include <rigidsweep/sweep/outline_mesher.hpp>
#endif

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "cad_cli.hpp"
#include "cli_common.hpp"
#include "subcommands.hpp"

namespace rigidsweep::cli {
namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string spec;
  std::string output;
  std::string report;
  std::string projection;
  std::string layers_method;
  int layers = 0;
  double twist_deg = 0.0;
  int msh_version = 41;
  bool binary = false;
  MeshWriteOptions write;  // the .vtu flags (cli_common)
  bool quiet = false;
  double size = 0.0;
  bool dry_run = false;
  bool no_optimize = false;
  bool no_slide = false;
  bool no_cad_names = false;
  bool stream = false;
  int order = 1;
  std::string element;
};

/// --order / --element on top of the spec's element (the same rules as the spec's keys).
HexElement element_override(const CLI::App& sub, const SweepArgs& a, HexElement from_spec) {
  return cli::element_override(sub, a.order, a.element, from_spec);
}

bool given_size(const CLI::App& sub) {
  return sub.count("--size") > 0;
}

/// The spec's text, to tell a CAD spec from a path spec; "" if it cannot be read (the spec reader
/// then says why, in its own words).
std::string read_spec_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string stage_line(const StageReport& s) {
  std::string line = s.method;
  if (s.iterations > 0)
    line += fmt::format(", {} iterations{}", s.iterations, s.converged ? "" : " (not converged)");
  if (s.inverted_before > 0)
    line += fmt::format(", {} inverted -> untangled ({} outer iterations, {} local moves, {:.3f} s)",
                        s.inverted_before, s.untangle_iterations, s.untangle_local_moves, s.untangle_seconds);
  else
    line += ", nothing inverted";
  line += fmt::format(", min planar SJ {}", short_number(s.min_quality));
  return line;
}

void print_summary(const SweepArgs& a, const SweepSpec& spec, const SweepResult& r, const QualityReport& q,
                   double read_seconds, double write_seconds) {
  Index nb = static_cast<Index>(r.correspondence.boundary_nodes.size());
  fmt::print("rigidsweep sweep: {}\n", a.spec);
  fmt::print("  source        {} nodes, {} quads, {} boundary nodes in {} loop{}\n", r.source.n_vertices(),
             r.source.n_faces(), nb, r.correspondence.loops.size(),
             r.correspondence.loops.size() == 1 ? "" : "s");
  fmt::print("  path          {}, {} layers{}\n", to_string(spec.path.type),
             r.n_hexes / std::max<Index>(1, r.source.n_faces()),
             spec.path.twist_deg != 0.0 ? fmt::format(", twist {}°", short_number(spec.path.twist_deg)) : "");
  fmt::print("  corners       {}\n", r.correspondence.corners.empty()
                                         ? std::string("none")
                                         : fmt::format("{} matched", r.correspondence.corners.size()));
  for (std::size_t i = 0; i < r.correspondence.corners.size(); ++i) {
    const CornerReport& c = r.correspondence.corners[i];
    std::string bound;
    if (c.target_vertex >= 0 && i < r.corner_quality.size()) {
      const CornerQuality& cq = r.corner_quality[i];
      bound = fmt::format("; k {}, θ/k {:.1f}°, ceiling {:.3f}, reached {:.3f}", cq.k, cq.theta_over_k_deg,
                          cq.ceiling, cq.achieved);
    }
    fmt::print("    loop {}: {} [{}]{}\n", c.loop, c.note, to_string(c.how), bound);
  }
  fmt::print("  projection    {}\n", stage_line(r.projection));
  if (r.projection.shape_ran) {
    const ShapeResult& h = r.projection.shape;
    fmt::print(
        "  shape         min planar SJ {:.4f} -> {:.4f}, mean {:.4f} -> {:.4f}, {} passes, {} moves{}, "
        "{:.3f} s\n",
        h.min_sj_before, h.min_sj_after, h.mean_sj_before, h.mean_sj_after, h.passes, h.moves,
        r.projection.shape_slide ? fmt::format(", {} boundary nodes sliding", h.sliding_vertices)
                                 : std::string(", boundary fixed"),
        h.seconds);
  }
  if (r.hexes.done)
    fmt::print(
        "  ceiling       corners allow {:.3f}, source face {:.3f}: bound {:.3f}, hexes reach {:.3f}{}\n",
        r.ceiling.worst_corner_ceiling, r.ceiling.source_min_sj, r.ceiling.bound, r.ceiling.min_hex_sj,
        r.ceiling.within ? "" : " (" + r.ceiling.reason + ")");
  Index layer_inverted = 0, layer_untangled = 0;
  for (const LayerReport& l : r.layers) {
    layer_inverted += l.stage.inverted_before;
    layer_untangled += l.stage.untangled ? 1 : 0;
  }
  std::string tried;
  for (LayersMethod m : r.layers_tried) tried += (tried.empty() ? "" : " -> ") + std::string(to_string(m));
  fmt::print("  layers        {} (tried {}), {} interior layer{} untangled ({} elements were inverted)\n",
             to_string(r.layers_method), tried, layer_untangled, layer_untangled == 1 ? "" : "s",
             layer_inverted);
  fmt::print("  hexes         {} hexes, {} nodes, inverted {}{}\n", r.n_hexes, r.n_nodes, q.n_inverted,
             r.streamed ? ", streamed layer by layer" : "");
  fmt::print("  quality       scaled Jacobian min {} mean {}", short_number(q.scaled_jacobian.min),
             short_number(q.scaled_jacobian.mean));
  for (const ThresholdCount& t : q.below) fmt::print(", < {:g}: {}", t.threshold, t.count);
  fmt::print("\n");
  if (q.curved.nodes_per_hex > 8)
    fmt::print(
        "  second order  hex{}: {} curved mid-edge nodes, Gauss-point det J min/max ratio {} (hex {}), "
        "{} with det J <= 0, {} straightened\n",
        q.curved.nodes_per_hex, r.high_order.curved_edges, short_number(q.curved.ratio.min),
        q.curved.ratio.argmin, q.curved.n_nonpositive, r.high_order.straightened_hexes);
  if (!q.worst.empty()) {
    const WorstElement& w = q.worst.front();
    fmt::print("  worst hex     {} (layer {}) at ({:.4g}, {:.4g}, {:.4g}), SJ {}\n", w.id, w.layer,
               w.centroid.x(), w.centroid.y(), w.centroid.z(), short_number(w.scaled_jacobian));
  }
  for (const std::string& n : r.notes) fmt::print("  note          {}\n", n);
  fmt::print(
      "  time          read {:.3f} s, mesh {:.3f} s, match {:.3f} s, project {:.3f} s, layers {:.3f} s, "
      "hexes {:.3f} s, check {:.3f} s, write {:.3f} s\n",
      read_seconds, r.times.meshing, r.times.correspondence, r.times.projection, r.times.layers,
      r.times.assembly, r.times.check, write_seconds);
  fmt::print("  wrote         {}{}\n", a.output, a.report.empty() ? "" : ", " + a.report);
}

/// Rethrows the library exception being handled with "FILE: " in front, keeping its type (and
/// so its exit code): a stage's message names the element, the file is the spec.
[[noreturn]] void rethrow_naming(const std::string& file) {
  const auto named = [&](const char* what) {
    const std::string_view w(what);
    return w.substr(0, file.size() + 1) == file + ":" ? std::string(w) : file + ": " + std::string(w);
  };
  try {
    throw;
  } catch (const ParseError&) {
    throw;  // already FILE:LINE
  } catch (const InvalidMeshError& e) {
    throw InvalidMeshError(named(e.what()), e.element(), e.vertex());
  } catch (const HandleError& e) {
    throw HandleError(named(e.what()));
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(named(e.what()));
  } catch (const SolverError& e) {
    throw SolverError(named(e.what()));
  } catch (const NoValidResultError& e) {
    throw NoValidResultError(named(e.what()), e.element());
  } catch (const IoError& e) {
    throw IoError(named(e.what()));
  }
}

/// Counts the inverted hexes (refusing any: never write one silently), then writes the mesh and,
/// with --report, the report, all or nothing. \returns the quality report and the write time.
template <class WriteReport>
std::pair<QualityReport, double> check_and_write(const SweepArgs& a, const HexMesh& mesh, double read_seconds,
                                                 const std::string& spec_file, WriteReport&& write_report) {
  QualityReport quality = hex_quality_report(mesh);
  if (quality.n_inverted > 0)
    throw NoValidResultError(fmt::format("{} hexes are inverted; nothing was written", quality.n_inverted),
                             quality.worst.empty() ? -1 : quality.worst.front().id);
  if (quality.curved.n_nonpositive > 0)
    throw NoValidResultError(
        fmt::format("{} second-order hexes have det J <= 0 at a Gauss point (the first: hex {}); nothing was "
                    "written",
                    quality.curved.n_nonpositive, quality.curved.nonpositive.front()),
        quality.curved.nonpositive.front());
  const Stopwatch write_clock;
  StagedOutputs staged;
  MeshWriteOptions write_options = a.write;
  write_options.msh_version = a.msh_version;
  write_options.binary = a.binary;
  staged.write(a.output, [&](const fs::path& p) { write_hex_mesh(p, mesh, write_options); });
  if (!a.report.empty()) {
    SweepReportContext context;
    context.version = RIGIDSWEEP_VERSION;
    context.spec_file = spec_file;
    context.output_file = a.output;
    context.read_seconds = read_seconds;
    context.write_seconds = write_clock.seconds();
    context.quality = &quality;
    staged.write(a.report, [&](const fs::path& p) { write_report(p, context); });
  }
  throw_if_interrupted();
  staged.commit_all();
  return {std::move(quality), write_clock.seconds()};
}

#ifdef RIGIDSWEEP_HAVE_GMSH
/// The faces of a volume for the summary: "12" or "12 ('top')" when the face has a name of its own.
std::string face_text(const CadTopology& topo, int f) {
  const CadFace& face = topo.faces.at(f);
  return face.name == fmt::format("surface_{}", f) ? std::to_string(f)
                                                   : fmt::format("{} ('{}')", f, face.name);
}

void print_classification(const CadClassification& cls) {
  fmt::print("  model         {} volume{}, {} faces, size {} (model {})\n", cls.topology.volumes.size(),
             cls.topology.volumes.size() == 1 ? "" : "s", cls.topology.faces.size(), short_number(cls.size),
             short_number(cls.topology.model_size));
  for (std::size_t i = 0; i < cls.volumes.size(); ++i) {
    const CadVolumeClass& c = cls.volumes[i];
    if (!c.sweepable) {
      fmt::print("  volume {} '{}': NOT SWEEPABLE: {}\n", c.volume, c.name, c.reason);
      continue;
    }
    std::string link;
    int bands = 0;
    for (const LinkingFace& l : c.linking) {
      if (!link.empty()) link += ' ';
      link += face_text(cls.topology, l.face);
      bands = std::max(bands, l.band + 1);
    }
    if (bands > 1) link += fmt::format(" (in {} bands along the sweep)", bands);
    fmt::print("  volume {} '{}': source {}, target {}, linking {}; {} layers{}{}\n", c.volume, c.name,
               face_text(cls.topology, c.source), face_text(cls.topology, c.target), link, cls.layers[i],
               c.chosen_by_user ? " (faces chosen by the spec)" : "",
               c.candidates > 1 ? fmt::format(" ({} possible pairs)", c.candidates) : "");
  }
}
#endif

void run_cad_sweep(const CLI::App& sub, const SweepArgs& a, const fs::path& spec_path, bool from_json) {
  const Stopwatch read_clock;
  CadSweepSpec spec;
  if (from_json)
    spec = read_cad_sweep_spec(spec_path);
  else
    spec.file = a.spec;
  if (a.stream)
    throw CliError("--stream applies to a spec with a path (one volume), not to a CAD sweep; drop --stream");
  // The CAD flags are bound as rigidsweep-mpi binds them (apps/cad_cli.cpp).
  bind_cad_flags(sub,
                 CadFlags{a.projection, a.layers_method, a.layers, a.size, a.no_optimize, a.no_slide,
                          a.no_cad_names, a.order, a.element},
                 spec);
  const double read_seconds = read_clock.seconds();
#ifndef RIGIDSWEEP_HAVE_GMSH
  (void)read_seconds;
  throw InvalidInputError(fmt::format(
      "{}: sweeping a CAD file needs the Gmsh module, and this build has none (rebuild with the Gmsh SDK, "
      "RIGIDSWEEP_WITH_GMSH)",
      spec.file));
#else
  if (a.dry_run) {
    const CadClassification cls = classify_cad(spec);
    fmt::print("rigidsweep sweep --dry-run: {}\n", spec.file);
    print_classification(cls);
    if (!a.report.empty()) {
      StagedOutputs staged;
      staged.write(a.report, [&](const fs::path& p) {
        AtomicFile f(p);
        f.stream() << cad_classification_json(cls);
        f.commit();
      });
      staged.commit_all();
    }
    for (const CadVolumeClass& c : cls.volumes)
      if (!c.sweepable)
        throw InvalidInputError(
            fmt::format("{}: volume {} ('{}') cannot be swept: {}", spec.file, c.volume, c.name, c.reason));
    return;
  }
  spec.deform.on_iteration = [](const IterationInfo&) { return !interrupt_requested(); };
  spec.untangle.should_continue = [](const UntangleProgress&) { return !interrupt_requested(); };
  CadSweepResult result;
  try {
    result = sweep_cad(spec);
  } catch (const Error&) {
    throw_if_interrupted();
    throw;
  }
  throw_if_interrupted();
  const auto [quality, write_seconds] =
      check_and_write(a, result.mesh, read_seconds, from_json ? a.spec : "",
                      [&](const fs::path& p, const SweepReportContext& context) {
                        write_cad_sweep_report(p, spec, result, context);
                      });
  if (a.quiet) return;
  fmt::print("rigidsweep sweep: {}\n", spec.file);
  print_classification(result.classification);
  for (const CadVolumeReport& v : result.volumes)
    fmt::print("  volume '{}'  {} quads ({}) x {} layers = {} hexes; projection {}; min SJ {}\n",
               v.classification.name, v.source_quads, v.source_mesh, v.layers, v.hexes,
               stage_line(v.projection), short_number(v.min_scaled_jacobian));
  for (const CadVolumeReport& v : result.volumes)
    for (const std::string& n : v.notes)
      fmt::print("  note          volume '{}': {}\n", v.classification.name, n);
  fmt::print("  hexes         {} hexes, {} nodes, inverted {}\n", result.mesh.n_hexes(),
             result.mesh.n_nodes(), quality.n_inverted);
  fmt::print("  quality       scaled Jacobian min {} mean {}", short_number(quality.scaled_jacobian.min),
             short_number(quality.scaled_jacobian.mean));
  for (const ThresholdCount& t : quality.below) fmt::print(", < {:g}: {}", t.threshold, t.count);
  fmt::print("\n");
  if (quality.curved.nodes_per_hex > 8)
    fmt::print(
        "  second order  hex{}: {} mid-edge and {} mid-face nodes on the CAD, Gauss-point det J "
        "min/max ratio {}, {} with det J <= 0, {} straightened\n",
        quality.curved.nodes_per_hex, result.high_order.curved_edges, result.high_order.curved_faces,
        short_number(quality.curved.ratio.min), quality.curved.n_nonpositive,
        result.high_order.straightened_hexes);
  if (!quality.worst.empty()) {
    const WorstElement& w = quality.worst.front();
    const Index b = result.mesh.block.empty() ? 0 : result.mesh.block[static_cast<std::size_t>(w.id)];
    fmt::print("  worst hex     {} (volume '{}', layer {}) at ({:.4g}, {:.4g}, {:.4g}), SJ {}\n", w.id,
               result.classification.volumes[static_cast<std::size_t>(b)].name, w.layer, w.centroid.x(),
               w.centroid.y(), w.centroid.z(), short_number(w.scaled_jacobian));
  }
  const CadSweepTimes& t = result.times;
  fmt::print(
      "  time          import {:.3f} s, classify {:.3f} s, surface mesh {:.3f} s, linking {:.3f} s, project "
      "{:.3f} s, layers {:.3f} s, hexes {:.3f} s, check {:.3f} s, write {:.3f} s ({:.0f}% inside Gmsh)\n",
      t.import, t.classify, t.surface_meshing, t.linking, t.projection, t.layers, t.assembly, t.check,
      write_seconds, t.total > 0.0 ? 100.0 * t.in_gmsh / t.total : 0.0);
  for (const std::string& n : result.notes) fmt::print("  note          {}\n", n);
  fmt::print("  wrote         {}{}\n", a.output, a.report.empty() ? "" : ", " + a.report);
#endif
}

/// The write options of --stream: binary MSH 4.1, or VTU with raw appended data.
MeshWriteOptions stream_write_options(const SweepArgs& a, MeshFormat format) {
  MeshWriteOptions o = a.write;
  o.msh_version = 41;
  o.binary = true;
  if (format == MeshFormat::vtu) o.vtu_encoding = VtuEncoding::appended;
  return o;
}

/// --stream: the hexes go to the file layer by layer as they are made (docs/SWEEP.md "Streaming");
/// the mesh and the report are committed together, as without it.
template <class Stage>
void run_streamed(const SweepArgs& a, const SweepSpec& spec, Sweeper& sweeper, Stage&& stage,
                  double read_seconds, const MeshWriteOptions& write_options) {
  SweepResult result;
  QualityReport quality;
  StagedOutputs staged;
  staged.write(a.output, [&](const fs::path& p) {
    HexStreamWriter writer(p, write_options);
    stage([&] { result = sweeper.run(writer, &quality); });
  });
  if (!a.report.empty()) {
    SweepReportContext context;
    context.version = RIGIDSWEEP_VERSION;
    context.spec_file = a.spec;
    context.output_file = a.output;
    context.read_seconds = read_seconds;
    context.write_seconds = result.times.write;
    context.quality = &quality;
    staged.write(a.report, [&](const fs::path& p) { write_sweep_report(p, spec, result, context); });
  }
  throw_if_interrupted();
  staged.commit_all();
  if (!a.quiet) print_summary(a, spec, result, quality, read_seconds, result.times.write);
}

void run_sweep(const CLI::App& sub, const SweepArgs& a) {
  // ---- what can be checked before reading anything ---------------------------------------------
  const fs::path spec_path(a.spec), out_path(a.output);
  if (a.output.empty() && !a.dry_run) throw CliError("--output is required (unless --dry-run)");
  const MeshFormat format = a.output.empty() ? MeshFormat::msh : format_from_path(out_path);
  if (format == MeshFormat::obj || format == MeshFormat::off || format == MeshFormat::svg)
    throw CliError(
        fmt::format("cannot write a hex mesh to '{}': use .msh, .vtu, .pvtu, .vtk, .inp or .exo", a.output));
  if (a.msh_version != 22 && a.msh_version != 41)
    throw CliError(fmt::format("--msh-version must be 22 or 41, got {}", a.msh_version));
  if (a.binary && format != MeshFormat::msh) throw CliError("--binary applies to .msh output only");
  check_vtu_write_flags(a.write, format);
  if (a.stream && !a.output.empty()) {
    if (format == MeshFormat::msh && a.msh_version != 41)
      throw CliError("--stream writes binary MSH 4.1: drop --msh-version 22");
    if (format == MeshFormat::vtu && sub.count("--vtu-encoding") > 0 &&
        a.write.vtu_encoding != VtuEncoding::appended)
      throw CliError(
          "--stream writes .vtu with raw appended data: use --vtu-encoding appended (or leave it out)");
    const std::string why = hex_stream_refusal(out_path, stream_write_options(a, format));
    if (!why.empty()) throw CliError(why);
  }
  if (!a.output.empty()) check_output_path(out_path, "output mesh");
  if (!a.report.empty()) check_output_path(a.report, "report");
  check_distinct_outputs({out_path, fs::path(a.report)});
  for (const fs::path& p : {out_path, fs::path(a.report)}) {
    std::error_code ec;
    if (!p.empty() && fs::exists(spec_path, ec) && fs::equivalent(p, spec_path, ec))
      throw CliError(fmt::format("'{}' is both the spec and an output", p.string()));
  }

  // ---- a CAD file, or a spec naming one: the CAD sweep ------------------------------------------
  const bool cad_file = is_cad_file(spec_path);
  const std::string spec_text = cad_file ? std::string() : read_spec_text(spec_path);
  if (cad_file || (!spec_text.empty() && spec_names_geometry(spec_text, a.spec))) {
    run_cad_sweep(sub, a, spec_path, !cad_file);
    return;
  }
  if (a.dry_run)
    throw CliError("--dry-run applies to a CAD sweep (a .step file, or a spec with \"geometry\")");
  if (given_size(sub)) throw CliError("--size applies to a CAD sweep; a spec's source has its own \"size\"");
  if (a.no_cad_names)
    throw CliError("--no-cad-names applies to a CAD sweep (a .step file, or a spec with \"geometry\")");

  // ---- inputs -------------------------------------------------------------------------------------
  const Stopwatch read_clock;
  SweepSpec spec = read_sweep_spec(spec_path);
  auto given = [&](const char* name) { return sub.count(name) > 0; };
  if (given("--projection")) spec.projection = parse_projection_method(a.projection);
  if (given("--layers-method")) spec.layers_method = parse_layers_method(a.layers_method);
  if (a.no_optimize) {
    spec.shape.optimize = false;
    spec.shape.source = false;
    spec.untangle.shape_optimize = false;
  }
  if (a.no_slide) spec.shape.options.slide_boundary = false;
  if (given("--layers")) {
    if (a.layers < 1) throw CliError(fmt::format("--layers must be at least 1, got {}", a.layers));
    spec.path.layers = a.layers;
    spec.path.layer_weights.clear();
  }
  if (given("--twist")) spec.path.twist_deg = a.twist_deg;
  spec.element = element_override(sub, a, spec.element);
  const double read_seconds = read_clock.seconds();
  throw_if_interrupted();
  // Long stages stop early on Ctrl-C; the check after the stage then aborts the run.
  spec.deform.on_iteration = [](const IterationInfo&) { return !interrupt_requested(); };
  spec.untangle.should_continue = [](const UntangleProgress&) { return !interrupt_requested(); };

  // ---- the sweep, stage by stage so that an interruption is honoured between them ---------------
  SweepOptions options;
  options.should_continue = [] { return !interrupt_requested(); };
#ifdef RIGIDSWEEP_HAVE_GMSH
  options.outline_mesher = mesh_outline_quads;
#endif
  Sweeper sweeper(spec, options);
  // An interrupted deformer or untangler leaves an unfinished stage, which may then fail: report
  // the interruption, not the failure.
  auto stage = [&a](auto&& f) {
    try {
      f();
    } catch (const Error&) {
      throw_if_interrupted();
      rethrow_naming(a.spec);
    }
    throw_if_interrupted();
  };
  stage([&] { sweeper.source(); });
  stage([&] { sweeper.correspondence(); });
  stage([&] { sweeper.projection(); });
  if (a.stream) {
    // No sweeper.layers() here: that is the whole stack, which the stream never holds.
    run_streamed(a, spec, sweeper, stage, read_seconds, stream_write_options(a, format));
    return;
  }
  stage([&] { sweeper.layers(); });
  SweepResult result;
  stage([&] { result = sweeper.run(); });
  const auto [quality, write_seconds] = check_and_write(
      a, result.mesh, read_seconds, a.spec, [&](const fs::path& p, const SweepReportContext& context) {
        write_sweep_report(p, spec, result, context);
      });
  if (!a.quiet) print_summary(a, spec, result, quality, read_seconds, write_seconds);
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  args->projection = to_string(ProjectionMethod::paper);
  args->layers_method = to_string(LayersMethod::automatic);
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "Build an all-hex mesh by sweeping: a CAD file (STEP, IGES, BREP) with its source, target and linking "
      "faces found per volume, or a spec of a quad source face, a target outline and a path.");
  sub->footer(
      "\nThe spec (JSON) names the source face (\"mesh\": a quad mesh file, or \"loops\" + \"size\" meshed\n"
      "with Gmsh), the target outline (\"loops\" or \"mesh\"), the path (extrude | revolve | guide,\n"
      "\"layers\", \"twist_deg\") and the methods; see docs/SWEEP.md.\n"
      "A CAD file (.step .stp .iges .igs .brep), or a spec with \"geometry\": {\"file\": ...}, is swept "
      "volume\n"
      "by volume: the source/target pair is found automatically (or named per volume in the spec), the\n"
      "source face is meshed with Gmsh, projected onto the target, and layers follow the linking faces;\n"
      "see docs/CAD_SWEEP.md. --dry-run prints what was found per volume and writes nothing.\n"
      "Examples: rigidsweep sweep examples/sweep_circle_to_square.json -o hexes.msh --report sweep.json\n"
      "          rigidsweep sweep examples/cad/loft_circle_square.step -o loft.msh --size 0.05");
  sub->add_option("SPEC", args->spec, "Sweep spec (JSON), or a CAD file (.step .stp .iges .igs .brep)")
      ->required()
      ->type_name("FILE");
  sub->add_option(
         "-o,--output", args->output,
         "Hex mesh (.msh .vtu .vtk .inp .exo, or .pvtu: one .vtu piece and its ParaView master; format by "
         "extension); required unless --dry-run")
      ->type_name("FILE");
  sub->add_flag("--dry-run", args->dry_run,
                "CAD sweep: print each volume's source, target, linking faces and layers; mesh nothing");
  sub->add_option("--report", args->report, "Write a JSON report (corners, stages, quality, times)")
      ->type_name("FILE");
  const auto group = "Overrides of the spec";
  sub->add_option("--projection", args->projection, "paper | arap | affine | laplace | siiv | igarashi")
      ->group(group);
  sub->add_option("--layers-method", args->layers_method, "auto | linear | affine_blend | deform")
      ->group(group);
  sub->add_option("--layers", args->layers, "Number of layers (uniform); CAD: of every volume")->group(group);
  sub->add_option("--size", args->size,
                  "CAD sweep: element size (default: the model's bounding-box diagonal / 30)")
      ->group(group);
  sub->add_option("--twist", args->twist_deg, "Twist of the section along the path, degrees")->group(group);
  sub->add_flag(
         "--no-optimize", args->no_optimize,
         "Skip every shape optimisation: of the meshed source, of the end face after the projection and "
         "after untangling (the spec's \"shape\": {\"optimize\": false} and \"untangle\": "
         "{\"shape_optimize\": false})")
      ->group(group);
  sub->add_flag(
         "--no-slide", args->no_slide,
         "Keep the end face's boundary nodes where the correspondence put them instead of letting them "
         "slide along the target outline (\"shape\": {\"slide_boundary\": false})")
      ->group(group);
  sub->add_flag("--no-cad-names", args->no_cad_names,
                "CAD sweep: name the volumes volume_<tag> instead of reading the file's names (a STEP file's "
                "names come from its product structure, read by rigidsweep in about linear time; the spec's "
                "\"geometry\": {\"names\": false})")
      ->group(group);
  const auto out_group = "Output";
  sub->add_option("--order", args->order,
                  "Element order: 1 (hex8) or 2 (hex20 unless --element says hex27); spec key \"order\"")
      ->group(out_group);
  sub->add_option("--element", args->element, "hex8 | hex20 | hex27 (spec key \"element\")")
      ->check(CLI::IsMember({"hex8", "hex20", "hex27"}))
      ->group(out_group);
  sub->add_option("--msh-version", args->msh_version, "MSH version of .msh output: 41 or 22")
      ->capture_default_str()
      ->group(out_group);
  sub->add_flag("--binary", args->binary, "Binary .msh output")->group(out_group);
  sub->add_flag(
         "--stream", args->stream,
         "Write the hexes layer by layer as they are made, holding a few layers instead of the mesh: "
         ".msh (binary MSH 4.1), .vtu (raw appended data) or .exo; hex8, hex20 or hex27; a spec with a path")
      ->group(out_group);
  add_vtu_write_flags(*sub, args->write, out_group);
  sub->add_flag("-q,--quiet", args->quiet, "Print only warnings and errors")->group(out_group);
  sub->callback([sub, args] { run_sweep(*sub, *args); });
}

}  // namespace rigidsweep::cli
