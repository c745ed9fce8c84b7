// The synthetic human pose source: natural hand poses drawn from a mixture of grasp-like
// prototypes (open, flat, fist, point, pinches, tripod, power grasp, lateral, ...), blended and
// perturbed with inter-finger-correlated noise, in a random orientation relative to the forearm
// (which carries the camera), with a random hand scale and a jittered camera mount.
//
// Determinism: sample_hand(config, seed) is a pure function of its arguments. It draws from its
// own std::mt19937_64 (fully specified by the standard) through project-made uniform and normal
// transforms (std::*_distribution differ between standard libraries), so the same seed gives the
// same pose with any thread count. derive_sample_seed(config seed, shard, index) gives every
// sample of a sharded run its own seed.
//
// One sample:
//   1. prototype A ~ prototype_weights; with probability blend_probability also B (another
//      prototype, same weights) and t ~ U(0, 1): angles = (1 - t) A + t B, else angles = A.
//   2. flexion noise, correlated between fingers: c ~ N(0, 1) common to the four long fingers,
//      z_index ~ N(0, 1), z_f = rho z_(f-1) + sqrt(1 - rho^2) e_f toward the pinky (an AR(1)
//      chain: neighbouring fingers correlate by rho, fingers two apart by rho^2); finger f's MCP
//      and PIP flexion get  curl_noise_rad c + finger_noise_rad z_f  (and DIP 2/3 of it), plus
//      joint_noise_rad N(0, 1) per joint. Abductions get abduction_noise_rad N(0, 1), the four
//      thumb DoFs thumb_noise_rad N(0, 1).
//   3. long-finger MCP flexion below min_mcp_flexion_rad is reflected above it; then everything
//      is clamped into the anatomical limits (hand_pose.h).
//   4. wrist: flexion, deviation, roll ~ uniform in their ranges (see HandSample).
//   5. scale ~ U(scale range); camera mount = nominal + U(-jitter, jitter) per parameter.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "render/camera.h"
#include "render/hand_pose.h"

namespace transteleop {

struct PosePrototype {
  std::string name;
  std::array<double, kNumHandDofs> angles_rad{};  // HandDof order, DIP included; within limits
};

// The built-in prototypes, in a fixed order (their index is what HandSample records):
// open, flat, fist, point, pinch_index (thumb-index tip pinch), pinch_middle (thumb-middle),
// tripod, power (cylindrical power grasp), lateral (key pinch), spherical, hook, two (V sign),
// thumbs_up, relaxed.
const std::vector<PosePrototype>& pose_prototypes();
// Index of a prototype by name; Error naming the closest valid name otherwise.
int pose_prototype_index(const std::string& name);

struct ValueRange {
  double lower = 0.0;
  double upper = 0.0;
};

struct PoseSamplerConfig {
  // Relative weight per prototype, pose_prototypes() order; default all 1. Zero excludes one.
  std::vector<double> prototype_weights = std::vector<double>(pose_prototypes().size(), 1.0);
  double blend_probability = 0.4;
  double curl_noise_rad = 0.10;        // common to the four long fingers
  double finger_noise_rad = 0.15;      // per finger, correlated along the hand by rho
  double neighbour_correlation = 0.6;  // rho in [0, 1)
  double joint_noise_rad = 0.06;       // independent per flexion joint
  double abduction_noise_rad = 0.05;
  double thumb_noise_rad = 0.10;
  // The least MCP flexion of the long fingers after the noise (a flexion below it is reflected
  // above it): the anatomical range goes to -0.35 rad (hyperextension), but relaxed hands are
  // rarely hyperextended and robot hands rarely can be (the Shadow's J3 starts at 0).
  double min_mcp_flexion_rad = -0.05;
  // Hand orientation relative to the forearm, radians (see HandSample for the axes).
  ValueRange wrist_flexion_rad{-0.5, 0.5};
  ValueRange wrist_deviation_rad{-0.25, 0.25};
  ValueRange wrist_roll_rad{-0.3, 0.3};
  ValueRange scale{kMinHandScale, kMaxHandScale};
  // The camera mount (camera.h) and its jitter: each parameter uniform in nominal +- jitter.
  ForearmCameraMount camera_nominal;
  double camera_distance_jitter_m = 0.04;
  double camera_elevation_jitter_rad = 0.15;
  double camera_azimuth_jitter_rad = 0.15;
  double camera_roll_jitter_rad = 0.10;
  double camera_target_jitter_m = 0.01;  // per axis
};

// Reads a `pose_sampler` section of a dataset config; absent keys keep the defaults above:
//   prototypes: {open: 1.0, fist: 2.0, ...}      # weights by name; unnamed ones keep 1
//   blend_probability, curl_noise_rad, finger_noise_rad, neighbour_correlation,
//   joint_noise_rad, abduction_noise_rad, thumb_noise_rad, min_mcp_flexion_rad: numbers
//   wrist: {flexion_rad: [lo, hi], deviation_rad: [lo, hi], roll_rad: [lo, hi]}
//   scale: [lo, hi]
//   camera: {distance_m, elevation_rad, azimuth_rad, roll_rad, target_m: [x, y, z],
//            jitter: {distance_m, elevation_rad, azimuth_rad, roll_rad, target_m}}
// Calls finish() on every section it reads. Throws Error for unknown keys or prototype names (closest valid name given), a range
// with lower > upper, a scale outside [kMinHandScale, kMaxHandScale], a negative noise or weight,
// all weights zero, a correlation outside [0, 1) or a probability outside [0, 1].
PoseSamplerConfig read_pose_sampler_config(ConfigReader reader);
// The checks above on a config built in code.
void validate_pose_sampler_config(const PoseSamplerConfig& config);

struct HandSample {
  // Angles (DIP explicit: couple_dip_to_pip = false), scale, and T_world_wrist = the hand's
  // wrist frame (hand_pose.h: +z distal, +y palmar, +x toward the little finger of a right hand)
  // in the forearm frame F, the wrist frame at zero wrist angles:
  //   T_world_wrist = Rz(roll) * Ry(-deviation) * Rx(-flexion),  translation 0,
  // flexion > 0 bends the hand toward the palm, deviation > 0 toward the thumb (radial) for a
  // right hand, roll > 0 turns it about the distal axis (z).
  HandPose pose;
  double wrist_flexion_rad = 0.0, wrist_deviation_rad = 0.0, wrist_roll_rad = 0.0;
  // The jittered camera mount; the camera is fixed to the forearm, so it is relative to F.
  ForearmCameraMount camera_mount;
  int prototype = 0;         // pose_prototypes() index
  int blend_prototype = -1;  // -1 when not blended
  double blend_t = 0.0;      // weight of blend_prototype
};

// Throws Error for an invalid config (validate_pose_sampler_config).
HandSample sample_hand(const PoseSamplerConfig& config, uint64_t seed);

// The prototype's angles with no noise, identity wrist, scale 1.
HandPose prototype_pose(int prototype_index);

// A well-mixed 64-bit seed for sample `index` of shard `shard` of a run seeded `config_seed`
// (splitmix64 over the three words): neighbouring indices give unrelated streams.
uint64_t derive_sample_seed(uint64_t config_seed, uint64_t shard, uint64_t index);

}  // namespace transteleop
