// The STEP product-structure reader (include/rigidsweep/io/step_structure.hpp) on small files
// written here: names, placements (a part placed twice, nested assemblies), units, the
// ISO 10303-21 syntax (quotes, comments, records over lines, complex instances), what it refuses,
// and malformed text (ParseError naming the file and line).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/step_structure.hpp>
#include <string>
#include <vector>

namespace rigidsweep {
namespace {

const std::string kHead =
    "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('a test; with a semicolon'),'2;1');\nENDSEC;\nDATA;\n"
    "#1 = APPLICATION_CONTEXT('core data');\n"
    "#2 = PRODUCT_CONTEXT('',#1,'mechanical');\n"
    "#3 = PRODUCT_DEFINITION_CONTEXT('part definition',#1,'design');\n";
const std::string kTail = "ENDSEC;\nEND-ISO-10303-21;\n";

// A length unit and a context using it: ids base, base + 1.
std::string context(int base, const std::string& unit) {
  return fmt::format(
      "#{0} = {1};\n#{2} = ( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#{0})) "
      "REPRESENTATION_CONTEXT('ctx','3D') );\n",
      base, unit, base + 1);
}
const std::string kMm = "( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) )";

// A part with one solid (2 faces, vertices (1,0,0) (0,1,0) (0,0,1)) in context `ctx`; its
// PRODUCT_DEFINITION is #base+2, its representation #base+5, its frame #base+6 (identity).
std::string part(int base, const std::string& name, const std::string& id, int ctx) {
  return fmt::format(
      "#{0} = PRODUCT('{1}','{2}','',(#2));\n"
      "#{3} = PRODUCT_DEFINITION_FORMATION('','',#{0});\n"
      "#{4} = PRODUCT_DEFINITION('design','',#{3},#3);\n"
      "#{5} = PRODUCT_DEFINITION_SHAPE('','',#{4});\n"
      "#{6} = SHAPE_DEFINITION_REPRESENTATION(#{5},#{7});\n"
      "#{7} = ADVANCED_BREP_SHAPE_REPRESENTATION('',(#{8},#{10}),#{9});\n"
      "#{8} = AXIS2_PLACEMENT_3D('',#{11},$,$);\n"
      "#{11} = CARTESIAN_POINT('',(0.,0.,0.));\n"
      "#{10} = MANIFOLD_SOLID_BREP('ignored',#{12});\n"
      "#{12} = CLOSED_SHELL('',(#{13},#{14}));\n"
      "#{13} = ADVANCED_FACE('',(#{15}),#{11},.T.);\n"
      "#{14} = ADVANCED_FACE('',(#{15}),#{11},.F.);\n"
      "#{15} = FACE_OUTER_BOUND('',#{16},.T.);\n"
      "#{16} = EDGE_LOOP('',(#{17},#{18}));\n"
      "#{17} = ORIENTED_EDGE('',*,*,#{19},.T.);\n"
      "#{18} = ORIENTED_EDGE('',*,*,#{20},.F.);\n"
      "#{19} = EDGE_CURVE('',#{21},#{22},#{11},.T.);\n"
      "#{20} = EDGE_CURVE('',#{22},#{23},#{11},.T.);\n"
      "#{21} = VERTEX_POINT('',#{24});\n#{22} = VERTEX_POINT('',#{25});\n#{23} = VERTEX_POINT('',#{26});\n"
      "#{24} = CARTESIAN_POINT('',(1.,0.,0.));\n#{25} = CARTESIAN_POINT('',(0.,1.,0.));\n"
      "#{26} = CARTESIAN_POINT('',(0.,0.,1.));\n",
      base, id, name, base + 1, base + 2, base + 3, base + 4, base + 5, base + 6, ctx, base + 7, base + 8,
      base + 9, base + 10, base + 11, base + 12, base + 13, base + 14, base + 15, base + 16, base + 17,
      base + 18, base + 19, base + 20, base + 21, base + 22, base + 23, base + 24, base + 25);
}

// An assembly product with a shape representation holding frames: PD #base+2, rep #base+5;
// frame k (0-based) is #base+10+4k, at `origins[k]` with axis `axes[k]` and reference `refs[k]`.
std::string assembly(int base, const std::string& name, int ctx, const std::vector<std::string>& frames) {
  std::string items, defs;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const int f = base + 10 + 4 * static_cast<int>(k);
    if (k > 0) items += ',';
    items += fmt::format("#{}", f);
    defs += fmt::format("#{} = AXIS2_PLACEMENT_3D('',{});\n", f,
                        fmt::format(fmt::runtime(frames[k]), f + 1, f + 2, f + 3));
  }
  return fmt::format(
             "#{0} = PRODUCT('{1}','{1}','',(#2));\n#{2} = PRODUCT_DEFINITION_FORMATION('','',#{0});\n"
             "#{3} = PRODUCT_DEFINITION('design','',#{2},#3);\n#{4} = PRODUCT_DEFINITION_SHAPE('','',#{3});\n"
             "#{5} = SHAPE_DEFINITION_REPRESENTATION(#{4},#{6});\n#{6} = "
             "SHAPE_REPRESENTATION('',({7}),#{8});\n",
             base, name, base + 1, base + 2, base + 3, base + 4, base + 5, items, ctx) +
         defs;
}

// A frame: "#{0},#{1},#{2}); #{0} = CARTESIAN_POINT..." as a format for assembly().
std::string frame(const std::string& origin, const std::string& axis, const std::string& ref) {
  return "#{0},#{1},#{2});\n#{0} = CARTESIAN_POINT('',(" + origin + "));\n#{1} = DIRECTION('',(" + axis +
         "));\n#{2} = DIRECTION('',(" + ref + ")";
}
const std::string kIdentity = frame("0.,0.,0.", "0.,0.,1.", "1.,0.,0.");

// An occurrence of child (PD, rep, frame) in parent (PD, rep, frame): NAUO #base, its
// placement #base+1..#base+4.
std::string occurrence(int base, const std::string& id, int parent_pd, int parent_rep, int parent_frame,
                       int child_pd, int child_rep, int child_frame) {
  return fmt::format(
      "#{0} = NEXT_ASSEMBLY_USAGE_OCCURRENCE('{1}','','',#{2},#{3},$);\n"
      "#{4} = PRODUCT_DEFINITION_SHAPE('Placement','',#{0});\n"
      "#{5} = CONTEXT_DEPENDENT_SHAPE_REPRESENTATION(#{6},#{4});\n"
      "#{6} = ( REPRESENTATION_RELATIONSHIP('','',#{7},#{8})\n"
      "REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION(#{9})\nSHAPE_REPRESENTATION_RELATIONSHIP() );\n"
      "#{9} = ITEM_DEFINED_TRANSFORMATION('','',#{10},#{11});\n",
      base, id, parent_pd, child_pd, base + 1, base + 2, base + 3, child_rep, parent_rep, base + 4,
      child_frame, parent_frame);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::vector<Vec3> sorted(std::vector<Vec3> v) {
  std::sort(v.begin(), v.end(), [](const Vec3& a, const Vec3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return v;
}

void expect_points(const std::vector<Vec3>& got, std::vector<Vec3> want) {
  const auto g = sorted(got), w = sorted(std::move(want));
  ASSERT_EQ(g.size(), w.size());
  for (std::size_t i = 0; i < g.size(); ++i)
    EXPECT_LT((g[i] - w[i]).norm(), 1e-12) << g[i].transpose() << " / " << w[i].transpose();
}

const std::vector<Vec3> kLocal{Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};

TEST(StepStructure, OnePartItsNameVerticesAndFaces) {
  const std::string text = kHead + context(5, kMm) + part(100, "cylinder", "cyl-id", 6) + kTail;
  const StepStructure s = parse_step_structure(text, "one.step");
  EXPECT_EQ(s.unsupported, "");
  ASSERT_EQ(s.solids.size(), 1u);
  EXPECT_EQ(s.solids[0].name, "cylinder");
  EXPECT_EQ(s.solids[0].faces, 2u);
  EXPECT_EQ(s.solids[0].entity, 107);
  expect_points(s.solids[0].vertices, kLocal);
}

TEST(StepStructure, ABlankNameGivesTheProductsId) {
  for (const std::string name : {"", "   "}) {
    const std::string text = kHead + context(5, kMm) + part(100, name, "the_id", 6) + kTail;
    const StepStructure s = parse_step_structure(text, "id.step");
    ASSERT_EQ(s.solids.size(), 1u);
    EXPECT_EQ(s.solids[0].name, "the_id");
  }
}

TEST(StepStructure, QuotesCommentsLinesAndComplexInstances) {
  // A comment between records, a record broken over lines, blanks around '='.
  const std::string p = replaced(part(100, "it''s /* no comment */ (here);", "x", 6),
                                 "#101 =", "/* a comment\n over two lines */ #101   =\n  ");
  const std::string text = kHead + context(5, kMm) + p + kTail;
  const StepStructure s = parse_step_structure(text, "syntax.step");
  ASSERT_EQ(s.solids.size(), 1u) << s.unsupported;
  EXPECT_EQ(s.solids[0].name, "it's /* no comment */ (here);");
}

TEST(StepStructure, APartPlacedTwiceGivesBothInstancesPlaced) {
  // Root frames: the identity, and 90 degrees about z moved to (5, 0, 0).
  const std::string text = kHead + context(5, kMm) + part(100, "pin", "pin", 6) +
                           assembly(200, "root", 6, {kIdentity, frame("5.,0.,0.", "0.,0.,1.", "0.,1.,0.")}) +
                           occurrence(300, "pin_a", 202, 205, 210, 102, 105, 106) +
                           occurrence(310, "pin_b", 202, 205, 214, 102, 105, 106) + kTail;
  const StepStructure s = parse_step_structure(text, "twice.step");
  EXPECT_EQ(s.unsupported, "");
  ASSERT_EQ(s.solids.size(), 2u);
  EXPECT_EQ(s.solids[0].name, "pin");
  EXPECT_EQ(s.solids[1].name, "pin");
  expect_points(s.solids[0].vertices, kLocal);
  // (x, y, z) -> (5 - y, x, z)
  expect_points(s.solids[1].vertices, {Vec3(5, 1, 0), Vec3(4, 0, 0), Vec3(5, 0, 1)});
}

TEST(StepStructure, NestedAssembliesComposeTheirPlacements) {
  // root --(its frame at (10, 0, 0))--> sub --(its frame at (0, 1, 0), axis -y)--> part, whose
  // own frame is at (0, 0, 2): its points are taken relative to that frame.
  const std::string p = replaced(part(100, "leaf", "leaf", 6), "#108 = CARTESIAN_POINT('',(0.,0.,0.));",
                                 "#108 = CARTESIAN_POINT('',(0.,0.,2.));");
  const std::string text = kHead + context(5, kMm) + p +
                           assembly(200, "root", 6, {frame("10.,0.,0.", "0.,0.,1.", "1.,0.,0.")}) +
                           assembly(400, "sub", 6, {kIdentity, frame("0.,1.,0.", "0.,-1.,0.", "1.,0.,0.")}) +
                           occurrence(300, "sub_1", 202, 205, 210, 402, 405, 410) +
                           occurrence(500, "leaf_1", 402, 405, 414, 102, 105, 106) + kTail;
  const StepStructure s = parse_step_structure(text, "nested.step");
  EXPECT_EQ(s.unsupported, "");
  ASSERT_EQ(s.solids.size(), 1u);
  EXPECT_EQ(s.solids[0].name, "leaf");
  // The sub's frame: x = (1,0,0), y = z x x = (0,0,1), z = (0,-1,0): q -> (q.x, 1 - q.z, q.y);
  // then + (10, 0, 0) into the root.
  auto place = [](const Vec3& v) {
    const Vec3 q = v - Vec3(0, 0, 2);
    return Vec3(q.x() + 10, 1 - q.z(), q.y());
  };
  expect_points(s.solids[0].vertices, {place(kLocal[0]), place(kLocal[1]), place(kLocal[2])});
}

TEST(StepStructure, LengthsAreConvertedToMillimetres) {
  const std::string metre = "( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT($,.METRE.) )";
  StepStructure s =
      parse_step_structure(kHead + context(5, metre) + part(100, "p", "p", 6) + kTail, "m.step");
  ASSERT_EQ(s.solids.size(), 1u);
  expect_points(s.solids[0].vertices, {Vec3(1000, 0, 0), Vec3(0, 1000, 0), Vec3(0, 0, 1000)});
  const std::string inch =
      "( CONVERSION_BASED_UNIT('INCH',#7) LENGTH_UNIT() NAMED_UNIT(#8) );\n"
      "#7 = LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#9);\n#8 = "
      "DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);\n"
      "#9 = " +
      kMm;
  s = parse_step_structure(kHead + context(5, inch) + part(100, "p", "p", 6) + kTail, "in.step");
  ASSERT_EQ(s.solids.size(), 1u) << s.unsupported;
  expect_points(s.solids[0].vertices, {Vec3(25.4, 0, 0), Vec3(0, 25.4, 0), Vec3(0, 0, 25.4)});
}

TEST(StepStructure, WhatItDoesNotFollowIsSaid) {
  const std::string base = kHead + context(5, kMm) + part(100, "p", "p", 6);
  // A colour: OpenCASCADE may make labels of it.
  StepStructure s = parse_step_structure(base + "#900 = STYLED_ITEM('',(),#107);\n" + kTail, "style.step");
  EXPECT_NE(s.unsupported.find("STYLED_ITEM"), std::string::npos) << s.unsupported;
  EXPECT_TRUE(s.solids.empty());
  // A part of two solids (Gmsh's labels would name their compound, not them).
  s = parse_step_structure(replaced(base, "(#106,#107)", "(#106,#107,#107)") + kTail, "two.step");
  EXPECT_NE(s.unsupported.find("2 solids"), std::string::npos) << s.unsupported;
  // An occurrence without its placement.
  s = parse_step_structure(base + assembly(200, "root", 6, {kIdentity}) +
                               "#300 = NEXT_ASSEMBLY_USAGE_OCCURRENCE('a','','',#202,#102,$);\n" + kTail,
                           "loose.step");
  EXPECT_NE(s.unsupported.find("without a placement"), std::string::npos) << s.unsupported;
  // A shell-based surface model in a representation.
  s = parse_step_structure(
      replaced(base, "#107 = MANIFOLD_SOLID_BREP('ignored',#109);", "#107 = OPEN_SHELL('',(#110));") + kTail,
      "surface.step");
  EXPECT_NE(s.unsupported.find("OPEN_SHELL"), std::string::npos) << s.unsupported;
}

void expect_parse_error(const std::string& text, std::int64_t line, const std::string& what) {
  try {
    parse_step_structure(text, "bad.step");
    ADD_FAILURE() << "no error for: " << what;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "bad.step");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.step:", 0), 0u) << e.what();
  }
}

TEST(StepStructure, MalformedTextIsAParseErrorNamingTheLine) {
  const std::string head = kHead + context(5, kMm);  // 10 lines: the next record is on line 11
  expect_parse_error("FOO;\n", 1, "ISO-10303-21");
  expect_parse_error(head + "#20 = PRODUCT('never closed,'',(#2));\n" + kTail, 11, "never closed");
  expect_parse_error(head + "#20 = PRODUCT('a','a','',(#2))\n", 11, "never ends");
  expect_parse_error(head + "#20 = PRODUCT('a','a','',(#2)));\n" + kTail, 11, "without its '('");
  expect_parse_error(head + "#5 = PRODUCT('a','a','',(#2));\n" + kTail, 11, "#5 is defined twice");
  expect_parse_error(head + "#20 = PRODUCT('a','a','',(#2));\n/* open comment\n" + kTail, 12, "never closed");
  expect_parse_error(head + "#20 = PRODUCT('a','a','',(#2));\nENDSEC;\n", 13, "END-ISO-10303-21");
}

TEST(StepStructure, ADanglingReferenceNamesTheRecord) {
  const std::string text =
      kHead + context(5, kMm) +
      replaced(part(100, "p", "p", 6), "#118 = VERTEX_POINT('',#121);", "#118 = VERTEX_POINT('',#999);") +
      kTail;
  try {
    parse_step_structure(text, "dangling.step");
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("#118 refers to #999"), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), 29) << e.what();
  }
}

TEST(StepStructure, AMissingFileIsAnIoError) {
  EXPECT_THROW(read_step_structure("/nonexistent/dir/x.step"), IoError);
}

}  // namespace
}  // namespace rigidsweep
