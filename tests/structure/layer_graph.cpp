#include "structure/layer_graph.hpp"

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace exodyad::structure {
namespace {

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

bool is_source(const std::filesystem::path& p) {
  const auto e = p.extension().string();
  return e == ".hpp" || e == ".cpp" || e == ".h" || e == ".in";
}

// The layer's CMakeLists.txt links only what its sources may include (exodyad::LAYER), so the
// build itself cannot see a forbidden layer's headers or symbols.
void check_links(const LayerGraph& graph, const std::string& layer,
                 const std::filesystem::path& cmake, const std::filesystem::path& src,
                 std::vector<std::string>& out) {
  static const std::regex target_re(R"(exodyad::([a-z_]+))");
  std::ifstream in(cmake);
  std::string line;
  const auto& allowed = graph.may_include.at(layer);
  for (int n = 1; std::getline(in, line); ++n) {
    const auto code = line.substr(0, line.find('#'));
    for (std::sregex_iterator it(code.begin(), code.end(), target_re), end; it != end; ++it) {
      const std::string target = (*it)[1];
      if (target == layer || allowed.count(target)) continue;
      out.push_back(std::filesystem::relative(cmake, src.parent_path()).string() + ":" +
                    std::to_string(n) + ": " + layer + " links exodyad::" + target +
                    ", which it may not use");
    }
  }
}

}  // namespace

LayerGraph parse_layer_graph(const std::string& text, const std::string& name) {
  LayerGraph g;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    if (words(line).empty()) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos)
      throw std::runtime_error(name + ":" + std::to_string(n) + ": no ':' in \"" + line + "\"");
    auto left = words(line.substr(0, colon));
    const auto right = words(line.substr(colon + 1));
    if (!left.empty() && left[0] == "only") {
      left.erase(left.begin());
      if (left.empty() || right.empty())
        throw std::runtime_error(name + ":" + std::to_string(n) +
                                 ": 'only' needs header prefixes and layers");
      for (const auto& prefix : left)
        g.only.emplace_back(prefix, std::set(right.begin(), right.end()));
      continue;
    }
    if (left.size() != 1)
      throw std::runtime_error(name + ":" + std::to_string(n) + ": one layer before ':'");
    if (g.may_include.count(left[0]))
      throw std::runtime_error(name + ":" + std::to_string(n) + ": layer " + left[0] +
                               " named twice");
    auto& deps = g.may_include[left[0]];
    for (const auto& d : right) {
      // Lowest layers first: a layer may only name the layers above it in the file, which makes
      // the graph acyclic by construction and the file readable top to bottom.
      if (!g.may_include.count(d) || d == left[0])
        throw std::runtime_error(name + ":" + std::to_string(n) + ": " + left[0] + " names " + d +
                                 ", which is not a layer listed before it");
      deps.insert(d);
    }
  }
  for (const auto& [prefix, layers] : g.only)
    for (const auto& l : layers)
      if (!g.may_include.count(l))
        throw std::runtime_error(name + ": 'only " + prefix + "' names " + l +
                                 ", which is not a layer");
  return g;
}

std::vector<std::string> check_tree(const LayerGraph& graph, const std::filesystem::path& src) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  static const std::regex include_re(R"(^\s*#\s*include\s*([<"])([^>"]+)[>"])");
  std::vector<fs::path> files;
  for (const auto& top : fs::directory_iterator(src)) {
    if (!top.is_directory()) continue;
    const auto layer = top.path().filename().string();
    if (!graph.may_include.count(layer)) {
      out.push_back(top.path().string() + ": the folder " + layer + " is not a layer of the graph");
      continue;
    }
    for (const auto& e : fs::recursive_directory_iterator(top.path()))
      if (e.is_regular_file() && is_source(e.path())) files.push_back(e.path());
    check_links(graph, layer, top.path() / "CMakeLists.txt", src, out);
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    const auto layer = fs::relative(file, src).begin()->string();
    const auto& allowed = graph.may_include.at(layer);
    std::ifstream in(file);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      std::smatch m;
      if (!std::regex_search(line, m, include_re)) continue;
      const std::string header = m[2];
      const std::string where =
          fs::relative(file, src.parent_path()).string() + ":" + std::to_string(n) + ": ";
      if (m[1] == "<") {
        for (const auto& [prefix, layers] : graph.only)
          if (header.rfind(prefix, 0) == 0 && !layers.count(layer))
            out.push_back(where + "<" + header + "> belongs to another layer (only " + prefix +
                          " may be included by the layers the graph lists for it), not " + layer);
        continue;
      }
      if (header.find("..") != std::string::npos) {
        out.push_back(where + "\"" + header + "\": a relative include; name the layer instead");
        continue;
      }
      const auto slash = header.find('/');
      if (slash == std::string::npos) continue;  // a generated header of the build (version.hpp)
      const auto target = header.substr(0, slash);
      if (target == layer || allowed.count(target)) continue;
      out.push_back(where + layer + " includes \"" + header + "\", but " + layer +
                    (graph.may_include.count(target) ? " may not use " + target
                                                     : ": " + target + " is not a layer"));
    }
  }
  return out;
}

}  // namespace exodyad::structure
