#include "script/suggest.hpp"

#include <algorithm>
#include <cctype>
#include <vector>

namespace exodyad::script {

int edit_distance(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return std::tolower(static_cast<unsigned char>(c)); };
  const std::size_t n = a.size(), m = b.size();
  // Three rows: the one before the previous is needed for transpositions.
  std::vector<int> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= m; ++j) {
      const int cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1]))
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

std::optional<std::string> closest(std::string_view word, std::span<const std::string> candidates) {
  // A name without its unit suffix ("rate" for "rate_hz", "stop_max" for "stop_max_deg") names
  // that key whatever its edit distance: the shortest such candidate.
  std::optional<std::string> unit_less;
  if (!word.empty())
    for (const std::string& c : candidates)
      if (c.size() > word.size() + 1 && c[word.size()] == '_' &&
          edit_distance(word, std::string_view(c).substr(0, word.size())) == 0 &&
          (!unit_less || c.size() < unit_less->size()))
        unit_less = c;
  if (unit_less) return unit_less;
  const int allowed = word.size() <= 1 ? 0 : word.size() <= 3 ? 1 : word.size() <= 6 ? 2 : 3;
  std::optional<std::string> best;
  int best_distance = allowed + 1;
  for (const std::string& c : candidates) {
    if (c == word) continue;
    const int d = edit_distance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

}  // namespace exodyad::script
