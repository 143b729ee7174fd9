// sweep() and SweepResult (sweep/sweeper.hpp, config/sweep_spec.hpp).
#include <fmt/format.h>

#include <memory>
#include <optional>
#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#ifdef RIGIDSWEEP_HAVE_GMSH
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <rigidsweep/sweep/outline_mesher.hpp>
#endif
#include <fstream>
#include <sstream>

#include "common.hpp"

namespace rigidsweep::python {
namespace {

struct PySweepResult {
  py::object mesh;    // rigidsweep.HexMesh
  py::object report;  // dict
  py::object source;  // (V, F)

  py::tuple as_tuple() const { return py::make_tuple(mesh.attr("nodes"), mesh.attr("hexes"), report); }
};

SweepSpec spec_from(py::handle spec, py::handle base_dir, std::string& spec_name) {
  if (py::isinstance<py::dict>(spec)) {
    const std::string text = py::module_::import("json").attr("dumps")(spec).cast<std::string>();
    const std::filesystem::path base =
        base_dir.is_none() ? std::filesystem::current_path() : to_path(base_dir, "base_dir");
    spec_name = "<spec dict>";
    return parse_sweep_spec(text, spec_name, base);
  }
  if (!base_dir.is_none())
    throw_invalid("base_dir applies to a spec given as a dict (a spec file's meshes are found next to it)");
  const std::filesystem::path p = to_path(spec, "spec");
  spec_name = p.string();
  py::gil_scoped_release release;
  return read_sweep_spec(p);
}

/// A CAD file, a spec with "geometry" (file or dict): the CAD sweep's spec; else nullopt.
std::optional<CadSweepSpec> cad_spec_from(py::handle spec, py::handle base_dir) {
  if (py::isinstance<py::dict>(spec)) {
    if (!py::cast<py::dict>(spec).contains("geometry")) return std::nullopt;
    const std::string text = py::module_::import("json").attr("dumps")(spec).cast<std::string>();
    const std::filesystem::path base =
        base_dir.is_none() ? std::filesystem::current_path() : to_path(base_dir, "base_dir");
    return parse_cad_sweep_spec(text, "<spec dict>", base);
  }
  const std::filesystem::path p = to_path(spec, "spec");
  if (is_cad_file(p)) {
    CadSweepSpec c;
    c.file = p.string();
    return c;
  }
  std::ifstream in(p, std::ios::binary);
  if (!in) return std::nullopt;  // read_sweep_spec() says why
  std::ostringstream text;
  text << in.rdbuf();
  if (!spec_names_geometry(text.str(), p.string())) return std::nullopt;
  return read_cad_sweep_spec(p);
}

constexpr const char* sweep_doc =
    R"doc(sweep(spec, *, base_dir=None, projection=None, layers_method=None, layers=None, twist=None,
      check_hexes=True, size=None) -> SweepResult

Builds an all-hex mesh by sweeping a quad source face onto a target outline along a path
(docs/SWEEP.md): source face -> boundary correspondence -> projection onto the target -> layers ->
hexahedra -> check.

spec           a sweep spec file (str or os.PathLike; its meshes are found next to it) or the
               same JSON as a dict (meshes found relative to base_dir, default the current folder).
projection     override: 'paper' | 'arap' | 'affine' | 'laplace' (as the CLI's --projection)
layers_method  override: 'auto' | 'linear' | 'affine_blend' | 'deform'
layers         override: number of uniform layers (>= 1; drops the spec's layer_weights)
twist          override: twist of the section along the path, degrees
check_hexes    check every hex's scaled Jacobian and raise NoValidResultError naming the first
               inverted one (default True, as the CLI)

Returns a SweepResult, which unpacks as

    nodes, hexes, report = rigidsweep.sweep("examples/sweep_circle_to_square.json")

nodes (n, 3) float64, hexes (m, 8) int32 (views of result.mesh, a HexMesh with the boundary groups,
layers and cell fields: result.mesh.write("out.msh")), report the dict of the CLI's
`rigidsweep sweep --report` JSON (corners, projection and layer figures, hex check, quality, times).

A CAD file (.step .stp .iges .igs .brep), or a spec with "geometry" (docs/CAD_SWEEP.md), is swept
volume by volume with the source, target and linking faces found automatically; `size` overrides
its element size, `layers` its layer count, and the report is the CAD sweep's (classification,
per-volume figures, times); `source` is None. It needs a build with Gmsh, like an outline.

A spec that gives the source as an outline ("loops" + "size") needs a build with Gmsh
(has_outline_meshing()). Raises ParseError ('FILE:LINE: key: ...'), InvalidInputError,
InvalidMeshError, NoValidResultError, IoError with the library's message. Ctrl-C interrupts
(KeyboardInterrupt); the GIL is released while the library works.)doc";

}  // namespace

void bind_sweep(py::module_& m) {
  py::class_<PySweepResult> cls(m, "SweepResult", R"doc(The result of sweep().

Unpacks as (nodes, hexes, report). Attributes: mesh (HexMesh, with groups), nodes, hexes (views of
mesh), report (dict, the CLI's sweep report), source ((V, F) of the source face as swept).)doc");
  cls.def_property_readonly(
      "mesh", [](const PySweepResult& r) { return r.mesh; }, "The hex mesh (HexMesh).");
  cls.def_property_readonly(
      "nodes", [](const PySweepResult& r) { return r.mesh.attr("nodes"); },
      "(n, 3) float64, a view of mesh.");
  cls.def_property_readonly(
      "hexes", [](const PySweepResult& r) { return r.mesh.attr("hexes"); }, "(m, 8) int32, a view of mesh.");
  cls.def_property_readonly(
      "report", [](const PySweepResult& r) { return r.report; }, "The sweep report (dict).");
  cls.def_property_readonly(
      "source", [](const PySweepResult& r) { return r.source; },
      "(V, F): the source face as swept (validated, counter-clockwise quads).");
  cls.def("__iter__", [](const PySweepResult& r) { return r.as_tuple().attr("__iter__")(); });
  cls.def("__len__", [](const PySweepResult&) { return 3; });
  cls.def("__getitem__", [](const PySweepResult& r, py::object i) { return r.as_tuple()[i]; });
  cls.def("__repr__", [](const PySweepResult& r) {
    return fmt::format("<rigidsweep.SweepResult: {}>", std::string(py::repr(r.mesh)));
  });

  m.def(
      "sweep",
      [](py::handle spec_arg, py::handle base_dir, py::handle projection, py::handle layers_method,
         py::handle layers, py::handle twist, bool check_hexes, py::handle size) {
        if (std::optional<CadSweepSpec> cad = cad_spec_from(spec_arg, base_dir)) {
          if (!twist.is_none()) throw_invalid("twist applies to a spec with a path, not to a CAD sweep");
          if (!projection.is_none())
            cad->projection = parse_projection_method(str_arg(projection, "projection"));
          if (!layers_method.is_none())
            cad->layers_method = parse_layers_method(str_arg(layers_method, "layers_method"));
          if (!layers.is_none()) {
            const long long n = int_arg(layers, "layers");
            if (n < 1) throw_invalid(fmt::format("layers must be at least 1, got {}", n));
            cad->layers = static_cast<Index>(n);
            for (auto& [k, v] : cad->volumes) v.layers = 0;
          }
          if (!size.is_none()) {
            cad->size = float_arg(size, "size");
            if (!(cad->size > 0.0)) throw_invalid(fmt::format("size must be positive, got {}", cad->size));
          }
#ifdef RIGIDSWEEP_HAVE_GMSH
          InterruptPoll poll;
          cad->deform.on_iteration = [&poll](const IterationInfo&) { return poll.poll(); };
          cad->untangle.should_continue = [&poll](const UntangleProgress&) { return poll.poll(); };
          CadSweepResult result;
          QualityReport quality;
          {
            py::gil_scoped_release release;
            try {
              result = sweep_cad(*cad);
            } catch (const Error&) {
              if (!poll.raised()) throw;
            }
            if (!poll.raised()) quality = hex_quality_report(result.mesh);
          }
          poll.rethrow_if_raised();
          if (check_hexes && quality.n_inverted > 0)
            throw NoValidResultError(fmt::format("{} hexes are inverted", quality.n_inverted),
                                     quality.worst.empty() ? -1 : quality.worst.front().id);
          SweepReportContext context;
          context.version = version();
          context.quality = &quality;
          cad->deform.on_iteration = nullptr;
          cad->untangle.should_continue = nullptr;
          PySweepResult out;
          out.report = json_loads(cad_sweep_report_json(*cad, result, context));
          out.source = py::none();
          out.mesh = hex_mesh_object(std::move(result.mesh));
          return out;
#else
          throw_invalid(fmt::format("{}: sweeping a CAD file needs a build with Gmsh (has_outline_meshing())",
                                    cad->file));
#endif
        }
        if (!size.is_none())
          throw_invalid("size applies to a CAD sweep; a spec's source has its own \"size\"");
        std::string spec_name;
        SweepSpec spec = spec_from(spec_arg, base_dir, spec_name);
        if (!projection.is_none())
          spec.projection = parse_projection_method(str_arg(projection, "projection"));
        if (!layers_method.is_none())
          spec.layers_method = parse_layers_method(str_arg(layers_method, "layers_method"));
        if (!layers.is_none()) {
          const long long n = int_arg(layers, "layers");
          if (n < 1) throw_invalid(fmt::format("layers must be at least 1, got {}", n));
          spec.path.layers = static_cast<Index>(n);
          spec.path.layer_weights.clear();
        }
        if (!twist.is_none()) spec.path.twist_deg = float_arg(twist, "twist");

        InterruptPoll poll;
        spec.deform.on_iteration = [&poll](const IterationInfo&) { return poll.poll(); };
        spec.untangle.should_continue = [&poll](const UntangleProgress&) { return poll.poll(); };
        SweepOptions options;
        options.check_hexes = check_hexes;
#ifdef RIGIDSWEEP_HAVE_GMSH
        options.outline_mesher = mesh_outline_quads;
#endif
        SweepResult result;
        QualityReport quality;
        {
          py::gil_scoped_release release;
          Sweeper sweeper(spec, options);
          // Stage by stage, as the CLI: an interrupted stage may then fail; report the interruption.
          auto stage = [&poll](auto&& f) {
            try {
              f();
            } catch (const Error&) {
              if (poll.raised()) return false;
              throw;
            }
            return !poll.raised();
          };
          const bool done = stage([&] { sweeper.source(); }) && stage([&] { sweeper.correspondence(); }) &&
                            stage([&] { sweeper.projection(); }) && stage([&] { sweeper.layers(); }) &&
                            stage([&] { result = sweeper.run(); });
          if (done) quality = hex_quality_report(result.mesh);
        }
        poll.rethrow_if_raised();
        if (check_hexes && quality.n_inverted > 0)
          throw NoValidResultError(fmt::format("{} hexes are inverted", quality.n_inverted),
                                   quality.worst.empty() ? -1 : quality.worst.front().id);

        SweepReportContext context;
        context.version = version();
        context.spec_file = spec_name;
        context.quality = &quality;
        spec.deform.on_iteration = nullptr;
        spec.untangle.should_continue = nullptr;
        PySweepResult out;
        out.report = json_loads(sweep_report_json(spec, result, context));
        PolyMesh2 source = std::move(result.source);
        out.source =
            py::make_tuple(points_array(std::move(source.points)), faces_array(std::move(source.faces)));
        out.mesh = hex_mesh_object(std::move(result.mesh));
        return out;
      },
      py::arg("spec"), py::kw_only(), py::arg("base_dir") = py::none(), py::arg("projection") = py::none(),
      py::arg("layers_method") = py::none(), py::arg("layers") = py::none(), py::arg("twist") = py::none(),
      py::arg("check_hexes") = true, py::arg("size") = py::none(), sweep_doc);

  m.def(
      "classify",
      [](py::handle spec_arg, py::handle base_dir, py::handle size) -> py::object {
        std::optional<CadSweepSpec> cad = cad_spec_from(spec_arg, base_dir);
        if (!cad) throw_invalid("classify() takes a CAD file or a spec with \"geometry\"");
        if (!size.is_none()) cad->size = float_arg(size, "size");
#ifdef RIGIDSWEEP_HAVE_GMSH
        std::string text;
        {
          py::gil_scoped_release release;
          text = cad_classification_json(classify_cad(*cad));
        }
        return json_loads(text);
#else
        throw_invalid(fmt::format("{}: reading a CAD file needs a build with Gmsh", cad->file));
#endif
      },
      py::arg("spec"), py::kw_only(), py::arg("base_dir") = py::none(), py::arg("size") = py::none(),
      R"doc(classify(spec, *, base_dir=None, size=None) -> dict

What the CAD sweep finds in a CAD file (or a spec with "geometry"), without meshing: per volume its
name, whether it can be swept (else the reason), its source, target and linking faces and layers
(the JSON of `rigidsweep sweep FILE --dry-run --report R`).)doc");

  m.def(
      "has_outline_meshing",
      []() {
#ifdef RIGIDSWEEP_HAVE_GMSH
        return true;
#else
        return false;
#endif
      },
      "has_outline_meshing() -> bool\n\nWhether this build meshes outlines (sweep specs with source "
      "\"loops\"), i.e. was built with the Gmsh SDK.");
}

}  // namespace rigidsweep::python
