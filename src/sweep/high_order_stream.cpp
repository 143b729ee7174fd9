// elevate_hex_order() one hex layer at a time for the streamed sweep (high_order_stream.hpp). Every
// expression that places a node is written as in high_order.cpp, in the same order of operations.
#include "high_order_stream.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <rigidsweep/error.hpp>
#include <unordered_map>

#include "util/index.hpp"

namespace rigidsweep::detail {
namespace {

using util::sz;

/// Bottom edge b of a quad (0-1, 1-2, 2-3, 3-0) joining local corners a < c (both < 4).
int bottom_edge(int a, int c) {
  return c - a == 1 ? a : 3;  // (0, 3) is edge 3-0
}

struct EdgeSlot {
  std::uint8_t kind;  // 0 bottom, 1 vertical, 2 top
  int local;          // bottom edge (bottom/top) or corner (vertical)
};

/// Where the 12 edges of hex27_edges sit in a swept hex (corners 0-3 on node layer k, 4-7 above).
std::array<EdgeSlot, 12> edge_slots() {
  std::array<EdgeSlot, 12> s{};
  for (std::size_t e = 0; e < 12; ++e) {
    const int a = std::min(hex27_edges[e][0], hex27_edges[e][1]),
              c = std::max(hex27_edges[e][0], hex27_edges[e][1]);
    if (c < 4)
      s[e] = {0, bottom_edge(a, c)};
    else if (a >= 4)
      s[e] = {2, bottom_edge(a - 4, c - 4)};
    else
      s[e] = {1, a};
  }
  return s;
}

/// The same for the 6 faces of hex27_faces: bottom, side (over bottom edge `local`), top.
std::array<EdgeSlot, 6> face_slots() {
  std::array<EdgeSlot, 6> s{};
  for (std::size_t f = 0; f < 6; ++f) {
    int low = 0;
    std::array<int, 2> below{};
    for (int v : hex27_faces[f])
      if (v < 4 && low < 2) below[sz(low++)] = v;
    int n_low = 0;
    for (int v : hex27_faces[f]) n_low += v < 4;
    if (n_low == 4)
      s[f] = {0, -1};
    else if (n_low == 0)
      s[f] = {2, -1};
    else
      s[f] = {1, bottom_edge(std::min(below[0], below[1]), std::max(below[0], below[1]))};
  }
  return s;
}

const std::array<EdgeSlot, 12> kEdge = edge_slots();
const std::array<EdgeSlot, 6> kFace = face_slots();

/// Face f's edge from its corner k to corner k + 1 (an index into hex27_edges).
std::array<std::array<int, 4>, 6> face_edges() {
  std::array<std::array<int, 4>, 6> r{};
  for (std::size_t f = 0; f < 6; ++f)
    for (std::size_t k = 0; k < 4; ++k) {
      const int a = hex27_faces[f][k], b = hex27_faces[f][(k + 1) % 4];
      for (std::size_t e = 0; e < 12; ++e)
        if ((hex27_edges[e][0] == a && hex27_edges[e][1] == b) ||
            (hex27_edges[e][0] == b && hex27_edges[e][1] == a))
          r[f][k] = static_cast<int>(e);
    }
  return r;
}

const std::array<std::array<int, 4>, 6> kFaceEdge = face_edges();

}  // namespace

SweptSecondOrder::SweptSecondOrder(HexElement element, Index n, std::vector<Quad> quads, Index L)
    : element_(element),
      npe_(hex_element_nodes(element)),
      full_(element == HexElement::hex27),
      n_(n),
      m_(static_cast<Index>(quads.size())),
      L_(L),
      quads_(std::move(quads)) {
  if (element == HexElement::hex8) throw InvalidInputError("SweptSecondOrder: hex8 has no mid nodes");
  // Source edges, numbered as met.
  std::unordered_map<std::uint64_t, Index> id;
  id.reserve(quads_.size() * 2 + 16);
  qedge_.resize(quads_.size());
  for (std::size_t c = 0; c < quads_.size(); ++c)
    for (int b = 0; b < 4; ++b) {
      Index u = quads_[c][sz(b)], v = quads_[c][sz((b + 1) % 4)];
      if (u > v) std::swap(u, v);
      const std::uint64_t key =
          (static_cast<std::uint64_t>(static_cast<std::uint32_t>(u)) << 32) | static_cast<std::uint32_t>(v);
      auto [it, fresh] = id.try_emplace(key, n_edges_);
      if (fresh) {
        edge_ends_.push_back({u, v});
        ++n_edges_;
      }
      qedge_[c][sz(b)] = it->second;
    }
  side_owner_.assign(sz(n_edges_), {-1, -1});
  // The order in which elevate_hex_order() meets the new nodes: layer 0 (p = 0), later layers (1).
  for (int p = 0; p < 2; ++p) {
    const std::array<Index, 3> sizes{n_edges_, n_, n_edges_};
    for (int kind = 0; kind < 3; ++kind) {
      edge_pos_[sz(p)][sz(kind)].assign(sz(sizes[sz(kind)]), -1);
      face_pos_[sz(p)][sz(kind)].assign(sz(kind == 1 ? n_edges_ : m_), -1);
    }
    for (Index c = 0; c < m_; ++c)
      for (std::size_t e = 0; e < 12; ++e) {
        const EdgeSlot s = kEdge[e];
        if (p == 1 && s.kind == kBottom) continue;  // the layer below's top edge
        const Index item = s.kind == kVertical ? quads_[sz(c)][sz(s.local)] : qedge_[sz(c)][sz(s.local)];
        Index& pos = edge_pos_[sz(p)][s.kind][sz(item)];
        if (pos < 0) {
          pos = static_cast<Index>(edge_order_[sz(p)].size());
          edge_order_[sz(p)].push_back({s.kind, item});
        }
      }
    if (!full_) continue;
    for (Index c = 0; c < m_; ++c)
      for (std::size_t f = 0; f < 6; ++f) {
        const EdgeSlot s = kFace[f];
        if (p == 1 && s.kind == kBottom) continue;  // the layer below's top face
        const Index item = s.kind == kVertical ? qedge_[sz(c)][sz(s.local)] : c;
        Index& pos = face_pos_[sz(p)][s.kind][sz(item)];
        if (pos < 0) {
          pos = static_cast<Index>(face_order_[sz(p)].size());
          face_order_[sz(p)].push_back({s.kind, item});
          if (s.kind == kVertical && side_owner_[sz(item)].first < 0)
            side_owner_[sz(item)] = {c, static_cast<int>(f)};
        }
      }
  }
  const Index corners = n_ * (L_ + 1);
  const auto e0 = static_cast<Index>(edge_order_[0].size()), e1 = static_cast<Index>(edge_order_[1].size());
  const auto f0 = static_cast<Index>(face_order_[0].size()), f1 = static_cast<Index>(face_order_[1].size());
  first_face_ = corners + e0 + (L_ - 1) * e1;
  first_centre_ = first_face_ + (full_ ? f0 + (L_ - 1) * f1 : 0);
  xb_.resize(sz(n_edges_));
  xt_.resize(sz(n_edges_));
  xv_.resize(sz(n_));
  curved_.assign(sz(n_), 0);
  if (full_) {
    xfb_.resize(sz(m_));
    xft_.resize(sz(m_));
    xfs_.resize(sz(n_edges_));
    xc_.resize(sz(m_));
  }
}

Hex27 SweptSecondOrder::hex27(Index k, Index c) const noexcept {
  const Index corners = n_ * (L_ + 1);
  const auto e0 = static_cast<Index>(edge_order_[0].size()), e1 = static_cast<Index>(edge_order_[1].size());
  const auto f0 = static_cast<Index>(face_order_[0].size()), f1 = static_cast<Index>(face_order_[1].size());
  const auto ebase = [&](Index l) { return corners + (l == 0 ? 0 : e0 + (l - 1) * e1); };
  const auto fbase = [&](Index l) { return first_face_ + (l == 0 ? 0 : f0 + (l - 1) * f1); };
  const int p = k == 0 ? 0 : 1;
  Hex27 h;
  h.fill(-1);
  const Quad& q = quads_[sz(c)];
  for (std::size_t i = 0; i < 4; ++i) {
    h[i] = k * n_ + q[i];
    h[4 + i] = (k + 1) * n_ + q[i];
  }
  for (std::size_t e = 0; e < 12; ++e) {
    const EdgeSlot s = kEdge[e];
    const Index item = s.kind == kVertical ? q[sz(s.local)] : qedge_[sz(c)][sz(s.local)];
    if (s.kind == kBottom && k > 0)
      h[8 + e] = ebase(k - 1) + edge_pos_[sz(k == 1 ? 0 : 1)][kTop][sz(item)];
    else
      h[8 + e] = ebase(k) + edge_pos_[sz(p)][s.kind][sz(item)];
  }
  if (!full_) return h;
  for (std::size_t f = 0; f < 6; ++f) {
    const EdgeSlot s = kFace[f];
    const Index item = s.kind == kVertical ? qedge_[sz(c)][sz(s.local)] : c;
    if (s.kind == kBottom && k > 0)
      h[20 + f] = fbase(k - 1) + face_pos_[sz(k == 1 ? 0 : 1)][kTop][sz(item)];
    else
      h[20 + f] = fbase(k) + face_pos_[sz(p)][s.kind][sz(item)];
  }
  h[26] = first_centre_ + k * m_ + c;
  return h;
}

std::vector<Index> SweptSecondOrder::set_entries(Index k, std::span<const std::pair<Index, int>> faces,
                                                 std::span<const Quad> quads, Index& n_edge) const {
  const Index corners = n_ * (L_ + 1);
  const auto e0 = static_cast<Index>(edge_order_[0].size()), e1 = static_cast<Index>(edge_order_[1].size());
  const auto f0 = static_cast<Index>(face_order_[0].size()), f1 = static_cast<Index>(face_order_[1].size());
  const Index eb = corners + (k == 0 ? 0 : e0 + (k - 1) * e1), ee = eb + edge_nodes(k);
  const Index fb = first_face_ + (k == 0 ? 0 : f0 + (k - 1) * f1), fe = fb + face_nodes(k);
  std::vector<Index> edges, mids;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const std::array<Index, 9> q = hex27_face_nodes(hex27(k, faces[i].first), faces[i].second);
    if (!std::equal(quads[i].begin(), quads[i].end(), q.begin()))
      throw InvalidMeshError(
          fmt::format("a face quad of layer {} is not local face {} of hex {} in its order", k,
                      faces[i].second, k * m_ + faces[i].first));
    for (std::size_t t = 4; t < (full_ ? 9u : 8u); ++t) {
      const Index v = q[t];
      if (v >= eb && v < ee) edges.push_back(v);
      if (v >= fb && v < fe) mids.push_back(v);
    }
  }
  for (auto* v : {&edges, &mids}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  n_edge = static_cast<Index>(edges.size());
  edges.insert(edges.end(), mids.begin(), mids.end());
  return edges;
}

Vec3 SweptSecondOrder::node_x(Index c, int i) const noexcept {
  const Quad& q = quads_[sz(c)];
  if (i < 4) return lo_[sz(q[sz(i)])];
  if (i < 8) return hi_[sz(q[sz(i - 4)])];
  if (i < 20) {
    const EdgeSlot s = kEdge[sz(i - 8)];
    if (s.kind == kVertical) return xv_[sz(q[sz(s.local)])];
    const Index e = qedge_[sz(c)][sz(s.local)];
    return s.kind == kBottom ? xb_[sz(e)] : xt_[sz(e)];
  }
  if (i < 26) {
    const EdgeSlot s = kFace[sz(i - 20)];
    if (s.kind == kVertical) return xfs_[sz(qedge_[sz(c)][sz(s.local)])];
    return s.kind == kBottom ? xfb_[sz(c)] : xft_[sz(c)];
  }
  return xc_[sz(c)];
}

void SweptSecondOrder::gather(Index c, std::array<Vec3, 27>& p) const noexcept {
  for (int i = 0; i < npe_; ++i) p[sz(i)] = node_x(c, i);
}

Vec3 SweptSecondOrder::coons(Index c, int f) const noexcept {
  // high_order.cpp's place_face(): corners in the order of the hex that met the face first.
  Vec3 r = Vec3::Zero();
  for (std::size_t k = 0; k < 4; ++k)
    r += 0.5 * node_x(c, 8 + kFaceEdge[sz(f)][k]) - 0.25 * node_x(c, hex27_faces[sz(f)][k]);
  return r;
}

Vec3 SweptSecondOrder::centre(Index c) const noexcept {
  // high_order.cpp's place_centre().
  Vec3 r = Vec3::Zero();
  for (int i = 0; i < 8; ++i) r += node_x(c, i) / 8.0;
  for (int i = 8; i < 20; ++i) r -= node_x(c, i) / 4.0;
  for (int i = 20; i < 26; ++i) r += node_x(c, i) / 2.0;
  return r;
}

void SweptSecondOrder::place_faces_and_centres() {
  // The layer's own faces (the bottom ones only in layer 0: later, they are the layer below's).
  if (k_ == 0)
    for (Index c = 0; c < m_; ++c) xfb_[sz(c)] = coons(c, 0);
  for (Index s = 0; s < n_edges_; ++s) {
    const auto [c, f] = side_owner_[sz(s)];
    if (c >= 0) xfs_[sz(s)] = coons(c, f);
  }
  for (Index c = 0; c < m_; ++c) xft_[sz(c)] = coons(c, 5);
  for (Index c = 0; c < m_; ++c) xc_[sz(c)] = centre(c);
}

void SweptSecondOrder::make_layer(Index k, std::span<const Vec3> lo, std::span<const Vec3> hi,
                                  const std::function<Vec3(Index)>& vertical) {
  if (k != k_ + 1 || k >= L_ || lo.size() != sz(n_) || hi.size() != sz(n_))
    throw InvalidInputError(fmt::format("SweptSecondOrder: layer {} out of order or of the wrong size", k));
  k_ = k;
  lo_ = lo;
  hi_ = hi;
  // Mid-edge nodes: the edges within a node layer at their midpoints, the vertical ones placed.
  if (k == 0) {
    for (Index s = 0; s < n_edges_; ++s)
      xb_[sz(s)] = 0.5 * (lo[sz(edge_ends_[sz(s)][0])] + lo[sz(edge_ends_[sz(s)][1])]);
  } else {
    std::swap(xb_, xt_);
    if (full_) std::swap(xfb_, xft_);
  }
  for (Index s = 0; s < n_edges_; ++s)
    xt_[sz(s)] = 0.5 * (hi[sz(edge_ends_[sz(s)][0])] + hi[sz(edge_ends_[sz(s)][1])]);
  const std::vector<Index>& vpos = edge_pos_[1][kVertical];
  for (Index j = 0; j < n_; ++j) {
    if (vpos[sz(j)] < 0) continue;  // a node of no quad has no edge
    const Vec3 mid = 0.5 * (lo[sz(j)] + hi[sz(j)]);
    const Vec3 p = vertical(j);
    curved_[sz(j)] = (p - mid).norm() > 0.0 ? 1 : 0;
    xv_[sz(j)] = p;
  }
  if (full_) place_faces_and_centres();

  // The Gauss-point check; a folding hex's curved edges go straight (its faces and centre follow).
  // Only vertical edges are curved, and each belongs to this layer alone, so this is
  // elevate_hex_order()'s loop on this layer's hexes.
  std::array<Vec3, 27> p{};
  const auto n = static_cast<std::size_t>(npe_);
  jac_.resize(sz(m_));
  const auto check_all = [&] {
    for (Index c = 0; c < m_; ++c) {
      gather(c, p);
      jac_[sz(c)] = hex2_gauss_jacobian(std::span<const Vec3>(p.data(), n));
    }
  };
  check_all();
  std::vector<char> straightened;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<Index> bad;
    for (Index c = 0; c < m_; ++c)
      if (jac_[sz(c)].n_nonpositive > 0) bad.push_back(c);
    if (bad.empty()) break;
    straightened.resize(sz(m_), 0);
    bool changed = false;
    for (Index c : bad) {
      bool any = false;
      for (std::size_t e = 0; e < 12; ++e) {
        if (kEdge[e].kind != kVertical) continue;
        const Index j = quads_[sz(c)][sz(kEdge[e].local)];
        if (curved_[sz(j)]) {
          xv_[sz(j)] = 0.5 * (lo[sz(j)] + hi[sz(j)]);
          curved_[sz(j)] = 0;
          any = true;
        }
      }
      if (any && !straightened[sz(c)]) {
        straightened[sz(c)] = 1;
        ++straightened_;
      }
      changed = changed || any;
    }
    if (!changed) break;
    if (full_) place_faces_and_centres();
    check_all();
  }
  for (Index j = 0; j < n_; ++j) curved_edges_ += vpos[sz(j)] >= 0 && curved_[sz(j)];
  for (const CurvedJacobian& j : jac_) {
    if (j.n_nonpositive > 0) ++nonpositive_;
    min_ratio_ = std::min(min_ratio_, j.ratio());
  }

  // What the layer hands on: its hexes' nodes and its new nodes in node order.
  hexes2_.resize(sz(m_));
  for (Index c = 0; c < m_; ++c) hexes2_[sz(c)] = hex27(k, c);
  const int pat = k == 0 ? 0 : 1;
  out_edge_.clear();
  for (const Item& it : edge_order_[sz(pat)])
    out_edge_.push_back(it.kind == kBottom ? xb_[sz(it.id)]
                                           : (it.kind == kVertical ? xv_[sz(it.id)] : xt_[sz(it.id)]));
  out_face_.clear();
  for (const Item& it : face_order_[sz(pat)])
    out_face_.push_back(it.kind == kBottom ? xfb_[sz(it.id)]
                                           : (it.kind == kVertical ? xfs_[sz(it.id)] : xft_[sz(it.id)]));
}

HighOrderReport SweptSecondOrder::report() const {
  HighOrderReport r;
  r.element = element_;
  r.mid_edge_nodes = sz(first_face_ - n_ * (L_ + 1));
  r.curved_edges = curved_edges_;
  r.curved_faces = 0;  // the sweep places no face node (HighOrderPlacement::face)
  r.straightened_hexes = straightened_;
  r.nonpositive_hexes = nonpositive_;
  r.min_jacobian_ratio = m_ * L_ == 0 ? 1.0 : min_ratio_;
  return r;
}

}  // namespace rigidsweep::detail
