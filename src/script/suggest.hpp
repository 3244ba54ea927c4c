#pragma once
// "Did you mean" hints: the closest name by edit distance.
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace exodyad::script {

// Optimal-string-alignment distance (Levenshtein plus adjacent transpositions), case-insensitive:
// "trail" -> "trial" is 1, "stifness" -> "stiffness" is 1, "k" -> "K" is 0.
int edit_distance(std::string_view a, std::string_view b);

// The candidate closest to `word` if it is close enough to be a plausible typo (a single
// character only by case, at most 1 edit for names of up to 3 characters, 2 up to 6, 3 beyond);
// ties go to the first candidate. A word that a candidate begins with, up to an underscore (a
// name without its unit suffix: "rate" for "rate_hz"), gets the shortest such candidate first.
std::optional<std::string> closest(std::string_view word, std::span<const std::string> candidates);

}  // namespace exodyad::script
