// apps/cli_common: staged outputs appear together or not at all; output paths are checked early.
#include "cli_common.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <rigidsweep/error.hpp>
#include <sstream>

#include "subcommands.hpp"

namespace rigidsweep::cli {
namespace {

namespace fs = std::filesystem;

class StagedOutputsTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rs_staged_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static void put(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  static std::string get(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::size_t entries() const {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++n;
    return n;
  }

  fs::path dir_;
};

TEST_F(StagedOutputsTest, CommitRenamesEveryFileAndKeepsExtensions) {
  StagedOutputs staged;
  const fs::path a = staged.stage(dir_ / "mesh.obj");
  const fs::path b = staged.stage(dir_ / "report.json");
  EXPECT_EQ(a.extension(), ".obj");  // writers choose the format by extension
  EXPECT_EQ(b.extension(), ".json");
  EXPECT_EQ(a.parent_path(), dir_);  // same folder: the rename is atomic
  EXPECT_NE(a, dir_ / "mesh.obj");
  put(a, "new mesh");
  put(b, "new report");
  EXPECT_FALSE(fs::exists(dir_ / "mesh.obj"));
  staged.commit_all();
  EXPECT_EQ(get(dir_ / "mesh.obj"), "new mesh");
  EXPECT_EQ(get(dir_ / "report.json"), "new report");
  EXPECT_EQ(entries(), 2u);
}

TEST_F(StagedOutputsTest, WithoutCommitNothingChanges) {
  put(dir_ / "mesh.obj", "previous");
  {
    StagedOutputs staged;
    put(staged.stage(dir_ / "mesh.obj"), "new mesh");
    put(staged.stage(dir_ / "report.json"), "new report");
    EXPECT_EQ(entries(), 3u);
  }  // e.g. an exception while writing the third output
  EXPECT_EQ(get(dir_ / "mesh.obj"), "previous");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(StagedOutputsTest, MissingStagedFileFailsTheCommit) {
  StagedOutputs staged;
  put(staged.stage(dir_ / "a.obj"), "a");
  staged.stage(dir_ / "b.obj");  // never written
  EXPECT_THROW(staged.commit_all(), IoError);
}

TEST_F(StagedOutputsTest, OutputPathChecks) {
  EXPECT_NO_THROW(check_output_path(dir_ / "x.obj", "output"));
  EXPECT_THROW(check_output_path(dir_ / "missing" / "x.obj", "output"), IoError);
  EXPECT_THROW(check_output_path(dir_, "output"), IoError);  // a folder
  put(dir_ / "file", "x");
  EXPECT_THROW(check_output_path(dir_ / "file" / "x.obj", "output"), IoError);
  try {
    check_output_path(dir_ / "missing" / "x.obj", "report");
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("report"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
  EXPECT_THROW(check_distinct_outputs({dir_ / "a.obj", dir_ / "." / "a.obj"}), CliError);
  EXPECT_NO_THROW(check_distinct_outputs({dir_ / "a.obj", dir_ / "b.obj", fs::path()}));
}

TEST(ShortNumber, ReadableForms) {
  EXPECT_EQ(short_number(1.0), "1");
  EXPECT_EQ(short_number(59.924118), "59.92");
  EXPECT_EQ(short_number(2.5e-7), "2.500e-07");
  EXPECT_EQ(short_number(0.0), "0");
}

}  // namespace
}  // namespace rigidsweep::cli
