#include "core/config_reader.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "core/text_match.h"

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

// The message text is checked whole: the dataset and import configs report range errors this way.
void expect_error(const std::function<void()>& f, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no Error thrown, expected: " << message;
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(ConfigReader, RangeChecksNameTheKeyAndTheBound) {
  ConfigReader root = ConfigReader::parse("n: 0\nlevel: 10\nok: 3\n", "r.yaml");
  expect_error([&] { root.get_at_least<int64_t>("n", 5, 1); },
               "config 'r.yaml': n = 0, expected >= 1");
  expect_error([&] { root.get_in_range<int>("level", 1, 0, 9); },
               "config 'r.yaml': level = 10, expected 0..9");
  EXPECT_EQ(root.get_at_least<int>("ok", 5, 3), 3);
  EXPECT_EQ(root.get_in_range<int>("ok", 5, 3, 3), 3);
  EXPECT_EQ(root.get_at_least<int>("absent", 5, 1), 5);
  expect_error([&] { root.get_in_range<int>("absent2", -1, 0, 9); },
               "config 'r.yaml': absent2 = -1, expected 0..9");
}

TEST(ConfigReader, CheckPrefixesTheSection) {
  ConfigReader root = ConfigReader::parse("camera:\n  fx: 1\n", "c.yaml");
  ConfigReader cam = root.section("camera");
  expect_error([&] { cam.check([] { throw Error("fx must be > 100"); }); },
               "config 'c.yaml' (section camera): fx must be > 100");
  EXPECT_NO_THROW(cam.check([] {}));
}

}  // namespace
}  // namespace transteleop
