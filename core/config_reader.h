// Strict YAML config reading: every key a section may hold is named by the code that reads it,
// and finish() rejects the rest, naming the file, the section and the closest valid key.
//
//   ConfigReader root = ConfigReader::load("configs/render/default.yaml");
//   ConfigReader cam = root.section("camera");
//   double fx = cam.get("fx", 475.066);
//   cam.finish();  root.finish();
#pragma once

#include <yaml-cpp/yaml.h>

#include <memory>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace transteleop {

// The whole file at `path` (bytes as they are); Error "<what> '<path>': cannot open the file"
// when it cannot be opened.
std::string read_text_file(const std::string& path, const char* what);

class ConfigReader {
 public:
  // Parses `path`; a missing file or a YAML syntax error throws Error naming the file (and line).
  static ConfigReader load(const std::string& path);
  // For configs held in memory (tests, embedded defaults); `origin` names them in errors.
  static ConfigReader parse(const std::string& yaml_text, const std::string& origin);

  // The value at `key`, or `fallback` when the key is absent. A value of the wrong type throws
  // Error naming origin:line, the key path, the expected type and the text found.
  template <typename T>
  T get(const std::string& key, const T& fallback) {
    known_.insert(key);
    const YAML::Node value = node_[key];
    if (!value.IsDefined() || value.IsNull()) return fallback;
    return convert<T>(key, value);
  }
  // Like get() but the key must be present.
  template <typename T>
  T require(const std::string& key) {
    known_.insert(key);
    const YAML::Node value = node_[key];
    if (!value.IsDefined() || value.IsNull())
      throw Error(str(where(), ": missing required key '", key, "'"));
    return convert<T>(key, value);
  }
  // get() for a number that must be at least `min`; Error "<where>: key = v, expected >= min".
  template <typename T>
  T get_at_least(const std::string& key, const T& fallback, const std::type_identity_t<T>& min) {
    const T value = get(key, fallback);
    if (value < min) throw Error(str(where(), ": ", key, " = ", value, ", expected >= ", min));
    return value;
  }
  // get() for a number in [lo, hi]; Error "<where>: key = v, expected lo..hi".
  template <typename T>
  T get_in_range(const std::string& key, const T& fallback, const std::type_identity_t<T>& lo,
                 const std::type_identity_t<T>& hi) {
    const T value = get(key, fallback);
    if (value < lo || value > hi)
      throw Error(str(where(), ": ", key, " = ", value, ", expected ", lo, "..", hi));
    return value;
  }
  bool has(const std::string& key) const { return node_[key].IsDefined(); }

  // Runs validate(); an Error it throws is thrown again with where() in front, so that a check
  // of the values read from this section names the file and the section.
  template <typename Validate>
  void check(Validate&& validate) const {
    try {
      validate();
    } catch (const Error& e) {
      throw Error(str(where(), ": ", e.what()));
    }
  }

  // A nested map. An absent section reads as empty (all defaults); a non-map is an Error.
  ConfigReader section(const std::string& key);

  // Throws Error for every key present in this section that no get/require/section asked for.
  void finish() const;

  const std::string& origin() const { return origin_; }
  std::string where() const;  // "file.yaml (section a.b)"

 private:
  ConfigReader(YAML::Node node, std::string origin, std::string path);

  template <typename T>
  T convert(const std::string& key, const YAML::Node& value) const {
    try {
      return value.as<T>();
    } catch (const YAML::Exception&) {
      throw Error(str(where(), ", line ", value.Mark().line + 1, ": key '", key,
                      "' expects ", type_name<T>(), ", found '", dump(value), "'"));
    }
  }
  template <typename T>
  static const char* type_name() {
    if constexpr (std::is_same_v<T, bool>) return "true/false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else if constexpr (std::is_same_v<T, std::string>) return "a string";
    else return "a list";
  }
  static std::string dump(const YAML::Node& value);

  YAML::Node node_;
  std::string origin_;  // file name (or description) of the document
  std::string path_;    // dotted section path inside it, "" for the root
  std::set<std::string> known_;
};

}  // namespace transteleop
