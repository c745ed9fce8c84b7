#include "dataset/pose_sampler.h"

#include <cmath>
#include <numbers>
#include <random>

#include "core/error.h"
#include "core/text_match.h"

namespace transteleop {
namespace {

// A finger's (MCP flexion, MCP abduction, PIP flexion, DIP flexion) and the thumb's (CMC
// flexion, CMC abduction, MCP flexion, IP flexion), radians, hand_pose.h signs.
struct Finger {
  double a, b, c, d;
};

PosePrototype make(const char* name, Finger thumb, Finger index, Finger middle, Finger ring,
                   Finger pinky) {
  PosePrototype p;
  p.name = name;
  p.angles_rad = {thumb.a, thumb.b, thumb.c, thumb.d,  index.a, index.b, index.c, index.d,
                  middle.a, middle.b, middle.c, middle.d, ring.a, ring.b, ring.c, ring.d,
                  pinky.a, pinky.b, pinky.c, pinky.d};
  return p;
}

// The prototypes. Fingers in a curled pose have DIP about 2/3 PIP (the tendon coupling of a free
// finger); pinches and the tripod oppose the thumb pad to the finger pads (CMC flexion and
// abduction both up), the lateral pinch puts it against the side of the curled index finger.
std::vector<PosePrototype> build_prototypes() {
  const Finger curled{1.45, 0.0, 1.65, 1.05};
  return {
      make("open", {0.00, 0.40, 0.10, 0.10}, {0.10, 0.15, 0.10, 0.07}, {0.10, 0.00, 0.10, 0.07},
           {0.10, 0.10, 0.10, 0.07}, {0.10, 0.25, 0.10, 0.07}),
      make("flat", {-0.10, 0.00, 0.00, 0.00}, {0.00, -0.05, 0.00, 0.00}, {0.00, 0.00, 0.00, 0.00},
           {0.00, -0.05, 0.00, 0.00}, {0.00, -0.05, 0.00, 0.00}),
      make("fist", {0.55, 0.40, 0.35, 0.35}, {1.45, -0.05, 1.70, 1.10}, curled,
           {1.45, -0.05, 1.65, 1.05}, {1.45, -0.10, 1.60, 1.05}),
      make("point", {0.55, 0.40, 0.35, 0.35}, {0.05, 0.05, 0.05, 0.03}, curled, curled, curled),
      make("pinch_index", {0.60, 0.20, 0.00, 0.30}, {0.60, 0.00, 1.00, 0.60},
           {0.45, 0.00, 0.50, 0.30}, {0.40, 0.00, 0.45, 0.30}, {0.35, 0.10, 0.40, 0.25}),
      make("pinch_middle", {0.70, 0.30, 0.20, 0.40}, {0.30, 0.05, 0.30, 0.20},
           {0.90, 0.00, 0.80, 0.48}, {0.45, 0.00, 0.50, 0.30}, {0.40, 0.10, 0.45, 0.30}),
      make("tripod", {0.50, 0.40, 0.20, 0.50}, {1.00, -0.05, 0.70, 0.42}, {1.05, 0.05, 0.70, 0.42},
           {1.00, 0.00, 1.30, 0.80}, {1.00, 0.00, 1.30, 0.80}),
      make("power", {0.50, 0.50, 0.50, 0.30}, {0.80, 0.00, 1.20, 0.80}, {0.80, 0.00, 1.20, 0.80},
           {0.80, 0.00, 1.20, 0.80}, {0.80, 0.05, 1.20, 0.80}),
      make("lateral", {0.10, 0.00, 0.30, 0.30}, {0.90, 0.00, 1.40, 0.70}, {1.10, 0.00, 1.50, 0.90},
           {1.10, 0.00, 1.50, 0.90}, {1.10, 0.00, 1.50, 0.90}),
      make("spherical", {0.30, 0.60, 0.30, 0.20}, {0.50, 0.15, 0.60, 0.40}, {0.50, 0.00, 0.60, 0.40},
           {0.50, 0.10, 0.60, 0.40}, {0.50, 0.20, 0.60, 0.40}),
      make("hook", {0.00, 0.20, 0.00, 0.00}, {0.05, 0.00, 1.50, 1.00}, {0.05, 0.00, 1.50, 1.00},
           {0.05, 0.00, 1.50, 1.00}, {0.05, 0.00, 1.50, 1.00}),
      make("two", {0.55, 0.40, 0.35, 0.35}, {0.05, 0.25, 0.05, 0.03}, {0.05, -0.15, 0.05, 0.03},
           curled, curled),
      make("thumbs_up", {-0.20, 0.30, 0.00, 0.00}, {1.45, -0.05, 1.70, 1.10}, curled, curled,
           curled),
      make("relaxed", {0.20, 0.30, 0.20, 0.20}, {0.30, 0.05, 0.40, 0.25}, {0.35, 0.00, 0.45, 0.30},
           {0.40, 0.00, 0.50, 0.33}, {0.45, 0.10, 0.55, 0.37}),
  };
}

std::vector<std::string> prototype_names() {
  std::vector<std::string> names;
  for (const PosePrototype& p : pose_prototypes()) names.push_back(p.name);
  return names;
}

// Portable random numbers: std::mt19937_64 is specified bit for bit; these transforms are ours.
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1), 53 random bits
}
double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }
double uniform(std::mt19937_64& rng, const ValueRange& r) { return uniform(rng, r.lower, r.upper); }
// Box-Muller, one value per call (the second one is dropped to keep the draw order simple).
double normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

int draw_prototype(std::mt19937_64& rng, const std::vector<double>& weights, double total) {
  const double u = uniform01(rng) * total;
  double acc = 0.0;
  int last = 0;
  for (int i = 0; i < static_cast<int>(weights.size()); ++i) {
    if (weights[i] <= 0.0) continue;
    last = i;
    acc += weights[i];
    if (u < acc) return i;
  }
  return last;  // u within rounding of the total
}

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

ValueRange read_range(ConfigReader* reader, const std::string& key, const ValueRange& fallback) {
  if (!reader->has(key)) {
    reader->get<YAML::Node>(key, YAML::Node());
    return fallback;
  }
  const auto v = reader->get<std::vector<double>>(key, {});
  if (v.size() != 2) {
    throw Error(str(reader->where(), ": key '", key, "' expects [lower, upper], found ", v.size(),
                    " values"));
  }
  return {v[0], v[1]};
}

void check_range(const ValueRange& r, const char* name) {
  if (!std::isfinite(r.lower) || !std::isfinite(r.upper) || r.lower > r.upper) {
    throw Error(str("pose sampler: ", name, " range [", r.lower, ", ", r.upper,
                    "] must be finite with lower <= upper"));
  }
}

void check_nonnegative(double v, const char* name) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw Error(str("pose sampler: ", name, " must be >= 0, found ", v));
}

}  // namespace

const std::vector<PosePrototype>& pose_prototypes() {
  static const std::vector<PosePrototype> prototypes = build_prototypes();  // immutable table
  return prototypes;
}

int pose_prototype_index(const std::string& name) {
  const auto& prototypes = pose_prototypes();
  for (int i = 0; i < static_cast<int>(prototypes.size()); ++i)
    if (prototypes[i].name == name) return i;
  std::string all;
  for (const PosePrototype& p : prototypes) all += (all.empty() ? "" : ", ") + p.name;
  throw Error(str("unknown pose prototype '", name, "'", did_you_mean(name, prototype_names()),
                  "; valid: ", all));
}

void validate_pose_sampler_config(const PoseSamplerConfig& c) {
  if (c.prototype_weights.size() != pose_prototypes().size()) {
    throw Error(str("pose sampler: ", c.prototype_weights.size(), " prototype weights for ",
                    pose_prototypes().size(), " prototypes"));
  }
  double total = 0.0;
  for (size_t i = 0; i < c.prototype_weights.size(); ++i) {
    check_nonnegative(c.prototype_weights[i], pose_prototypes()[i].name.c_str());
    total += c.prototype_weights[i];
  }
  if (!(total > 0.0)) throw Error("pose sampler: every prototype weight is 0");
  if (!(c.blend_probability >= 0.0 && c.blend_probability <= 1.0))
    throw Error(str("pose sampler: blend_probability must be in [0, 1], found ", c.blend_probability));
  check_nonnegative(c.curl_noise_rad, "curl_noise_rad");
  check_nonnegative(c.finger_noise_rad, "finger_noise_rad");
  check_nonnegative(c.joint_noise_rad, "joint_noise_rad");
  check_nonnegative(c.abduction_noise_rad, "abduction_noise_rad");
  check_nonnegative(c.thumb_noise_rad, "thumb_noise_rad");
  if (!std::isfinite(c.min_mcp_flexion_rad) || c.min_mcp_flexion_rad < -0.35 ||
      c.min_mcp_flexion_rad > 1.0) {
    throw Error(str("pose sampler: min_mcp_flexion_rad must be in [-0.35, 1] (the MCP range ",
                    "starts at -0.35), found ", c.min_mcp_flexion_rad));
  }
  if (!(c.neighbour_correlation >= 0.0 && c.neighbour_correlation < 1.0)) {
    throw Error(str("pose sampler: neighbour_correlation must be in [0, 1), found ",
                    c.neighbour_correlation));
  }
  check_range(c.wrist_flexion_rad, "wrist flexion_rad");
  check_range(c.wrist_deviation_rad, "wrist deviation_rad");
  check_range(c.wrist_roll_rad, "wrist roll_rad");
  check_range(c.scale, "scale");
  if (c.scale.lower < kMinHandScale || c.scale.upper > kMaxHandScale) {
    throw Error(str("pose sampler: scale range [", c.scale.lower, ", ", c.scale.upper,
                    "] must lie within the hand model's [", kMinHandScale, ", ", kMaxHandScale, "]"));
  }
  validate_mount(c.camera_nominal);
  check_nonnegative(c.camera_distance_jitter_m, "camera jitter distance_m");
  check_nonnegative(c.camera_elevation_jitter_rad, "camera jitter elevation_rad");
  check_nonnegative(c.camera_azimuth_jitter_rad, "camera jitter azimuth_rad");
  check_nonnegative(c.camera_roll_jitter_rad, "camera jitter roll_rad");
  check_nonnegative(c.camera_target_jitter_m, "camera jitter target_m");
  if (c.camera_distance_jitter_m >= c.camera_nominal.distance_m) {
    throw Error(str("pose sampler: camera distance jitter ", c.camera_distance_jitter_m,
                    " m must be below the nominal distance ", c.camera_nominal.distance_m, " m"));
  }
}

PoseSamplerConfig read_pose_sampler_config(ConfigReader reader) {
  PoseSamplerConfig c;
  {
    ConfigReader weights = reader.section("prototypes");
    const auto& prototypes = pose_prototypes();
    for (size_t i = 0; i < prototypes.size(); ++i)
      c.prototype_weights[i] = weights.get<double>(prototypes[i].name, 1.0);
    weights.finish();
  }
  c.blend_probability = reader.get<double>("blend_probability", c.blend_probability);
  c.curl_noise_rad = reader.get<double>("curl_noise_rad", c.curl_noise_rad);
  c.finger_noise_rad = reader.get<double>("finger_noise_rad", c.finger_noise_rad);
  c.neighbour_correlation = reader.get<double>("neighbour_correlation", c.neighbour_correlation);
  c.joint_noise_rad = reader.get<double>("joint_noise_rad", c.joint_noise_rad);
  c.abduction_noise_rad = reader.get<double>("abduction_noise_rad", c.abduction_noise_rad);
  c.thumb_noise_rad = reader.get<double>("thumb_noise_rad", c.thumb_noise_rad);
  c.min_mcp_flexion_rad = reader.get<double>("min_mcp_flexion_rad", c.min_mcp_flexion_rad);
  {
    ConfigReader wrist = reader.section("wrist");
    c.wrist_flexion_rad = read_range(&wrist, "flexion_rad", c.wrist_flexion_rad);
    c.wrist_deviation_rad = read_range(&wrist, "deviation_rad", c.wrist_deviation_rad);
    c.wrist_roll_rad = read_range(&wrist, "roll_rad", c.wrist_roll_rad);
    wrist.finish();
  }
  c.scale = read_range(&reader, "scale", c.scale);
  {
    ConfigReader camera = reader.section("camera");
    ForearmCameraMount& m = c.camera_nominal;
    m.distance_m = camera.get<double>("distance_m", m.distance_m);
    m.elevation_rad = camera.get<double>("elevation_rad", m.elevation_rad);
    m.azimuth_rad = camera.get<double>("azimuth_rad", m.azimuth_rad);
    m.roll_rad = camera.get<double>("roll_rad", m.roll_rad);
    if (camera.has("target_m")) {
      const auto t = camera.get<std::vector<double>>("target_m", {});
      if (t.size() != 3)
        throw Error(str(camera.where(), ": key 'target_m' expects [x, y, z], found ", t.size(),
                        " values"));
      m.target_wrist_m = Eigen::Vector3d(t[0], t[1], t[2]);
    } else {
      camera.get<YAML::Node>("target_m", YAML::Node());
    }
    ConfigReader jitter = camera.section("jitter");
    c.camera_distance_jitter_m = jitter.get<double>("distance_m", c.camera_distance_jitter_m);
    c.camera_elevation_jitter_rad = jitter.get<double>("elevation_rad", c.camera_elevation_jitter_rad);
    c.camera_azimuth_jitter_rad = jitter.get<double>("azimuth_rad", c.camera_azimuth_jitter_rad);
    c.camera_roll_jitter_rad = jitter.get<double>("roll_rad", c.camera_roll_jitter_rad);
    c.camera_target_jitter_m = jitter.get<double>("target_m", c.camera_target_jitter_m);
    jitter.finish();
    camera.finish();
  }
  reader.finish();
  reader.check([&] { validate_pose_sampler_config(c); });
  return c;
}

HandPose prototype_pose(int prototype_index) {
  const auto& prototypes = pose_prototypes();
  TT_CHECK(prototype_index >= 0 && prototype_index < static_cast<int>(prototypes.size()),
           "prototype ", prototype_index, " out of range");
  HandPose pose;
  pose.angles_rad = prototypes[prototype_index].angles_rad;
  return pose;
}

HandSample sample_hand(const PoseSamplerConfig& config, uint64_t seed) {
  validate_pose_sampler_config(config);
  std::mt19937_64 rng(seed);
  const auto& prototypes = pose_prototypes();
  double total = 0.0;
  for (double w : config.prototype_weights) total += w;

  // 1. Prototype, optionally blended with a second one.
  HandSample sample;
  sample.prototype = draw_prototype(rng, config.prototype_weights, total);
  std::array<double, kNumHandDofs> angles = prototypes[sample.prototype].angles_rad;
  if (uniform01(rng) < config.blend_probability) {
    sample.blend_prototype = draw_prototype(rng, config.prototype_weights, total);
    sample.blend_t = uniform01(rng);
    const auto& other = prototypes[sample.blend_prototype].angles_rad;
    for (int i = 0; i < kNumHandDofs; ++i)
      angles[i] = (1.0 - sample.blend_t) * angles[i] + sample.blend_t * other[i];
  }

  // 2. Noise: a common curl, an AR(1) chain of finger curls index -> pinky, per-joint terms.
  const double rho = config.neighbour_correlation;
  const double curl = config.curl_noise_rad * normal(rng);
  double z = normal(rng);
  for (int f = 0; f < 4; ++f) {
    if (f > 0) z = rho * z + std::sqrt(1.0 - rho * rho) * normal(rng);
    const LongFinger finger = static_cast<LongFinger>(f);
    const double flex = curl + config.finger_noise_rad * z;
    angles[static_cast<int>(mcp_flexion_dof(finger))] += flex + config.joint_noise_rad * normal(rng);
    angles[static_cast<int>(pip_flexion_dof(finger))] += flex + config.joint_noise_rad * normal(rng);
    angles[static_cast<int>(dip_flexion_dof(finger))] +=
        kDipPerPipCoupling * flex + config.joint_noise_rad * normal(rng);
    angles[static_cast<int>(mcp_abduction_dof(finger))] += config.abduction_noise_rad * normal(rng);
  }
  for (int i = 0; i < 4; ++i) angles[i] += config.thumb_noise_rad * normal(rng);  // thumb DoFs

  // 3. Hyperextension reflected, then into the anatomical limits.
  for (int f = 0; f < 4; ++f) {
    double& mcp = angles[static_cast<int>(mcp_flexion_dof(static_cast<LongFinger>(f)))];
    if (mcp < config.min_mcp_flexion_rad) mcp = 2.0 * config.min_mcp_flexion_rad - mcp;
  }
  sample.pose.angles_rad = angles;
  sample.pose.couple_dip_to_pip = false;
  sample.pose.scale = uniform(rng, config.scale);
  clamp_hand_pose(&sample.pose);

  // 4. Wrist orientation relative to the forearm.
  sample.wrist_flexion_rad = uniform(rng, config.wrist_flexion_rad);
  sample.wrist_deviation_rad = uniform(rng, config.wrist_deviation_rad);
  sample.wrist_roll_rad = uniform(rng, config.wrist_roll_rad);
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(sample.wrist_roll_rad, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(-sample.wrist_deviation_rad, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(-sample.wrist_flexion_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  sample.pose.T_world_wrist = Eigen::Isometry3d::Identity();
  sample.pose.T_world_wrist.linear() = R;

  // 5. Camera mount jitter.
  ForearmCameraMount& m = sample.camera_mount;
  m = config.camera_nominal;
  m.distance_m += uniform(rng, -config.camera_distance_jitter_m, config.camera_distance_jitter_m);
  m.elevation_rad +=
      uniform(rng, -config.camera_elevation_jitter_rad, config.camera_elevation_jitter_rad);
  m.azimuth_rad += uniform(rng, -config.camera_azimuth_jitter_rad, config.camera_azimuth_jitter_rad);
  m.roll_rad += uniform(rng, -config.camera_roll_jitter_rad, config.camera_roll_jitter_rad);
  for (int i = 0; i < 3; ++i)
    m.target_wrist_m[i] += uniform(rng, -config.camera_target_jitter_m, config.camera_target_jitter_m);
  return sample;
}

uint64_t derive_sample_seed(uint64_t config_seed, uint64_t shard, uint64_t index) {
  return splitmix64(splitmix64(splitmix64(config_seed) ^ shard) ^ index);
}

}  // namespace transteleop
