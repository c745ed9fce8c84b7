#include "core/config_reader.h"

#include <fstream>
#include <iterator>

#include "core/text_match.h"

namespace transteleop {

ConfigReader::ConfigReader(YAML::Node node, std::string origin, std::string path)
    : node_(std::move(node)), origin_(std::move(origin)), path_(std::move(path)) {}

std::string read_text_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(str(what, " '", path, "': cannot open the file (does it exist?)"));
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

ConfigReader ConfigReader::load(const std::string& path) { return parse(read_text_file(path, "config"), path); }

ConfigReader ConfigReader::parse(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw Error(str("config '", origin, "', line ", e.mark.line + 1, ": YAML syntax error: ",
                    e.msg));
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);  // an empty file: all defaults
  if (!root.IsMap())
    throw Error(str("config '", origin, "': expected a map of keys at the top, found '",
                    dump(root), "'"));
  return ConfigReader(root, origin, "");
}

ConfigReader ConfigReader::section(const std::string& key) {
  known_.insert(key);
  const std::string path = path_.empty() ? key : path_ + "." + key;
  YAML::Node value = node_[key];
  if (!value.IsDefined() || value.IsNull())
    return ConfigReader(YAML::Node(YAML::NodeType::Map), origin_, path);
  if (!value.IsMap())
    throw Error(str(where(), ", line ", value.Mark().line + 1, ": key '", key,
                    "' expects a map of keys, found '", dump(value), "'"));
  return ConfigReader(value, origin_, path);
}

void ConfigReader::finish() const {
  const std::vector<std::string> valid(known_.begin(), known_.end());
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    if (known_.count(key)) continue;
    std::string valid_list;
    for (const std::string& k : valid) valid_list += (valid_list.empty() ? "" : ", ") + k;
    throw Error(str(where(), ", line ", entry.first.Mark().line + 1, ": unknown key '", key, "'",
                    did_you_mean(key, valid), "; valid keys here: ", valid_list));
  }
}

std::string ConfigReader::where() const {
  return path_.empty() ? str("config '", origin_, "'")
                       : str("config '", origin_, "' (section ", path_, ")");
}

std::string ConfigReader::dump(const YAML::Node& value) {
  YAML::Emitter out;
  out << YAML::Flow << value;
  std::string text = out.c_str();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

}  // namespace transteleop
