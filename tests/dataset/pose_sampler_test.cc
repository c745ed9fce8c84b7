// The synthetic pose sampler: reproducible, inside the limits, prototypes that differ, ranges
// honoured, neighbouring fingers correlated, config read strictly.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include "core/error.h"
#include "dataset/pose_sampler.h"
#include "render/human_hand_skinning.h"
#include "tests/render/human_hand_test_support.h"

namespace transteleop {
namespace {

double total_flexion(const HandPose& pose, LongFinger f) {
  return pose[mcp_flexion_dof(f)] + pose[pip_flexion_dof(f)] + pose[dip_flexion_dof(f)];
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

bool same_sample(const HandSample& a, const HandSample& b) {
  return a.pose.angles_rad == b.pose.angles_rad && a.pose.scale == b.pose.scale &&
         a.pose.T_world_wrist.matrix() == b.pose.T_world_wrist.matrix() &&
         a.prototype == b.prototype && a.blend_prototype == b.blend_prototype &&
         a.blend_t == b.blend_t && a.camera_mount.distance_m == b.camera_mount.distance_m &&
         a.camera_mount.elevation_rad == b.camera_mount.elevation_rad &&
         a.camera_mount.azimuth_rad == b.camera_mount.azimuth_rad &&
         a.camera_mount.roll_rad == b.camera_mount.roll_rad &&
         a.camera_mount.target_wrist_m == b.camera_mount.target_wrist_m;
}

TEST(PoseSamplerTest, SameSeedSameSampleDifferentSeedDifferentSample) {
  const PoseSamplerConfig config;
  for (uint64_t i = 0; i < 50; ++i) {
    const uint64_t seed = derive_sample_seed(7, 3, i);
    EXPECT_TRUE(same_sample(sample_hand(config, seed), sample_hand(config, seed)));
    EXPECT_FALSE(same_sample(sample_hand(config, seed), sample_hand(config, seed + 1)));
  }
  // Seeds of neighbouring samples, shards and runs all differ.
  std::set<uint64_t> seeds;
  for (uint64_t run = 0; run < 3; ++run)
    for (uint64_t shard = 0; shard < 10; ++shard)
      for (uint64_t i = 0; i < 100; ++i) seeds.insert(derive_sample_seed(run, shard, i));
  EXPECT_EQ(seeds.size(), 3000u);
}

// Golden values pin the stream: std::mt19937_64 is specified bit for bit and the transforms on
// top are the project's, so these hold on every machine and standard library. A change to the
// sampler that moves them changes every synthetic dataset: update them deliberately.
TEST(PoseSamplerTest, StreamIsPinned) {
  std::mt19937_64 engine;  // the standard's check: the 10000th output of a default engine
  engine.discard(9999);
  EXPECT_EQ(engine(), 9981545732273789042ull);
  EXPECT_EQ(derive_sample_seed(0, 0, 0), 2558736989570252433ull);
  EXPECT_EQ(derive_sample_seed(1, 2, 3), 15020427595393229491ull);
  const HandSample s = sample_hand(PoseSamplerConfig{}, 12345);
  EXPECT_EQ(s.prototype, 5);
  EXPECT_EQ(s.blend_prototype, -1);
  EXPECT_NEAR(s.pose.angles_rad[4], 0.20382295558329208, 1e-15);
  EXPECT_NEAR(s.pose.scale, 1.1134766022818061, 1e-15);
  EXPECT_NEAR(s.wrist_flexion_rad, -0.41849561421243486, 1e-15);
}

TEST(PoseSamplerTest, EveryPoseIsWithinTheLimitsAndRanges) {
  const PoseSamplerConfig config;
  for (uint64_t i = 0; i < 2000; ++i) {
    const HandSample s = sample_hand(config, derive_sample_seed(1, 0, i));
    EXPECT_NO_THROW(check_hand_pose(s.pose)) << "sample " << i;
    EXPECT_FALSE(s.pose.couple_dip_to_pip);
    EXPECT_GE(s.pose.scale, config.scale.lower);
    EXPECT_LE(s.pose.scale, config.scale.upper);
    for (LongFinger f : {LongFinger::kIndex, LongFinger::kMiddle, LongFinger::kRing, LongFinger::kPinky})
      EXPECT_GE(s.pose[mcp_flexion_dof(f)], config.min_mcp_flexion_rad - 1e-12);
    EXPECT_GE(s.wrist_flexion_rad, config.wrist_flexion_rad.lower);
    EXPECT_LE(s.wrist_flexion_rad, config.wrist_flexion_rad.upper);
    EXPECT_GE(s.wrist_deviation_rad, config.wrist_deviation_rad.lower);
    EXPECT_LE(s.wrist_deviation_rad, config.wrist_deviation_rad.upper);
    EXPECT_GE(s.wrist_roll_rad, config.wrist_roll_rad.lower);
    EXPECT_LE(s.wrist_roll_rad, config.wrist_roll_rad.upper);
    // T_world_wrist is the documented rotation, and a rotation.
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(s.wrist_roll_rad, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(-s.wrist_deviation_rad, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(-s.wrist_flexion_rad, Eigen::Vector3d::UnitX())).toRotationMatrix();
    EXPECT_LT((s.pose.T_world_wrist.linear() - R).norm(), 1e-12);
    EXPECT_EQ(s.pose.T_world_wrist.translation(), Eigen::Vector3d::Zero());
    // The distal axis stays within the flexion / deviation cone.
    const double tilt = std::acos(std::clamp(s.pose.T_world_wrist.linear()(2, 2), -1.0, 1.0));
    EXPECT_LE(tilt, std::hypot(0.5, 0.25) + 1e-9);
    const ForearmCameraMount& m = s.camera_mount;
    EXPECT_LE(std::abs(m.distance_m - config.camera_nominal.distance_m), config.camera_distance_jitter_m);
    EXPECT_LE(std::abs(m.elevation_rad - config.camera_nominal.elevation_rad), config.camera_elevation_jitter_rad);
    EXPECT_LE(std::abs(m.azimuth_rad - config.camera_nominal.azimuth_rad), config.camera_azimuth_jitter_rad);
    EXPECT_LE(std::abs(m.roll_rad - config.camera_nominal.roll_rad), config.camera_roll_jitter_rad);
    EXPECT_LE((m.target_wrist_m - config.camera_nominal.target_wrist_m).cwiseAbs().maxCoeff(),
              config.camera_target_jitter_m);
  }
}

TEST(PoseSamplerTest, ConfiguredRangesAreHonoured) {
  PoseSamplerConfig config;
  config.wrist_flexion_rad = {0.2, 0.3};
  config.wrist_deviation_rad = {-0.05, 0.0};
  config.wrist_roll_rad = {0.0, 0.0};
  config.scale = {0.9, 0.95};
  config.camera_distance_jitter_m = 0.0;
  double lo = 1e9, hi = -1e9;
  for (uint64_t i = 0; i < 500; ++i) {
    const HandSample s = sample_hand(config, i);
    EXPECT_GE(s.wrist_flexion_rad, 0.2);
    EXPECT_LE(s.wrist_flexion_rad, 0.3);
    EXPECT_EQ(s.wrist_roll_rad, 0.0);
    EXPECT_GE(s.pose.scale, 0.9);
    EXPECT_LE(s.pose.scale, 0.95);
    EXPECT_EQ(s.camera_mount.distance_m, config.camera_nominal.distance_m);
    lo = std::min(lo, s.wrist_flexion_rad);
    hi = std::max(hi, s.wrist_flexion_rad);
  }
  EXPECT_LT(lo, 0.21);  // the range is used, not just its middle
  EXPECT_GT(hi, 0.29);
}

TEST(PoseSamplerTest, PrototypesAreDistinguishable) {
  const auto& prototypes = pose_prototypes();
  ASSERT_GE(prototypes.size(), 9u);
  std::set<std::string> names;
  for (size_t i = 0; i < prototypes.size(); ++i) {
    names.insert(prototypes[i].name);
    EXPECT_NO_THROW(check_hand_pose(prototype_pose(static_cast<int>(i)))) << prototypes[i].name;
    EXPECT_EQ(pose_prototype_index(prototypes[i].name), static_cast<int>(i));
    for (size_t j = 0; j < i; ++j) {  // every pair differs by a visible amount somewhere
      double largest = 0.0;
      for (int d = 0; d < kNumHandDofs; ++d)
        largest = std::max(largest, std::abs(prototypes[i].angles_rad[d] - prototypes[j].angles_rad[d]));
      EXPECT_GT(largest, 0.15) << prototypes[i].name << " vs " << prototypes[j].name;
    }
  }
  EXPECT_EQ(names.size(), prototypes.size());
  for (const char* name : {"open", "flat", "fist", "point", "pinch_index", "pinch_middle", "tripod",
                           "power", "lateral"})
    EXPECT_TRUE(names.count(name)) << name;
  auto curl = [&](const char* name) {
    const HandPose p = prototype_pose(pose_prototype_index(name));
    double sum = 0;
    for (LongFinger f : {LongFinger::kIndex, LongFinger::kMiddle, LongFinger::kRing, LongFinger::kPinky})
      sum += total_flexion(p, f);
    return sum / 4;
  };
  EXPECT_GT(curl("fist"), 3.5);  // MCP + PIP + DIP of a closed finger: ~4 rad
  EXPECT_LT(curl("open"), 0.5);
  EXPECT_LT(curl("flat"), 0.1);
  const HandPose point = prototype_pose(pose_prototype_index("point"));
  EXPECT_LT(total_flexion(point, LongFinger::kIndex), 0.3);
  EXPECT_GT(total_flexion(point, LongFinger::kMiddle), 3.5);
  try {
    pose_prototype_index("fisst");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'fist'"), std::string::npos) << e.what();
  }
}

// Pinch prototypes bring the thumb tip to the finger tip on the real hand mesh.
TEST(PoseSamplerTest, PinchesTouchOnTheHumanHandModel) {
  // A missing mesh fails the test, naming the file and how to fetch it.
  const HumanHandModel* model = testing_support::generic_hand(HandSide::kRight);
  ASSERT_NE(model, nullptr);
  auto tip_distance_mm = [&](const char* prototype, BigHandKeypoint other) {
    std::array<Eigen::Vector3d, kNumBigHandKeypoints> kp;
    pose_human_hand_keypoints(*model, prototype_pose(pose_prototype_index(prototype)), &kp);
    return 1e3 * (kp[static_cast<int>(BigHandKeypoint::kTTIP)] - kp[static_cast<int>(other)]).norm();
  };
  EXPECT_LT(tip_distance_mm("pinch_index", BigHandKeypoint::kITIP), 20.0);
  EXPECT_LT(tip_distance_mm("pinch_middle", BigHandKeypoint::kMTIP), 20.0);
  EXPECT_LT(tip_distance_mm("tripod", BigHandKeypoint::kITIP), 20.0);
  EXPECT_LT(tip_distance_mm("tripod", BigHandKeypoint::kMTIP), 20.0);
  EXPECT_GT(tip_distance_mm("open", BigHandKeypoint::kITIP), 80.0);
}

// Inter-finger correlation from the noise model alone: one prototype, no blending.
TEST(PoseSamplerTest, NeighbouringFingersAreCorrelated) {
  PoseSamplerConfig config;
  std::fill(config.prototype_weights.begin(), config.prototype_weights.end(), 0.0);
  config.prototype_weights[pose_prototype_index("relaxed")] = 1.0;
  config.blend_probability = 0.0;
  std::vector<std::vector<double>> flexion(4);
  for (uint64_t i = 0; i < 4000; ++i) {
    const HandSample s = sample_hand(config, derive_sample_seed(2, 0, i));
    EXPECT_EQ(s.prototype, pose_prototype_index("relaxed"));
    for (int f = 0; f < 4; ++f) flexion[f].push_back(total_flexion(s.pose, static_cast<LongFinger>(f)));
  }
  for (int f = 0; f + 1 < 4; ++f) EXPECT_GT(correlation(flexion[f], flexion[f + 1]), 0.3) << f;
  // The AR(1) chain: index-pinky correlate less than neighbours.
  EXPECT_LT(correlation(flexion[0], flexion[3]), correlation(flexion[0], flexion[1]));
  // Without the correlated terms, the fingers are independent.
  config.curl_noise_rad = 0.0;
  config.neighbour_correlation = 0.0;
  for (auto& v : flexion) v.clear();
  for (uint64_t i = 0; i < 4000; ++i) {
    const HandSample s = sample_hand(config, derive_sample_seed(2, 1, i));
    for (int f = 0; f < 4; ++f) flexion[f].push_back(total_flexion(s.pose, static_cast<LongFinger>(f)));
  }
  for (int f = 0; f + 1 < 4; ++f) EXPECT_LT(std::abs(correlation(flexion[f], flexion[f + 1])), 0.1);
}

TEST(PoseSamplerTest, PrototypeWeightsAndBlendingAreHonoured) {
  PoseSamplerConfig config;
  std::fill(config.prototype_weights.begin(), config.prototype_weights.end(), 0.0);
  config.prototype_weights[pose_prototype_index("fist")] = 3.0;
  config.prototype_weights[pose_prototype_index("open")] = 1.0;
  config.blend_probability = 0.5;
  int fist = 0, blended = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const HandSample s = sample_hand(config, derive_sample_seed(3, 0, i));
    ASSERT_TRUE(s.prototype == pose_prototype_index("fist") || s.prototype == pose_prototype_index("open"));
    fist += s.prototype == pose_prototype_index("fist");
    if (s.blend_prototype >= 0) {
      ++blended;
      EXPECT_GE(s.blend_t, 0.0);
      EXPECT_LT(s.blend_t, 1.0);
    }
  }
  EXPECT_NEAR(fist / double(n), 0.75, 0.03);
  EXPECT_NEAR(blended / double(n), 0.5, 0.03);
}

TEST(PoseSamplerTest, ConfigIsReadStrictly) {
  const std::string yaml = R"(
prototypes: {fist: 2.0, hook: 0.0}
blend_probability: 0.1
finger_noise_rad: 0.2
wrist: {flexion_rad: [-0.1, 0.4], roll_rad: [0, 0]}
scale: [0.9, 1.1]
camera: {distance_m: 0.4, jitter: {distance_m: 0.02}}
)";
  const PoseSamplerConfig c = read_pose_sampler_config(ConfigReader::parse(yaml, "test.yaml"));
  EXPECT_EQ(c.prototype_weights[pose_prototype_index("fist")], 2.0);
  EXPECT_EQ(c.prototype_weights[pose_prototype_index("hook")], 0.0);
  EXPECT_EQ(c.prototype_weights[pose_prototype_index("open")], 1.0);
  EXPECT_EQ(c.blend_probability, 0.1);
  EXPECT_EQ(c.finger_noise_rad, 0.2);
  EXPECT_EQ(c.wrist_flexion_rad.lower, -0.1);
  EXPECT_EQ(c.wrist_deviation_rad.upper, PoseSamplerConfig{}.wrist_deviation_rad.upper);
  EXPECT_EQ(c.scale.upper, 1.1);
  EXPECT_EQ(c.camera_nominal.distance_m, 0.4);
  EXPECT_EQ(c.camera_distance_jitter_m, 0.02);

  auto error_of = [](const std::string& text) -> std::string {
    try {
      read_pose_sampler_config(ConfigReader::parse(text, "test.yaml"));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  std::string e = error_of("prototypes: {fisst: 1.0}");
  EXPECT_NE(e.find("did you mean 'fist'"), std::string::npos) << e;
  e = error_of("blend_probabilty: 0.2");
  EXPECT_NE(e.find("did you mean 'blend_probability'"), std::string::npos) << e;
  e = error_of("scale: [0.5, 1.0]");
  EXPECT_NE(e.find("scale"), std::string::npos) << e;
  e = error_of("wrist: {flexion_rad: [0.5, 0.1]}");
  EXPECT_NE(e.find("lower <= upper"), std::string::npos) << e;
  e = error_of("neighbour_correlation: 1.0");
  EXPECT_NE(e.find("neighbour_correlation"), std::string::npos) << e;
  e = error_of("prototypes: {open: 0, flat: 0, fist: 0, point: 0, pinch_index: 0, pinch_middle: 0, "
               "tripod: 0, power: 0, lateral: 0, spherical: 0, hook: 0, two: 0, thumbs_up: 0, "
               "relaxed: 0}");
  EXPECT_NE(e.find("every prototype weight is 0"), std::string::npos) << e;
}

}  // namespace
}  // namespace transteleop
