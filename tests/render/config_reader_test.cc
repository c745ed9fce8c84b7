#include "render/config_reader.h"

#include <gtest/gtest.h>

#include "cli/args.h"
#include "render/text_match.h"

namespace transteleop {
namespace {

TEST(TextMatch, EditDistanceAndClosest) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(closest_match("fxx", {"fx", "fy", "width"}), "fx");
  EXPECT_EQ(closest_match("zzzzzzzz", {"fx", "fy"}), "");
}

TEST(ConfigReader, ReadsValuesAndDefaults) {
  ConfigReader root = ConfigReader::parse("seed: 7\ncamera:\n  fx: 500.5\n  name: sr300\n", "t.yaml");
  EXPECT_EQ(root.get("seed", 1), 7);
  EXPECT_EQ(root.get("threads", 2), 2);
  ConfigReader cam = root.section("camera");
  EXPECT_DOUBLE_EQ(cam.get("fx", 1.0), 500.5);
  EXPECT_EQ(cam.get<std::string>("name", ""), "sr300");
  EXPECT_NO_THROW(cam.finish());
  EXPECT_NO_THROW(root.finish());
}

TEST(ConfigReader, UnknownKeyNamesClosestValidKey) {
  ConfigReader root = ConfigReader::parse("camera:\n  fx: 500\n  fyy: 3\n", "cam.yaml");
  ConfigReader cam = root.section("camera");
  cam.get("fx", 1.0);
  cam.get("fy", 1.0);
  try {
    cam.finish();
    FAIL() << "unknown key accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cam.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("camera"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'fyy'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean 'fy'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  }
}

TEST(ConfigReader, WrongTypeAndSyntaxErrorsNameTheFile) {
  ConfigReader root = ConfigReader::parse("seed: abc\n", "s.yaml");
  try {
    root.get("seed", 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expects an integer, found 'abc'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ConfigReader::parse("a: [1, 2\n", "bad.yaml"), Error);
  EXPECT_THROW(ConfigReader::load("/nonexistent/x.yaml"), Error);
  ConfigReader r2 = ConfigReader::parse("a: 1\n", "r.yaml");
  EXPECT_THROW(r2.require<int>("b"), Error);
}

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
