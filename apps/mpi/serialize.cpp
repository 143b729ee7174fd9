// Bytes of a group's CAD sweep result (apps/mpi/serialize.hpp).
#include "serialize.hpp"

#include <fmt/format.h>

#include <cstring>
#include <rigidsweep/error.hpp>
#include <string>
#include <type_traits>

namespace rigidsweep::mpi {
namespace {

// Eigen's fixed-size vectors declare their copy constructor, but are three doubles in a row.
template <class T>
constexpr bool plain = std::is_trivially_copyable_v<T> || std::is_same_v<T, Vec3> || std::is_same_v<T, Vec2>;

template <class T>
void put(Bytes& out, const T& v) {
  static_assert(plain<T>);
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

template <class T>
void put(Bytes& out, const std::vector<T>& v) {
  static_assert(plain<T>);
  put(out, static_cast<std::uint64_t>(v.size()));
  const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size() * sizeof(T));
}

void put(Bytes& out, const std::string& s) {
  put(out, static_cast<std::uint64_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}

void put(Bytes& out, const std::vector<std::string>& v) {
  put(out, static_cast<std::uint64_t>(v.size()));
  for (const std::string& s : v) put(out, s);
}

struct Reader {
  const Bytes& in;
  std::size_t& at;
  void need(std::size_t n) const {
    if (n > in.size() || at > in.size() - n)
      throw Error(
          fmt::format("rigidsweep-mpi: a gathered result is truncated (byte {} of {})", at, in.size()));
  }
  template <class T>
  T get() {
    static_assert(plain<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  template <class T>
  void get(T& v) {
    v = get<T>();
  }
  template <class T>
  void get(std::vector<T>& v) {
    const auto n = get<std::uint64_t>();
    if (n > (in.size() - at) / (sizeof(T) > 0 ? sizeof(T) : 1)) need(n * sizeof(T));
    v.resize(static_cast<std::size_t>(n));
    need(v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(static_cast<void*>(v.data()), in.data() + at, v.size() * sizeof(T));
    at += v.size() * sizeof(T);
  }
  void get(std::string& s) {
    const auto n = get<std::uint64_t>();
    need(static_cast<std::size_t>(n));
    s.assign(reinterpret_cast<const char*>(in.data() + at), static_cast<std::size_t>(n));
    at += static_cast<std::size_t>(n);
  }
  void get(std::vector<std::string>& v) {
    const auto n = get<std::uint64_t>();
    need(static_cast<std::size_t>(n));  // every string takes at least 8 bytes
    v.resize(static_cast<std::size_t>(n));
    for (std::string& s : v) get(s);
  }
};

void put_stage(Bytes& out, const StageReport& s) {
  put(out, s.method);
  put(out, s.iterations);
  put(out, s.energy);
  put(out, s.converged);
  put(out, s.inverted_before);
  put(out, s.inverted_elements_before);
  put(out, s.inverted_after);
  put(out, s.untangled);
  put(out, s.untangle_iterations);
  put(out, s.untangle_local_moves);
  put(out, s.min_quality);
  put(out, s.max_boundary_error);
  put(out, s.seconds);
  put(out, s.untangle_seconds);
  put(out, s.shape_ran);
  put(out, s.shape_slide);
  put(out, s.shape);
}

void get_stage(Reader& r, StageReport& s) {
  r.get(s.method);
  r.get(s.iterations);
  r.get(s.energy);
  r.get(s.converged);
  r.get(s.inverted_before);
  r.get(s.inverted_elements_before);
  r.get(s.inverted_after);
  r.get(s.untangled);
  r.get(s.untangle_iterations);
  r.get(s.untangle_local_moves);
  r.get(s.min_quality);
  r.get(s.max_boundary_error);
  r.get(s.seconds);
  r.get(s.untangle_seconds);
  r.get(s.shape_ran);
  r.get(s.shape_slide);
  r.get(s.shape);
}

void put_stats(Bytes& out, const MetricStats& s) {
  put(out, static_cast<std::uint64_t>(s.count));
  put(out, s.min);
  put(out, s.mean);
  put(out, s.max);
  put(out, s.argmin);
  put(out, s.argmax);
}

void get_stats(Reader& r, MetricStats& s) {
  s.count = static_cast<std::size_t>(r.get<std::uint64_t>());
  r.get(s.min);
  r.get(s.mean);
  r.get(s.max);
  r.get(s.argmin);
  r.get(s.argmax);
}

void put_volume_report(Bytes& out, const CadVolumeReport& v) {
  put(out, v.classification.volume);
  put(out, v.source_quads);
  put(out, v.layers);
  put(out, v.hexes);
  put(out, v.source_mesh);
  put_stage(out, v.projection);
  put(out, v.min_scaled_jacobian);
  put(out, v.worst_hex);
  put(out, v.per_layer_min_sj);
  put(out, v.per_layer_mean_sj);
  put(out, v.source_face_min_planar_sj);
  put(out, v.end_face_min_planar_sj);
  put(out, v.interior_layers_ok);
  put(out, v.worst_interior_layer);
  put(out, v.notes);
}

void get_volume_report(Reader& r, CadVolumeReport& v, const CadClassification& cls) {
  const int tag = r.get<int>();
  bool found = false;
  for (const CadVolumeClass& c : cls.volumes)
    if (c.volume == tag) {
      v.classification = c;
      found = true;
    }
  if (!found)
    throw Error(fmt::format("rigidsweep-mpi: a gathered result names volume {}, which rank 0 lacks", tag));
  r.get(v.source_quads);
  r.get(v.layers);
  r.get(v.hexes);
  r.get(v.source_mesh);
  get_stage(r, v.projection);
  r.get(v.min_scaled_jacobian);
  r.get(v.worst_hex);
  r.get(v.per_layer_min_sj);
  r.get(v.per_layer_mean_sj);
  r.get(v.source_face_min_planar_sj);
  r.get(v.end_face_min_planar_sj);
  r.get(v.interior_layers_ok);
  r.get(v.worst_interior_layer);
  r.get(v.notes);
}

void put_face_group(Bytes& out, const FaceGroup& g) {
  put(out, g.name);
  put(out, g.quads);
  put(out, g.hex);
  put(out, g.local_face);
}

void get_face_group(Reader& r, FaceGroup& g) {
  r.get(g.name);
  r.get(g.quads);
  r.get(g.hex);
  r.get(g.local_face);
}

std::size_t checked_volume(std::uint64_t v, const CadClassification& cls) {
  if (v >= cls.volumes.size())
    throw Error(fmt::format("rigidsweep-mpi: a split group's part names volume index {} of {}", v,
                            cls.volumes.size()));
  return static_cast<std::size_t>(v);
}

}  // namespace

void write_volume_surface(Bytes& out, const CadVolumeSurface& s) {
  put(out, static_cast<std::uint64_t>(s.volume));
  put(out, s.layers);
  put(out, s.band_start);
  put(out, s.x);
  put(out, s.id);
  put(out, s.interior_first);
  put(out, s.hex_first);
  put(out, s.quads);
  put(out, s.source);
  put(out, s.target);
  put(out, s.boundary);
  put(out, s.inner);
  put(out, s.rings);
  put(out, s.flat);
  put(out, s.side_face);
  put_volume_report(out, s.report);
}

CadVolumeSurface read_volume_surface(const Bytes& in, std::size_t& at, const CadClassification& cls) {
  Reader r{in, at};
  CadVolumeSurface s;
  s.volume = checked_volume(r.get<std::uint64_t>(), cls);
  r.get(s.layers);
  r.get(s.band_start);
  r.get(s.x);
  r.get(s.id);
  r.get(s.interior_first);
  r.get(s.hex_first);
  r.get(s.quads);
  r.get(s.source);
  r.get(s.target);
  r.get(s.boundary);
  r.get(s.inner);
  r.get(s.rings);
  r.get(s.flat);
  r.get(s.side_face);
  get_volume_report(r, s.report, cls);
  return s;
}

void write_volume_interior(Bytes& out, const CadVolumeInterior& v) {
  put(out, static_cast<std::uint64_t>(v.volume));
  put(out, v.interior_first);
  put(out, v.hex_first);
  put(out, v.x);
  put(out, v.hexes);
  put(out, v.layer);
  put(out, v.face_tags);
  put(out, static_cast<std::uint64_t>(v.faces.size()));
  for (const FaceGroup& g : v.faces) put_face_group(out, g);
  put(out, v.scaled_jacobian);
  put_volume_report(out, v.report);
  put(out, v.times);
}

CadVolumeInterior read_volume_interior(const Bytes& in, std::size_t& at, const CadClassification& cls) {
  Reader r{in, at};
  CadVolumeInterior v;
  v.volume = checked_volume(r.get<std::uint64_t>(), cls);
  r.get(v.interior_first);
  r.get(v.hex_first);
  r.get(v.x);
  r.get(v.hexes);
  r.get(v.layer);
  r.get(v.face_tags);
  const auto n = r.get<std::uint64_t>();
  r.need(static_cast<std::size_t>(n));  // every group takes at least 8 bytes
  v.faces.resize(static_cast<std::size_t>(n));
  for (FaceGroup& g : v.faces) get_face_group(r, g);
  r.get(v.scaled_jacobian);
  get_volume_report(r, v.report, cls);
  r.get(v.times);
  return v;
}

void write_quality(Bytes& out, const QualityReport& q, const std::vector<Index>& worst_block) {
  for (std::size_t n : {q.n_elements, q.n_hexes, q.n_quads, q.n_triangles, q.n_inverted})
    put(out, static_cast<std::uint64_t>(n));
  for (Metric m : all_metrics) put_stats(out, q.stats(m));
  put(out, q.histogram.lo);
  put(out, q.histogram.hi);
  put(out, static_cast<std::uint64_t>(q.histogram.counts.size()));
  for (std::size_t c : q.histogram.counts) put(out, static_cast<std::uint64_t>(c));
  put(out, static_cast<std::uint64_t>(q.below.size()));
  for (const ThresholdCount& t : q.below) {
    put(out, t.threshold);
    put(out, static_cast<std::uint64_t>(t.count));
  }
  put(out, static_cast<std::uint64_t>(q.worst.size()));
  for (const WorstElement& w : q.worst) {
    put(out, w.id);
    put(out, w.tag);
    put(out, w.layer);
    for (int c = 0; c < 3; ++c) put(out, w.centroid[c]);
    put(out, w.scaled_jacobian);
    put(out, w.sample);
  }
  put(out, worst_block);
  put(out, static_cast<std::uint64_t>(q.layers.size()));
  for (const LayerSummary& l : q.layers) {
    put(out, l.layer);
    put(out, static_cast<std::uint64_t>(l.n_elements));
    put(out, l.min_scaled_jacobian);
    put(out, l.mean_scaled_jacobian);
    put(out, static_cast<std::uint64_t>(l.n_inverted));
    put(out, l.worst);
  }
  put(out, q.curved.nodes_per_hex);
  put_stats(out, q.curved.ratio);
  put(out, static_cast<std::uint64_t>(q.curved.n_nonpositive));
  put(out, q.curved.nonpositive);
}

QualityReport read_quality(const Bytes& in, std::size_t& at, std::vector<Index>& worst_block) {
  Reader r{in, at};
  QualityReport q;
  for (std::size_t* n : {&q.n_elements, &q.n_hexes, &q.n_quads, &q.n_triangles, &q.n_inverted})
    *n = static_cast<std::size_t>(r.get<std::uint64_t>());
  for (Metric m : all_metrics) get_stats(r, q.stats(m));
  r.get(q.histogram.lo);
  r.get(q.histogram.hi);
  const auto n_bins = r.get<std::uint64_t>();
  r.need(static_cast<std::size_t>(n_bins));
  for (std::uint64_t b = 0; b < n_bins; ++b)
    q.histogram.counts.push_back(static_cast<std::size_t>(r.get<std::uint64_t>()));
  const auto n_below = r.get<std::uint64_t>();
  r.need(static_cast<std::size_t>(n_below));
  for (std::uint64_t t = 0; t < n_below; ++t) {
    ThresholdCount c;
    r.get(c.threshold);
    c.count = static_cast<std::size_t>(r.get<std::uint64_t>());
    q.below.push_back(c);
  }
  const auto n_worst = r.get<std::uint64_t>();
  r.need(static_cast<std::size_t>(n_worst));
  for (std::uint64_t k = 0; k < n_worst; ++k) {
    WorstElement w;
    r.get(w.id);
    r.get(w.tag);
    r.get(w.layer);
    for (int c = 0; c < 3; ++c) r.get(w.centroid[c]);
    r.get(w.scaled_jacobian);
    r.get(w.sample);
    q.worst.push_back(w);
  }
  r.get(worst_block);
  const auto n_layers = r.get<std::uint64_t>();
  r.need(static_cast<std::size_t>(n_layers));
  for (std::uint64_t k = 0; k < n_layers; ++k) {
    LayerSummary l;
    r.get(l.layer);
    l.n_elements = static_cast<std::size_t>(r.get<std::uint64_t>());
    r.get(l.min_scaled_jacobian);
    r.get(l.mean_scaled_jacobian);
    l.n_inverted = static_cast<std::size_t>(r.get<std::uint64_t>());
    r.get(l.worst);
    q.layers.push_back(l);
  }
  r.get(q.curved.nodes_per_hex);
  get_stats(r, q.curved.ratio);
  q.curved.n_nonpositive = static_cast<std::size_t>(r.get<std::uint64_t>());
  r.get(q.curved.nonpositive);
  return q;
}

void write_group_names(Bytes& out, std::uint64_t g, const HexMesh& m) {
  put(out, g);
  put(out, static_cast<std::uint64_t>(m.surfaces.size()));
  for (const FaceGroup& f : m.surfaces) put(out, f.name);
  put(out, static_cast<std::uint64_t>(m.node_sets.size()));
  for (const NodeGroup& n : m.node_sets) put(out, n.name);
  put(out, static_cast<std::uint64_t>(m.cell_fields.size()));
  for (const CellField& f : m.cell_fields) put(out, f.name);
}

std::uint64_t read_group_names(const Bytes& in, std::size_t& at, GroupNames& names) {
  Reader r{in, at};
  const auto g = r.get<std::uint64_t>();
  r.get(names.surfaces);
  r.get(names.node_sets);
  r.get(names.cell_fields);
  return g;
}

CadSweepResult without_mesh(const CadSweepResult& r) {
  CadSweepResult s;
  s.mesh.nodes_per_hex = r.mesh.nodes_per_hex;
  s.surface_face = r.surface_face;
  s.volumes = r.volumes;
  s.times = r.times;
  s.notes = r.notes;
  s.high_order = r.high_order;
  return s;
}

void write_u64(Bytes& out, std::uint64_t v) {
  put(out, v);
}

std::uint64_t read_u64(const Bytes& in, std::size_t& at) {
  Reader r{in, at};
  return r.get<std::uint64_t>();
}

void write_group_result(Bytes& out, const CadSweepResult& res) {
  const HexMesh& m = res.mesh;
  put(out, m.nodes);
  put(out, m.hexes);
  put(out, m.nodes_per_hex);
  put(out, m.hexes2);
  put(out, m.layer);
  put(out, m.block);
  put(out, static_cast<std::uint64_t>(m.surfaces.size()));
  for (const FaceGroup& g : m.surfaces) put_face_group(out, g);
  put(out, static_cast<std::uint64_t>(m.node_sets.size()));
  for (const NodeGroup& g : m.node_sets) {
    put(out, g.name);
    put(out, g.nodes);
  }
  put(out, static_cast<std::uint64_t>(m.cell_fields.size()));
  for (const CellField& f : m.cell_fields) {
    put(out, f.name);
    put(out, f.values);
  }
  put(out, res.surface_face);
  put(out, static_cast<std::uint64_t>(res.volumes.size()));
  for (const CadVolumeReport& v : res.volumes) put_volume_report(out, v);
  put(out, res.times);
  put(out, res.notes);
  put(out, res.high_order);
}

CadSweepResult read_group_result(const Bytes& in, std::size_t& at, const CadClassification& cls) {
  Reader r{in, at};
  CadSweepResult res;
  HexMesh& m = res.mesh;
  r.get(m.nodes);
  r.get(m.hexes);
  r.get(m.nodes_per_hex);
  r.get(m.hexes2);
  r.get(m.layer);
  r.get(m.block);
  m.surfaces.resize(static_cast<std::size_t>(r.get<std::uint64_t>()));
  for (FaceGroup& g : m.surfaces) get_face_group(r, g);
  m.node_sets.resize(static_cast<std::size_t>(r.get<std::uint64_t>()));
  for (NodeGroup& g : m.node_sets) {
    r.get(g.name);
    r.get(g.nodes);
  }
  m.cell_fields.resize(static_cast<std::size_t>(r.get<std::uint64_t>()));
  for (CellField& f : m.cell_fields) {
    r.get(f.name);
    r.get(f.values);
  }
  r.get(res.surface_face);
  res.volumes.resize(static_cast<std::size_t>(r.get<std::uint64_t>()));
  for (CadVolumeReport& v : res.volumes) get_volume_report(r, v, cls);
  r.get(res.times);
  r.get(res.notes);
  r.get(res.high_order);
  return res;
}

}  // namespace rigidsweep::mpi
