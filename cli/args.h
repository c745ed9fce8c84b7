// A small command-line parser shared by every `transteleop <subcommand>`: options are declared
// with their help text, `--help` prints them, an unknown option names the closest valid one.
//
//   ArgParser p("transteleop model info", "Print a robot model's joints and link poses.");
//   p.positional("MODEL", "builtin:shadow_e_right or a URDF path");
//   p.option("joints", "NAME=VAL,...", "joint values in rad (or m)");
//   p.repeated("package-path", "DIR", "where package:// URIs are looked up");
//   p.flag("strict", "reject joint values outside limits instead of clamping");
//   if (!p.parse(argc, argv)) return p.exit_code();   // --help or a usage error
#pragma once

#include <map>
#include <string>
#include <vector>

namespace transteleop {

class ArgParser {
 public:
  ArgParser(std::string command, std::string summary);

  void positional(const std::string& name, const std::string& help, bool optional = false);
  void option(const std::string& name, const std::string& value_name, const std::string& help,
              const std::string& default_value = "");
  void repeated(const std::string& name, const std::string& value_name, const std::string& help);
  // An option followed by one or more values: `--runs A B C` (the values end at the next
  // argument that starts with "--"); also repeatable. Read with all().
  void multi(const std::string& name, const std::string& value_name, const std::string& help);
  void flag(const std::string& name, const std::string& help);
  // Free text printed after the options in --help (examples, notes).
  void epilog(const std::string& text) { epilog_ = text; }

  // argv[0..argc) are the arguments after the subcommand words. Returns false when the caller
  // should stop: --help was printed (exit code 0) or a usage error was printed (exit code 2).
  bool parse(int argc, char** argv);
  int exit_code() const { return exit_code_; }

  bool has(const std::string& name) const;  // given on the command line
  std::string get(const std::string& name) const;  // value or default
  double get_double(const std::string& name) const;  // throws Error naming the option
  int get_int(const std::string& name) const;
  bool flag_set(const std::string& name) const;
  std::vector<std::string> all(const std::string& name) const;  // repeated option values
  std::string positional_value(const std::string& name) const;  // "" if optional and absent

  std::string help_text() const;

 private:
  struct Spec {
    std::string name, value_name, help, default_value;
    enum Kind { kOption, kRepeated, kMulti, kFlag } kind;
  };
  struct Positional {
    std::string name, help;
    bool optional;
  };
  const Spec* find(const std::string& name) const;

  std::string command_, summary_, epilog_;
  std::vector<Spec> specs_;
  std::vector<Positional> positionals_;
  std::map<std::string, std::vector<std::string>> values_;
  std::map<std::string, std::string> positional_values_;
  int exit_code_ = 0;
};

}  // namespace transteleop
