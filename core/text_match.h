// Closest-name suggestions for error messages ("unknown key 'fxx'; did you mean 'fx'?").
#pragma once

#include <string>
#include <vector>

namespace transteleop {

// Levenshtein edit distance between a and b.
int edit_distance(const std::string& a, const std::string& b);

// The candidate closest to `name` by edit distance, or "" when none is within
// max(2, name.size() / 2) edits (a suggestion that far off would only confuse).
std::string closest_match(const std::string& name, const std::vector<std::string>& candidates);

// " (did you mean 'x'?)" or "" when there is no close candidate; for appending to messages.
std::string did_you_mean(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace transteleop
