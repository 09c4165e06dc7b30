// Names of a closed set of choices (an enum) as they appear in config files and on the command
// line, and their lookup: one table per enum, shared by readers, writers and messages.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace glass {

// Names of an enum's values in config files: {{"flat", Arch::kFlat}, …}.
template <typename E>
using EnumNames = std::vector<std::pair<const char*, E>>;

// Sets *value to the enum named `text` and returns true; otherwise returns false with `valid`
// listing the names ("flat, point-mlp").
template <typename E>
bool FindEnum(const std::string& text, const EnumNames<E>& names, E* value, std::string* valid) {
  valid->clear();
  for (const auto& [n, e] : names) {
    if (text == n) {
      *value = e;
      return true;
    }
    *valid += std::string(valid->empty() ? "" : ", ") + n;
  }
  return false;
}

// The name of `value` in `names` ("?" if it has none: a programmer error).
template <typename E>
const char* EnumName(E value, const EnumNames<E>& names) {
  for (const auto& [n, e] : names)
    if (e == value) return n;
  return "?";
}

}  // namespace glass
