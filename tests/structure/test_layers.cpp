// The layering of src/ as src/layers.txt writes it down: the tree obeys it, and the check finds
// what breaks it (each kind of violation planted in a small tree of its own).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "structure/layer_graph.hpp"

namespace exodyad::structure {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

const fs::path kSource = EXODYAD_SOURCE_DIR;

TEST(Layers, TheSourceTreeKeepsTheGraphOfSrcLayersTxt) {
  const auto graph = parse_layer_graph(read(kSource / "src/layers.txt"), "src/layers.txt");
  const auto violations = check_tree(graph, kSource / "src");
  EXPECT_TRUE(violations.empty()) << joined(violations);
}

TEST(Layers, TheEngineNeitherIncludesNorLinksTheSimulator) {
  // What the graph says, asked directly: the file may not grant it without this test noticing.
  const auto graph = parse_layer_graph(read(kSource / "src/layers.txt"), "src/layers.txt");
  ASSERT_TRUE(graph.may_include.count("engine"));
  EXPECT_FALSE(graph.may_include.at("engine").count("sim"));
}

class PlantedTree : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("exodyad_layers_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    for (const char* d : {"src/low", "src/mid", "src/top"}) fs::create_directories(root_ / d);
    graph_ = parse_layer_graph("low:\nmid: low\ntop: mid low\nonly vendor/: mid\n", "planted");
    write("src/low/a.hpp", "#pragma once\n#include <vector>\n");
    write("src/mid/b.cpp", "#include \"low/a.hpp\"\n#include <vendor/lib.h>\n");
    write("src/top/c.cpp", "#include \"mid/b.hpp\"\n#include \"version.hpp\"\n");
    write("src/mid/CMakeLists.txt", "exodyad_library(mid DEPS exodyad::low)\n");
  }
  void TearDown() override { fs::remove_all(root_); }
  void write(const std::string& rel, const std::string& text) {
    std::ofstream(root_ / rel) << text;
  }
  std::vector<std::string> check() { return check_tree(graph_, root_ / "src"); }

  fs::path root_;
  LayerGraph graph_;
};

TEST_F(PlantedTree, AnAllowedTreeHasNoViolation) {
  EXPECT_TRUE(check().empty()) << joined(check());
}

TEST_F(PlantedTree, AnIncludeUpwardsIsNamedWithItsFileAndLine) {
  write("src/low/a.cpp", "#include <cmath>\n\n#include \"top/c.hpp\"\n");
  const auto v = check();
  ASSERT_EQ(v.size(), 1u) << joined(v);
  EXPECT_EQ(v[0], "src/low/a.cpp:3: low includes \"top/c.hpp\", but low may not use top");
}

TEST_F(PlantedTree, AThirdPartyHeaderOutsideItsLayerIsNamed) {
  write("src/top/d.cpp", "#include <vendor/other.h>\n");
  const auto v = check();
  ASSERT_EQ(v.size(), 1u) << joined(v);
  EXPECT_NE(v[0].find("src/top/d.cpp:1: <vendor/other.h> belongs to another layer"),
            std::string::npos)
      << v[0];
}

TEST_F(PlantedTree, AFolderTheGraphDoesNotNameIsAViolation) {
  fs::create_directories(root_ / "src/stray");
  const auto v = check();
  ASSERT_EQ(v.size(), 1u) << joined(v);
  EXPECT_NE(v[0].find("the folder stray is not a layer"), std::string::npos) << v[0];
}

TEST_F(PlantedTree, ARelativeIncludeAndAnUnknownLayerAreViolations) {
  write("src/mid/e.cpp", "#include \"../top/c.hpp\"\n#include \"nowhere/x.hpp\"\n");
  const auto v = check();
  ASSERT_EQ(v.size(), 2u) << joined(v);
  EXPECT_NE(v[0].find("a relative include"), std::string::npos) << v[0];
  EXPECT_NE(v[1].find("nowhere is not a layer"), std::string::npos) << v[1];
}

TEST_F(PlantedTree, ALinkToAForbiddenLayerInCMakeIsAViolation) {
  write("src/mid/CMakeLists.txt", "exodyad_library(mid DEPS exodyad::low\n  exodyad::top)\n");
  const auto v = check();
  ASSERT_EQ(v.size(), 1u) << joined(v);
  EXPECT_EQ(v[0], "src/mid/CMakeLists.txt:2: mid links exodyad::top, which it may not use");
}

TEST(LayerGraphFile, ALayerNamingOneNotListedBeforeItIsRefusedSoNoCycleCanBeWritten) {
  EXPECT_THROW(
      {
        try {
          parse_layer_graph("a: b\nb: a\n", "cyclic");
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "cyclic:1: a names b, which is not a layer listed before it");
          throw;
        }
      },
      std::runtime_error);
  EXPECT_THROW(parse_layer_graph("a:\na: \n", "twice"), std::runtime_error);
  EXPECT_THROW(parse_layer_graph("a\n", "nocolon"), std::runtime_error);
  EXPECT_THROW(parse_layer_graph("a:\nonly x/: b\n", "only"), std::runtime_error);
}

}  // namespace
}  // namespace exodyad::structure
