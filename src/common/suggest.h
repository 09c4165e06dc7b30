// "Did you mean …?" for mistyped names (command-line flags, commands, config keys).
#pragma once

#include <string>
#include <vector>

namespace glass {

// Optimal-string-alignment distance: insertions, deletions, substitutions and transpositions of
// adjacent characters each cost 1 ("trian" → "train" is 1).
int EditDistance(const std::string& a, const std::string& b);

// The candidate closest to `word`, or "" when none is close: a distance of at most
// max(1, |word| / 3) (so "epocs" → "epochs", "x" → nothing), ties broken by list order.
std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates);

// " (did you mean 'PREFIX<closest>'?)" or "" when ClosestName finds none; `prefix` is "--" for a
// flag.
std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates,
                       const std::string& prefix = "");

}  // namespace glass
