// The configs shipped under configs/, for the tests that read every one of them with the
// project's own readers (tests/{render,dataset,train}/configs_test.cc): they list the folder
// rather than name its files, so a config added later is read by a test too.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace transteleop::testing {

inline std::filesystem::path shipped_configs_dir() {
  return std::filesystem::path(TT_SOURCE_DIR) / "configs";
}

// Every file in configs/<folder>/, sorted. Records a failure for a file that is not .yaml (every
// file there is meant to be read), for a folder that cannot be listed and for an empty one.
inline std::vector<std::string> shipped_configs(const std::string& folder) {
  const std::filesystem::path dir = shipped_configs_dir() / folder;
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".yaml")
      paths.push_back(entry.path().string());
    else
      ADD_FAILURE() << entry.path()
                    << " is not a .yaml config (the config tests read every file in " << dir << ")";
  }
  if (ec) ADD_FAILURE() << "cannot list " << dir << ": " << ec.message();
  if (paths.empty()) ADD_FAILURE() << "no config in " << dir;
  std::sort(paths.begin(), paths.end());
  return paths;
}

inline std::string config_name(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace transteleop::testing
