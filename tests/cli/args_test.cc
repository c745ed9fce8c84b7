#include "cli/args.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace transteleop {
namespace {

TEST(ArgParser, ParsesOptionsFlagsAndPositionals) {
  ArgParser p("transteleop x", "test");
  p.positional("MODEL", "m");
  p.option("width", "PX", "w", "96");
  p.repeated("package-path", "DIR", "p");
  p.flag("strict", "s");
  const char* argv[] = {"builtin:a", "--width=128", "--package-path", "/a", "--package-path",
                        "/b", "--strict"};
  ASSERT_TRUE(p.parse(7, const_cast<char**>(argv)));
  EXPECT_EQ(p.positional_value("MODEL"), "builtin:a");
  EXPECT_EQ(p.get_int("width"), 128);
  EXPECT_EQ(p.all("package-path"), (std::vector<std::string>{"/a", "/b"}));
  EXPECT_TRUE(p.flag_set("strict"));
}

TEST(ArgParser, MultiValueOptionTakesValuesUpToTheNextOption) {
  ArgParser p("transteleop x", "test");
  p.multi("runs", "RUN...", "r");
  p.option("out", "DIR", "o");
  const char* argv[] = {"--runs", "a", "b", "c", "--out", "r", "--runs", "d"};
  ASSERT_TRUE(p.parse(8, const_cast<char**>(argv)));
  EXPECT_EQ(p.all("runs"), (std::vector<std::string>{"a", "b", "c", "d"}));
  EXPECT_EQ(p.get("out"), "r");
  ArgParser q("transteleop x", "test");
  q.multi("runs", "RUN...", "r");
  q.option("out", "DIR", "o");
  const char* empty[] = {"--runs", "--out", "r"};
  EXPECT_FALSE(q.parse(3, const_cast<char**>(empty)));
  EXPECT_EQ(q.exit_code(), 2);
}

TEST(ArgParser, RejectsUnknownOptionsAndMissingArguments) {
  ArgParser p("transteleop x", "test");
  p.positional("MODEL", "m");
  p.option("width", "PX", "w", "96");
  const char* bad[] = {"m", "--widht", "3"};
  EXPECT_FALSE(p.parse(3, const_cast<char**>(bad)));
  EXPECT_EQ(p.exit_code(), 2);
  ArgParser q("transteleop x", "test");
  q.positional("MODEL", "m");
  EXPECT_FALSE(q.parse(0, nullptr));
  EXPECT_EQ(q.exit_code(), 2);
  ArgParser h("transteleop x", "test");
  const char* help[] = {"--help"};
  EXPECT_FALSE(h.parse(1, const_cast<char**>(help)));
  EXPECT_EQ(h.exit_code(), 0);
  ArgParser n("transteleop x", "test");
  n.option("width", "PX", "w", "96");
  const char* notnum[] = {"--width", "abc"};
  ASSERT_TRUE(n.parse(2, const_cast<char**>(notnum)));
  EXPECT_THROW(n.get_int("width"), Error);
}

}  // namespace
}  // namespace transteleop
