// Handle files: every error case names file, line and handle; region handles move rigidly.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <set>
#include <string>

#include "test_util.hpp"

namespace rigidsweep {
namespace {

// 4 x 1 bar, 40 x 10 cells: vertex (i, j) = i + 41 j at (0.1 i, 0.1 j).
PolyMesh2 bar() {
  return make_grid(40, 10, Vec2(0, 0), Vec2(4, 1));
}

template <class E>
std::string error_of(const std::string& text, const PolyMesh2& mesh) {
  try {
    parse_handle_file(text, "h.json", mesh);
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG EXCEPTION TYPE: ") + e.what();
  }
  return "NO ERROR";
}

std::string fmt_double(double v) {
  return fmt::format("{:.17g}", v);
}

using test::contains;

TEST(HandleFile, VertexHandlesInOrder) {
  const auto mesh = bar();
  const auto h = parse_handles(R"({"handles": [{"vertex": 12, "position": [1.5, -2]},
                                                {"vertex": 0, "position": [0, 0.25]}]})",
                               "h.json", mesh);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].vertex, 12);
  EXPECT_EQ(h[0].position, Vec2(1.5, -2.0));
  EXPECT_EQ(h[1].vertex, 0);
  EXPECT_EQ(h[1].position, Vec2(0.0, 0.25));
}

TEST(HandleFile, SyntaxErrorGivesLineAndColumn) {
  const std::string text = "{\n  \"handles\": [\n    {\"vertex\": 1, \"position\": [0, 0],}\n  ]\n}\n";
  try {
    parse_handle_file(text, "h.json", bar());
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.file(), "h.json");
    EXPECT_TRUE(contains(e.what(), "h.json:3: column")) << e.what();
  }
}

TEST(HandleFile, EmptyAndTruncatedTextAreSyntaxErrors) {
  EXPECT_TRUE(contains(error_of<ParseError>("", bar()), "h.json:1:"));
  EXPECT_TRUE(contains(error_of<ParseError>("{\"handles\": [", bar()), "invalid JSON"));
  // JSON has no NaN literal.
  EXPECT_TRUE(contains(error_of<ParseError>(R"({"handles": [{"vertex": 1, "position": [NaN, 0]}]})", bar()),
                       "invalid JSON"));
}

TEST(HandleFile, UnknownKeyNamesKeyIndexAndLine) {
  const std::string text =
      "{\"handles\": [\n  {\"vertex\": 0, \"position\": [0, 0]},\n  {\"vertex\": 1,\n   \"postion\": [1, "
      "1]}\n]}";
  const std::string what = error_of<ParseError>(text, bar());
  EXPECT_TRUE(contains(what, "h.json:4:")) << what;
  EXPECT_TRUE(contains(what, "handles[1]")) << what;
  EXPECT_TRUE(contains(what, "\"postion\"")) << what;
  EXPECT_TRUE(contains(what, "position")) << what;  // the known keys are listed
}

TEST(HandleFile, UnknownTopLevelAndRegionKeys) {
  EXPECT_TRUE(contains(
      error_of<ParseError>(R"({"handles": [{"vertex": 0, "position": [0, 0]}], "handels": []})", bar()),
      "\"handels\""));
  const std::string what =
      error_of<ParseError>(R"({"handles": [{"region": {"box": [0, 0, 1, 1], "circle": 1}}]})", bar());
  EXPECT_TRUE(contains(what, "handles[0].region")) << what;
  EXPECT_TRUE(contains(what, "\"circle\"")) << what;
}

TEST(HandleFile, DuplicateJsonKeyIsAnError) {
  const std::string what =
      error_of<ParseError>(R"({"handles": [{"vertex": 0, "vertex": 1, "position": [0, 0]}]})", bar());
  EXPECT_TRUE(contains(what, "duplicate key \"vertex\"")) << what;
}

TEST(HandleFile, WrongTypes) {
  const auto mesh = bar();
  std::string w = error_of<ParseError>(R"({"handles": [{"vertex": "3", "position": [0, 0]}]})", mesh);
  EXPECT_TRUE(contains(w, "handles[0].vertex") && contains(w, "integer")) << w;
  w = error_of<ParseError>(R"({"handles": [{"vertex": 1.5, "position": [0, 0]}]})", mesh);
  EXPECT_TRUE(contains(w, "integer") && contains(w, "1.5")) << w;
  w = error_of<ParseError>(R"({"handles": [{"vertex": 3, "position": [0]}]})", mesh);
  EXPECT_TRUE(contains(w, "handles[0].position") && contains(w, "2 numbers")) << w;
  w = error_of<ParseError>(R"({"handles": [{"vertex": 3, "position": ["a", 0]}]})", mesh);
  EXPECT_TRUE(contains(w, "handles[0].position[0]") && contains(w, "number")) << w;
  w = error_of<ParseError>(R"({"handles": {"vertex": 3}})", mesh);
  EXPECT_TRUE(contains(w, "handles") && contains(w, "array")) << w;
  w = error_of<ParseError>(R"([1, 2])", mesh);
  EXPECT_TRUE(contains(w, "object")) << w;
  w = error_of<ParseError>(R"({"handles": [{"region": {"box": [0, 0, 1, 1]}, "rotate_deg": "90"}]})", mesh);
  EXPECT_TRUE(contains(w, "rotate_deg") && contains(w, "number")) << w;
  w = error_of<ParseError>(R"({"handles": [{"vertex": 3}]})", mesh);
  EXPECT_TRUE(contains(w, "missing key \"position\"")) << w;
  w = error_of<ParseError>(R"({"handles": [{"position": [0, 0]}]})", mesh);
  EXPECT_TRUE(contains(w, "needs \"vertex\"")) << w;
  w = error_of<ParseError>(
      R"({"handles": [{"vertex": 1, "position": [0, 0], "region": {"box": [0, 0, 1, 1]}}]})", mesh);
  EXPECT_TRUE(contains(w, "both")) << w;
}

TEST(HandleFile, NonFiniteNumbersAreRejected) {
  const std::string w =
      error_of<ParseError>(R"({"handles": [{"vertex": 3, "position": [1e999, 0]}]})", bar());
  EXPECT_TRUE(contains(w, "h.json:1:") && contains(w, "overflow") && !contains(w, "json.exception")) << w;
}

TEST(HandleFile, VertexOutOfRangeOrNegative) {
  const auto mesh = bar();  // 451 vertices
  std::string w = error_of<HandleError>("{\"handles\": [\n{\"vertex\": 451, \"position\": [0, 0]}]}", mesh);
  EXPECT_TRUE(contains(w, "h.json:2:") && contains(w, "451") && contains(w, "out of range") &&
              contains(w, "0..450"))
      << w;
  w = error_of<HandleError>(R"({"handles": [{"vertex": -1, "position": [0, 0]}]})", mesh);
  EXPECT_TRUE(contains(w, "negative")) << w;
  w = error_of<HandleError>(R"({"handles": [{"vertex": 99999999999999, "position": [0, 0]}]})", mesh);
  EXPECT_TRUE(contains(w, "out of range")) << w;
}

TEST(HandleFile, DuplicateVertexSamePositionIsMerged) {
  const auto f = parse_handle_file(R"({"handles": [{"vertex": 5, "position": [1, 2]},
                                                    {"vertex": 5, "position": [1, 2]}]})",
                                   "h.json", bar());
  ASSERT_EQ(f.handles.size(), 1u);
  EXPECT_EQ(f.entries.size(), 2u);
}

TEST(HandleFile, DuplicateVertexConflictNamesBothEntries) {
  const std::string w = error_of<HandleError>(
      R"({"handles": [{"vertex": 5, "position": [1, 2], "name": "first"}, {"vertex": 5, "position": [1, 3]}]})",
      bar());
  EXPECT_TRUE(contains(w, "vertex 5") && contains(w, "handles[1]") && contains(w, "handles[0]") &&
              contains(w, "first"))
      << w;
}

TEST(HandleFile, EmptyOrMissingHandles) {
  EXPECT_TRUE(contains(error_of<HandleError>(R"({"handles": []})", bar()), "empty"));
  EXPECT_TRUE(contains(error_of<ParseError>(R"({"options": {}})", bar()), "missing key \"handles\""));
}

TEST(HandleFile, BoxRegionRotatedBy90IsExactlyRigid) {
  const auto mesh = bar();
  const double tx = 8 / std::numbers::pi - 4, ty = 8 / std::numbers::pi;
  const std::string text = R"({"handles": [
      {"region": {"box": [-0.05, -0.05, 0.05, 1.05]}, "name": "left"},
      {"region": {"box": [3.95, -0.05, 4.05, 1.05]}, "rotate_deg": 90, "about": [4, 0.5],
       "translate": [)" + fmt_double(tx) +
                           ", " + fmt_double(ty) + R"(]}]})";
  const auto f = parse_handle_file(text, "h.json", mesh);
  ASSERT_EQ(f.handles.size(), 22u);
  ASSERT_EQ(f.entries.size(), 2u);
  EXPECT_EQ(f.entries[0].vertices, 11);
  EXPECT_EQ(f.entries[0].name, "left");
  EXPECT_EQ(f.entries[1].kind, HandleEntryInfo::Kind::box);
  std::set<Index> left, right;
  for (const Handle& h : f.handles) {
    const Vec2& p = mesh.points[h.vertex];
    if (p.x() < 2) {
      left.insert(h.vertex);
      EXPECT_EQ(h.position, p);  // no motion given: stays exactly
    } else {
      right.insert(h.vertex);
      EXPECT_NEAR(p.x(), 4.0, 1e-12);
      // rotation by +90 about (4, 0.5): (x, y) -> (4 - (y - 0.5), 0.5 + (x - 4)), then translate.
      const Vec2 expected(4.0 - (p.y() - 0.5) + tx, 0.5 + (p.x() - 4.0) + ty);
      EXPECT_NEAR((h.position - expected).norm(), 0.0, 1e-15);
    }
  }
  EXPECT_EQ(left.size(), 11u);
  EXPECT_EQ(right.size(), 11u);
}

TEST(HandleFile, DiskRegionArbitraryAngleKeepsDistancesAndDefaultsAboutToCentre) {
  const auto mesh = bar();
  const auto f = parse_handle_file(R"({"handles": [{"region": {"disk": [2, 0.5, 0.32]}, "rotate_deg": 37}]})",
                                   "h.json", mesh);
  ASSERT_GE(f.handles.size(), 5u);
  const double a = 37 * std::numbers::pi / 180;
  for (const Handle& h : f.handles) {
    const Vec2& p = mesh.points[h.vertex];
    EXPECT_LE((p - Vec2(2, 0.5)).norm(), 0.32 + 1e-9);
    const Vec2 d = p - Vec2(2, 0.5);
    const Vec2 expected = Vec2(2, 0.5) + Vec2(std::cos(a) * d.x() - std::sin(a) * d.y(),
                                              std::sin(a) * d.x() + std::cos(a) * d.y());
    EXPECT_NEAR((h.position - expected).norm(), 0.0, 1e-14);
  }
  // Rigid: all pairwise distances preserved.
  for (std::size_t i = 0; i < f.handles.size(); ++i) {
    for (std::size_t j = i + 1; j < f.handles.size(); ++j) {
      const double rest = (mesh.points[f.handles[i].vertex] - mesh.points[f.handles[j].vertex]).norm();
      EXPECT_NEAR((f.handles[i].position - f.handles[j].position).norm(), rest, 1e-13);
    }
  }
  // Every vertex inside the disk is selected, none outside.
  std::size_t inside = 0;
  for (const Vec2& p : mesh.points) inside += (p - Vec2(2, 0.5)).norm() <= 0.32 ? 1 : 0;
  EXPECT_EQ(f.handles.size(), inside);
}

TEST(HandleFile, BoxOnAnExactCoordinateSelectsThatColumn) {
  // Round-off in the mesh's coordinates must not drop vertices lying on the box edge.
  const auto f =
      parse_handle_file(R"({"handles": [{"region": {"box": [0.3, 0, 0.3, 1]}}]})", "h.json", bar());
  EXPECT_EQ(f.handles.size(), 11u);
}

TEST(HandleFile, RegionSelectingNothingIsNamed) {
  const std::string w = error_of<HandleError>(
      "{\"handles\": [\n {\"vertex\": 0, \"position\": [0, 0]},\n {\"name\": \"far away\",\n  \"region\": "
      "{\"disk\": [10, 10, 0.5]}}]}",
      bar());
  EXPECT_TRUE(contains(w, "h.json:4:") && contains(w, "handles[1]") && contains(w, "far away") &&
              contains(w, "selects no vertex") && contains(w, "disk"))
      << w;
}

TEST(HandleFile, BadRegionShapes) {
  const auto mesh = bar();
  EXPECT_TRUE(contains(error_of<ParseError>(R"({"handles": [{"region": {"box": [1, 0, 0, 1]}}]})", mesh),
                       "x0 <= x1"));
  EXPECT_TRUE(
      contains(error_of<ParseError>(R"({"handles": [{"region": {"disk": [1, 0, 0]}}]})", mesh), "radius"));
  EXPECT_TRUE(contains(error_of<ParseError>(R"({"handles": [{"region": {}}]})", mesh), "exactly one"));
  EXPECT_TRUE(contains(
      error_of<ParseError>(R"({"handles": [{"region": {"box": [0, 0, 1, 1], "disk": [0, 0, 1]}}]})", mesh),
      "exactly one"));
}

TEST(HandleFile, MixedVertexAndRegionHandles) {
  const auto mesh = bar();
  // Vertex 0 is in the left box with the same (rest) target: merged. Vertex 40 (4, 0) is moved.
  const auto f = parse_handle_file(R"({"handles": [
      {"region": {"box": [-0.05, -0.05, 0.05, 1.05]}},
      {"vertex": 0, "position": [0, 0]},
      {"vertex": 40, "position": [4.5, 0.25]}]})",
                                   "h.json", mesh);
  EXPECT_EQ(f.handles.size(), 12u);
  EXPECT_EQ(f.handles.back().vertex, 40);
  EXPECT_EQ(f.handles.back().position, Vec2(4.5, 0.25));
  // A vertex handle that contradicts the region is an error.
  const std::string w = error_of<HandleError>(R"({"handles": [
      {"region": {"box": [-0.05, -0.05, 0.05, 1.05]}, "translate": [1, 0]},
      {"vertex": 41, "position": [0, 0.1]}]})",
                                              mesh);
  EXPECT_TRUE(contains(w, "vertex 41") && contains(w, "handles[0]")) << w;
}

TEST(HandleFile, CommentsAndByteOrderMarkAreAccepted) {
  const std::string text =
      "\xEF\xBB\xBF// bar handles\n{\"handles\": [ /* fixed */ {\"vertex\": 1, \"position\": [0.1, 0]}]}";
  EXPECT_EQ(parse_handles(text, "h.json", bar()).size(), 1u);
}

TEST(HandleFile, OptionsObjectIsApplied) {
  const auto f = parse_handle_file(R"({"handles": [{"vertex": 1, "position": [0, 0]}],
      "options": {"method": "arap", "omega": 2.5, "iterations": 7, "constraints": "soft", "weights": "uniform",
                  "formulation": "local-global", "initial": "rest", "anderson": false}})",
                                   "h.json", bar());
  EXPECT_EQ(f.options.method, Method::arap);
  EXPECT_EQ(f.options.omega, 2.5);
  EXPECT_EQ(f.options.max_iterations, 7);
  EXPECT_EQ(f.options.constraints, ConstraintMode::soft);
  EXPECT_EQ(f.options.elastic_weights, ElasticWeights::uniform);
  EXPECT_EQ(f.options.formulation, Formulation::local_global);
  EXPECT_EQ(f.options.initial, InitialGuess::rest);
  EXPECT_FALSE(f.options.anderson);
  EXPECT_EQ(f.option_keys.size(), 8u);
}

TEST(HandleFile, BadOptions) {
  const auto mesh = bar();
  const std::string h = R"({"handles": [{"vertex": 1, "position": [0, 0]}], "options": )";
  std::string w = error_of<ParseError>(h + R"({"method": "arapp"}})", mesh);
  EXPECT_TRUE(contains(w, "options.method") && contains(w, "arapp") && contains(w, "paper")) << w;
  w = error_of<ParseError>(h + R"({"omgea": 1}})", mesh);
  EXPECT_TRUE(contains(w, "\"omgea\"") && contains(w, "omega")) << w;
  w = error_of<ParseError>(h + R"({"omega": -1}})", mesh);
  EXPECT_TRUE(contains(w, "omega")) << w;
  w = error_of<ParseError>(h + R"({"iterations": -3}})", mesh);
  EXPECT_TRUE(contains(w, "options.iterations")) << w;
}

TEST(DeformOptionsJson, StandaloneObject) {
  DeformOptions base;
  base.max_iterations = 3;
  const DeformOptions o = deform_options_from_json(R"({"omega": 4, "tolerance": 1e-5})", "o.json", base);
  EXPECT_EQ(o.omega, 4.0);
  EXPECT_EQ(o.move_tolerance, 1e-5);
  EXPECT_EQ(o.max_iterations, 3);  // untouched keys keep the base
  EXPECT_THROW(deform_options_from_json(R"({"omega": true})", "o.json"), ParseError);
}

}  // namespace
}  // namespace rigidsweep
