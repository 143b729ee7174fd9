// The CAD sweep's classification (docs/CAD_SWEEP.md, "Classification"): which faces of a volume are
// its source, target and linking faces, found from hand-made B-rep topologies (pure topology, no
// Gmsh): a cylinder, a box, a box with a boss, a pipe whose side is cut in two along the sweep,
// wrong choices, and two volumes sharing a face.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace rigidsweep {
namespace {

using P3 = std::array<double, 3>;

double dist(const P3& a, const P3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

/// Builds a CadTopology from points, straight edges (made on first use, keyed by their end
/// vertices) and faces given as vertex cycles.
struct Builder {
  CadTopology t;
  std::map<int, P3> pts;
  std::map<std::pair<int, int>, int> edge;
  int next_curve = 1;

  void point(int id, P3 p) { pts[id] = p; }

  /// A curve of its own (a circle: start == end vertex), of the given length and type.
  int curve(int tag, int start, int end, double length, const std::string& type) {
    t.curves[tag] = CadCurve{tag, start, end, length, type};
    next_curve = std::max(next_curve, tag + 1);
    return tag;
  }

  CadLoopCurve line(int a, int b) {
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    auto it = edge.find(key);
    if (it == edge.end()) {
      const int c = next_curve++;
      t.curves[c] = CadCurve{c, a, b, dist(pts.at(a), pts.at(b)), "Line"};
      it = edge.emplace(key, c).first;
    }
    return CadLoopCurve{it->second, t.curves.at(it->second).start_vertex != a};
  }

  CadLoop cycle(const std::vector<int>& vs) {
    CadLoop l;
    for (std::size_t k = 0; k < vs.size(); ++k) l.push_back(line(vs[k], vs[(k + 1) % vs.size()]));
    return l;
  }

  void face(int tag, std::vector<CadLoop> loops, double area, const std::string& type = "Plane") {
    CadFace f;
    f.tag = tag;
    f.name = "surface_" + std::to_string(tag);
    f.type = type;
    f.loops = std::move(loops);
    f.area = area;
    t.faces[tag] = f;
  }

  /// A planar quadrilateral face through four points (area from its diagonals).
  void quad(int tag, int a, int b, int c, int d) {
    const P3 &pa = pts.at(a), &pb = pts.at(b), &pc = pts.at(c), &pd = pts.at(d);
    const P3 d1{pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]}, d2{pd[0] - pb[0], pd[1] - pb[1], pd[2] - pb[2]};
    const P3 x{d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0]};
    face(tag, {cycle({a, b, c, d})}, 0.5 * dist(x, {0, 0, 0}));
  }

  void volume(int tag, const std::string& name, std::vector<int> faces) {
    t.volumes.push_back(CadVolume{tag, name, std::move(faces)});
  }
};

/// The 8 corners of the box [x0, x1] x [y0, y1] x [z0, z1] as points base + 0..7 (0-3 at z0, 4-7
/// at z1, counter-clockwise from (x0, y0)).
void box_points(Builder& b, int base, P3 lo, P3 hi) {
  b.point(base + 0, {lo[0], lo[1], lo[2]});
  b.point(base + 1, {hi[0], lo[1], lo[2]});
  b.point(base + 2, {hi[0], hi[1], lo[2]});
  b.point(base + 3, {lo[0], hi[1], lo[2]});
  b.point(base + 4, {lo[0], lo[1], hi[2]});
  b.point(base + 5, {hi[0], lo[1], hi[2]});
  b.point(base + 6, {hi[0], hi[1], hi[2]});
  b.point(base + 7, {lo[0], hi[1], hi[2]});
}

/// Face tags of a box: z0, z1, y0, x1, y1, x0.
struct BoxFaces {
  int z0, z1, y0, x1, y1, x0;
};

void box_faces(Builder& b, int base, BoxFaces f, bool make_z0 = true, bool make_z1 = true) {
  if (make_z0) b.quad(f.z0, base + 0, base + 3, base + 2, base + 1);
  if (make_z1) b.quad(f.z1, base + 4, base + 5, base + 6, base + 7);
  b.quad(f.y0, base + 0, base + 1, base + 5, base + 4);
  b.quad(f.x1, base + 1, base + 2, base + 6, base + 5);
  b.quad(f.y1, base + 2, base + 3, base + 7, base + 6);
  b.quad(f.x0, base + 3, base + 0, base + 4, base + 7);
}

std::set<int> pair_of(const CadVolumeClass& c) {
  return {c.source, c.target};
}

std::set<int> curves_of(const CadLoop& run) {
  std::set<int> s;
  for (const CadLoopCurve& c : run) s.insert(c.curve);
  return s;
}

/// A cylinder r 0.5, z 0..2: curve 1 the bottom circle (vertex 1), 2 the top circle (vertex 2),
/// 3 the seam from vertex 1 to 2; face 1 the side, loop [top circle, seam, bottom circle, seam
/// reversed] as OCC lists a periodic face; face 2 the top disc, face 3 the bottom disc.
CadTopology cylinder() {
  Builder b;
  const double pi = std::acos(-1.0);
  b.curve(1, 1, 1, pi, "Circle");
  b.curve(2, 2, 2, pi, "Circle");
  b.curve(3, 1, 2, 2.0, "Line");
  b.face(1, {{{2, true}, {3, true}, {1, false}, {3, false}}}, 2.0 * pi, "Cylinder");
  b.face(2, {{{2, false}}}, pi / 4.0);
  b.face(3, {{{1, true}}}, pi / 4.0);
  b.volume(1, "cyl", {1, 2, 3});
  b.t.file = "cylinder.step";
  b.t.model_size = 2.5;
  return b.t;
}

TEST(CadClassify, CylinderSweepsFromDiscToDiscWithTheSideAsOneLinkingFace) {
  const CadTopology t = cylinder();
  const std::vector<CadVolumeClass> c = classify_volumes(t);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_TRUE(c[0].sweepable) << c[0].reason;
  EXPECT_TRUE(c[0].reason.empty());
  EXPECT_EQ(c[0].volume, 1);
  EXPECT_EQ(c[0].name, "cyl");
  EXPECT_EQ(pair_of(c[0]), (std::set<int>{2, 3}));
  EXPECT_EQ(c[0].candidates, 1);
  EXPECT_FALSE(c[0].chosen_by_user);
  ASSERT_EQ(c[0].linking.size(), 1u);
  const LinkingFace& l = c[0].linking[0];
  EXPECT_EQ(l.face, 1);
  // The bottom runs along the source's circle, the top along the target's; the seam is both sides.
  const int src_circle = c[0].source == 3 ? 1 : 2, tgt_circle = 3 - src_circle;
  EXPECT_EQ(curves_of(l.bottom), std::set<int>{src_circle});
  EXPECT_EQ(curves_of(l.top), std::set<int>{tgt_circle});
  EXPECT_EQ(curves_of(l.left), std::set<int>{3});
  EXPECT_EQ(curves_of(l.right), std::set<int>{3});
  ASSERT_EQ(l.left.size(), 1u);
  ASSERT_EQ(l.right.size(), 1u);
  EXPECT_NE(l.left[0].reversed, l.right[0].reversed) << "the seam is walked once each way";
}

TEST(CadClassify, CylinderEitherDirectionChecksAndTheUsersChoiceWins) {
  const CadTopology t = cylinder();
  std::vector<LinkingFace> linking;
  std::string reason;
  ASSERT_TRUE(check_sweep_pair(t, t.volumes[0], 3, 2, linking, reason)) << reason;
  ASSERT_EQ(linking.size(), 1u);
  EXPECT_EQ(curves_of(linking[0].bottom), std::set<int>{1});
  EXPECT_EQ(curves_of(linking[0].top), std::set<int>{2});
  ASSERT_TRUE(check_sweep_pair(t, t.volumes[0], 2, 3, linking, reason)) << reason;
  EXPECT_EQ(curves_of(linking[0].bottom), std::set<int>{2});
  EXPECT_EQ(curves_of(linking[0].top), std::set<int>{1});
  // The side as a cap: the discs then touch the side's source.
  EXPECT_FALSE(check_sweep_pair(t, t.volumes[0], 1, 2, linking, reason));
  EXPECT_NE(reason.find("share curve"), std::string::npos) << reason;
  EXPECT_FALSE(check_sweep_pair(t, t.volumes[0], 2, 2, linking, reason));
  EXPECT_NE(reason.find("same face"), std::string::npos) << reason;

  for (const auto& [src, tgt] : {std::pair{"3", 2}, std::pair{"2", 3}}) {
    const std::vector<CadVolumeClass> c = classify_volumes(t, {{"cyl", CadVolumeChoice{src, "", 0}}});
    ASSERT_TRUE(c[0].sweepable) << c[0].reason;
    EXPECT_TRUE(c[0].chosen_by_user);
    EXPECT_EQ(std::to_string(c[0].source), src);
    EXPECT_EQ(c[0].target, tgt);
  }
  // By volume tag and face name; a target alone fixes the source too.
  const std::vector<CadVolumeClass> c = classify_volumes(t, {{"1", CadVolumeChoice{"", "surface_3", 0}}});
  EXPECT_EQ(c[0].target, 3);
  EXPECT_EQ(c[0].source, 2);
  // The side cannot be a cap: not sweepable with that choice, and the reason says why.
  const std::vector<CadVolumeClass> bad = classify_volumes(t, {{"cyl", CadVolumeChoice{"1", "", 0}}});
  EXPECT_FALSE(bad[0].sweepable);
  EXPECT_NE(bad[0].reason.find("with the chosen faces"), std::string::npos) << bad[0].reason;
}

/// A box [0, 1] x [0, 1] x [0, 3]: faces 1 z0, 2 z1, 3 y0, 4 x1, 5 y1, 6 x0.
CadTopology long_box() {
  Builder b;
  box_points(b, 1, {0, 0, 0}, {1, 1, 3});
  box_faces(b, 1, {1, 2, 3, 4, 5, 6});
  b.volume(1, "box", {1, 2, 3, 4, 5, 6});
  b.t.file = "box.step";
  return b.t;
}

TEST(CadClassify, BoxHasThreeOppositePairsAndSweepsTheLongWay) {
  const CadTopology t = long_box();
  ASSERT_EQ(t.curves.size(), 12u);
  const CadVolume& v = t.volumes[0];
  int valid = 0;
  std::set<std::set<int>> pairs;
  for (int a = 1; a <= 6; ++a)
    for (int b = a + 1; b <= 6; ++b) {
      std::vector<LinkingFace> linking;
      std::string reason;
      if (check_sweep_pair(t, v, a, b, linking, reason)) {
        ++valid;
        pairs.insert({a, b});
        EXPECT_EQ(linking.size(), 4u);
        for (const LinkingFace& l : linking) {
          EXPECT_EQ(l.bottom.size(), 1u);
          EXPECT_EQ(l.right.size(), 1u);
          EXPECT_EQ(l.top.size(), 1u);
          EXPECT_EQ(l.left.size(), 1u);
        }
      } else {
        EXPECT_NE(reason.find("share curve"), std::string::npos) << a << "," << b << ": " << reason;
        EXPECT_TRUE(linking.empty());
      }
    }
  EXPECT_EQ(valid, 3);
  EXPECT_EQ(pairs, (std::set<std::set<int>>{{1, 2}, {3, 5}, {4, 6}}));
  const std::vector<CadVolumeClass> c = classify_volumes(t);
  ASSERT_TRUE(c[0].sweepable) << c[0].reason;
  EXPECT_EQ(c[0].candidates, 3);
  EXPECT_EQ(pair_of(c[0]), (std::set<int>{1, 2})) << "the box is 3 long in z, 1 in x and y";
  EXPECT_EQ(c[0].linking.size(), 4u);
  // The bottoms of the four linking faces are the source's four curves, once each.
  std::set<int> bottoms;
  for (const LinkingFace& l : c[0].linking) bottoms.insert(l.bottom[0].curve);
  std::set<int> src;
  for (const CadLoopCurve& k : t.faces.at(c[0].source).loops[0]) src.insert(k.curve);
  EXPECT_EQ(bottoms, src);
}

/// The box [0, 2] x [0, 1] x [0, 1] with a boss on its side y = 0 (face 3): that face gets a second
/// loop (the boss's circle, curve 20); face 7 is the boss's side (seam 22 from the circle to its
/// end circle 21), face 8 its end.
CadTopology box_boss() {
  Builder b;
  box_points(b, 1, {0, 0, 0}, {2, 1, 1});
  box_faces(b, 1, {1, 2, 3, 4, 5, 6});
  const double pi = std::acos(-1.0);
  b.curve(20, 20, 20, 0.4 * pi, "Circle");
  b.curve(21, 21, 21, 0.4 * pi, "Circle");
  b.curve(22, 20, 21, 0.3, "Line");
  b.t.faces[3].loops.push_back({{20, true}});
  b.t.faces[3].area -= 0.04 * pi;
  b.face(7, {{{20, false}, {22, false}, {21, true}, {22, true}}}, 0.12 * pi, "Cylinder");
  b.face(8, {{{21, false}}}, 0.04 * pi);
  b.volume(1, "box_boss", {1, 2, 3, 4, 5, 6, 7, 8});
  b.t.file = "box_boss.step";
  return b.t;
}

TEST(CadClassify, BoxWithABossIsNotSweepableAndTheReasonNamesTheFaceWithTwoLoops) {
  const CadTopology t = box_boss();
  const std::vector<CadVolumeClass> c = classify_volumes(t);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FALSE(c[0].sweepable);
  EXPECT_EQ(c[0].candidates, 0);
  EXPECT_EQ(c[0].source, 0);
  EXPECT_EQ(c[0].target, 0);
  EXPECT_TRUE(c[0].linking.empty());
  EXPECT_NE(c[0].reason.find("face 3 "), std::string::npos) << c[0].reason;
  EXPECT_NE(c[0].reason.find("2 boundary loops"), std::string::npos) << c[0].reason;
  // The pair a person would try (the ends x = 0 and x = 2) fails on the same face.
  const std::vector<CadVolumeClass> chosen =
      classify_volumes(t, {{"box_boss", CadVolumeChoice{"6", "4", 0}}});
  EXPECT_FALSE(chosen[0].sweepable);
  EXPECT_NE(chosen[0].reason.find("with the chosen faces"), std::string::npos) << chosen[0].reason;
  EXPECT_NE(chosen[0].reason.find("face 3 "), std::string::npos) << chosen[0].reason;
  // Without the boss the same box is sweepable along x.
  CadTopology plain = t;
  plain.faces[3].loops.resize(1);
  plain.faces.erase(7);
  plain.faces.erase(8);
  plain.volumes[0].faces = {1, 2, 3, 4, 5, 6};
  const std::vector<CadVolumeClass> p = classify_volumes(plain);
  EXPECT_TRUE(p[0].sweepable) << p[0].reason;
  EXPECT_EQ(pair_of(p[0]), (std::set<int>{4, 6}));
}

TEST(CadClassify, ALinkingFaceThatTouchesOnlyTheSourceDoesNotReachTheTarget) {
  // The boss's face 3 as source and its end 8 as target: face 7 (the boss's side) runs from one
  // to the other, face 1 (a side of the box) starts on face 3 and never reaches face 8.
  const CadTopology t = box_boss();
  std::vector<LinkingFace> linking;
  std::string reason;
  EXPECT_FALSE(check_sweep_pair(t, t.volumes[0], 3, 8, linking, reason));
  EXPECT_NE(reason.find("face 1"), std::string::npos) << reason;
  EXPECT_NE(reason.find("does not"), std::string::npos) << reason;
  EXPECT_TRUE(linking.empty()) << "a refused pair leaves no linking faces";
}

/// A pipe whose side is cut in two along the sweep (two faces in series, 10 then 11).
Builder split_pipe() {
  Builder b;
  const double pi = std::acos(-1.0);
  b.curve(1, 1, 1, pi, "Circle");  // bottom (source)
  b.curve(2, 2, 2, pi, "Circle");  // middle
  b.curve(4, 3, 3, pi, "Circle");  // top (target)
  b.curve(5, 1, 2, 1.0, "Line");   // seam, lower half
  b.curve(6, 2, 3, 1.0, "Line");   // seam, upper half
  b.face(10, {{{2, true}, {5, true}, {1, false}, {5, false}}}, pi, "Cylinder");
  b.face(11, {{{4, true}, {6, true}, {2, false}, {6, false}}}, pi, "Cylinder");
  b.face(12, {{{1, true}}}, pi / 4.0);
  b.face(13, {{{4, false}}}, pi / 4.0);
  b.volume(1, "pipe", {10, 11, 12, 13});
  return b;
}

TEST(CadClassify, SideFacesInSeriesAlongTheSweepAreBandsInEitherOrder) {
  for (const std::vector<int>& order : {std::vector<int>{10, 11, 12, 13}, std::vector<int>{11, 10, 12, 13}}) {
    Builder b = split_pipe();
    b.t.volumes[0].faces = order;
    std::vector<LinkingFace> linking;
    std::string reason;
    ASSERT_TRUE(check_sweep_pair(b.t, b.t.volumes[0], 12, 13, linking, reason)) << reason;
    ASSERT_EQ(linking.size(), 2u);
    std::map<int, int> band;
    for (const LinkingFace& l : linking) band[l.face] = l.band;
    EXPECT_EQ(band[10], 0);
    EXPECT_EQ(band[11], 1);
    for (const LinkingFace& l : linking) {
      ASSERT_EQ(l.top.size(), 1u);
      EXPECT_EQ(l.top[0].curve, l.face == 10 ? 2 : 4) << "face " << l.face;
      EXPECT_EQ(l.bottom[0].curve, l.face == 10 ? 1 : 2) << "face " << l.face;
    }
    const std::vector<CadVolumeClass> c = classify_volumes(b.t);
    ASSERT_TRUE(c[0].sweepable) << c[0].reason;
    EXPECT_EQ((std::set<int>{c[0].source, c[0].target}), (std::set<int>{12, 13}));
  }
}

TEST(CadClassify, ABandThatStopsShortOfTheTargetIsRefusedNamingTheFace) {
  // Face 11 is missing: face 10's top (curve 2) borders no further face.
  Builder b = split_pipe();
  b.t.volumes[0].faces = {10, 12, 13};
  std::vector<LinkingFace> linking;
  std::string reason;
  EXPECT_FALSE(check_sweep_pair(b.t, b.t.volumes[0], 12, 13, linking, reason));
  EXPECT_NE(reason.find("do not reach the target (face 13)"), std::string::npos) << reason;
  EXPECT_NE(reason.find("curve 2"), std::string::npos) << reason;
  const std::vector<CadVolumeClass> c = classify_volumes(b.t);
  EXPECT_FALSE(c[0].sweepable);
  EXPECT_NE(c[0].reason.find("no pair of its 3 faces"), std::string::npos) << c[0].reason;
}

TEST(CadClassify, AChoiceNamingAMissingVolumeOrFaceIsInvalidInputNamingIt) {
  const CadTopology t = cylinder();
  const auto message = [&](const std::map<std::string, CadVolumeChoice>& choices) -> std::string {
    try {
      classify_volumes(t, choices);
    } catch (const InvalidInputError& e) {
      return e.what();
    }
    return "(no InvalidInputError)";
  };
  std::string m = message({{"no_such_volume", CadVolumeChoice{"3", "2", 0}}});
  EXPECT_NE(m.find("'no_such_volume'"), std::string::npos) << m;
  EXPECT_NE(m.find("cylinder.step"), std::string::npos) << m;
  EXPECT_NE(m.find("1 ('cyl')"), std::string::npos) << "lists the volumes there are: " << m;
  m = message({{"7", CadVolumeChoice{}}});
  EXPECT_NE(m.find("'7'"), std::string::npos) << m;
  m = message({{"cyl", CadVolumeChoice{"99", "2", 0}}});
  EXPECT_NE(m.find("'99'"), std::string::npos) << m;
  EXPECT_NE(m.find("source"), std::string::npos) << m;
  EXPECT_NE(m.find("its faces: 1, 2, 3"), std::string::npos) << m;
  m = message({{"cyl", CadVolumeChoice{"3", "lid", 0}}});
  EXPECT_NE(m.find("'lid'"), std::string::npos) << m;
  EXPECT_NE(m.find("target"), std::string::npos) << m;
  // A face of another volume is not a face of this one.
  CadTopology two = t;
  two.volumes.push_back(CadVolume{2, "other", {1, 2}});
  try {
    classify_volumes(two, {{"other", CadVolumeChoice{"3", "", 0}}});
    ADD_FAILURE() << "no InvalidInputError for a face of another volume";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("'3'"), std::string::npos) << e.what();
  }
}

/// Two boxes stacked along z, sharing face 5 (the lower box's top, the upper box's bottom).
/// Lower: [0, 2] x [0, 1] x [0, 3] (long in z), faces 3 (z = 0), 5, 10-13. Upper: [0, 2] x [0, 1]
/// x [3, 3.5] (flat: alone it would sweep along x), faces 5, 1 (z = 3.5), 20-23. The tags are such
/// that "the lower tag is the source" would make face 5 the target of both.
CadTopology stacked_boxes(bool with_lower = true) {
  Builder b;
  box_points(b, 1, {0, 0, 0}, {2, 1, 3});
  box_points(b, 5, {0, 0, 3}, {2, 1, 3.5});  // shares its points 5-8 with the lower box's top
  if (with_lower) box_faces(b, 1, {3, 5, 10, 11, 12, 13});
  box_faces(b, 5, {5, 1, 20, 21, 22, 23}, /*make_z0=*/!with_lower);
  if (with_lower) b.volume(1, "lower", {3, 5, 10, 11, 12, 13});
  b.volume(2, "upper", {5, 1, 20, 21, 22, 23});
  b.t.file = "stacked.step";
  return b.t;
}

TEST(CadClassify, TwoVolumesSharingAFaceAgreeOnItAndItIsNeverTheTargetOfBoth) {
  // Alone, the flat upper box sweeps along x (the long way).
  const std::vector<CadVolumeClass> alone = classify_volumes(stacked_boxes(false));
  ASSERT_EQ(alone.size(), 1u);
  ASSERT_TRUE(alone[0].sweepable) << alone[0].reason;
  EXPECT_EQ(pair_of(alone[0]), (std::set<int>{21, 23}));

  const CadTopology t = stacked_boxes();
  // The shared face is one face with the same curves for both volumes.
  ASSERT_EQ(t.faces.size(), 11u);
  ASSERT_EQ(t.curves.size(), 20u);
  const std::vector<CadVolumeClass> c = classify_volumes(t);
  ASSERT_EQ(c.size(), 2u);
  ASSERT_TRUE(c[0].sweepable) << c[0].reason;
  ASSERT_TRUE(c[1].sweepable) << c[1].reason;
  EXPECT_EQ(pair_of(c[0]), (std::set<int>{3, 5}));
  // Next to the lower box, the upper one takes the shared face as a cap as well (neighbour
  // agreement), so the sweep goes on through the stack.
  EXPECT_EQ(pair_of(c[1]), (std::set<int>{1, 5}));
  // Orientation: the lower box, first, goes from its lower tag 3 to 5; the upper one would go
  // from 1 to 5 by tag, but 5 is already the lower box's target: it goes from 5 to 1.
  EXPECT_EQ(c[0].source, 3);
  EXPECT_EQ(c[0].target, 5);
  EXPECT_EQ(c[1].source, 5);
  EXPECT_EQ(c[1].target, 1);
  EXPECT_FALSE(c[0].target == 5 && c[1].target == 5) << "a shared cap is the target of both";
  // The upper box's linking faces start from the shared face's curves: the same curves the lower
  // box's linking faces end on.
  std::set<int> lower_tops, upper_bottoms;
  for (const LinkingFace& l : c[0].linking) lower_tops.insert(l.top[0].curve);
  for (const LinkingFace& l : c[1].linking) upper_bottoms.insert(l.bottom[0].curve);
  EXPECT_EQ(lower_tops.size(), 4u);
  EXPECT_EQ(lower_tops, upper_bottoms);

  // The user turning the lower box round: the upper box follows (5 is then the lower's source and
  // may be the upper's source too, never both targets).
  const std::vector<CadVolumeClass> turned = classify_volumes(t, {{"lower", CadVolumeChoice{"5", "", 0}}});
  EXPECT_EQ(turned[0].source, 5);
  EXPECT_EQ(turned[0].target, 3);
  EXPECT_EQ(pair_of(turned[1]), (std::set<int>{1, 5}));
  EXPECT_FALSE(turned[0].target == turned[1].target);
}

/// A rod in a tube, as after the fragment: the rod's side (face 1) is a linking face of both.
/// Rod: circles 1 (bottom, vertex 1) and 2 (top, vertex 2), seam 3; faces 1 side, 2 top disc,
/// 3 bottom disc. Tube: outer circles 4 (bottom) and 5 (top), seam 6; faces 4 outer side, 5 top
/// annulus (circles 5 and 2), 6 bottom annulus (circles 4 and 1). Each volume has one pair.
CadTopology rod_in_tube() {
  Builder b;
  const double pi = std::acos(-1.0);
  b.curve(1, 1, 1, 0.8 * pi, "Circle");
  b.curve(2, 2, 2, 0.8 * pi, "Circle");
  b.curve(3, 1, 2, 2.0, "Line");
  b.curve(4, 3, 3, 1.6 * pi, "Circle");
  b.curve(5, 4, 4, 1.6 * pi, "Circle");
  b.curve(6, 3, 4, 2.0, "Line");
  b.face(1, {{{2, true}, {3, true}, {1, false}, {3, false}}}, 1.6 * pi, "Cylinder");
  b.face(2, {{{2, false}}}, 0.16 * pi);
  b.face(3, {{{1, true}}}, 0.16 * pi);
  b.face(4, {{{5, true}, {6, true}, {4, false}, {6, false}}}, 3.2 * pi, "Cylinder");
  b.face(5, {{{5, false}}, {{2, true}}}, 0.48 * pi);
  b.face(6, {{{4, true}}, {{1, false}}}, 0.48 * pi);
  b.volume(1, "rod", {1, 2, 3});
  b.volume(2, "tube", {4, 5, 6, 1});
  b.t.file = "rod_in_tube.step";
  return b.t;
}

TEST(CadClassify, AVolumeNextToAChosenOneFollowsItsDirectionThroughASharedLinkingFace) {
  const CadTopology t = rod_in_tube();
  const auto bottom_of = [](const CadVolumeClass& v, int face) {
    for (const LinkingFace& l : v.linking)
      if (l.face == face) return curves_of(l.bottom);
    return std::set<int>{};
  };
  // Without choices: the rod from its lower tag (2, the top), the tube the same way.
  const std::vector<CadVolumeClass> c = classify_volumes(t);
  ASSERT_TRUE(c[0].sweepable && c[1].sweepable) << c[0].reason << c[1].reason;
  EXPECT_EQ(c[0].candidates, 1);
  EXPECT_EQ(c[1].candidates, 1);
  EXPECT_EQ(c[0].source, 2);
  EXPECT_EQ(c[1].source, 5);
  EXPECT_EQ(bottom_of(c[0], 1), bottom_of(c[1], 1));
  // The tube chosen from the bottom (face 6): the rod, free, follows it through the shared side,
  // although it comes first and its lower tag would make it start at the top.
  const std::vector<CadVolumeClass> turned = classify_volumes(t, {{"tube", CadVolumeChoice{"6", "", 0}}});
  EXPECT_EQ(turned[1].source, 6);
  EXPECT_EQ(turned[1].target, 5);
  EXPECT_EQ(turned[0].source, 3) << "the rod does not follow the user's choice next to it";
  EXPECT_EQ(turned[0].target, 2);
  EXPECT_EQ(bottom_of(turned[0], 1), (std::set<int>{1}));
  EXPECT_EQ(bottom_of(turned[1], 1), (std::set<int>{1}));
}

}  // namespace
}  // namespace rigidsweep
