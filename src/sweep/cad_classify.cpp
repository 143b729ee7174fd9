// Which faces of a CAD volume are its source, target and linking faces (docs/CAD_SWEEP.md,
// "Classification"). Pure topology: faces as loops of curves.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad.hpp>
#include <set>

namespace rigidsweep {
namespace {

enum class Side { bottom, top, other };

const CadFace& face_of(const CadTopology& topo, int tag) {
  auto it = topo.faces.find(tag);
  if (it == topo.faces.end()) throw InvalidInputError(fmt::format("the model has no face {}", tag));
  return it->second;
}

std::string face_label(const CadTopology& topo, int tag) {
  const CadFace& f = face_of(topo, tag);
  const std::string plain = fmt::format("surface_{}", tag);
  return f.name.empty() || f.name == plain ? fmt::format("face {}", tag)
                                           : fmt::format("face {} ('{}')", tag, f.name);
}

std::set<int> curves_of(const CadFace& f) {
  std::set<int> s;
  for (const CadLoop& l : f.loops)
    for (const CadLoopCurve& c : l) s.insert(c.curve);
  return s;
}

bool simple_four_sided(const CadFace& f) {
  return f.loops.size() == 1 && f.loops[0].size() == 4;
}

int curved_curves(const CadTopology& topo, const CadFace& f) {
  int n = 0;
  for (const CadLoop& l : f.loops)
    for (const CadLoopCurve& c : l) {
      auto it = topo.curves.find(c.curve);
      if (it != topo.curves.end() && it->second.type != "Line") ++n;
    }
  return n;
}

/// The face tag a choice names within the volume: a tag or a face name.
int resolve_face(const CadTopology& topo, const CadVolume& v, const std::string& what,
                 const std::string& key) {
  for (int f : v.faces) {
    if (key == std::to_string(f) || key == face_of(topo, f).name) return f;
  }
  std::string list;
  for (int f : v.faces) list += fmt::format("{}{}", list.empty() ? "" : ", ", f);
  throw InvalidInputError(fmt::format("volumes.{}.{}: volume {} ('{}') has no face '{}' (its faces: {})",
                                      v.name, what, v.tag, v.name, key, list));
}

struct Candidate {
  int a = 0, b = 0;  // unordered cap pair, a < b
  std::vector<LinkingFace> linking;
};

/// Bottom curves of linking face `face` when `source` is the source.
std::set<int> bottom_curves(const CadTopology& topo, int face, int source) {
  std::set<int> src = curves_of(face_of(topo, source)), out;
  for (const CadLoop& l : face_of(topo, face).loops)
    for (const CadLoopCurve& c : l)
      if (src.count(c.curve)) out.insert(c.curve);
  return out;
}

}  // namespace

namespace {

/// A volume's faces around each curve, and each face's position in the volume: built once per
/// volume, so that trying every pair of faces stays cheap on a cap with hundreds of holes.
struct CurveFaces {
  std::map<int, std::vector<int>> around;
  std::map<int, std::size_t> position;
};

CurveFaces curve_faces(const CadTopology& topo, const CadVolume& volume) {
  CurveFaces out;
  for (std::size_t k = 0; k < volume.faces.size(); ++k) {
    const int h = volume.faces[k];
    out.position[h] = k;
    for (const CadLoop& l : face_of(topo, h).loops)
      for (const CadLoopCurve& c : l) {
        std::vector<int>& v = out.around[c.curve];
        if (v.empty() || v.back() != h) v.push_back(h);
      }
  }
  return out;
}

bool check_pair(const CadTopology& topo, const CadVolume& volume, const CurveFaces& index, int source,
                int target, std::vector<LinkingFace>& linking, std::string& reason) {
  for (int f : {source, target})
    if (!index.position.count(f)) {
      reason = fmt::format("face {} is not a face of volume {} ('{}')", f, volume.tag, volume.name);
      return false;
    }
  if (source == target) {
    reason = fmt::format("the source and target are the same face ({})", face_label(topo, source));
    return false;
  }
  const std::set<int> cs = curves_of(face_of(topo, source)), ct = curves_of(face_of(topo, target));
  for (int c : cs)
    if (ct.count(c)) {
      reason = fmt::format("the source ({}) and the target ({}) share curve {}", face_label(topo, source),
                           face_label(topo, target), c);
      return false;
    }
  // Band by band from the source: the faces that start on the current front (the source's curves,
  // then the tops of the band before) run to the target, or to a new front that the next band
  // starts on (a pipe along a line, an arc and a line has three bands of side faces).
  std::set<int> front = cs;
  // The faces not yet placed in a band (flags by position in the volume).
  std::vector<char> remaining(volume.faces.size(), 1);
  std::size_t n_remaining = volume.faces.size() - 2;
  remaining[index.position.at(source)] = remaining[index.position.at(target)] = 0;
  const auto is_remaining = [&](int h) { return remaining[index.position.at(h)] != 0; };
  const auto pattern_of = [](const std::vector<std::pair<Side, CadLoop>>& runs) {
    std::string pattern;
    for (const auto& r : runs)
      pattern += fmt::format("{}{}", pattern.empty() ? "" : ", ",
                             r.first == Side::bottom ? "source"
                             : r.first == Side::top  ? "target"
                                                     : "side");
    return pattern;
  };
  for (int band = 0;; ++band) {
    const std::string below = band == 0 ? fmt::format("the source ({})", face_label(topo, source))
                                        : fmt::format("the faces of band {}", band - 1);
    std::set<int> band_faces;  // the remaining faces on the front's curves
    for (int c : front)
      if (auto it = index.around.find(c); it != index.around.end())
        for (int h : it->second)
          if (is_remaining(h)) band_faces.insert(h);
    const std::vector<int> in_band(band_faces.begin(), band_faces.end());
    if (in_band.empty()) {
      if (band == 0) {
        reason = fmt::format("no face starts on the source ({})", face_label(topo, source));
      } else {
        reason = fmt::format(
            "the linking faces do not reach the target ({}): curve {} at the top of band {} borders no "
            "further "
            "face",
            face_label(topo, target), *front.begin(), band - 1);
      }
      return false;
    }
    std::map<int, int> bottom_use;
    std::set<int> next_front;
    std::vector<int> at_target, short_of_target;
    for (int h : in_band) {
      remaining[index.position.at(h)] = 0;
      --n_remaining;
      const CadFace& f = face_of(topo, h);
      if (f.loops.size() != 1) {
        reason = fmt::format(
            "{} has {} boundary loops; a linking face between the source ({}) and the target ({}) has one",
            face_label(topo, h), f.loops.size(), face_label(topo, source), face_label(topo, target));
        return false;
      }
      const CadLoop& loop = f.loops[0];
      const std::size_t n = loop.size();
      std::vector<Side> side(n);
      for (std::size_t i = 0; i < n; ++i) {
        const int c = loop[i].curve;
        side[i] = front.count(c) ? Side::bottom : ct.count(c) ? Side::top : Side::other;
      }
      // Rotate the loop to the start of a bottom run, then read off the runs.
      std::size_t start = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (side[i] == Side::bottom && side[(i + n - 1) % n] != Side::bottom) {
          start = i;
          break;
        }
      std::vector<std::pair<Side, CadLoop>> runs;
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t i = (start + k) % n;
        if (runs.empty() || runs.back().first != side[i]) runs.push_back({side[i], {}});
        runs.back().second.push_back(loop[i]);
      }
      LinkingFace lf;
      lf.face = h;
      lf.band = band;
      if (runs.size() == 4 && runs[0].first == Side::bottom && runs[1].first == Side::other &&
          runs[2].first == Side::top && runs[3].first == Side::other) {
        lf.bottom = runs[0].second;
        lf.right = runs[1].second;
        lf.top = runs[2].second;
        lf.left = runs[3].second;
        at_target.push_back(h);
      } else if (runs.size() == 2 && runs[0].first == Side::bottom && runs[1].first == Side::other &&
                 runs[1].second.size() == 3) {
        // Short of the target: side, top, side, the top being the next band's front.
        lf.bottom = runs[0].second;
        lf.right = {runs[1].second[0]};
        lf.top = {runs[1].second[1]};
        lf.left = {runs[1].second[2]};
        next_front.insert(lf.top[0].curve);
        short_of_target.push_back(h);
      } else {
        const bool touches_target =
            std::any_of(side.begin(), side.end(), [](Side x) { return x == Side::top; });
        reason =
            runs.size() == 2 && runs[1].first == Side::other
                ? fmt::format(
                      "{} starts on {} but does not reach the target ({}): after its bottom it has {} "
                      "curves, and "
                      "a linking face that continues into a further face needs exactly 3 (side, top, side)",
                      face_label(topo, h), below, face_label(topo, target), runs[1].second.size())
                : fmt::format(
                      "{} is not four-sided between {} and {}: its loop runs along {} (a linking face "
                      "needs source, side, target, side){}",
                      face_label(topo, h), below,
                      touches_target ? fmt::format("the target ({})", face_label(topo, target))
                                     : std::string("the next band"),
                      pattern_of(runs), "");
        return false;
      }
      for (const CadLoopCurve& c : lf.bottom) ++bottom_use[c.curve];
      linking.push_back(std::move(lf));
    }
    if (!at_target.empty() && !short_of_target.empty()) {
      reason = fmt::format(
          "{} reaches the target ({}) from {} but {} does not: the side faces must end at the target "
          "together "
          "(bands of side faces around the whole section)",
          face_label(topo, at_target.front()), face_label(topo, target), below,
          face_label(topo, short_of_target.front()));
      return false;
    }
    for (int c : front)
      if (bottom_use[c] != 1) {
        reason = fmt::format("curve {} of {} borders {} linking faces; it must border one", c, below,
                             bottom_use[c]);
        return false;
      }
    if (!at_target.empty()) break;
    if (band > 10000) {
      reason = "too many bands of side faces";
      return false;
    }
    front = std::move(next_front);
  }
  if (n_remaining > 0) {
    const int left = *std::find_if(volume.faces.begin(), volume.faces.end(), is_remaining);
    reason = fmt::format("{} lies neither on the source ({}), nor on the target ({}), nor between them",
                         face_label(topo, left), face_label(topo, source), face_label(topo, target));
    return false;
  }
  return true;
}

}  // namespace

bool check_sweep_pair(const CadTopology& topo, const CadVolume& volume, int source, int target,
                      std::vector<LinkingFace>& linking, std::string& reason) {
  linking.clear();
  if (check_pair(topo, volume, curve_faces(topo, volume), source, target, linking, reason)) return true;
  linking.clear();
  return false;
}

std::vector<CadVolumeClass> classify_volumes(const CadTopology& topo,
                                             const std::map<std::string, CadVolumeChoice>& choices) {
  // Choices by volume index.
  std::map<std::size_t, CadVolumeChoice> chosen;
  for (const auto& [key, choice] : choices) {
    bool found = false;
    for (std::size_t i = 0; i < topo.volumes.size(); ++i) {
      const CadVolume& v = topo.volumes[i];
      if (key == std::to_string(v.tag) || key == v.name) {
        chosen[i] = choice;
        found = true;
        break;
      }
    }
    if (!found) {
      std::string list;
      for (const CadVolume& v : topo.volumes)
        list += fmt::format("{}{} ('{}')", list.empty() ? "" : ", ", v.tag, v.name);
      throw InvalidInputError(
          fmt::format("volumes: {} has no volume '{}' (its volumes: {})", topo.file, key, list));
    }
  }

  std::vector<CadVolumeClass> out(topo.volumes.size());
  std::vector<std::vector<Candidate>> cands(topo.volumes.size());
  std::vector<int> fixed_source(topo.volumes.size(), 0), fixed_target(topo.volumes.size(), 0);
  for (std::size_t i = 0; i < topo.volumes.size(); ++i) {
    const CadVolume& v = topo.volumes[i];
    CadVolumeClass& c = out[i];
    c.volume = v.tag;
    c.name = v.name;
    if (auto it = chosen.find(i); it != chosen.end()) {
      if (!it->second.source.empty()) fixed_source[i] = resolve_face(topo, v, "source", it->second.source);
      if (!it->second.target.empty()) fixed_target[i] = resolve_face(topo, v, "target", it->second.target);
      c.chosen_by_user = fixed_source[i] != 0 || fixed_target[i] != 0;
    }
    std::string first_reason;
    const CurveFaces around = curve_faces(topo, v);
    for (std::size_t x = 0; x < v.faces.size(); ++x)
      for (std::size_t y = x + 1; y < v.faces.size(); ++y) {
        const int a = v.faces[x], b = v.faces[y];
        const auto in = [&](int f) { return f == a || f == b; };
        if (fixed_source[i] && !in(fixed_source[i])) continue;
        if (fixed_target[i] && !in(fixed_target[i])) continue;
        if (fixed_source[i] && fixed_source[i] == fixed_target[i]) continue;
        Candidate cand{std::min(a, b), std::max(a, b), {}};
        std::string reason;
        if (check_pair(topo, v, around, cand.a, cand.b, cand.linking, reason))
          cands[i].push_back(std::move(cand));
        else if (first_reason.empty() || fixed_source[i] || fixed_target[i] ||
                 (first_reason.find("share curve") != std::string::npos &&
                  reason.find("share curve") == std::string::npos))
          first_reason = reason;  // the most telling: a pair of caps that do not touch
      }
    c.candidates = static_cast<int>(cands[i].size());
    if (cands[i].empty()) {
      if (fixed_source[i] && fixed_source[i] == fixed_target[i])
        c.reason = fmt::format("the chosen source and target are the same face ({})",
                               face_label(topo, fixed_source[i]));
      else if (v.faces.size() < 3)
        c.reason = fmt::format("it has {} faces; a sweepable volume has a source, a target and linking faces",
                               v.faces.size());
      else if (c.chosen_by_user)
        c.reason = "with the chosen faces: " + first_reason;
      else
        c.reason = fmt::format(
            "no pair of its {} faces is a source and target with linking faces between "
            "them; for example, {}",
            v.faces.size(), first_reason);
    }
  }

  // Which volumes hold each face, to agree with neighbours at shared faces.
  std::map<int, std::vector<std::size_t>> holders;
  for (std::size_t i = 0; i < topo.volumes.size(); ++i)
    for (int f : topo.volumes[i].faces) holders[f].push_back(i);

  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < topo.volumes.size(); ++i)
    if (!cands[i].empty()) order.push_back(i);
  // The user's choices first, so that their neighbours follow them (a shared linking face runs the
  // same way in both volumes); then the volumes with fewer pairs to choose from.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    if (out[x].chosen_by_user != out[y].chosen_by_user) return out[x].chosen_by_user;
    return cands[x].size() < cands[y].size();
  });
  std::vector<bool> done(topo.volumes.size(), false);
  const auto is_cap = [&](std::size_t w, int f) { return out[w].source == f || out[w].target == f; };

  for (std::size_t i : order) {
    const CadVolume& v = topo.volumes[i];
    double total_area = 0.0;
    for (int f : v.faces) total_area += face_of(topo, f).area;
    const Candidate* best = nullptr;
    double best_score = -1e300;
    for (const Candidate& cand : cands[i]) {
      double score = 0.0;
      for (int f : {cand.a, cand.b}) {
        if (!simple_four_sided(face_of(topo, f))) score += 100.0;
        for (std::size_t w : holders[f])
          if (w != i && done[w]) score += is_cap(w, f) ? 20.0 : -20.0;
        if (face_of(topo, f).type == "Plane") score += 5.0;
        score += total_area > 0.0 ? 0.1 * face_of(topo, f).area / total_area : 0.0;
      }
      // The long way: an extrusion, revolution or loft runs along its side curves.
      double side = 0.0;
      int n_side = 0;
      for (const LinkingFace& l : cand.linking)
        for (const CadLoop* run : {&l.right, &l.left})
          for (const CadLoopCurve& k : *run) {
            side += topo.curves.at(k.curve).length;
            ++n_side;
          }
      const double cap = std::sqrt(0.5 * (face_of(topo, cand.a).area + face_of(topo, cand.b).area));
      if (n_side > 0 && cap > 0.0) score += 2.0 * std::min(5.0, side / n_side / cap);
      // A shared linking face must run the same way in both volumes: its bottom curves in the
      // neighbour are its bottom or top curves here.
      for (const LinkingFace& l : cand.linking)
        for (std::size_t w : holders[l.face])
          if (w != i && done[w]) {
            const bool agrees =
                !is_cap(w, l.face) &&
                (bottom_curves(topo, l.face, cand.a) == bottom_curves(topo, l.face, out[w].source) ||
                 bottom_curves(topo, l.face, cand.b) == bottom_curves(topo, l.face, out[w].source));
            score += agrees ? 10.0 : -10.0;
          }
      if (score > best_score) {
        best_score = score;
        best = &cand;
      }
    }
    CadVolumeClass& c = out[i];
    // Orientation: the user's choice; else agree with oriented neighbours (a shared linking face
    // has the same bottom in both volumes; a shared cap is never the target of both); else the cap
    // with more curved boundary (a circle onto a square) is the source; else the lower tag.
    int source = best->a, target = best->b;
    if (fixed_source[i]) {
      source = fixed_source[i];
      target = source == best->a ? best->b : best->a;
    } else if (fixed_target[i]) {
      target = fixed_target[i];
      source = target == best->a ? best->b : best->a;
    } else {
      const auto conflicts = [&](int s, int t) {
        int bad = 0;
        for (std::size_t w : holders[t])
          if (w != i && done[w] && out[w].target == t) ++bad;
        for (const LinkingFace& l : best->linking)
          for (std::size_t w : holders[l.face])
            if (w != i && done[w] && !is_cap(w, l.face) &&
                bottom_curves(topo, l.face, s) != bottom_curves(topo, l.face, out[w].source))
              ++bad;
        return bad;
      };
      const int keep = conflicts(best->a, best->b), flip = conflicts(best->b, best->a);
      bool swap = flip < keep;
      if (flip == keep) {
        const int ca = curved_curves(topo, face_of(topo, best->a)),
                  cb = curved_curves(topo, face_of(topo, best->b));
        swap = cb > ca;
      }
      if (swap) std::swap(source, target);
    }
    std::string reason;
    std::vector<LinkingFace> linking;
    check_sweep_pair(topo, v, source, target, linking, reason);  // in the chosen direction
    c.sweepable = true;
    c.source = source;
    c.target = target;
    c.linking = std::move(linking);
    done[i] = true;
  }
  return out;
}

bool is_cad_file(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  for (char& ch : e) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return e == ".step" || e == ".stp" || e == ".iges" || e == ".igs" || e == ".brep";
}

void check_cad_spec(const CadSweepSpec& spec) {
  if (spec.file.empty()) throw InvalidInputError("geometry.file: no CAD file given");
  if (!(spec.size >= 0.0) || !std::isfinite(spec.size))
    throw InvalidInputError(
        fmt::format("size: must be a positive element size, or 0 for automatic (got {})", spec.size));
  if (spec.layers < 0)
    throw InvalidInputError(fmt::format("layers: must be at least 1 (got {})", spec.layers));
  if (spec.layers_method != LayersMethod::automatic && spec.layers_method != LayersMethod::deform)
    throw InvalidInputError(fmt::format(
        "layers_method: the CAD sweep places its interior layers with \"auto\" or \"deform\", not \"{}\"",
        to_string(spec.layers_method)));
  for (const auto& [key, c] : spec.volumes)
    if (c.layers < 0)
      throw InvalidInputError(fmt::format("volumes.{}.layers: must be at least 1 (got {})", key, c.layers));
}

}  // namespace rigidsweep
