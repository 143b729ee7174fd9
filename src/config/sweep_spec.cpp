#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/sweep/outline.hpp>

#include "deform_options_json.hpp"
#include "json_doc.hpp"
#include "quality_json_detail.hpp"
#include "shape_json.hpp"

namespace rigidsweep {
namespace {

using config_detail::child_pointer;
using config_detail::Json;
using config_detail::JsonDoc;
using config_detail::JsonReader;

/// "target.loops[1]: ..." -> "/target/loops/1": where a library message about a key points to.
std::string pointer_from_message(const std::string& msg) {
  std::size_t end = 0;
  while (end < msg.size() && (std::isalnum(static_cast<unsigned char>(msg[end])) || msg[end] == '_' ||
                              msg[end] == '.' || msg[end] == '[' || msg[end] == ']'))
    ++end;
  std::string label = msg.substr(0, end);
  std::string ptr;
  std::string token;
  auto flush = [&] {
    if (!token.empty()) ptr += "/" + token;
    token.clear();
  };
  for (char c : label) {
    if (c == '.' || c == '[' || c == ']')
      flush();
    else
      token += c;
  }
  flush();
  return ptr;
}

/// Runs a library check, turning its InvalidInputError into FILE:LINE form at the key it names.
template <class F>
void with_location(const JsonDoc& doc, const std::string& fallback_pointer, F&& f) {
  try {
    f();
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidInputError& e) {
    std::string ptr = pointer_from_message(e.what());
    if (ptr.empty() || doc.lines.find(ptr) == doc.lines.end()) {
      // Fall back to the nearest known ancestor, else to the caller's key.
      std::int64_t line = ptr.empty() ? 0 : doc.line_of(ptr);
      if (line == 0) line = doc.line_of(fallback_pointer);
      throw ParseError(doc.file, line, e.what());
    }
    throw ParseError(doc.file, doc.line_of(ptr), e.what());
  }
}

Vec2 get_point2(const JsonReader& r, const Json& v, const std::string& p) {
  double xy[2];
  r.get_doubles(v, p, xy, 2);
  return Vec2(xy[0], xy[1]);
}

Vec3 get_point3(const JsonReader& r, const Json& v, const std::string& p) {
  double xyz[3];
  r.get_doubles(v, p, xyz, 3);
  return Vec3(xyz[0], xyz[1], xyz[2]);
}

std::vector<Loop2> get_loops(const JsonReader& r, const Json& v, const std::string& p) {
  r.expect_array(v, p);
  if (v.empty()) r.fail(p, "needs at least one loop (the outer boundary)");
  std::vector<Loop2> loops;
  for (std::size_t l = 0; l < v.size(); ++l) {
    const std::string lp = child_pointer(p, l);
    const Json& loop = r.expect_array(v[l], lp);
    Loop2 pts;
    for (std::size_t i = 0; i < loop.size(); ++i) pts.push_back(get_point2(r, loop[i], child_pointer(lp, i)));
    // A closing point equal to the first is a common habit; drop it rather than fail.
    if (pts.size() > 3 && pts.front() == pts.back()) pts.pop_back();
    if (pts.size() < 3) r.fail(lp, fmt::format("a loop needs at least 3 points, got {}", pts.size()));
    loops.push_back(std::move(pts));
  }
  return loops;
}

PolyMesh2 read_mesh_key(const JsonReader& r, const Json& v, const std::string& p,
                        const std::filesystem::path& base_dir, std::string& name) {
  std::filesystem::path file = r.get_string(v, p);
  if (file.empty()) r.fail(p, "the mesh path is empty");
  if (file.is_relative()) file = base_dir / file;
  name = file.string();
  const std::string where = fmt::format("{}: ", config_detail::pointer_label(p));
  try {
    return read_poly_mesh(file);
  } catch (const ParseError& e) {
    throw ParseError(r.doc().file, r.doc().line_of(p), where + e.what());
  } catch (const IoError& e) {
    throw IoError(fmt::format("{}:{}: {}{}", r.doc().file, r.doc().line_of(p), where, e.what()));
  } catch (const InvalidInputError& e) {
    throw ParseError(r.doc().file, r.doc().line_of(p), where + e.what());
  }
}

int get_int(const JsonReader& r, const Json& v, const std::string& p, std::int64_t lo) {
  const std::int64_t x = r.get_integer(v, p);
  if (x < lo) r.fail(p, fmt::format("must be at least {}, got {}", lo, x));
  if (x > 2147483647) r.fail(p, fmt::format("is too large ({})", x));
  return static_cast<int>(x);
}

template <class Parse>
auto get_enum(const JsonReader& r, const Json& v, const std::string& p, Parse parse) {
  const std::string s = r.get_string(v, p);
  try {
    return parse(s);
  } catch (const InvalidInputError& e) {
    r.fail(p, e.what());
  }
}

void parse_source(const JsonReader& r, const Json& v, const std::string& p, const std::filesystem::path& base,
                  SourceSpec& s) {
  r.expect_object(v, p, {"mesh", "loops", "size"});
  if (v.contains("mesh") && v.contains("loops")) r.fail(p, "give either \"mesh\" or \"loops\", not both");
  if (!v.contains("mesh") && !v.contains("loops"))
    r.fail(p, "needs \"mesh\" (a quad mesh file) or \"loops\" with a \"size\" (an outline to mesh)");
  if (v.contains("mesh")) {
    if (v.contains("size")) r.fail(child_pointer(p, "size"), "is only used with \"loops\"");
    s.mesh = read_mesh_key(r, v["mesh"], child_pointer(p, "mesh"), base, s.name);
  } else {
    s.loops = get_loops(r, v["loops"], child_pointer(p, "loops"));
    s.name = "source.loops";
    if (!v.contains("size")) r.fail(p, "\"loops\" needs a \"size\" (the element size of the quad mesh)");
    s.size = r.get_double(v["size"], child_pointer(p, "size"));
    if (!(s.size > 0.0)) r.fail(child_pointer(p, "size"), fmt::format("must be positive, got {}", s.size));
  }
}

void parse_target(const JsonReader& r, const Json& v, const std::string& p, const std::filesystem::path& base,
                  TargetSpec& t) {
  r.expect_object(v, p, {"mesh", "loops", "hole_matching"});
  if (v.contains("mesh") && v.contains("loops")) r.fail(p, "give either \"loops\" or \"mesh\", not both");
  if (!v.contains("mesh") && !v.contains("loops"))
    r.fail(p, "needs \"loops\" (the target outline) or \"mesh\" (a target face mesh)");
  if (v.contains("mesh"))
    t.mesh = read_mesh_key(r, v["mesh"], child_pointer(p, "mesh"), base, t.name);
  else {
    t.loops = get_loops(r, v["loops"], child_pointer(p, "loops"));
    t.name = "target.loops";
  }
  if (v.contains("hole_matching"))
    t.hole_matching = get_enum(r, v["hole_matching"], child_pointer(p, "hole_matching"), parse_hole_matching);
}

void parse_path(const JsonReader& r, const Json& v, const std::string& p, PathSpec& path) {
  r.expect_object(v, p,
                  {"type", "direction", "length", "axis_point", "axis_direction", "angle_deg", "points",
                   "layers", "twist_deg"});
  if (v.contains("type")) path.type = get_enum(r, v["type"], child_pointer(p, "type"), parse_path_type);
  const std::string type(to_string(path.type));
  auto only = [&](std::initializer_list<std::string_view> keys, PathType owner) {
    for (std::string_view k : keys)
      if (v.contains(std::string(k)) && path.type != owner)
        r.fail(child_pointer(p, k), fmt::format("is not used by a path of type \"{}\" (it belongs to \"{}\")",
                                                type, to_string(owner)));
  };
  only({"direction", "length"}, PathType::extrude);
  only({"axis_point", "axis_direction", "angle_deg"}, PathType::revolve);
  only({"points"}, PathType::guide);
  auto require = [&](std::string_view k) {
    if (!v.contains(std::string(k))) r.fail(p, fmt::format("a path of type \"{}\" needs \"{}\"", type, k));
  };
  switch (path.type) {
    case PathType::extrude:
      require("length");
      if (v.contains("direction"))
        path.direction = get_point3(r, v["direction"], child_pointer(p, "direction"));
      path.length = r.get_double(v["length"], child_pointer(p, "length"));
      break;
    case PathType::revolve:
      require("axis_point");
      require("axis_direction");
      require("angle_deg");
      path.axis_point = get_point3(r, v["axis_point"], child_pointer(p, "axis_point"));
      path.axis_direction = get_point3(r, v["axis_direction"], child_pointer(p, "axis_direction"));
      path.angle_deg = r.get_double(v["angle_deg"], child_pointer(p, "angle_deg"));
      break;
    case PathType::guide: {
      require("points");
      const std::string pp = child_pointer(p, "points");
      const Json& pts = r.expect_array(v["points"], pp);
      for (std::size_t i = 0; i < pts.size(); ++i)
        path.guide.push_back(get_point3(r, pts[i], child_pointer(pp, i)));
      break;
    }
  }
  if (v.contains("layers")) {
    const std::string lp = child_pointer(p, "layers");
    const Json& l = v["layers"];
    if (l.is_array()) {
      if (l.empty()) r.fail(lp, "a list of layer thicknesses needs at least one entry");
      for (std::size_t i = 0; i < l.size(); ++i) {
        const double w = r.get_double(l[i], child_pointer(lp, i));
        if (!(w > 0.0))
          r.fail(child_pointer(lp, i), fmt::format("a layer thickness must be positive, got {}", w));
        path.layer_weights.push_back(w);
      }
    } else if (l.is_number()) {
      const std::int64_t n = r.get_integer(l, lp);
      if (n < 1) r.fail(lp, fmt::format("must be at least 1, got {}", n));
      if (n > 1000000) r.fail(lp, fmt::format("is too large ({})", n));
      path.layers = static_cast<Index>(n);
    } else {
      r.fail(lp, "must be a layer count or a list of relative layer thicknesses, got " +
                     config_detail::type_name(l));
    }
  }
  if (v.contains("twist_deg")) path.twist_deg = r.get_double(v["twist_deg"], child_pointer(p, "twist_deg"));
}

void parse_untangle(const JsonReader& r, const Json& v, const std::string& p, UntangleOptions& o) {
  r.expect_object(
      v, p,
      {"local_first", "local_passes", "global", "polish", "region_rings", "lambda", "reference", "max_outer",
       "max_inner", "outer_tolerance", "inner_tolerance", "epsilon_floor", "max_seconds", "shape_optimize"});
  for (const auto& [key, value] : v.items()) {
    const std::string k = child_pointer(p, key);
    if (key == "local_first")
      o.local_first = r.get_bool(value, k);
    else if (key == "local_passes")
      o.local_passes = get_int(r, value, k, 0);
    else if (key == "global")
      o.global = r.get_bool(value, k);
    else if (key == "polish")
      o.polish = r.get_bool(value, k);
    else if (key == "region_rings")
      o.region_rings = get_int(r, value, k, -2147483647);
    else if (key == "lambda")
      o.lambda = r.get_double(value, k);
    else if (key == "reference")
      o.reference = get_enum(r, value, k, parse_untangle_reference);
    else if (key == "max_outer")
      o.max_outer = get_int(r, value, k, 0);
    else if (key == "max_inner")
      o.max_inner = get_int(r, value, k, 0);
    else if (key == "outer_tolerance")
      o.outer_tolerance = r.get_double(value, k);
    else if (key == "inner_tolerance")
      o.inner_tolerance = r.get_double(value, k);
    else if (key == "epsilon_floor")
      o.epsilon_floor = r.get_double(value, k);
    else if (key == "max_seconds")
      o.max_seconds = r.get_double(value, k);
    else if (key == "shape_optimize")
      o.shape_optimize = r.get_bool(value, k);
  }
  try {
    check_options(o);
  } catch (const InvalidInputError& e) {
    r.fail(p, e.what());
  }
}

void parse_shape(const JsonReader& r, const Json& v, const std::string& p, ShapeSpec& o) {
  r.expect_object(v, p,
                  {"optimize", "source", "slide_boundary", "max_passes", "min_edge_ratio", "max_seconds"});
  for (const auto& [key, value] : v.items()) {
    const std::string k = child_pointer(p, key);
    if (key == "optimize")
      o.optimize = r.get_bool(value, k);
    else if (key == "source")
      o.source = r.get_bool(value, k);
    else if (key == "slide_boundary")
      o.options.slide_boundary = r.get_bool(value, k);
    else if (key == "max_passes")
      o.options.max_passes = get_int(r, value, k, 0);
    else if (key == "min_edge_ratio")
      o.options.min_edge_ratio = r.get_double(value, k);
    else if (key == "max_seconds")
      o.options.max_seconds = r.get_double(value, k);
  }
  try {
    check_options(o.options);
  } catch (const InvalidInputError& e) {
    r.fail(p, e.what());
  }
}

void parse_correspondence(const JsonReader& r, const Json& v, const std::string& p,
                          CorrespondenceOptions& o) {
  r.expect_object(v, p, {"corner_angle_deg", "unmatched_source_corner_cost"});
  if (v.contains("corner_angle_deg")) {
    const std::string k = child_pointer(p, "corner_angle_deg");
    o.corner_angle_deg = r.get_double(v["corner_angle_deg"], k);
    if (!(o.corner_angle_deg > 0.0 && o.corner_angle_deg < 180.0))
      r.fail(k, fmt::format("must lie in (0, 180), got {}", o.corner_angle_deg));
  }
  if (v.contains("unmatched_source_corner_cost")) {
    const std::string k = child_pointer(p, "unmatched_source_corner_cost");
    o.unmatched_source_corner_cost = r.get_double(v["unmatched_source_corner_cost"], k);
    if (!(o.unmatched_source_corner_cost >= 0.0)) r.fail(k, "must be >= 0");
  }
}

using OJson = nlohmann::ordered_json;

OJson number(double v) {
  return std::isfinite(v) ? OJson(v) : OJson(nullptr);
}
OJson vec(const Vec2& p) {
  return OJson::array({number(p.x()), number(p.y())});
}
OJson vec(const Vec3& p) {
  return OJson::array({number(p.x()), number(p.y()), number(p.z())});
}
OJson numbers(const std::vector<double>& v) {
  OJson a = OJson::array();
  for (double x : v) a.push_back(number(x));
  return a;
}

OJson stage_json(const StageReport& s) {
  OJson j = OJson::object();
  j["method"] = s.method;
  j["iterations"] = s.iterations;
  j["energy"] = number(s.energy);
  j["converged"] = s.converged;
  j["inverted_before_untangle"] = s.inverted_before;
  OJson ids = OJson::array();
  for (std::size_t i = 0; i < s.inverted_elements_before.size() && i < 100; ++i)
    ids.push_back(s.inverted_elements_before[i]);
  j["inverted_elements_before_untangle"] = std::move(ids);
  j["inverted_after"] = s.inverted_after;
  j["untangled"] = s.untangled;
  j["untangle_iterations"] = s.untangle_iterations;
  j["untangle_local_moves"] = s.untangle_local_moves;
  j["min_planar_scaled_jacobian"] = number(s.min_quality);
  j["max_boundary_error"] = number(s.max_boundary_error);
  j["seconds"] = number(s.seconds);
  j["untangle_seconds"] = number(s.untangle_seconds);
  if (s.shape_ran) {
    OJson shape = {{"ran", true}, {"slide_boundary", s.shape_slide}};
    shape.update(config_detail::shape_result_json(s.shape));
    j["shape"] = std::move(shape);
  }
  return j;
}

OJson second_order_json(const HighOrderReport& h) {
  return {{"element", std::string(hex_element_name(h.element))},
          {"mid_edge_nodes", h.mid_edge_nodes},
          {"curved_edges", h.curved_edges},
          {"curved_faces", h.curved_faces},
          {"straightened_hexes", h.straightened_hexes},
          {"nonpositive_hexes", h.nonpositive_hexes},
          {"min_gauss_jacobian_ratio", number(h.min_jacobian_ratio)}};
}

/// "order": 1 | 2 and "element": "hex8" | "hex20" | "hex27" (docs/SWEEP.md "Second-order hexes"):
/// order 2 alone means hex20; an element alone sets its order; the two must agree.
HexElement parse_element(const JsonReader& r, const Json& root) {
  int order = 0;
  if (root.contains("order")) {
    const std::int64_t o = r.get_integer(root["order"], "/order");
    if (o != 1 && o != 2) r.fail("/order", fmt::format("must be 1 or 2, got {}", o));
    order = static_cast<int>(o);
  }
  if (!root.contains("element")) return order == 2 ? HexElement::hex20 : HexElement::hex8;
  const HexElement e = get_enum(r, root["element"], "/element", parse_hex_element);
  if (order != 0 && (order == 1) != (e == HexElement::hex8))
    r.fail("/element", fmt::format("{} does not have order {}", hex_element_name(e), order));
  return e;
}

}  // namespace

SweepSpec parse_sweep_spec(std::string_view json_text, const std::string& file_name,
                           const std::filesystem::path& base_dir) {
  const JsonDoc doc = config_detail::parse_json(json_text, file_name);
  const JsonReader r(doc);
  const Json& root = doc.root;
  r.expect_object(root, "",
                  {"description", "source", "target", "path", "projection", "layers_method", "correspondence",
                   "deform", "untangle", "shape", "order", "element"});
  for (const char* k : {"source", "target", "path"})
    if (!root.contains(k)) r.fail("", fmt::format("missing key \"{}\"", k));
  SweepSpec s;
  if (root.contains("description")) (void)r.get_string(root["description"], "/description");
  parse_source(r, root["source"], "/source", base_dir, s.source);
  parse_target(r, root["target"], "/target", base_dir, s.target);
  parse_path(r, root["path"], "/path", s.path);
  if (root.contains("projection"))
    s.projection = get_enum(r, root["projection"], "/projection", parse_projection_method);
  if (root.contains("layers_method"))
    s.layers_method = get_enum(r, root["layers_method"], "/layers_method", parse_layers_method);
  if (root.contains("correspondence"))
    parse_correspondence(r, root["correspondence"], "/correspondence", s.correspondence);
  if (root.contains("deform")) config_detail::apply_deform_options(r, root["deform"], "/deform", s.deform);
  if (root.contains("untangle")) parse_untangle(r, root["untangle"], "/untangle", s.untangle);
  if (root.contains("shape")) parse_shape(r, root["shape"], "/shape", s.shape);
  s.element = parse_element(r, root);

  with_location(doc, "", [&] { check_spec(s); });
  with_location(doc, "/path", [&] {
    if (s.source.mesh) check_revolve_axis(s.path, s.source.mesh->points, "source node");
    for (std::size_t l = 0; l < s.source.loops.size(); ++l)
      check_revolve_axis(s.path, s.source.loops[l], fmt::format("source.loops[{}] point", l));
    for (std::size_t l = 0; l < s.target.loops.size(); ++l)
      check_revolve_axis(s.path, s.target.loops[l], fmt::format("target.loops[{}] point", l));
    if (s.target.mesh) check_revolve_axis(s.path, s.target.mesh->points, "target mesh node");
  });
  return s;
}

SweepSpec read_sweep_spec(const std::filesystem::path& path) {
  const std::string text = config_detail::read_text_file(path);
  return parse_sweep_spec(text, path.string(), path.parent_path());
}

std::string sweep_report_json(const SweepSpec& spec, const SweepResult& res, const SweepReportContext& ctx) {
  OJson j = OJson::object();
  if (!ctx.version.empty()) j["version"] = ctx.version;
  if (!ctx.spec_file.empty()) j["spec"] = ctx.spec_file;
  if (!ctx.output_file.empty()) j["output"] = ctx.output_file;
  Index nb = 0;
  for (const auto& l : res.correspondence.loops) nb += static_cast<Index>(l.nodes.size());
  j["source"] = {{"name", spec.source.name},
                 {"nodes", res.source.n_vertices()},
                 {"quads", res.source.n_faces()},
                 {"boundary_nodes", nb},
                 {"loops", res.correspondence.loops.size()}};
  j["path"] = {
      {"type", std::string(to_string(spec.path.type))},
      {"layers", res.n_hexes > 0 && res.source.n_faces() > 0 ? res.n_hexes / res.source.n_faces() : 0},
      {"twist_deg", number(spec.path.twist_deg)}};
  OJson corners = OJson::array();
  for (std::size_t ci = 0; ci < res.correspondence.corners.size(); ++ci) {
    const CornerReport& c = res.correspondence.corners[ci];
    const CornerQuality cq = ci < res.corner_quality.size() ? res.corner_quality[ci] : CornerQuality{};
    const bool matched = c.target_vertex >= 0;
    corners.push_back(
        {{"loop", c.loop},
         {"how", std::string(to_string(c.how))},
         {"target_vertex", c.target_vertex >= 0 ? OJson(c.target_vertex) : OJson(nullptr)},
         {"target_position", c.target_vertex >= 0 ? vec(c.target_position) : OJson(nullptr)},
         {"target_angle_deg", c.target_vertex >= 0 ? number(c.target_angle_deg) : OJson(nullptr)},
         {"source_node", c.source_node},
         {"source_elements", c.source_elements},
         {"source_angle_deg", number(c.source_angle_deg)},
         {"source_is_corner", c.source_is_corner},
         {"k", cq.k},
         {"theta_over_k_deg", matched ? number(cq.theta_over_k_deg) : OJson(nullptr)},
         {"ceiling", matched ? number(cq.ceiling) : OJson(nullptr)},
         {"achieved_sj", number(cq.achieved)},
         {"note", c.note}});
  }
  j["corners"] = std::move(corners);
  const QualityCeiling& qc = res.ceiling;
  j["ceiling"] = {{"worst_corner_ceiling", number(qc.worst_corner_ceiling)},
                  {"worst_corner", qc.worst_corner >= 0 ? OJson(qc.worst_corner) : OJson(nullptr)},
                  {"source_min_sj", number(qc.source_min_sj)},
                  {"end_face_min_sj", number(qc.end_face_min_sj)},
                  {"bound", number(qc.bound)},
                  {"min_planar_sj", number(std::min(qc.source_min_sj, qc.end_face_min_sj))},
                  {"min_hex_sj", number(qc.min_hex_sj)},
                  {"within", qc.within},
                  {"reason", qc.reason}};
  j["projection"] = stage_json(res.projection);
  OJson tried = OJson::array();
  for (LayersMethod m : res.layers_tried) tried.push_back(std::string(to_string(m)));
  OJson per = OJson::array();
  for (const LayerReport& l : res.layers) {
    OJson e = stage_json(l.stage);
    e["layer"] = l.layer;
    e["t"] = number(l.t);
    per.push_back(std::move(e));
  }
  j["layers"] = {{"method", std::string(to_string(res.layers_method))},
                 {"tried", std::move(tried)},
                 {"interior", std::move(per)}};
  j["hexes"] = {{"nodes", res.n_nodes},
                {"hexes", res.n_hexes},
                {"checked", res.hexes.done},
                {"inverted", res.hexes.n_inverted},
                {"min_scaled_jacobian", number(res.hexes.min_scaled_jacobian)},
                {"worst_hex", res.hexes.worst_hex},
                {"worst_layer", res.hexes.worst_layer},
                {"worst_centroid", vec(res.hexes.worst_centroid)},
                {"per_layer_min_sj", numbers(res.hexes.per_layer_min_sj)},
                {"per_layer_mean_sj", numbers(res.hexes.per_layer_mean_sj)},
                {"source_face_min_planar_sj", number(res.hexes.source_face_min_planar_sj)},
                {"end_face_min_planar_sj", number(res.hexes.end_face_min_planar_sj)},
                {"interior_layers_ok", res.hexes.interior_layers_ok},
                {"worst_interior_layer", res.hexes.worst_interior_layer},
                {"blend_skew", number(res.hexes.blend_skew)}};
  if (spec.element != HexElement::hex8) {
    j["hexes"]["second_order"] = second_order_json(res.high_order);
  }
  j["times"] = {{"read", number(ctx.read_seconds)},
                {"meshing", number(res.times.meshing)},
                {"correspondence", number(res.times.correspondence)},
                {"projection", number(res.times.projection)},
                {"layers", number(res.times.layers)},
                {"assembly", number(res.times.assembly)},
                {"check", number(res.times.check)},
                {"sweep_total", number(res.times.total)},
                {"write", number(ctx.write_seconds)}};
  j["notes"] = res.notes;
  if (ctx.quality) j["quality"] = config_detail::quality_report_to_json(*ctx.quality);
  return j.dump(2) + "\n";
}

void write_sweep_report(const std::filesystem::path& path, const SweepSpec& spec, const SweepResult& result,
                        const SweepReportContext& context) {
  const std::string text = sweep_report_json(spec, result, context);
  AtomicFile f(path);
  f.stream() << text;
  f.commit();
}

namespace {

std::string tag_or_name(const JsonReader& r, const Json& v, const std::string& p) {
  if (v.is_number_integer()) return std::to_string(get_int(r, v, p, 1));
  const std::string s = r.get_string(v, p);
  if (s.empty()) r.fail(p, "names no face (an empty string)");
  return s;
}

OJson classification_json(const CadClassification& cls) {
  OJson vols = OJson::array();
  for (std::size_t i = 0; i < cls.volumes.size(); ++i) {
    const CadVolumeClass& c = cls.volumes[i];
    OJson v = {{"volume", c.volume}, {"name", c.name}, {"sweepable", c.sweepable}};
    if (!c.sweepable) {
      v["reason"] = c.reason;
    } else {
      v["source"] = c.source;
      v["target"] = c.target;
      OJson link = OJson::array();
      int bands = 0;
      for (const LinkingFace& l : c.linking) {
        link.push_back(l.face);
        bands = std::max(bands, l.band + 1);
      }
      v["linking"] = std::move(link);
      v["bands"] = bands;
      v["layers"] = i < cls.layers.size() ? cls.layers[i] : 0;
      v["chosen_by_user"] = c.chosen_by_user;
      v["candidate_pairs"] = c.candidates;
    }
    vols.push_back(std::move(v));
  }
  OJson faces = OJson::array();
  for (const auto& [tag, f] : cls.topology.faces)
    faces.push_back({{"face", tag},
                     {"name", f.name},
                     {"type", f.type},
                     {"loops", f.loops.size()},
                     {"area", number(f.area)}});
  return {{"file", cls.topology.file},
          {"model_size", number(cls.topology.model_size)},
          {"size", number(cls.size)},
          {"volumes", std::move(vols)},
          {"faces", std::move(faces)}};
}

}  // namespace

bool spec_names_geometry(std::string_view json_text, const std::string& file_name) {
  const JsonDoc doc = config_detail::parse_json(json_text, file_name);
  return doc.root.is_object() && doc.root.contains("geometry");
}

CadSweepSpec parse_cad_sweep_spec(std::string_view json_text, const std::string& file_name,
                                  const std::filesystem::path& base_dir) {
  const JsonDoc doc = config_detail::parse_json(json_text, file_name);
  const JsonReader r(doc);
  const Json& root = doc.root;
  r.expect_object(root, "",
                  {"description", "geometry", "size", "layers", "volumes", "projection", "layers_method",
                   "deform", "untangle", "shape", "order", "element"});
  if (!root.contains("geometry")) r.fail("", "missing key \"geometry\"");
  CadSweepSpec s;
  if (root.contains("description")) (void)r.get_string(root["description"], "/description");
  const Json& g = root["geometry"];
  r.expect_object(g, "/geometry", {"file", "names"});
  if (!g.contains("file")) r.fail("/geometry", "missing key \"file\" (a .step, .iges or .brep file)");
  std::filesystem::path file = r.get_string(g["file"], "/geometry/file");
  if (file.empty()) r.fail("/geometry/file", "the file name is empty");
  if (file.is_relative()) file = base_dir / file;
  s.file = file.string();
  if (g.contains("names")) s.read_names = r.get_bool(g["names"], "/geometry/names");
  if (root.contains("size")) {
    s.size = r.get_double(root["size"], "/size");
    if (!(s.size > 0.0)) r.fail("/size", fmt::format("must be a positive element size, got {}", s.size));
  }
  if (root.contains("layers")) s.layers = get_int(r, root["layers"], "/layers", 1);
  if (root.contains("volumes")) {
    const Json& vs = root["volumes"];
    if (!vs.is_object())
      r.fail("/volumes", "must be an object of volume (tag or name) -> {\"source\", \"target\", \"layers\"}");
    for (const auto& [key, value] : vs.items()) {
      const std::string vp = child_pointer("/volumes", key);
      r.expect_object(value, vp, {"source", "target", "layers"});
      CadVolumeChoice c;
      if (value.contains("source")) c.source = tag_or_name(r, value["source"], child_pointer(vp, "source"));
      if (value.contains("target")) c.target = tag_or_name(r, value["target"], child_pointer(vp, "target"));
      if (value.contains("layers")) c.layers = get_int(r, value["layers"], child_pointer(vp, "layers"), 1);
      s.volumes[key] = c;
    }
  }
  if (root.contains("projection"))
    s.projection = get_enum(r, root["projection"], "/projection", parse_projection_method);
  if (root.contains("layers_method"))
    s.layers_method = get_enum(r, root["layers_method"], "/layers_method", parse_layers_method);
  if (root.contains("deform")) config_detail::apply_deform_options(r, root["deform"], "/deform", s.deform);
  if (root.contains("untangle")) parse_untangle(r, root["untangle"], "/untangle", s.untangle);
  if (root.contains("shape")) parse_shape(r, root["shape"], "/shape", s.shape);
  s.element = parse_element(r, root);
  with_location(doc, "", [&] { check_cad_spec(s); });
  return s;
}

CadSweepSpec read_cad_sweep_spec(const std::filesystem::path& path) {
  const std::string text = config_detail::read_text_file(path);
  return parse_cad_sweep_spec(text, path.string(), path.parent_path());
}

std::string cad_classification_json(const CadClassification& cls) {
  return classification_json(cls).dump(2) + "\n";
}

std::string cad_sweep_report_json(const CadSweepSpec& spec, const CadSweepResult& res,
                                  const SweepReportContext& ctx) {
  OJson j = OJson::object();
  if (!ctx.version.empty()) j["version"] = ctx.version;
  j["geometry"] = spec.file;
  if (!ctx.spec_file.empty()) j["spec"] = ctx.spec_file;
  if (!ctx.output_file.empty()) j["output"] = ctx.output_file;
  j["classification"] = classification_json(res.classification);
  OJson vols = OJson::array();
  for (const CadVolumeReport& v : res.volumes)
    vols.push_back({{"volume", v.classification.volume},
                    {"name", v.classification.name},
                    {"source", v.classification.source},
                    {"target", v.classification.target},
                    {"source_mesh", v.source_mesh},
                    {"source_quads", v.source_quads},
                    {"layers", v.layers},
                    {"hexes", v.hexes},
                    {"projection", stage_json(v.projection)},
                    {"min_scaled_jacobian", number(v.min_scaled_jacobian)},
                    {"worst_hex", v.worst_hex},
                    {"per_layer_min_sj", numbers(v.per_layer_min_sj)},
                    {"per_layer_mean_sj", numbers(v.per_layer_mean_sj)},
                    {"source_face_min_planar_sj", number(v.source_face_min_planar_sj)},
                    {"end_face_min_planar_sj", number(v.end_face_min_planar_sj)},
                    {"interior_layers_ok", v.interior_layers_ok},
                    {"worst_interior_layer", v.worst_interior_layer},
                    {"notes", v.notes}});
  j["volumes"] = std::move(vols);
  bool layers_ok = true;
  for (const CadVolumeReport& v : res.volumes) layers_ok = layers_ok && v.interior_layers_ok;
  j["hexes"] = {
      {"nodes", res.mesh.n_nodes()}, {"hexes", res.mesh.n_hexes()}, {"interior_layers_ok", layers_ok}};
  if (spec.element != HexElement::hex8) j["hexes"]["second_order"] = second_order_json(res.high_order);
  const CadSweepTimes& t = res.times;
  j["times"] = {{"read", number(ctx.read_seconds)}, {"import", number(t.import)},
                {"classify", number(t.classify)},   {"surface_meshing", number(t.surface_meshing)},
                {"linking", number(t.linking)},     {"projection", number(t.projection)},
                {"layers", number(t.layers)},       {"assembly", number(t.assembly)},
                {"check", number(t.check)},         {"in_gmsh", number(t.in_gmsh)},
                {"sweep_total", number(t.total)},   {"write", number(ctx.write_seconds)}};
  j["notes"] = res.notes;
  if (ctx.quality) {
    j["quality"] = config_detail::quality_report_to_json(*ctx.quality);
    // Name the volume of each worst hex.
    for (auto& w : j["quality"]["worst"]) {
      const auto id = w["id"].get<std::int64_t>();
      if (id < 0 || id >= res.mesh.n_hexes()) continue;
      const Index b = res.mesh.block.empty() ? 0 : res.mesh.block[static_cast<std::size_t>(id)];
      if (b >= 0 && static_cast<std::size_t>(b) < res.classification.volumes.size())
        w["volume"] = res.classification.volumes[static_cast<std::size_t>(b)].name;
    }
  }
  return j.dump(2) + "\n";
}

void write_cad_sweep_report(const std::filesystem::path& path, const CadSweepSpec& spec,
                            const CadSweepResult& result, const SweepReportContext& context) {
  const std::string text = cad_sweep_report_json(spec, result, context);
  AtomicFile f(path);
  f.stream() << text;
  f.commit();
}

}  // namespace rigidsweep
