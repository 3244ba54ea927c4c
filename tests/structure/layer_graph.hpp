// The allowed include graph of src/ (src/layers.txt) and a check of a source tree against it.
// A test-side tool: what it finds is reported as "file:line: why", one line per violation.
#pragma once

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace exodyad::structure {

struct LayerGraph {
  std::map<std::string, std::set<std::string>> may_include;  // layer -> the layers it may use
  // A third-party header prefix -> the layers that may include it.
  std::vector<std::pair<std::string, std::set<std::string>>> only;
};

// Parses the text of a layers file (a layer names only layers listed before it, so the graph
// is acyclic by construction); a line it cannot read throws std::runtime_error naming the
// line (the file is the project's own: a mistake in it is a programming error).
LayerGraph parse_layer_graph(const std::string& text, const std::string& name);

// Every violation of `graph` by the sources under `src` (*.hpp, *.cpp, *.h, *.in): an include of
// a layer not allowed, a third-party header outside its layers, a folder the graph does not
// name, a relative include that climbs out of its folder, a layer's CMakeLists.txt linking
// exodyad::X for a layer X it may not use.
std::vector<std::string> check_tree(const LayerGraph& graph, const std::filesystem::path& src);

}  // namespace exodyad::structure
