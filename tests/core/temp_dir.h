// A fresh directory for one test: unique to the process and the test (mkdtemp under the system's
// temporary directory, named after the test), removed with its contents when the object goes
// out of scope, so parallel runs and reruns never share or leave files. TT_KEEP_TEST_DIRS=1
// keeps it (its path is printed) for looking at what a failing test wrote.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

namespace transteleop {

class TempDir {
 public:
  explicit TempDir(const std::string& tag = "") {
    std::string name = "transteleop";
    if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
      name += std::string("-") + info->test_suite_name() + "." + info->name();
    if (!tag.empty()) name += "-" + tag;
    for (char& c : name)
      if (c == '/' || c == ' ') c = '_';
    std::string pattern = (std::filesystem::temp_directory_path() / (name + "-XXXXXX")).string();
    if (mkdtemp(pattern.data()) == nullptr) {
      ADD_FAILURE() << "mkdtemp(" << pattern << ") failed";
      return;
    }
    path_ = pattern;
  }
  ~TempDir() {
    if (path_.empty()) return;
    const char* keep = std::getenv("TT_KEEP_TEST_DIRS");
    if (keep != nullptr && std::string(keep) == "1") {
      std::fprintf(stderr, "TT_KEEP_TEST_DIRS: kept %s\n", path_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace transteleop
