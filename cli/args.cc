#include "cli/args.h"

#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/text_match.h"

namespace transteleop {

ArgParser::ArgParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {
  flag("help", "show this help and exit");
}

void ArgParser::positional(const std::string& name, const std::string& help, bool optional) {
  positionals_.push_back({name, help, optional});
}
void ArgParser::option(const std::string& name, const std::string& value_name,
                       const std::string& help, const std::string& default_value) {
  specs_.push_back({name, value_name, help, default_value, Spec::kOption});
}
void ArgParser::repeated(const std::string& name, const std::string& value_name,
                         const std::string& help) {
  specs_.push_back({name, value_name, help, "", Spec::kRepeated});
}

void ArgParser::multi(const std::string& name, const std::string& value_name, const std::string& help) {
  specs_.push_back({name, value_name, help, "", Spec::kMulti});
}

void ArgParser::flag(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, "", Spec::kFlag});
}

const ArgParser::Spec* ArgParser::find(const std::string& name) const {
  for (const Spec& s : specs_)
    if (s.name == name) return &s;
  return nullptr;
}

bool ArgParser::parse(int argc, char** argv) {
  std::vector<std::string> names;
  for (const Spec& s : specs_) names.push_back("--" + s.name);
  size_t next_positional = 0;
  auto usage_error = [&](const std::string& msg) {
    std::fprintf(stderr, "%s: %s\nRun '%s --help' for usage.\n", command_.c_str(), msg.c_str(),
                 command_.c_str());
    exit_code_ = 2;
    return false;
  };
  for (int i = 0; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) == 0 && arg.size() > 2) {
      std::string name = arg.substr(2), value;
      bool has_value = false;
      if (const size_t eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_value = true;
      }
      const Spec* spec = find(name);
      if (!spec) return usage_error("unknown option '--" + name + "'" + did_you_mean("--" + name, names));
      if (spec->kind == Spec::kFlag) {
        if (has_value) return usage_error("option '--" + name + "' takes no value");
        values_[name].push_back("1");
        if (name == "help") {
          std::fputs(help_text().c_str(), stdout);
          exit_code_ = 0;
          return false;
        }
        continue;
      }
      if (spec->kind == Spec::kMulti && !has_value) {
        const size_t before = values_[name].size();
        while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) values_[name].push_back(argv[++i]);
        if (values_[name].size() == before)
          return usage_error("option '--" + name + "' needs one or more values " + spec->value_name);
        continue;
      }
      if (!has_value) {
        if (i + 1 >= argc) return usage_error("option '--" + name + "' needs a value " + spec->value_name);
        value = argv[++i];
      }
      if (spec->kind == Spec::kOption && values_.count(name))
        return usage_error("option '--" + name + "' given twice");
      values_[name].push_back(value);
    } else if (arg == "-h") {
      std::fputs(help_text().c_str(), stdout);
      exit_code_ = 0;
      return false;
    } else {
      if (next_positional >= positionals_.size())
        return usage_error("unexpected argument '" + arg + "'");
      positional_values_[positionals_[next_positional++].name] = arg;
    }
  }
  for (size_t k = next_positional; k < positionals_.size(); ++k)
    if (!positionals_[k].optional) return usage_error("missing argument " + positionals_[k].name);
  return true;
}

bool ArgParser::has(const std::string& name) const { return values_.count(name) > 0; }

std::string ArgParser::get(const std::string& name) const {
  const Spec* spec = find(name);
  TT_CHECK(spec != nullptr, "option --", name, " was never declared");
  auto it = values_.find(name);
  return it == values_.end() ? spec->default_value : it->second.back();
}

double ArgParser::get_double(const std::string& name) const {
  const std::string text = get(name);
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw Error(str(command_, ": option --", name, " expects a number, found '", text, "'"));
}

int ArgParser::get_int(const std::string& name) const {
  const std::string text = get(name);
  try {
    size_t used = 0;
    const int v = std::stoi(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw Error(str(command_, ": option --", name, " expects an integer, found '", text, "'"));
}

bool ArgParser::flag_set(const std::string& name) const { return has(name); }

std::vector<std::string> ArgParser::all(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::string ArgParser::positional_value(const std::string& name) const {
  auto it = positional_values_.find(name);
  return it == positional_values_.end() ? std::string() : it->second;
}

std::string ArgParser::help_text() const {
  std::ostringstream os;
  os << "Usage: " << command_;
  for (const Positional& p : positionals_) os << (p.optional ? " [" : " ") << p.name << (p.optional ? "]" : "");
  os << " [options]\n\n" << summary_ << "\n";
  if (!positionals_.empty()) {
    os << "\nArguments:\n";
    for (const Positional& p : positionals_) os << "  " << p.name << "\n      " << p.help << "\n";
  }
  os << "\nOptions:\n";
  for (const Spec& s : specs_) {
    os << "  --" << s.name;
    if (s.kind != Spec::kFlag) os << " " << s.value_name;
    if (s.kind == Spec::kRepeated) os << " (repeatable)";
    if (s.kind == Spec::kMulti) os << " (one or more)";
    os << "\n      " << s.help;
    if (!s.default_value.empty()) os << " [default: " << s.default_value << "]";
    os << "\n";
  }
  if (!epilog_.empty()) os << "\n" << epilog_ << "\n";
  return os.str();
}

}  // namespace transteleop
