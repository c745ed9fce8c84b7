#include "render/forearm.h"

#include <cmath>
#include <numbers>

#include "core/error.h"

namespace transteleop {
namespace {

constexpr int kDomeBands = 4;

}  // namespace

void validate_forearm_shape(const ForearmShape& s, const std::string& where) {
  const auto check = [&where](const char* field, double v) {
    if (!(std::isfinite(v) && v > 0.0))
      throw Error(str(where, ": ", field, " = ", v, ", expected a finite size > 0 (metres)"));
  };
  check("length_m", s.length_m);
  check("wrist_width_m", s.wrist_width_m);
  check("wrist_thickness_m", s.wrist_thickness_m);
  check("elbow_width_m", s.elbow_width_m);
  check("elbow_thickness_m", s.elbow_thickness_m);
  check("dome_m", s.dome_m);
}

void make_forearm_mesh(const ForearmShape& s, double scale, TriangleMesh* mesh, int segments,
                       int rings) {
  TT_CHECK(mesh != nullptr && segments >= 3 && rings >= 2 && scale > 0.0);
  mesh->vertices.clear();
  mesh->triangles.clear();
  // Sections from the dome's tip (an apex vertex) toward the elbow: dome bands at latitude
  // phi = k / bands * pi / 2 (the wrist section at k = bands), then the cone's rings. Section i
  // holds `segments` vertices; angle theta goes from +x toward +y.
  const double a_wrist = 0.5 * s.wrist_width_m, b_wrist = 0.5 * s.wrist_thickness_m;
  const double a_elbow = 0.5 * s.elbow_width_m, b_elbow = 0.5 * s.elbow_thickness_m;
  mesh->vertices.emplace_back(0.0f, 0.0f, float(scale * s.dome_m));  // apex
  const auto add_section = [&](double a, double b, double z) {
    for (int k = 0; k < segments; ++k) {
      const double theta = 2.0 * std::numbers::pi * k / segments;
      mesh->vertices.emplace_back(float(scale * a * std::cos(theta)),
                                  float(scale * b * std::sin(theta)), float(scale * z));
    }
  };
  for (int band = 1; band <= kDomeBands; ++band) {
    const double phi = 0.5 * std::numbers::pi * band / kDomeBands;  // 0 at the apex
    add_section(a_wrist * std::sin(phi), b_wrist * std::sin(phi), s.dome_m * std::cos(phi));
  }
  for (int ring = 1; ring < rings; ++ring) {
    const double t = double(ring) / (rings - 1);  // 0 at the wrist, 1 at the elbow
    add_section(a_wrist + t * (a_elbow - a_wrist), b_wrist + t * (b_elbow - b_wrist),
                -t * s.length_m);
  }
  const int sections = kDomeBands + rings - 1;
  mesh->vertices.emplace_back(0.0f, 0.0f, float(-scale * s.length_m));  // the elbow cap's centre
  const int apex = 0, cap = int(mesh->vertices.size()) - 1;
  const auto at = [segments](int section, int k) { return 1 + section * segments + k % segments; };

  // Outward winding: seen from outside, theta increases counter-clockwise when looking from +z
  // down the axis, and the sections run toward -z.
  for (int k = 0; k < segments; ++k) mesh->triangles.emplace_back(apex, at(0, k), at(0, k + 1));
  for (int i = 0; i + 1 < sections; ++i) {
    for (int k = 0; k < segments; ++k) {
      mesh->triangles.emplace_back(at(i, k), at(i + 1, k), at(i + 1, k + 1));
      mesh->triangles.emplace_back(at(i, k), at(i + 1, k + 1), at(i, k + 1));
    }
  }
  for (int k = 0; k < segments; ++k)
    mesh->triangles.emplace_back(cap, at(sections - 1, k + 1), at(sections - 1, k));
}

}  // namespace transteleop
