// Pairs with known, varied contents for the shard and generator tests (no rendering): every
// field is a function of (seed), so two calls with the same seed give the same bytes.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "dataset/sample.h"
#include "tests/core/temp_dir.h"

namespace transteleop::testing {

inline uint64_t test_mix(uint64_t x) {  // splitmix64 finalizer
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
inline float test_unit(uint64_t seed, uint64_t k) {  // in [0, 1)
  return float(test_mix(seed * 1000003ull + k) >> 40) / float(1ull << 24);
}

// A crop with a disc of noisy foreground on the +1 background, like a depth crop.
inline cv::Mat1f test_crop(uint64_t seed) {
  cv::Mat1f crop(kPairCropSizePx, kPairCropSizePx, 1.0f);
  const float cu = 30 + 36 * test_unit(seed, 1), cv = 30 + 36 * test_unit(seed, 2);
  const float r = 10 + 15 * test_unit(seed, 3);
  for (int v = 0; v < crop.rows; ++v)
    for (int u = 0; u < crop.cols; ++u)
      if (std::hypot(u - cu, v - cv) < r)
        crop(v, u) = -0.5f + 0.8f * test_unit(seed, 100 + uint64_t(v) * 96 + uint64_t(u));
  return crop;
}

inline Pair test_pair(uint64_t seed) {
  Pair p = make_empty_pair();
  p.human_crop = test_crop(seed * 2);
  p.robot_crop = test_crop(seed * 2 + 1);
  for (int j = 0; j < kPairNumJoints; ++j) p.joints_rad[j] = 1.5f * test_unit(seed, 10 + j);
  for (int k = 0; k < kPairNumRobotKeypoints; ++k)
    p.robot_keypoints_px[k] = {96 * test_unit(seed, 40 + k), 96 * test_unit(seed, 60 + k)};
  for (int k = 0; k < kPairNumHumanKeypoints; ++k)
    p.human_keypoints_camera_m[k] = {test_unit(seed, 80 + k) - 0.5f, test_unit(seed, 110 + k) - 0.5f,
                                     0.3f + 0.1f * test_unit(seed, 140 + k)};
  for (int a = 0; a < kPairNumHandAngles; ++a) p.hand_angles_rad[a] = test_unit(seed, 170 + a);
  p.hand_scale = 0.85 + 0.3 * test_unit(seed, 200);
  p.T_world_wrist = Eigen::Translation3d(0.1, 0.2, test_unit(seed, 201)) *
                    Eigen::AngleAxisd(test_unit(seed, 202), Eigen::Vector3d::UnitZ());
  p.T_world_human_camera = Eigen::Translation3d(0, 0, 0.35) *
                           Eigen::AngleAxisd(test_unit(seed, 203), Eigen::Vector3d::UnitX());
  p.T_world_robot_camera = Eigen::Translation3d(0, -0.5, 0.35) *
                           Eigen::AngleAxisd(1.57, Eigen::Vector3d::UnitZ());
  for (int f = 0; f < kPairNumFingertips; ++f) p.retarget_tip_error_m[f] = 0.01f * test_unit(seed, 210 + f);
  p.retarget_cost = test_unit(seed, 220);
  p.seed = test_mix(seed);
  p.attempts = 1 + uint32_t(seed % 3);
  p.origin = seed % 2 ? PairOrigin::kRecording : PairOrigin::kSynthetic;
  p.frame_name = seed % 2 ? "image_D" + std::to_string(seed) + ".png" : "";
  return p;
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A fresh, empty directory for the running test, <scratch>/<suite>.<test>/<name>, where scratch
// is one TempDir (tests/core/temp_dir.h) per test program, removed when the program exits. ctest
// runs every test in its own process, so there that is the end of the test; a directory that
// several tests of one run share (made once, in a function-local static) stays until the end.
// A second call with the same name in the same test empties the directory again.
inline std::string fresh_test_dir(const std::string& name) {
  // Removed only by the process that made it, not by a forked child that exits.
  struct Scratch {
    pid_t owner = ::getpid();
    TempDir* dir = new TempDir();
    ~Scratch() {
      if (::getpid() == owner) delete dir;
    }
  };
  static Scratch scratch;
  std::string test = "outside_a_test";
  if (const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info())
    test = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : test)
    if (c == '/') c = '_';
  const std::filesystem::path dir = scratch.dir->path() / test / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace transteleop::testing
