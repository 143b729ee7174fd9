// `rigidsweep deform MESH --handles H.json -o OUT [--report R.json] [--svg P.svg]` (docs/CLI.md).
#include <fmt/format.h>
#include <fmt/ranges.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <rigidsweep/config/deform_option_table.hpp>
#include <rigidsweep/config/deform_report.hpp>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/valid_result.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/io/svg.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "cli_common.hpp"
#include "subcommands.hpp"
#include "util/id_list.hpp"

namespace rigidsweep::cli {
namespace {

namespace fs = std::filesystem;

// The flags of deform_option_table(), one per row (--max-iterations, with the aliases as more
// names of the same flag; a boolean as --anderson / --no-anderson), holding their values until
// apply() puts the ones given on top of a DeformOptions.
class DeformOptionFlags {
public:
  void add_to(CLI::App& sub, const std::string& group) {
    const DeformOptions defaults;
    const auto table = deform_option_table();
    values_.reserve(table.size());  // the flags bind into the variants: no reallocation after this
    for (const DeformOptionRow& row : table) values_.push_back(row.get(defaults));
    for (std::size_t i = 0; i < table.size(); ++i) {
      const DeformOptionRow& row = table[i];
      std::string names = option_flag(row.name);
      // append, not "," + string: GCC 12's -Wrestrict misfires on operator+(const char*, string&&)
      for (std::string_view alias : row.aliases) names.append(",").append(option_flag(alias));
      std::string help(row.help);
      if (row.choices) help += ": " + fmt::format("{}", fmt::join(row.choices(), " | "));
      help += fmt::format(" (default {})", option_value_text(values_[i]));
      OptionValue& v = values_[i];
      CLI::Option* flag = nullptr;
      switch (row.type) {
        case OptionType::number:
          flag = sub.add_option(names, std::get<double>(v), help)->type_name("FLOAT");
          break;
        case OptionType::integer:
          flag = sub.add_option(names, std::get<std::int64_t>(v), help)->type_name("INT");
          break;
        case OptionType::choice:
          flag = sub.add_option(names, std::get<std::string>(v), help)->type_name("NAME");
          break;
        case OptionType::boolean:
          flag = sub.add_flag(names + ",!" + option_flag(fmt::format("no_{}", row.name)), std::get<bool>(v),
                              help);
          break;
      }
      flags_.push_back(flag->group(group));
    }
  }

  /// `o` with the flags given on the command line (and only those) applied.
  DeformOptions apply(DeformOptions o) const {
    const auto table = deform_option_table();
    for (std::size_t i = 0; i < table.size(); ++i)
      if (flags_[i]->count() > 0) table[i].set(o, values_[i]);
    return o;
  }

private:
  std::vector<OptionValue> values_;
  std::vector<CLI::Option*> flags_;
};

struct DeformArgs {
  std::string mesh;
  std::string handles;
  std::string output;
  std::string report;
  std::string svg;
  DeformOptionFlags options;
  bool quiet = false;
  bool fail_on_inverted = false;
  bool untangle = true;
  int msh_version = 41;
  bool binary = false;
  MeshWriteOptions write;  // the .vtu flags (cli_common)
};

using util::id_list;

std::string method_text(const DeformOptions& o) {
  std::string s(to_string(o.method));
  if (o.method == Method::paper) s += fmt::format(" (omega {})", short_number(o.omega));
  s += fmt::format(", {} constraints", to_string(o.constraints));
  if (o.reference != Reference::none) s += fmt::format(", reference {}", to_string(o.reference));
  return s;
}

void run_deform(const DeformArgs& a) {
  const Stopwatch total;

  // ---- everything that can be checked before reading anything --------------------------------
  const DeformOptions flag_options = a.options.apply(DeformOptions{});
  try {
    check_options(flag_options);
  } catch (const InvalidInputError& e) {
    throw CliError(fmt::format("bad option on the command line: {}", e.what()));
  }
  if (a.msh_version != 22 && a.msh_version != 41) {
    throw CliError(fmt::format("--msh-version must be 22 or 41, got {}", a.msh_version));
  }
  const fs::path mesh_path(a.mesh), handles_path(a.handles), out_path(a.output);
  check_output_path(out_path, "output mesh");
  const MeshFormat out_format = format_from_path(out_path);
  if (out_format == MeshFormat::svg || out_format == MeshFormat::inp || out_format == MeshFormat::exo) {
    throw CliError(
        fmt::format("cannot write a planar mesh to '{}': use .obj, .off, .msh, .vtk or .vtu "
                    "(an SVG preview goes to --svg)",
                    a.output));
  }
  if (a.binary && out_format != MeshFormat::msh) throw CliError("--binary applies to .msh output only");
  check_vtu_write_flags(a.write, out_format);
  if (!a.svg.empty() && format_from_path(a.svg) != MeshFormat::svg) {
    throw CliError(fmt::format("--svg needs a file ending in .svg, got '{}'", a.svg));
  }
  if (!a.report.empty()) check_output_path(a.report, "report");
  if (!a.svg.empty()) check_output_path(a.svg, "SVG preview");
  check_distinct_outputs({out_path, fs::path(a.report), fs::path(a.svg)});
  for (const auto& p : {fs::path(a.report), fs::path(a.svg)}) {
    std::error_code ec;
    if (!p.empty() && fs::exists(mesh_path, ec) && fs::equivalent(p, mesh_path, ec)) {
      throw CliError(fmt::format("'{}' is both the input mesh and an output", p.string()));
    }
  }

  // A missing handle file should not cost a (possibly long) mesh read first.
  for (const auto& [path, what] : {std::pair{handles_path, "handle file"}, std::pair{mesh_path, "mesh"}}) {
    std::error_code ec;
    if (!fs::exists(path, ec)) {
      throw IoError(fmt::format("cannot open the {} '{}': no such file", what, path.string()));
    }
  }

  // ---- inputs ---------------------------------------------------------------------------------
  const Stopwatch read_clock;
  PolyMesh2 mesh = read_poly_mesh(mesh_path);
  // The library names the element; the message also needs the file.
  const ValidationReport validation = [&] {
    try {
      return validate_mesh(mesh);
    } catch (const InvalidMeshError& e) {
      throw InvalidMeshError(fmt::format("{}: {}", a.mesh, e.what()), e.element(), e.vertex());
    }
  }();
  if (!a.quiet) {
    for (const std::string& n : validation.notes) print_note(fmt::format("{}: {}", a.mesh, n));
  }
  throw_if_interrupted();
  const HandleFile handle_file = read_handle_file(handles_path, mesh, DeformOptions{});
  DeformOptions options = a.options.apply(handle_file.options);
  check_options(options);
  const double read_seconds = read_clock.seconds();

  // ---- deformation ------------------------------------------------------------------------------
  const double diag = bbox_diagonal(mesh.points);
  ProgressLine progress(!a.quiet);
  const int max_iterations = options.max_iterations;
  options.on_iteration = [&progress, max_iterations, diag](const IterationInfo& it) {
    if (interrupt_requested()) return false;
    progress.update(fmt::format("iteration {}/{}  energy {}  max move {}", it.iteration, max_iterations,
                                short_number(it.energy),
                                short_number(diag > 0 ? it.max_move / diag : it.max_move)));
    return true;
  };
  DeformResult result = [&] {
    try {
      return deform(mesh, handle_file.handles, options);
    } catch (const HandleError& e) {
      throw HandleError(fmt::format("{} with the handles of {}: {}", a.mesh, a.handles, e.what()));
    } catch (const SolverError& e) {
      throw SolverError(fmt::format("{}: {}", a.mesh, e.what()));
    }
  }();
  progress.clear();
  throw_if_interrupted();

  for (std::size_t v = 0; v < result.positions.size(); ++v) {
    if (!result.positions[v].allFinite()) {
      throw NoValidResultError(
          fmt::format("the deformation produced a non-finite position at vertex {}; "
                      "nothing was written",
                      v));
    }
  }
  if (result.positions.size() != mesh.points.size()) {
    throw Error(fmt::format("the deformation returned {} positions for {} vertices", result.positions.size(),
                            mesh.points.size()));
  }
  // ---- a valid result: untangle what the deformer left inverted, the handles held in place --------
  std::optional<ValidResultReport> untangled;
  if (a.untangle) {
    UntangleOptions untangle_options;
    untangle_options.should_continue = [](const UntangleProgress&) { return !interrupt_requested(); };
    if (result.inverted_count > 0)
      progress.update(fmt::format("untangling {} inverted elements", result.inverted_count));
    untangled = make_deform_valid(mesh, result, handle_file.handles, untangle_options);
    progress.clear();
    throw_if_interrupted();
    if (!untangled->success) {
      throw NoValidResultError(
          fmt::format("{}: {}; nothing was written (--no-untangle writes the raw result)", a.mesh,
                      untangled->message),
          untangled->element);
    }
  }
  if (result.inverted_count > 0) {
    const std::string what = fmt::format("{} of {} elements are inverted: {}", result.inverted_count,
                                         mesh.n_faces(), id_list(result.inverted_elements));
    if (a.fail_on_inverted) {
      throw NoValidResultError(what + " (--fail-on-inverted: nothing was written)",
                               result.inverted_elements.empty() ? -1 : result.inverted_elements.front());
    }
    print_warning(what + "; the output is written anyway (--no-untangle; use --fail-on-inverted to refuse)");
  }

  // ---- outputs: staged, then renamed into place together ----------------------------------------
  PolyMesh2 deformed = mesh;
  deformed.points = result.positions;
  StagedOutputs staged;
  MeshWriteOptions write_options = a.write;
  write_options.msh_version = a.msh_version;
  write_options.binary = a.binary;
  staged.write(out_path, [&](const fs::path& p) { write_poly_mesh(p, deformed, write_options); });
  if (!a.svg.empty()) {
    const SvgOptions svg_options;
    std::vector<Index> handle_vertices;
    handle_vertices.reserve(handle_file.handles.size());
    for (const Handle& h : handle_file.handles) handle_vertices.push_back(h.vertex);
    staged.write(a.svg, [&](const fs::path& p) {
      write_svg(p, mesh, result.positions, handle_vertices, result.inverted_elements, svg_options);
    });
  }
  DeformReportContext context;
  if (!a.report.empty()) {
    context.version = RIGIDSWEEP_VERSION;
    context.mesh_file = a.mesh;
    context.handles_file = a.handles;
    context.output_file = a.output;
    context.svg_file = a.svg;
    context.n_vertices = mesh.n_vertices();
    context.n_faces = mesh.n_faces();
    for (const Face& f : mesh.faces) (f.size() == 3 ? context.n_triangles : context.n_quads) += 1;
    context.n_components = validation.n_components;
    context.flipped_faces = validation.flipped_faces;
    context.n_handles = static_cast<Index>(handle_file.handles.size());
    context.bbox_diagonal = diag;
    context.notes = validation.notes;
    context.read_seconds = read_seconds;
    context.untangle_enabled = a.untangle;
    context.untangle = untangled;
    context.total_seconds = total.seconds();
#ifdef _OPENMP
    context.threads = omp_get_max_threads();
#else
    context.threads = 1;
#endif
    staged.write(a.report, [&](const fs::path& p) { write_deform_report(p, result, options, context); });
  }
  throw_if_interrupted();
  staged.commit_all();

  if (a.quiet) return;
  Index n_tri = 0;
  for (const Face& f : mesh.faces) n_tri += f.size() == 3 ? 1 : 0;
  const Index n_quad = mesh.n_faces() - n_tri;
  std::string elements;
  if (n_tri > 0) elements += fmt::format("{} triangles", n_tri);
  if (n_quad > 0) elements += fmt::format("{}{} quads", elements.empty() ? "" : ", ", n_quad);
  Index regions = 0;
  for (const auto& e : handle_file.entries) regions += e.kind == HandleEntryInfo::Kind::vertex ? 0 : 1;

  fmt::print("rigidsweep deform: {} ({} vertices, {})\n", a.mesh, mesh.n_vertices(), elements);
  fmt::print("  handles       {} vertices from {} entries ({} regions)\n", handle_file.handles.size(),
             handle_file.entries.size(), regions);
  fmt::print("  method        {}\n", method_text(options));
  fmt::print("  iterations    {} ({}, {})\n", result.iterations,
             result.converged ? "converged" : "not converged", to_string(result.stop_reason));
  fmt::print("  energy        {} (initial {})\n", short_number(result.energy),
             result.energy_history.empty() ? std::string("-") : short_number(result.energy_history.front()));
  if (untangled && untangled->attempted) {
    const ValidResultReport& u = *untangled;
    fmt::print("  inverted      {} (untangled: {} before, handles held in place{})\n", result.inverted_count,
               u.inverted_before, u.start == "laplace" ? ", restarted from the Laplacian solution" : "");
    fmt::print(
        "  untangle      {} outer / {} Newton iterations, {} local moves, {:.3f} s; min planar SJ {} -> {}, "
        "largest move {} (relative {})\n",
        u.iterations, u.newton_iterations, u.local_moves, u.seconds, short_number(u.min_quality_before),
        short_number(u.min_quality_after), short_number(u.max_move),
        short_number(diag > 0 ? u.max_move / diag : 0.0));
  } else {
    fmt::print("  inverted      {}{}\n", result.inverted_count,
               a.untangle || result.inverted_count == 0 ? "" : " (--no-untangle: the raw result)");
  }
  fmt::print("  handle error  {} (relative {})\n", short_number(result.max_handle_error),
             short_number(diag > 0 ? result.max_handle_error / diag : 0.0));
  fmt::print("  area ratio    [{:.4f}, {:.4f}]\n", result.area_ratio_min, result.area_ratio_max);
  fmt::print("  time          read {:.3f} s, setup {:.3f} s, solve {:.3f} s, total {:.3f} s\n", read_seconds,
             result.setup_seconds, result.solve_seconds, total.seconds());
  std::string written = a.output;
  if (!a.svg.empty()) written += ", " + a.svg;
  if (!a.report.empty()) written += ", " + a.report;
  fmt::print("  wrote         {}\n", written);
}

}  // namespace

void add_deform_command(CLI::App& app) {
  auto args = std::make_shared<DeformArgs>();

  CLI::App* sub = app.add_subcommand("deform",
                                     "Deform a planar tri/quad mesh as rigidly as possible so that its "
                                     "handle vertices reach their targets.");
  sub->footer(
      "\nThe handle file lists vertex handles {\"vertex\": 12, \"position\": [x, y]} and region handles\n"
      "{\"region\": {\"box\": [x0, y0, x1, y1]} or {\"disk\": [cx, cy, r]}, \"translate\": [dx, dy],\n"
      "\"rotate_deg\": a, \"about\": [cx, cy]}; an optional \"options\" object takes the Method options\n"
      "above in snake_case (\"max_iterations\": 50 for --max-iterations 50; flags given on the command\n"
      "line win). See docs/CLI.md.\n"
      "Example: rigidsweep deform examples/bar.obj --handles examples/bar_bend90.json -o bar_bent.obj");

  sub->add_option("MESH", args->mesh, fmt::format("Input mesh ({})", kPlanarInputs))
      ->required()
      ->type_name("FILE");
  sub->add_option("--handles", args->handles, "Handle file (JSON)")->required()->type_name("FILE");
  sub->add_option("-o,--output", args->output,
                  "Deformed mesh (.obj .off .msh .vtk .vtu; format by extension)")
      ->required()
      ->type_name("FILE");
  sub->add_option("--report", args->report, "Write a JSON report (energies, validity, times)")
      ->type_name("FILE");
  sub->add_option("--svg", args->svg,
                  "Write an SVG preview (rest mesh, deformed mesh, handles, inverted elements)")
      ->type_name("FILE");

  args->options.add_to(*sub, "Method");

  const auto out_group = "Output";
  sub->add_flag("--untangle,!--no-untangle", args->untangle,
                "Untangle inverted elements with the handles held in place; exit 2 and write nothing if "
                "that is impossible (default on; --no-untangle writes the raw result with a warning)")
      ->group(out_group);
  sub->add_flag(
         "--fail-on-inverted", args->fail_on_inverted,
         "Exit 2 and write nothing if the result has inverted elements (with --no-untangle; by default "
         "nothing inverted is written)")
      ->group(out_group);
  sub->add_option("--msh-version", args->msh_version, "MSH version of .msh output: 41 or 22")
      ->capture_default_str()
      ->group(out_group);
  sub->add_flag("--binary", args->binary, "Binary .msh output")->group(out_group);
  add_vtu_write_flags(*sub, args->write, out_group);
  sub->add_flag("-q,--quiet", args->quiet, "Print only warnings and errors")->group(out_group);

  sub->callback([args] { run_deform(*args); });
}

}  // namespace rigidsweep::cli
