#include "render/sensor_noise.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "render/error.h"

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

void sensor_noise_masks(const SensorNoiseOptions& o, const CameraIntrinsics& k, cv::Point origin_px,
                        const cv::Mat1f& depth, cv::Mat1b* edge_mask, cv::Mat1b* grazing_mask) {
  TT_CHECK(edge_mask && grazing_mask);
  const int rows = depth.rows, cols = depth.cols;
  const float gap = static_cast<float>(o.edge_gap_mm);
  const double cos_limit = std::cos(o.grazing_angle_rad);
  // (a, b) of the ray (a, b, 1) through pixel (c, r): a = (origin.x + c - cx) / fx, etc.
  const double inv_fx = 1.0 / k.fx_px, inv_fy = 1.0 / k.fy_px;
  cv::Mat1b discontinuity(rows, cols, uchar{0});
  grazing_mask->create(rows, cols);
  grazing_mask->setTo(0);
  for (int r = 0; r < rows; ++r) {
    const float* row = depth.ptr<float>(r);
    const float* up = r > 0 ? depth.ptr<float>(r - 1) : nullptr;
    const float* down = r + 1 < rows ? depth.ptr<float>(r + 1) : nullptr;
    uchar* disc = discontinuity.ptr<uchar>(r);
    uchar* graze = grazing_mask->ptr<uchar>(r);
    const double b = (origin_px.y + r - k.cy_px) * inv_fy;
    for (int c = 0; c < cols; ++c) {
      const float d = row[c];
      if (!foreground(d)) continue;
      // A 4-neighbour inside the image that is background or across a depth gap breaks the surface.
      auto breaks = [&](const float* e) { return e && (!foreground(*e) || std::abs(*e - d) > gap); };
      const float* l = c > 0 ? row + c - 1 : nullptr;
      const float* rt = c + 1 < cols ? row + c + 1 : nullptr;
      const float* u = up ? up + c : nullptr;
      const float* dn = down ? down + c : nullptr;
      if (breaks(l) || breaks(rt) || breaks(u) || breaks(dn)) {
        disc[c] = 255;
        continue;
      }
      if (!l || !rt || !u || !dn) continue;  // no central differences at the image border
      // Grazing: P(c, r) = z (a, b, 1). With the central differences
      //   du = P(c+1) - P(c-1) = (a_r zr - a_l zl, b (zr - zl), zr - zl),
      //   dv = P(r+1) - P(r-1) = (a (zd - zu), b_d zd - b_u zu, zd - zu),
      // n = du x dv and cos = |n . P| / (|n| |P|), with P taken as the ray (a, b, 1).
      const double a = (origin_px.x + c - k.cx_px) * inv_fx;
      const double zl = *l, zr = *rt, zu = *u, zd = *dn;
      const double du_x = (a + inv_fx) * zr - (a - inv_fx) * zl, du_y = b * (zr - zl), du_z = zr - zl;
      const double dv_x = a * (zd - zu), dv_y = (b + inv_fy) * zd - (b - inv_fy) * zu, dv_z = zd - zu;
      const double n_x = du_y * dv_z - du_z * dv_y;
      const double n_y = du_z * dv_x - du_x * dv_z;
      const double n_z = du_x * dv_y - du_y * dv_x;
      const double dot = n_x * a + n_y * b + n_z;
      const double norms2 = (n_x * n_x + n_y * n_y + n_z * n_z) * (a * a + b * b + 1.0);
      // |dot| / sqrt(norms2) < cos_limit, squared to avoid the root.
      if (norms2 > 0.0 && dot * dot < cos_limit * cos_limit * norms2) graze[c] = 255;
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

void apply_sensor_noise(const SensorNoiseOptions& o, const CameraIntrinsics& k, cv::Point origin_px,
                        std::mt19937_64* rng, cv::Mat1f* depth_mm) {
  TT_CHECK(rng && depth_mm);
  validate_sensor_noise(o);
  validate_intrinsics(k, "apply_sensor_noise intrinsics");
  cv::Mat1f& depth = *depth_mm;
  if (depth.empty()) throw Error("apply_sensor_noise: the depth image is empty");

  cv::Mat1b edge, grazing;
  sensor_noise_masks(o, k, origin_px, depth, &edge, &grazing);

  // 2-3: Gaussian noise, then quantization, over the foreground in raster order; the foreground
  // list (clean) also serves the holes.
  std::vector<int> foreground_index;
  foreground_index.reserve(depth.total());
  NormalSource normal(rng);
  const double inverse_step = o.quantization_quadratic_mm_per_m2 * 1e-6;  // 1/mm
  for (int r = 0; r < depth.rows; ++r) {
    float* row = depth.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const float clean = row[c];
      if (!foreground(clean)) continue;
      foreground_index.push_back(r * depth.cols + c);
      const double z_m = 1e-3 * clean;
      const double sigma_mm = o.sigma_min_mm + o.sigma_quadratic_mm_per_m2 * z_m * z_m;
      double noisy = clean + sigma_mm * normal.next();
      // Disparity grid: 1/z on multiples of delta (1/mm), delta = step_at_1m / (1000 mm)^2, so
      // the depth step there is z^2 delta = step_at_1m * z_m^2.
      if (inverse_step > 0.0 && noisy > 0.0)
        noisy = 1.0 / (std::max(1.0, std::round(1.0 / (noisy * inverse_step))) * inverse_step);
      if (o.quantization_mm > 0.0) noisy = std::round(noisy / o.quantization_mm) * o.quantization_mm;
      // Noise never turns a surface into background: the smallest reading is one step (or 1 mm).
      row[c] = static_cast<float>(std::max(noisy, o.quantization_mm > 0.0 ? o.quantization_mm : 1.0));
    }
  }

  // 4: dropout at edges and grazing angles.
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c) {
      if (edge(r, c) && uniform01(rng) < o.edge_dropout_probability) {
        depth(r, c) = 0.0f;
        continue;
      }
      if (grazing(r, c) && uniform01(rng) < o.grazing_dropout_probability) depth(r, c) = 0.0f;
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
}

void apply_sensor_noise(const SensorNoiseOptions& options, const CameraIntrinsics& intrinsics,
                        cv::Point origin_px, uint64_t seed, cv::Mat1f* depth_mm) {
  std::mt19937_64 rng(seed);
  apply_sensor_noise(options, intrinsics, origin_px, &rng, depth_mm);
}

}  // namespace transteleop
