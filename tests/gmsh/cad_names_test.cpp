// The volumes' names from the STEP file's product structure (docs/CAD_SWEEP.md, stage 1): the
// fast path (Gmsh's labels off, the project's reader, a match by vertices) must name every volume
// as Gmsh's labels do, tag by tag, or fall back to the labels.
#include <gtest/gtest.h>

#ifdef RIGIDSWEEP_HAVE_GMSH
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <rigidsweep/sweep/cad_session.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "gmsh/cad_model.hpp"
#include "gmsh/gmsh_session.hpp"
#endif

namespace rigidsweep {
namespace {

#ifndef RIGIDSWEEP_HAVE_GMSH
TEST(CadNames, NeedsTheGmshModule) {
  GTEST_SKIP() << "built without the Gmsh module";
}
#else

namespace fs = std::filesystem;
using gmsh_detail::ImportNotes;
using gmsh_detail::NamesRead;

struct Named {
  ImportNotes notes;
  std::map<int, std::string> names;  // volume tag -> the name the sweep uses
};

Named import_names(const std::string& file, NamesRead how) {
  std::lock_guard<std::mutex> lock(gmsh_detail::gmsh_mutex());
  gmsh_detail::GmshSession session;
  CadSweepSpec spec;
  spec.file = file;
  gmsh_detail::GmshClock clock;
  Named r;
  r.notes = gmsh_detail::import_model(spec, clock, how);
  const CadTopology t = gmsh_detail::read_topology(file, clock);
  for (const CadVolume& v : t.volumes) r.names[v.tag] = v.name;
  return r;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "rigidsweep_cad_names_test";
  fs::create_directories(dir);
  return dir / name;
}

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

// Both paths on one file: the fast one taken (unless `fast` is false) and the same names by tag.
void expect_same_names(const fs::path& file, bool fast = true) {
  SCOPED_TRACE(file.string());
  const Named labels = import_names(file.string(), NamesRead::labels);
  const Named mine = import_names(file.string(), NamesRead::automatic);
  EXPECT_EQ(labels.notes.names, ImportNotes::Names::labels);
  if (fast) {
    EXPECT_EQ(mine.notes.names, ImportNotes::Names::product_structure) << mine.notes.why_labels;
  }
  EXPECT_EQ(mine.names, labels.names);
}

const fs::path examples = fs::path(RIGIDSWEEP_SOURCE_DIR) / "examples" / "cad";

TEST(CadNames, EveryExampleAsGmshLabelsNameIt) {
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(examples)) {
    if (e.path().extension() != ".step") continue;
    expect_same_names(e.path());
    ++files;
  }
  EXPECT_GE(files, 14u);
  // And the names are the parts' (examples/cad/README.md), not volume_<tag>.
  const Named r = import_names((examples / "rod_in_tube.step").string(), NamesRead::automatic);
  EXPECT_EQ(r.names, (std::map<int, std::string>{{1, "rod"}, {2, "tube"}}));
}

// The files examples/cad/make_cad_examples.py writes at test time (a 100-pin block, a pin grid):
// ctest's gmsh.names.generated sets the folder.
TEST(CadNames, GeneratedAssembliesAsGmshLabelsNameThem) {
  const char* dir = std::getenv("RIGIDSWEEP_CAD_GENERATED_DIR");
  if (!dir) GTEST_SKIP() << "run through ctest's gmsh.names.generated";
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".step") continue;
    expect_same_names(e.path());
    ++files;
  }
  EXPECT_GE(files, 2u);
}

// rod_in_tube with its second occurrence turned into the rod again, 90 degrees about z and moved
// by (5, 0, 0): the part instanced twice; the tube, no longer used by the assembly, is a root of
// its own. Each rod must be matched at its own place.
TEST(CadNames, APartPlacedTwiceNamesBothInstances) {
  std::string text = slurp(examples / "rod_in_tube.step");
  replace(text, "#20 = CARTESIAN_POINT('',(0.,0.,0.));", "#20 = CARTESIAN_POINT('',(5.,0.,0.));");
  replace(text, "#22 = DIRECTION('',(1.,0.,-0.));", "#22 = DIRECTION('',(0.,1.,0.));");
  replace(text, "REPRESENTATION_RELATIONSHIP('','',#153,#10)", "REPRESENTATION_RELATIONSHIP('','',#36,#10)");
  replace(text, "NEXT_ASSEMBLY_USAGE_OCCURRENCE('tube','','',#5,#148,$)",
          "NEXT_ASSEMBLY_USAGE_OCCURRENCE('rod2','','',#5,#31,$)");
  const fs::path f = scratch("rod_twice.step");
  std::ofstream(f, std::ios::binary) << text;
  expect_same_names(f);
  const Named r = import_names(f.string(), NamesRead::automatic);
  ASSERT_EQ(r.names.size(), 3u);
  std::multiset<std::string> rods;
  for (const auto& [tag, n] : r.names) rods.insert(n.substr(0, 3));
  // Two rods (the second deduplicated as volume_<tag> by read_topology) and the tube.
  EXPECT_EQ(rods.count("rod"), 1u);
  EXPECT_EQ(rods.count("tub"), 1u);
}

// cylinder.step in metres and in inches: OpenCASCADE converts to millimetres, so must the reader
// (a wrong scale matches nothing and would fall back).
TEST(CadNames, LengthUnitsAreConvertedToMillimetres) {
  const std::string mm = "#114 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );";
  std::string metres = slurp(examples / "cylinder.step");
  replace(metres, mm, "#114 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT($,.METRE.) );");
  const fs::path m = scratch("cylinder_m.step");
  std::ofstream(m, std::ios::binary) << metres;
  expect_same_names(m);
  std::string inches = slurp(examples / "cylinder.step");
  replace(inches, mm,
          "#114 = ( CONVERSION_BASED_UNIT('INCH',#900) LENGTH_UNIT() NAMED_UNIT(#901) );\n"
          "#900 = LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#902);\n"
          "#901 = DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);\n"
          "#902 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );");
  const fs::path in = scratch("cylinder_in.step");
  std::ofstream(in, std::ios::binary) << inches;
  expect_same_names(in);
}

// Files the fast path must not trust: one with an entity it does not follow (a layer
// assignment), one with two identical rods at one place (two solids match one volume). Both take
// Gmsh's labels and say why.
TEST(CadNames, WhatIsNotCertainFallsBackToTheLabels) {
  std::string layered = slurp(examples / "rod_in_tube.step");
  replace(layered, "ENDSEC;\nEND-ISO-10303-21;",
          "#900 = PRESENTATION_LAYER_ASSIGNMENT('layer','',(#37));\nENDSEC;\nEND-ISO-10303-21;");
  const fs::path a = scratch("rod_layered.step");
  std::ofstream(a, std::ios::binary) << layered;
  expect_same_names(a, false);
  const Named ra = import_names(a.string(), NamesRead::automatic);
  EXPECT_EQ(ra.notes.names, ImportNotes::Names::labels);
  EXPECT_NE(ra.notes.why_labels.find("PRESENTATION_LAYER_ASSIGNMENT"), std::string::npos)
      << ra.notes.why_labels;
  EXPECT_EQ(ra.names, (std::map<int, std::string>{{1, "rod"}, {2, "tube"}}));

  std::string doubled = slurp(examples / "rod_in_tube.step");
  replace(doubled, "REPRESENTATION_RELATIONSHIP('','',#153,#10)",
          "REPRESENTATION_RELATIONSHIP('','',#36,#10)");
  replace(doubled, "NEXT_ASSEMBLY_USAGE_OCCURRENCE('tube','','',#5,#148,$)",
          "NEXT_ASSEMBLY_USAGE_OCCURRENCE('rod2','','',#5,#31,$)");
  const fs::path b = scratch("rod_doubled.step");
  std::ofstream(b, std::ios::binary) << doubled;
  expect_same_names(b, false);
  const Named rb = import_names(b.string(), NamesRead::automatic);
  EXPECT_EQ(rb.notes.names, ImportNotes::Names::labels);
  EXPECT_FALSE(rb.notes.why_labels.empty());
}

// --no-cad-names stays "no names at all": neither path runs.
TEST(CadNames, NoNamesReadsNone) {
  std::lock_guard<std::mutex> lock(gmsh_detail::gmsh_mutex());
  gmsh_detail::GmshSession session;
  CadSweepSpec spec;
  spec.file = (examples / "rod_in_tube.step").string();
  spec.read_names = false;
  gmsh_detail::GmshClock clock;
  const ImportNotes n = gmsh_detail::import_model(spec, clock);
  EXPECT_EQ(n.names, ImportNotes::Names::none);
  const CadTopology t = gmsh_detail::read_topology(spec.file, clock);
  ASSERT_EQ(t.volumes.size(), 2u);
  EXPECT_EQ(t.volumes[0].name, "volume_1");
  EXPECT_EQ(t.volumes[1].name, "volume_2");
}

// The classification says which path named the volumes (and why the labels), and the sweep's
// notes start with it: the product structure, the fallback with its reason, or no names.
TEST(CadNames, TheReportSaysWhereTheNamesCameFrom) {
  CadSweepSpec spec;
  spec.file = (examples / "rod_in_tube.step").string();
  CadClassification fast = classify_cad(spec);
  ASSERT_EQ(fast.notes.size(), 1u);
  EXPECT_EQ(fast.notes[0], "volume names: from the STEP file's product structure");
  fast.notes.push_back("a second note");
  EXPECT_EQ(concatenate_cad_results({}, fast).notes, fast.notes);

  std::string layered = slurp(examples / "rod_in_tube.step");
  replace(layered, "ENDSEC;\nEND-ISO-10303-21;",
          "#900 = PRESENTATION_LAYER_ASSIGNMENT('layer','',(#37));\nENDSEC;\nEND-ISO-10303-21;");
  spec.file = scratch("rod_layered_note.step").string();
  std::ofstream(spec.file, std::ios::binary) << layered;
  const CadClassification slow = classify_cad(spec);
  ASSERT_EQ(slow.notes.size(), 1u);
  EXPECT_EQ(slow.notes[0].rfind("volume names: from Gmsh's labels, not the product structure: ", 0), 0u)
      << slow.notes[0];
  EXPECT_NE(slow.notes[0].find("PRESENTATION_LAYER_ASSIGNMENT"), std::string::npos) << slow.notes[0];

  spec.file = (examples / "rod_in_tube.step").string();
  spec.read_names = false;
  const CadClassification none = classify_cad(spec);
  ASSERT_EQ(none.notes.size(), 1u);
  EXPECT_NE(none.notes[0].find("not read"), std::string::npos) << none.notes[0];
}
#endif

}  // namespace
}  // namespace rigidsweep
