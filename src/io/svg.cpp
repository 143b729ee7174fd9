// SVG preview: rest mesh, deformed mesh, inverted faces, handles.
#include <algorithm>
#include <cmath>
#include <limits>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/svg.hpp>

#include "formats.hpp"

namespace rigidsweep {

void write_svg(const std::filesystem::path& path, const PolyMesh2& rest, std::span<const Vec2> deformed,
               std::span<const Index> handle_vertices, std::span<const Index> inverted_faces,
               const SvgOptions& o) {
  io_detail::check_poly_mesh(rest);
  const Index n = rest.n_vertices();
  if (!deformed.empty() && deformed.size() != rest.points.size()) {
    throw InvalidInputError(
        fmt::format("write_svg: {} deformed positions for {} vertices", deformed.size(), n));
  }
  for (std::size_t i = 0; i < deformed.size(); ++i) {
    if (!deformed[i].allFinite()) {
      throw InvalidInputError(fmt::format("write_svg: deformed position of vertex {} is not finite", i));
    }
  }
  for (Index h : handle_vertices) {
    if (h < 0 || h >= n)
      throw InvalidInputError(fmt::format("write_svg: handle vertex {} is outside 0..{}", h, n - 1));
  }
  for (Index f : inverted_faces) {
    if (f < 0 || f >= rest.n_faces()) {
      throw InvalidInputError(
          fmt::format("write_svg: inverted face {} is outside 0..{}", f, rest.n_faces() - 1));
    }
  }
  if (!(o.width_px > 0) || !std::isfinite(o.width_px) || !(o.margin >= 0) || !std::isfinite(o.margin) ||
      !(o.stroke_px >= 0) || !(o.handle_radius_px >= 0)) {
    throw InvalidInputError(
        "write_svg: width_px must be positive and margin, stroke_px, handle_radius_px >= 0");
  }

  const bool has_deformed = !deformed.empty();
  const bool draw_rest = !has_deformed || o.show_rest;
  const std::span<const Vec2> rest_x(rest.points);
  const std::span<const Vec2> top_x = has_deformed ? deformed : rest_x;

  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 hi = -lo;
  auto grow = [&](std::span<const Vec2> x) {
    for (const Vec2& p : x) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  };
  if (draw_rest) grow(rest_x);
  grow(top_x);
  if (rest.points.empty()) lo = hi = Vec2::Zero();
  const double w = hi.x() - lo.x(), h = hi.y() - lo.y();
  double extent = std::max(w, h);
  if (!(extent > 0)) extent = 1.0;
  const double scale = o.width_px / (w > 1e-6 * extent ? w : extent);
  const double wpx = w * scale, hpx = h * scale;
  const double m = o.margin * std::max(std::max(wpx, hpx), o.width_px * 0.25);
  const double W = wpx + 2 * m, H = hpx + 2 * m;
  auto X = [&](double x) { return m + (x - lo.x()) * scale; };
  auto Y = [&](double y) { return m + (hi.y() - y) * scale; };  // SVG's y axis points down

  AtomicFile file(path);
  io_detail::Out out(file.stream(), 17);
  out.print(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.2f}\" height=\"{:.2f}\" viewBox=\"0 0 {:.2f} "
      "{:.2f}\">\n",
      W, H, W, H);
  out.print("<title>rigidsweep: {} vertices, {} faces, {} handles, {} inverted</title>\n", n, rest.n_faces(),
            handle_vertices.size(), inverted_faces.size());
  if (!o.background.empty())
    out.print("<rect width=\"100%\" height=\"100%\" fill=\"{}\"/>\n", io_detail::xml_escape(o.background));
  auto face_path = [&](const Face& f, std::span<const Vec2> x) {
    for (int k = 0; k < f.size(); ++k) {
      const Vec2& p = x[static_cast<std::size_t>(f[k])];
      out.print("{}{:.2f} {:.2f}", k == 0 ? "M" : "L", X(p.x()), Y(p.y()));
    }
    out.text("Z");
  };
  auto mesh_path = [&](const char* id, std::span<const Vec2> x, const std::string& color) {
    out.print(
        "<path id=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.2f}\" stroke-linejoin=\"round\" d=\"",
        id, io_detail::xml_escape(color), o.stroke_px);
    for (const Face& f : rest.faces) face_path(f, x);
    out.text("\"/>\n");
  };
  if (has_deformed && o.show_rest) mesh_path("rest", rest_x, o.rest_color);
  if (!inverted_faces.empty()) {
    out.print("<path id=\"inverted\" fill=\"{}\" fill-opacity=\"0.85\" stroke=\"none\" d=\"",
              io_detail::xml_escape(o.inverted_fill));
    for (Index f : inverted_faces) face_path(rest.faces[static_cast<std::size_t>(f)], top_x);
    out.text("\"/>\n");
  }
  mesh_path(has_deformed ? "deformed" : "mesh", top_x, o.deformed_color);
  if (!handle_vertices.empty()) {
    out.print("<g id=\"handles\" fill=\"{}\">\n", io_detail::xml_escape(o.handle_color));
    for (Index v : handle_vertices) {
      const Vec2& p = top_x[static_cast<std::size_t>(v)];
      out.print("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\"/>\n", X(p.x()), Y(p.y()),
                o.handle_radius_px);
    }
    out.text("</g>\n");
  }
  out.text("</svg>\n");
  out.flush();
  file.commit();
}

}  // namespace rigidsweep
