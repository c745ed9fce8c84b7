#include "render/primitive_meshes.h"

#include <cmath>
#include <numbers>
#include <vector>

#include "core/error.h"

namespace transteleop {
namespace {

// One point of a profile curve in the (rho, z) half plane; rho = 0 is a pole on the z axis.
struct ProfilePoint {
  double rho_m;
  double z_m;
};

// Surface of revolution about z. The profile runs from bottom to top; a point with rho = 0 becomes
// one pole vertex, any other a ring of `segments` vertices. Neighbouring rings are joined by
// quads, a pole and its ring by a fan, all counter-clockwise seen from outside (the normal of
// (a_i, a_i+1, b_i+1) is (angle tangent) x (profile tangent), which points away from the axis).
TriangleMesh revolve(const std::vector<ProfilePoint>& profile, int segments) {
  TT_CHECK(segments >= 3, "segments = ", segments);
  TriangleMesh mesh;
  std::vector<int> first_vertex;  // per profile point: index of its pole or first ring vertex
  for (const ProfilePoint& p : profile) {
    first_vertex.push_back(static_cast<int>(mesh.vertices.size()));
    if (p.rho_m == 0.0) {
      mesh.vertices.emplace_back(0.0f, 0.0f, static_cast<float>(p.z_m));
      continue;
    }
    for (int i = 0; i < segments; ++i) {
      const double angle_rad = 2.0 * std::numbers::pi * i / segments;
      mesh.vertices.emplace_back(static_cast<float>(p.rho_m * std::cos(angle_rad)),
                                 static_cast<float>(p.rho_m * std::sin(angle_rad)),
                                 static_cast<float>(p.z_m));
    }
  }
  for (size_t k = 0; k + 1 < profile.size(); ++k) {
    const bool lower_pole = profile[k].rho_m == 0.0;
    const bool upper_pole = profile[k + 1].rho_m == 0.0;
    TT_CHECK(!(lower_pole && upper_pole), "two poles in a row in the profile");
    const int a = first_vertex[k];
    const int b = first_vertex[k + 1];
    for (int i = 0; i < segments; ++i) {
      const int j = (i + 1) % segments;
      if (lower_pole) {
        mesh.triangles.emplace_back(a, b + j, b + i);
      } else if (upper_pole) {
        mesh.triangles.emplace_back(a + i, a + j, b);
      } else {
        mesh.triangles.emplace_back(a + i, a + j, b + j);
        mesh.triangles.emplace_back(a + i, b + j, b + i);
      }
    }
  }
  return mesh;
}

void check_positive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw Error(
        str("primitive shape: ", what, " must be a positive finite length in metres, got ", value));
  }
}

}  // namespace

TriangleMesh make_box_mesh(const Eigen::Vector3d& size_m) {
  check_positive(size_m.x(), "box size x");
  check_positive(size_m.y(), "box size y");
  check_positive(size_m.z(), "box size z");
  TriangleMesh mesh;
  // Corner v = x + 2y + 4z with each bit choosing -size/2 or +size/2 along that axis.
  const Eigen::Vector3f half = (0.5 * size_m).cast<float>();
  for (int v = 0; v < 8; ++v) {
    mesh.vertices.emplace_back((v & 1) ? half.x() : -half.x(), (v & 2) ? half.y() : -half.y(),
                               (v & 4) ? half.z() : -half.z());
  }
  // Faces -x, +x, -y, +y, -z, +z as quads, counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(q[0], q[1], q[2]);
    mesh.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

TriangleMesh make_cylinder_mesh(double radius_m, double length_m, int segments) {
  check_positive(radius_m, "cylinder radius");
  check_positive(length_m, "cylinder length");
  const double h = 0.5 * length_m;
  return revolve({{0.0, -h}, {radius_m, -h}, {radius_m, h}, {0.0, h}}, segments);
}

TriangleMesh make_sphere_mesh(double radius_m, int segments, int rings) {
  check_positive(radius_m, "sphere radius");
  TT_CHECK(rings >= 2, "rings = ", rings);
  std::vector<ProfilePoint> profile;
  // Polar angle from the south pole (pi) to the north pole (0) in `rings` equal steps.
  for (int k = 0; k <= rings; ++k) {
    const double polar_rad = std::numbers::pi * (1.0 - static_cast<double>(k) / rings);
    const double rho = (k == 0 || k == rings) ? 0.0 : radius_m * std::sin(polar_rad);
    profile.push_back({rho, radius_m * std::cos(polar_rad)});
  }
  return revolve(profile, segments);
}

TriangleMesh make_capsule_mesh(double radius_m, double length_m, int segments, int rings) {
  check_positive(radius_m, "capsule radius");
  if (!(length_m >= 0.0) || !std::isfinite(length_m)) {
    throw Error(str("primitive shape: capsule length must be >= 0 metres, got ", length_m));
  }
  TT_CHECK(rings >= 1, "rings = ", rings);
  const double h = 0.5 * length_m;
  std::vector<ProfilePoint> profile;
  // Bottom hemisphere centred at z = -h: polar angle pi .. pi/2; top one at +h: pi/2 .. 0. The
  // two equator rings are distinct unless length is 0, where the duplicate is skipped.
  for (int k = 0; k <= rings; ++k) {
    const double polar_rad = std::numbers::pi * (1.0 - 0.5 * k / rings);
    const double rho = k == 0 ? 0.0 : radius_m * std::sin(polar_rad);
    profile.push_back({rho, -h + radius_m * std::cos(polar_rad)});
  }
  for (int k = length_m > 0.0 ? 0 : 1; k <= rings; ++k) {
    const double polar_rad = 0.5 * std::numbers::pi * (1.0 - static_cast<double>(k) / rings);
    const double rho = k == rings ? 0.0 : radius_m * std::sin(polar_rad);
    profile.push_back({rho, h + radius_m * std::cos(polar_rad)});
  }
  return revolve(profile, segments);
}

Eigen::AlignedBox3f mesh_bounding_box(const TriangleMesh& mesh) {
  Eigen::AlignedBox3f box;  // empty
  for (const Eigen::Vector3f& v : mesh.vertices) box.extend(v);
  return box;
}

}  // namespace transteleop
