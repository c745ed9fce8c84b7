#include "render/sensor_noise.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"

namespace transteleop {
namespace {

// Uniform in [0, 1) from the top 53 bits of one engine output.
double uniform01(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

// Standard normals by Marsaglia's polar method (Box-Muller without the trigonometry): a point
// uniform in the unit disc (rejection, ~21% of draws) gives two independent normals.
class NormalSource {
 public:
  explicit NormalSource(std::mt19937_64* rng) : rng_(rng) {}
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    // Both coordinates from one engine output: two 24-bit uniforms (float resolution is plenty
    // for a noise model), halving the engine calls.
    double x, y, s;
    do {
      const uint64_t bits = (*rng_)();
      x = static_cast<double>(bits >> 40) * 0x1.0p-23 - 1.0;
      y = static_cast<double>((bits >> 16) & 0xFFFFFFu) * 0x1.0p-23 - 1.0;
      s = x * x + y * y;
    } while (s >= 1.0 || s == 0.0);
    const double scale = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = y * scale;
    has_spare_ = true;
    return x * scale;
  }

 private:
  std::mt19937_64* rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Poisson(mean) by Knuth's product of uniforms (fine for the small means used here).
int poisson(double mean, std::mt19937_64* rng) {
  if (mean <= 0.0) return 0;
  const double limit = std::exp(-mean);
  int k = 0;
  double product = uniform01(rng);
  while (product > limit && k < 1000) {
    ++k;
    product *= uniform01(rng);
  }
  return k;
}

bool foreground(float d) { return d > 0.0f && std::isfinite(d); }

void require(bool ok, const char* field, double value, const char* expected) {
  if (!ok)
    throw Error(str("SensorNoiseOptions: ", field, " must be ", expected, ", found ", value));
}

}  // namespace

void validate_sensor_noise(const SensorNoiseOptions& o) {
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  auto probability = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  require(finite_nonneg(o.sigma_min_mm), "sigma_min_mm", o.sigma_min_mm, "finite and >= 0");
  require(finite_nonneg(o.sigma_quadratic_mm_per_m2), "sigma_quadratic_mm_per_m2",
          o.sigma_quadratic_mm_per_m2, "finite and >= 0");
  require(finite_nonneg(o.quantization_mm), "quantization_mm", o.quantization_mm, "finite and >= 0");
  require(finite_nonneg(o.quantization_quadratic_mm_per_m2), "quantization_quadratic_mm_per_m2",
          o.quantization_quadratic_mm_per_m2, "finite and >= 0");
  require(std::isfinite(o.edge_gap_mm) && o.edge_gap_mm > 0.0, "edge_gap_mm", o.edge_gap_mm,
          "finite and > 0");
  require(o.edge_band_px >= 0, "edge_band_px", o.edge_band_px, ">= 0");
  require(probability(o.edge_dropout_probability), "edge_dropout_probability",
          o.edge_dropout_probability, "in [0, 1]");
  require(std::isfinite(o.grazing_angle_rad) && o.grazing_angle_rad > 0.0 &&
              o.grazing_angle_rad <= M_PI / 2,
          "grazing_angle_rad", o.grazing_angle_rad, "in (0, pi/2]");
  require(probability(o.grazing_dropout_probability), "grazing_dropout_probability",
          o.grazing_dropout_probability, "in [0, 1]");
  require(finite_nonneg(o.holes_mean) && o.holes_mean <= 100.0, "holes_mean", o.holes_mean,
          "in [0, 100]");
  require(o.hole_radius_min_px >= 0, "hole_radius_min_px", o.hole_radius_min_px, ">= 0");
  require(o.hole_radius_max_px >= o.hole_radius_min_px, "hole_radius_max_px",
          o.hole_radius_max_px, ">= hole_radius_min_px");
}

namespace {

// std::round (half away from zero), inline and branch-free (the fraction is random, a branch on
// it mispredicts half the time): x - trunc(x) is exact in double, so this is the same value as
// std::round for every x.
inline double round_half_away(double x) {
  const double t = std::trunc(x);
  return t + std::copysign(static_cast<double>(std::abs(x - t) >= 0.5), x);
}

// Step 1, plus the clean foreground's pixel indices (r * cols + c) in raster order. Border pixels
// (no 4-neighbour on some side) test only the neighbours they have and never graze.
void masks_and_foreground(const SensorNoiseOptions& o, const CameraIntrinsics& k, cv::Point origin_px,
                          const cv::Mat1f& depth, cv::Mat1b* edge_mask, cv::Mat1b* grazing_mask,
                          std::vector<int>* foreground_index) {
  const int rows = depth.rows, cols = depth.cols;
  const float gap = static_cast<float>(o.edge_gap_mm);
  const double cos_limit = std::cos(o.grazing_angle_rad);
  const double cos2 = cos_limit * cos_limit;
  // (a, b) of the ray (a, b, 1) through pixel (c, r): a = (origin.x + c - cx) / fx, etc.
  const double inv_fx = 1.0 / k.fx_px, inv_fy = 1.0 / k.fy_px;
  cv::Mat1b discontinuity(rows, cols, uchar{0});
  grazing_mask->create(rows, cols);
  grazing_mask->setTo(0);
  if (foreground_index) foreground_index->clear();
  for (int r = 0; r < rows; ++r) {
    const float* row = depth.ptr<float>(r);
    const float* up = r > 0 ? depth.ptr<float>(r - 1) : nullptr;
    const float* down = r + 1 < rows ? depth.ptr<float>(r + 1) : nullptr;
    uchar* disc = discontinuity.ptr<uchar>(r);
    uchar* graze = grazing_mask->ptr<uchar>(r);
    const double b = (origin_px.y + r - k.cy_px) * inv_fy;
    const bool inner_row = up && down;
    for (int c = 0; c < cols; ++c) {
      const float d = row[c];
      if (!foreground(d)) continue;
      if (foreground_index) foreground_index->push_back(r * cols + c);
      // A 4-neighbour inside the image that is background or across a depth gap breaks the surface.
      auto breaks = [&](float e) { return !foreground(e) || std::abs(e - d) > gap; };
      if (inner_row && c > 0 && c + 1 < cols) {
        const float zl_f = row[c - 1], zr_f = row[c + 1], zu_f = up[c], zd_f = down[c];
        if (breaks(zl_f) || breaks(zr_f) || breaks(zu_f) || breaks(zd_f)) {
          disc[c] = 255;
          continue;
        }
        // Grazing: P(c, r) = z (a, b, 1). With the central differences
        //   du = P(c+1) - P(c-1) = (a_r zr - a_l zl, b (zr - zl), zr - zl),
        //   dv = P(r+1) - P(r-1) = (a (zd - zu), b_d zd - b_u zu, zd - zu),
        // n = du x dv and cos = |n . P| / (|n| |P|), with P taken as the ray (a, b, 1).
        const double a = (origin_px.x + c - k.cx_px) * inv_fx;
        const double zl = zl_f, zr = zr_f, zu = zu_f, zd = zd_f;
        const double du_x = (a + inv_fx) * zr - (a - inv_fx) * zl, du_y = b * (zr - zl), du_z = zr - zl;
        const double dv_x = a * (zd - zu), dv_y = (b + inv_fy) * zd - (b - inv_fy) * zu, dv_z = zd - zu;
        const double n_x = du_y * dv_z - du_z * dv_y;
        const double n_y = du_z * dv_x - du_x * dv_z;
        const double n_z = du_x * dv_y - du_y * dv_x;
        const double dot = n_x * a + n_y * b + n_z;
        const double norms2 = (n_x * n_x + n_y * n_y + n_z * n_z) * (a * a + b * b + 1.0);
        // |dot| / sqrt(norms2) < cos_limit, squared to avoid the root.
        if (norms2 > 0.0 && dot * dot < cos2 * norms2) graze[c] = 255;
        continue;
      }
      // Border pixel: the neighbours it has; no central differences.
      if ((c > 0 && breaks(row[c - 1])) || (c + 1 < cols && breaks(row[c + 1])) ||
          (up && breaks(up[c])) || (down && breaks(down[c])))
        disc[c] = 255;
    }
  }
  // Edge band: within edge_band_px - 1 (Chebyshev) of a discontinuity pixel, foreground only.
  if (o.edge_band_px <= 0) {
    *edge_mask = cv::Mat1b(rows, cols, uchar{0});
  } else if (o.edge_band_px == 1) {
    *edge_mask = discontinuity;
  } else {
    const int size = 2 * (o.edge_band_px - 1) + 1;
    cv::dilate(discontinuity, *edge_mask, cv::getStructuringElement(cv::MORPH_RECT, {size, size}));
    for (int r = 0; r < rows; ++r) {
      const float* row = depth.ptr<float>(r);
      uchar* e = edge_mask->ptr<uchar>(r);
      for (int c = 0; c < cols; ++c)
        if (!foreground(row[c])) e[c] = 0;
    }
  }
}

}  // namespace

void sensor_noise_masks(const SensorNoiseOptions& o, const CameraIntrinsics& k, cv::Point origin_px,
                        const cv::Mat1f& depth, cv::Mat1b* edge_mask, cv::Mat1b* grazing_mask) {
  TT_CHECK(edge_mask && grazing_mask);
  masks_and_foreground(o, k, origin_px, depth, edge_mask, grazing_mask, nullptr);
}

void apply_sensor_noise(const SensorNoiseOptions& o, const CameraIntrinsics& k, cv::Point origin_px,
                        std::mt19937_64* rng, cv::Mat1f* depth_mm) {
  TT_CHECK(rng && depth_mm);
  validate_sensor_noise(o);
  validate_intrinsics(k, "apply_sensor_noise intrinsics");
  if (depth_mm->empty()) throw Error("apply_sensor_noise: the depth image is empty");
  // The steps index pixels as r * cols + c: a window of a larger image is worked on as a copy.
  const bool in_place = depth_mm->isContinuous();
  cv::Mat1f copy = in_place ? cv::Mat1f() : depth_mm->clone();
  cv::Mat1f& depth = in_place ? *depth_mm : copy;

  // 1: masks, and the clean foreground in raster order (every later step visits only it: the
  // noise, the dropout (edge and grazing pixels are foreground) and the holes' centres).
  cv::Mat1b edge, grazing;
  std::vector<int> foreground_index;
  foreground_index.reserve(depth.total() / 2);
  masks_and_foreground(o, k, origin_px, depth, &edge, &grazing, &foreground_index);

  // 2-3: Gaussian noise, then quantization, over the foreground in raster order.
  NormalSource normal(rng);
  const double inverse_step = o.quantization_quadratic_mm_per_m2 * 1e-6;  // 1/mm
  const double floor_mm = o.quantization_mm > 0.0 ? o.quantization_mm : 1.0;
  float* pixels = depth.ptr<float>(0);
  for (const int i : foreground_index) {
    const float clean = pixels[i];
    const double z_m = 1e-3 * clean;
    const double sigma_mm = o.sigma_min_mm + o.sigma_quadratic_mm_per_m2 * z_m * z_m;
    double noisy = clean + sigma_mm * normal.next();
    // Disparity grid: 1/z on multiples of delta (1/mm), delta = step_at_1m / (1000 mm)^2, so
    // the depth step there is z^2 delta = step_at_1m * z_m^2.
    if (inverse_step > 0.0 && noisy > 0.0)
      noisy = 1.0 / (std::max(1.0, round_half_away(1.0 / (noisy * inverse_step))) * inverse_step);
    if (o.quantization_mm > 0.0) noisy = round_half_away(noisy / o.quantization_mm) * o.quantization_mm;
    // Noise never turns a surface into background: the smallest reading is one step (or 1 mm).
    pixels[i] = static_cast<float>(std::max(noisy, floor_mm));
  }

  // 4: dropout at edges and grazing angles (raster order; both masks are foreground-only).
  const uchar* edge_p = edge.ptr<uchar>(0);
  const uchar* grazing_p = grazing.ptr<uchar>(0);
  TT_CHECK(edge.isContinuous() && grazing.isContinuous());
  for (const int i : foreground_index) {
    if (edge_p[i] && uniform01(rng) < o.edge_dropout_probability) {
      pixels[i] = 0.0f;
      continue;
    }
    if (grazing_p[i] && uniform01(rng) < o.grazing_dropout_probability) pixels[i] = 0.0f;
  }

  // 5: holes.
  if (!foreground_index.empty()) {
    const int holes = poisson(o.holes_mean, rng);
    const int radius_choices = o.hole_radius_max_px - o.hole_radius_min_px + 1;
    for (int h = 0; h < holes; ++h) {
      const size_t pick = std::min(foreground_index.size() - 1,
                                   static_cast<size_t>(uniform01(rng) * foreground_index.size()));
      const int centre = foreground_index[pick];
      const int radius = o.hole_radius_min_px +
                         std::min(radius_choices - 1, static_cast<int>(uniform01(rng) * radius_choices));
      const int cr = centre / depth.cols, cc = centre % depth.cols;
      for (int r = std::max(0, cr - radius); r <= std::min(depth.rows - 1, cr + radius); ++r)
        for (int c = std::max(0, cc - radius); c <= std::min(depth.cols - 1, cc + radius); ++c)
          if ((r - cr) * (r - cr) + (c - cc) * (c - cc) <= radius * radius) depth(r, c) = 0.0f;
    }
  }
  if (!in_place) copy.copyTo(*depth_mm);  // into the caller's window (same size and type)
}

void apply_sensor_noise(const SensorNoiseOptions& options, const CameraIntrinsics& intrinsics,
                        cv::Point origin_px, uint64_t seed, cv::Mat1f* depth_mm) {
  std::mt19937_64 rng(seed);
  apply_sensor_noise(options, intrinsics, origin_px, &rng, depth_mm);
}

}  // namespace transteleop
