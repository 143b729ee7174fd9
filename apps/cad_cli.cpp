// The CAD sweep's command-line overrides (apps/cad_cli.hpp).
#include "cad_cli.hpp"

#include <fmt/format.h>

#include <rigidsweep/sweep/spec.hpp>

#include "subcommands.hpp"

namespace rigidsweep::cli {

HexElement element_override(const CLI::App& sub, int order, const std::string& element,
                            HexElement from_spec) {
  const CLI::Option *o = sub.get_option_no_throw("--order"), *e = sub.get_option_no_throw("--element");
  const bool has_order = o != nullptr && o->count() > 0, has_element = e != nullptr && e->count() > 0;
  if (!has_order && !has_element) return from_spec;
  if (has_order && order != 1 && order != 2)
    throw CliError(fmt::format("--order must be 1 or 2, got {}", order));
  if (!has_element) return order == 2 ? HexElement::hex20 : HexElement::hex8;
  const HexElement kind = parse_hex_element(element);
  if (has_order && (order == 1) != (kind == HexElement::hex8))
    throw CliError(fmt::format("--element {} does not have --order {}", element, order));
  return kind;
}

void bind_cad_flags(const CLI::App& sub, const CadFlags& f, CadSweepSpec& spec) {
  // A flag the command does not have (rigidsweep-mpi has no --twist) counts as not given.
  auto given = [&](const char* name) {
    const CLI::Option* o = sub.get_option_no_throw(name);
    return o != nullptr && o->count() > 0;
  };
  if (given("--projection")) spec.projection = parse_projection_method(f.projection);
  if (f.no_optimize) {
    spec.shape.optimize = false;
    spec.shape.source = false;
    spec.untangle.shape_optimize = false;
  }
  if (f.no_slide) spec.shape.options.slide_boundary = false;
  if (f.no_names) spec.read_names = false;
  if (given("--layers")) {
    if (f.layers < 1) throw CliError(fmt::format("--layers must be at least 1, got {}", f.layers));
    spec.layers = f.layers;
    for (auto& [k, v] : spec.volumes) v.layers = 0;
  }
  if (given("--size")) {
    if (!(f.size > 0.0))
      throw CliError(fmt::format("--size must be a positive element size, got {}", f.size));
    spec.size = f.size;
  }
  if (given("--layers-method")) spec.layers_method = parse_layers_method(f.layers_method);
  if (given("--twist")) throw CliError("--twist applies to a spec with a path, not to a CAD sweep");
  spec.element = element_override(sub, f.order, f.element, spec.element);
}

void add_cad_flags(CLI::App& sub, CadFlags& f) {
  f.projection = to_string(ProjectionMethod::paper);
  f.layers_method = to_string(LayersMethod::automatic);
  const auto group = "Overrides of the spec";
  sub.add_option("--projection", f.projection, "paper | arap | affine | laplace | siiv | igarashi")
      ->group(group);
  sub.add_option("--layers-method", f.layers_method, "auto | linear | affine_blend | deform")->group(group);
  sub.add_option("--layers", f.layers, "Number of layers of every volume")->group(group);
  sub.add_option("--size", f.size, "Element size (default: the model's bounding-box diagonal / 30)")
      ->group(group);
  sub.add_flag("--no-optimize", f.no_optimize, "Skip every shape optimisation")->group(group);
  sub.add_flag("--no-slide", f.no_slide, "Keep the end faces' boundary nodes in place")->group(group);
  sub.add_flag("--no-cad-names", f.no_names,
               "Name the volumes volume_<tag> instead of reading the file's names (a STEP file's names are "
               "read from its product structure, about linear in the solids; IGES names from Gmsh's labels)")
      ->group(group);
  const auto out_group = "Output";
  sub.add_option("--order", f.order, "Element order: 1 (hex8) or 2 (hex20 unless --element says hex27)")
      ->group(out_group);
  sub.add_option("--element", f.element, "hex8 | hex20 | hex27")
      ->check(CLI::IsMember({"hex8", "hex20", "hex27"}))
      ->group(out_group);
}

}  // namespace rigidsweep::cli
