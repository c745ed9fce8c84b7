#include "train/data/augment.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/error.h"
#include "dataset/sample.h"
#include "train/data/seeding.h"

namespace transteleop {

namespace {
constexpr int kN = kPairCropSizePx;
constexpr uint64_t kAugmentTag = 0x4155474D454E54ull;  // "AUGMENT"
}  // namespace

uint64_t augment_seed(uint64_t seed, int64_t epoch, int64_t position) {
  return mix_seed(seed ^ kAugmentTag, uint64_t(epoch), uint64_t(position));
}

AugmentDraw augment_draw(const AugmentOptions& options, uint64_t sample_seed) {
  TT_CHECK(options.rotation_range_deg >= 0.0 && options.rotation_range_deg <= 180.0,
           "rotation range ", options.rotation_range_deg, " deg, expected [0, 180]");
  AugmentDraw d;
  const double range_rad = options.rotation_range_deg * std::numbers::pi / 180.0;
  d.angle_rad = range_rad * (2.0 * unit_interval(mix_seed(sample_seed, 1)) - 1.0);
  d.jitter_unit = unit_interval(mix_seed(sample_seed, 2));
  return d;
}

void rotate_crop(const float* in, double angle_rad, float* out) {
  if (angle_rad == 0.0) {
    std::memcpy(out, in, sizeof(float) * kN * kN);
    return;
  }
  // q = c + R(-a) (p - c): q_u = c + cos a (u - c) + sin a (v - c), q_v = c - sin a (u - c) + cos a (v - c).
  const double c = 0.5 * (kN - 1), ca = std::cos(angle_rad), sa = std::sin(angle_rad);
  for (int v = 0; v < kN; ++v) {
    const double dv = v - c;
    for (int u = 0; u < kN; ++u) {
      const double du = u - c;
      const double qu = std::floor(c + ca * du + sa * dv + 0.5);
      const double qv = std::floor(c - sa * du + ca * dv + 0.5);
      const bool inside = qu >= 0 && qu < kN && qv >= 0 && qv < kN;
      out[v * kN + u] = inside ? in[int(qv) * kN + int(qu)] : 1.0f;
    }
  }
}

float jitter_foreground(double jitter_unit, float* crop) {
  float lo = 1.0f, hi = -1.0f;
  for (int i = 0; i < kN * kN; ++i) {
    if (crop[i] < 1.0f) {
      lo = std::min(lo, crop[i]);
      hi = std::max(hi, crop[i]);
    }
  }
  if (lo > hi) return 0.0f;  // no foreground
  // Offsets t with lo + t >= -1 and hi + t < 1.
  const double t_min = -1.0 - lo, t_max = 1.0 - hi;
  const float t = float(t_min + jitter_unit * (t_max - t_min));
  const float below_one = std::nextafter(1.0f, 0.0f);
  for (int i = 0; i < kN * kN; ++i)
    if (crop[i] < 1.0f) crop[i] = std::clamp(crop[i] + t, -1.0f, below_one);  // rounding only
  return t;
}

void augment_human(const float* human_in, const AugmentOptions& options, uint64_t sample_seed,
                   float* human_out) {
  const AugmentDraw d = augment_draw(options, sample_seed);
  rotate_crop(human_in, options.rotation ? d.angle_rad : 0.0, human_out);
  if (options.depth_jitter) jitter_foreground(d.jitter_unit, human_out);
}

}  // namespace transteleop
