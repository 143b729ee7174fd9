// A program outside the project, built against the installed rigidsweep (tests/install): bends a
// bar by lifting its right end and checks the result.
#include <cstdio>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <vector>

int main() {
  using namespace rigidsweep;
  const PolyMesh2 bar = make_grid(20, 4, Vec2(0.0, 0.0), Vec2(5.0, 1.0));
  std::vector<Handle> handles;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2 p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-9) handles.push_back({v, p});
    if (p.x() > 5.0 - 1e-9) handles.push_back({v, p + Vec2(0.0, 1.5)});
  }
  const DeformResult r = deform(bar, handles);
  double top = 0.0;
  for (const Vec2& p : r.positions) top = p.y() > top ? p.y() : top;
  const bool ok = r.positions.size() == bar.points.size() && r.inverted_count == 0 &&
                  r.max_handle_error < 1e-6 && top > 2.4;
  std::printf("%s: %d iterations, %lld inverted, handle error %g\n", ok ? "ok" : "WRONG", r.iterations,
              static_cast<long long>(r.inverted_count), r.max_handle_error);
  return ok ? 0 : 1;
}
