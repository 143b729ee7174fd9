// deform(), Deformer and read_handles() (deform/deformer.hpp, config/handles.hpp).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <rigidsweep/config/deform_option_table.hpp>
#include <rigidsweep/config/deform_report.hpp>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/valid_result.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/topology.hpp>

#include "common.hpp"
#include "util/id_list.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep::python {
namespace {

// ---- options: generated from deform_option_table() (docs/CLI.md "Deformation options") ---------

// numpy.bool_ is not a Python bool ("bool_" in numpy 1, "bool" in numpy 2).
bool is_bool(py::handle v) {
  if (PyBool_Check(v.ptr())) return true;
  const std::string name = type_name(v);
  return name == "bool_" || name == "bool";
}

bool bool_of(py::handle v, const std::string& what) {
  if (!is_bool(v)) throw_invalid(fmt::format("{} must be True or False, got {}", what, type_name(v)));
  return PyObject_IsTrue(v.ptr()) == 1;
}

/// The keyword's value in the row's type; `name` is the keyword as written (maybe an alias).
OptionValue option_value(const DeformOptionRow& row, py::handle v, const std::string& name) {
  const std::string what = fmt::format("option '{}'", name);
  if (row.type == OptionType::boolean) return bool_of(v, what);
  if (row.type == OptionType::choice) return str_arg(v, what.c_str());
  // A numpy bool is a number to Python, not to an option.
  const char* kind = row.type == OptionType::number ? "a number" : "an integer";
  if (is_bool(v)) throw_invalid(fmt::format("{} must be {}, got {}", what, kind, type_name(v)));
  if (row.type == OptionType::number) return float_arg(v, what.c_str());
  const long long x = int_arg(v, what.c_str());
  const std::string wrong = integer_range_error(row, x);
  if (!wrong.empty()) throw_invalid(fmt::format("{} {}", what, wrong));
  return static_cast<std::int64_t>(x);
}

py::object python_value(const OptionValue& v) {
  return std::visit([](const auto& x) { return py::object(py::cast(x)); }, v);
}

/// Applies the keyword options on top of `o` (and checks them). Keys in `extra` are left alone.
DeformOptions apply_options(DeformOptions o, const py::dict& kwargs, const char* function,
                            const std::vector<std::string>& extra = {}) {
  std::vector<std::pair<const DeformOptionRow*, std::string>> seen;  // row, keyword as written
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    if (std::find(extra.begin(), extra.end(), name) != extra.end()) continue;
    const DeformOptionRow* row = find_deform_option(name);
    if (!row) {
      const DeformOptionRow* meant = closest_deform_option(name);
      std::string accepted = deform_option_names();
      for (const std::string& e : extra) accepted += ", " + e;
      throw py::type_error(fmt::format(
          "{}() got an unexpected keyword argument '{}'{}; the accepted options are: {}", function, name,
          meant ? fmt::format(" (did you mean '{}'?)", meant->name) : "", accepted));
    }
    const auto twice = std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == row; });
    if (twice != seen.end())
      throw py::type_error(fmt::format("{}() got '{}' and '{}', the same option ({}): give it once", function,
                                       twice->second, name, row->name));
    seen.emplace_back(row, name);
    row->set(o, option_value(*row, value, name));
  }
  check_options(o);
  return o;
}

py::dict options_dict(const DeformOptions& o, const std::vector<std::string>* only = nullptr) {
  py::dict d;
  for (const DeformOptionRow& row : deform_option_table()) {
    const std::string name(row.name);
    if (only && std::find(only->begin(), only->end(), name) == only->end()) continue;
    d[name.c_str()] = python_value(row.get(o));
  }
  return d;
}

std::string options_doc() {
  const DeformOptions d;
  std::string s;
  for (const DeformOptionRow& row : deform_option_table()) {
    std::string help(row.help);
    if (row.choices) help += ": " + fmt::format("{}", fmt::join(row.choices(), " | "));
    const std::string value = py::repr(python_value(row.get(d)));
    s += fmt::format("  {:<26} {}\n  {:<26}   default {}", row.name, help, "", value);
    if (!row.aliases.empty())
      s += fmt::format("; also accepted (deprecated): {}", fmt::join(row.aliases, ", "));
    s += "\n";
  }
  return s;
}

// ---- results ----------------------------------------------------------------------------------------

/// What the report says about the mesh, from its validation.
DeformReportContext mesh_context(const PolyMesh2& mesh, const ValidationReport& v) {
  DeformReportContext c;
  c.version = version();
  c.n_vertices = mesh.n_vertices();
  c.n_faces = mesh.n_faces();
  for (const Face& f : mesh.faces) (f.size() == 3 ? c.n_triangles : c.n_quads) += 1;
  c.n_components = v.n_components;
  c.flipped_faces = v.flipped_faces;
  c.bbox_diagonal = bbox_diagonal(mesh.points);
  c.notes = v.notes;
  return c;
}

using util::id_list;

/// The CLI's checks of a result (apps/deform.cpp), then (positions, report dict). `untangled` is
/// what make_deform_valid() did (none: untangle=False).
py::tuple finish(DeformResult&& r, const DeformOptions& options, DeformReportContext context, Index n_faces,
                 bool fail_on_inverted, double total_seconds, std::optional<ValidResultReport> untangled) {
  for (std::size_t v = 0; v < r.positions.size(); ++v)
    if (!r.positions[v].allFinite())
      throw NoValidResultError(fmt::format("the deformation produced a non-finite position at vertex {}", v));
  context.untangle_enabled = untangled.has_value();
  if (untangled) {
    require_valid(*untangled);  // NoValidResultError naming the element; nothing is returned
    context.untangle = std::move(untangled);
  }
  if (r.inverted_count > 0) {
    const std::string what = fmt::format("{} of {} elements are inverted: {}", r.inverted_count, n_faces,
                                         id_list(r.inverted_elements));
    if (fail_on_inverted)
      throw NoValidResultError(what + " (fail_on_inverted=True)",
                               r.inverted_elements.empty() ? -1 : r.inverted_elements.front());
    if (PyErr_WarnEx(PyExc_RuntimeWarning, (what + "; see report['inverted_elements']").c_str(), 1) != 0)
      throw py::error_already_set();
  }
  context.total_seconds = total_seconds;
  DeformOptions shown = options;
  shown.on_iteration = nullptr;
  py::object report = json_loads(deform_report_json(r, shown, context));
  return py::make_tuple(points_array(std::move(r.positions)), report);
}

/// make_deform_valid() with the handles fixed when `untangle` (GIL released by the caller),
/// interruptible through `poll`.
std::optional<ValidResultReport> valid_result(bool untangle, const PolyMesh2& mesh, DeformResult& r,
                                              std::span<const Index> handles, InterruptPoll& poll) {
  if (!untangle) return std::nullopt;
  UntangleOptions o;
  o.should_continue = [&poll](const UntangleProgress&) { return poll.poll(); };
  return make_deform_valid(mesh, r, handles, o);
}

using util::seconds_since;

std::vector<Vec2> targets_of(py::handle targets, std::size_t k) {
  std::vector<Vec2> t = to_points2(targets, "targets");
  if (t.size() != k)
    throw HandleError(
        fmt::format("{} handles but {} targets: give one (x, y) target per handle", k, t.size()));
  return t;
}

// ---- the Deformer class --------------------------------------------------------------------------

struct PyDeformer {
  std::unique_ptr<Deformer> deformer;
  DeformReportContext context;
  std::unique_ptr<InterruptPoll> poll;
  std::mutex busy;

  PyDeformer(py::handle V, py::handle F, const py::dict& kwargs) {
    PolyMesh2 mesh = to_poly_mesh(V, F);
    DeformOptions o = apply_options(DeformOptions{}, kwargs, "Deformer");
    const ValidationReport v = validate_mesh(mesh);
    context = mesh_context(mesh, v);
    o.on_iteration = callback();
    py::gil_scoped_release release;
    deformer = std::make_unique<Deformer>(std::move(mesh), std::move(o));
  }

  std::function<bool(const IterationInfo&)> callback() {
    return [this](const IterationInfo&) { return poll ? poll->poll() : true; };
  }

  std::unique_lock<std::mutex> lock() {
    std::unique_lock<std::mutex> l(busy, std::try_to_lock);
    if (!l.owns_lock()) throw std::runtime_error("this Deformer is in use by another thread");
    return l;
  }
};

constexpr const char* deform_doc_head = R"doc(deform(V, F, handles, targets, **options) -> (X, report)

Deforms a planar triangle, quad or mixed mesh as rigidly as possible so that vertex handles[i]
reaches targets[i] (docs/DEFORM.md). One-shot: builds a Deformer, factorises, solves; use Deformer
to move the same handles many times with one factorisation.

V        (n, 2) float64 rest positions.
F        (m, 3) or (m, 4) ints (-1 in the 4th column: a triangle), or a list of 3- and
         4-vertex lists. Faces are oriented counter-clockwise first (as the CLI does).
handles  (k,) ints: the controlled vertices (0-based).
targets  (k, 2) float64: where they go.

Returns X, an (n, 2) float64 array of the deformed positions, and report, a dict with the keys of
the CLI's `rigidsweep deform --report` JSON (docs/CLI.md): iterations, energy, energy_history,
converged, stop_reason, inverted_count, inverted_elements, max_handle_error, area_ratio_min/max,
options, times, mesh, ...

Options (keyword arguments: the keys of a handle file's "options" object; the CLI's flags are the
same names in kebab-case, --max-iterations for max_iterations; the choices are named alike):
)doc";

constexpr const char* deform_doc_tail =
    R"doc(  untangle                   untangle inverted elements with the handles held in place
                               (docs/DEFORM.md "Valid results"); what was done is
                               report['untangle']; if impossible, raise NoValidResultError
                               naming the element. False: the raw result, with a RuntimeWarning
                               default True
  fail_on_inverted           raise NoValidResultError if the result has inverted elements
                               (with untangle=False) default False (a RuntimeWarning instead)

An unknown keyword raises TypeError listing the accepted ones. Bad values raise
InvalidInputError; bad handles (out of range, repeated, a component without a handle) raise
HandleError; a failed factorisation SolverError; a non-finite result NoValidResultError; all
with the library's message. Ctrl-C interrupts the iterations (KeyboardInterrupt); the GIL is
released while the library works.

Example:
    X, report = rigidsweep.deform(V, F, [0, 40], [[0, 0], [3, 2]], method="arap", max_iterations=50)
)doc";

}  // namespace

void bind_deform(py::module_& m) {
  const std::string opts = options_doc();

  m.def(
      "deform",
      [](py::handle V, py::handle F, py::handle handles, py::handle targets, const py::kwargs& kwargs) {
        const auto start = std::chrono::steady_clock::now();
        PolyMesh2 mesh = to_poly_mesh(V, F);
        DeformOptions options =
            apply_options(DeformOptions{}, kwargs, "deform", {"fail_on_inverted", "untangle"});
        const bool fail_on_inverted = kwargs.contains("fail_on_inverted") &&
                                      bool_of(kwargs["fail_on_inverted"], "option 'fail_on_inverted'");
        const bool untangle =
            !kwargs.contains("untangle") || bool_of(kwargs["untangle"], "option 'untangle'");
        const std::vector<Index> vertices = to_index_vector(handles, "handles");
        const std::vector<Vec2> t = targets_of(targets, vertices.size());
        std::vector<Handle> hs(vertices.size());
        for (std::size_t i = 0; i < hs.size(); ++i) hs[i] = Handle{vertices[i], t[i]};
        const ValidationReport validation = validate_mesh(mesh);
        DeformReportContext context = mesh_context(mesh, validation);
        context.n_handles = static_cast<Index>(hs.size());

        InterruptPoll poll;
        options.on_iteration = [&poll](const IterationInfo&) { return poll.poll(); };
        DeformResult r;
        std::optional<ValidResultReport> untangled;
        {
          py::gil_scoped_release release;
          r = deform(mesh, hs, options);
          if (!poll.raised()) untangled = valid_result(untangle, mesh, r, vertices, poll);
        }
        poll.rethrow_if_raised();
        return finish(std::move(r), options, std::move(context), mesh.n_faces(), fail_on_inverted,
                      seconds_since(start), std::move(untangled));
      },
      py::arg("V"), py::arg("F"), py::arg("handles"), py::arg("targets"),
      (std::string(deform_doc_head) + opts + deform_doc_tail).c_str());

  py::class_<PyDeformer> cls(m, "Deformer",
                             (std::string(R"doc(Deformer(V, F, **options)

The as-rigid-as-possible deformer that keeps its factorisation while the handle set is unchanged:
the first solve() after set_handles() factorises, then every solve() for new targets costs only the
iterations (the interactive drag loop).

V, F as for deform(); the mesh is validated and oriented counter-clockwise here. Options as for
deform():
)doc") + opts + R"doc(
Example:
    d = rigidsweep.Deformer(V, F, method="paper")
    d.set_handles([0, 40])
    for t in path:
        X, report = d.solve([[0, 0], t])  # report['factorizations'] is 0 after the first solve
)doc")
                                 .c_str());
  cls.def(py::init([](py::handle V, py::handle F, const py::kwargs& kwargs) {
            return std::make_unique<PyDeformer>(V, F, kwargs);
          }),
          py::arg("V"), py::arg("F"));
  cls.def(
      "set_handles",
      [](PyDeformer& self, py::handle handles) {
        const std::vector<Index> v = to_index_vector(handles, "handles");
        auto lock = self.lock();
        py::gil_scoped_release release;
        self.deformer->set_handles(v);
      },
      py::arg("handles"),
      R"doc(set_handles(handles)

Chooses the controlled vertices ((k,) ints, 0-based); the next solve() factorises for them, later
ones reuse the factors (except with reference='affine', whose rest shape follows the targets).
Raises HandleError for an out-of-range or repeated vertex, or a component without a handle (two
for method='siiv'); SolverError if the factorisation fails.)doc");
  cls.def(
      "solve",
      [](PyDeformer& self, py::handle targets, py::handle initial, bool fail_on_inverted, bool untangle) {
        const auto start = std::chrono::steady_clock::now();
        const std::vector<Vec2> t = targets_of(targets, self.deformer->handle_vertices().size());
        const std::vector<Vec2> x0 = initial.is_none() ? std::vector<Vec2>{} : to_points2(initial, "initial");
        if (!initial.is_none() && x0.size() != static_cast<std::size_t>(self.deformer->rest().n_vertices()))
          throw_invalid(fmt::format("initial has {} positions for {} vertices", x0.size(),
                                    self.deformer->rest().n_vertices()));
        auto lock = self.lock();
        self.poll = std::make_unique<InterruptPoll>();
        DeformResult r;
        std::optional<ValidResultReport> untangled;
        {
          py::gil_scoped_release release;
          r = x0.empty() ? self.deformer->solve(t) : self.deformer->solve(t, x0);
          if (!self.poll->raised())
            untangled = valid_result(untangle, self.deformer->rest(), r, self.deformer->handle_vertices(),
                                     *self.poll);
        }
        std::unique_ptr<InterruptPoll> poll = std::move(self.poll);
        poll->rethrow_if_raised();
        DeformReportContext context = self.context;
        context.n_handles = static_cast<Index>(t.size());
        return finish(std::move(r), self.deformer->options(), std::move(context),
                      self.deformer->rest().n_faces(), fail_on_inverted, seconds_since(start),
                      std::move(untangled));
      },
      py::arg("targets"), py::arg("initial") = py::none(), py::kw_only(), py::arg("fail_on_inverted") = false,
      py::arg("untangle") = true,
      R"doc(solve(targets, initial=None, *, fail_on_inverted=False, untangle=True) -> (X, report)

Solves for new handle targets ((k, 2) float64, targets[i] for the i-th vertex given to
set_handles), starting from `initial` ((n, 2), optional) or the option `initial`. Returns the
deformed positions and the report dict, as deform(); inverted elements are untangled with the
handles held in place unless untangle=False (report['untangle']). Raises HandleError if the target
count differs from the handle count or a target is not finite, NoValidResultError if no valid
result exists.)doc");
  cls.def(
      "set_options",
      [](PyDeformer& self, const py::kwargs& kwargs) {
        auto lock = self.lock();
        DeformOptions o = apply_options(self.deformer->options(), kwargs, "set_options");
        o.on_iteration = self.callback();
        py::gil_scoped_release release;
        self.deformer->set_options(o);
      },
      R"doc(set_options(**options)

Changes options (the keywords of deform()) on top of the current ones. Iterations, tolerances and
the initial guess keep the factorisation; method, omega, elastic_weights, constraints, formulation,
reference re-factorise on the next solve.)doc");
  cls.def_property_readonly(
      "options", [](const PyDeformer& self) { return options_dict(self.deformer->options()); },
      "The current options as a dict (the keywords of deform()).");
  cls.def_property_readonly(
      "handles",
      [](const PyDeformer& self) {
        const auto h = self.deformer->handle_vertices();
        return vector_array(std::vector<Index>(h.begin(), h.end()));
      },
      "(k,) int32: the vertices given to set_handles().");
  cls.def_property_readonly(
      "factorizations", [](const PyDeformer& self) { return self.deformer->factorizations(); },
      "Numeric factorisations so far (the first solve of a handle set factorises; later ones reuse it).");
  cls.def_property_readonly(
      "rest",
      [](const PyDeformer& self) {
        PolyMesh2 rest = self.deformer->rest();
        return py::make_tuple(points_array(std::move(rest.points)), faces_array(std::move(rest.faces)));
      },
      "(V, F): the rest mesh as validated (faces counter-clockwise).");
  cls.def_property_readonly(
      "n_vertices", [](const PyDeformer& self) { return self.deformer->rest().n_vertices(); },
      "Number of vertices.");
  cls.def("__repr__", [](const PyDeformer& self) {
    return fmt::format("<rigidsweep.Deformer: {} vertices, {} faces, {} handles, method {}>",
                       self.deformer->rest().n_vertices(), self.deformer->rest().n_faces(),
                       self.deformer->handle_vertices().size(), to_string(self.deformer->options().method));
  });

  m.def(
      "read_handles",
      [](py::handle path, py::handle V, py::handle F) {
        const std::filesystem::path p = to_path(path);
        PolyMesh2 mesh;
        mesh.points = to_points2(V, "V");
        if (!F.is_none()) mesh.faces = to_faces(F, mesh.n_vertices(), "F");
        const HandleFile file = read_handle_file(p, mesh);
        std::vector<Index> vertices;
        std::vector<Vec2> targets;
        for (const Handle& h : file.handles) {
          vertices.push_back(h.vertex);
          targets.push_back(h.position);
        }
        return py::make_tuple(vector_array(std::move(vertices)), points_array(std::move(targets)),
                              options_dict(file.options, &file.option_keys));
      },
      py::arg("path"), py::arg("V"), py::arg("F") = py::none(),
      R"doc(read_handles(path, V, F=None) -> (handles, targets, options)

Reads a handle file (JSON, docs/CLI.md "Handle files": vertex handles and box/disk regions moved
rigidly) against the mesh's rest positions V ((n, 2) float64). Returns the handle vertices ((k,)
int32, deduplicated, in order of first appearance), their targets ((k, 2) float64) and the
file's "options" as a dict of deform() keywords (only those the file sets), so that

    h, t, opts = rigidsweep.read_handles("bend.json", V, F)
    X, report = rigidsweep.deform(V, F, h, t, **opts)

does what `rigidsweep deform MESH --handles bend.json` does.
Raises ParseError / HandleError ('FILE:LINE: ...'), IoError.)doc");

  m.def(
      "default_options", []() { return options_dict(DeformOptions{}); },
      "default_options() -> dict\n\nThe default value of every deform() option.");
}

}  // namespace rigidsweep::python
