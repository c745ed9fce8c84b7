#include "render/primitive_meshes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

using testing_support::signed_volume;
constexpr double kPi = std::numbers::pi;

void expect_box(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& min,
                const Eigen::Vector3f& max, float tolerance) {
  EXPECT_LT((box.max() - max).norm(), tolerance)
      << "max " << box.max().transpose() << " expected " << max.transpose();
  EXPECT_LT((box.min() - min).norm(), tolerance)
      << "min " << box.min().transpose() << " expected " << min.transpose();
}

// Every vertex index in range, no degenerate triangle.
void expect_well_formed(const TriangleMesh& mesh) {
  ASSERT_FALSE(mesh.empty());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(t[k], 0);
      ASSERT_LT(t[k], static_cast<int>(mesh.vertices.size()));
    }
    const Eigen::Vector3f n = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    EXPECT_GT(n.norm(), 0.0f) << "degenerate triangle " << t.transpose();
  }
}

TEST(PrimitiveMeshes, BoxIsCentredWithItsSizeAndOutwardWinding) {
  const TriangleMesh box = make_box_mesh(Eigen::Vector3d(0.098, 0.022, 0.095));
  expect_well_formed(box);
  EXPECT_EQ(box.vertices.size(), 8u);
  EXPECT_EQ(box.triangles.size(), 12u);
  expect_box(mesh_bounding_box(box), Eigen::Vector3f(-0.049f, -0.011f, -0.0475f),
             Eigen::Vector3f(0.049f, 0.011f, 0.0475f), 1e-6f);
  // Closed and counter-clockwise from outside: the signed volume is the box volume.
  EXPECT_NEAR(signed_volume(box), 0.098 * 0.022 * 0.095, 1e-9);
}

TEST(PrimitiveMeshes, CylinderAlongZ) {
  const int segments = 32;
  const TriangleMesh c = make_cylinder_mesh(0.01, 0.045, segments);
  expect_well_formed(c);
  expect_box(mesh_bounding_box(c), Eigen::Vector3f(-0.01f, -0.01f, -0.0225f),
             Eigen::Vector3f(0.01f, 0.01f, 0.0225f), 1e-6f);
  // An inscribed regular polygon of n sides has area n/2 r^2 sin(2 pi / n).
  const double polygon_area = 0.5 * segments * 0.01 * 0.01 * std::sin(2 * kPi / segments);
  EXPECT_NEAR(signed_volume(c), polygon_area * 0.045, 1e-10);
  for (const Eigen::Vector3f& v : c.vertices) {
    const float rho = std::hypot(v.x(), v.y());
    EXPECT_TRUE(rho < 1e-7f || std::abs(rho - 0.01f) < 1e-6f) << "vertex off the surface";
  }
}

TEST(PrimitiveMeshes, SphereVerticesOnTheSurface) {
  const TriangleMesh s = make_sphere_mesh(0.011, 24, 12);
  expect_well_formed(s);
  expect_box(mesh_bounding_box(s), Eigen::Vector3f(-0.011f, -0.011f, -0.011f),
             Eigen::Vector3f(0.011f, 0.011f, 0.011f), 1e-6f);
  for (const Eigen::Vector3f& v : s.vertices) EXPECT_NEAR(v.norm(), 0.011f, 1e-6f);
  const double volume = 4.0 / 3.0 * kPi * std::pow(0.011, 3);
  // The inscribed polyhedron is a little smaller than the sphere, never larger.
  EXPECT_GT(signed_volume(s), 0.95 * volume);
  EXPECT_LT(signed_volume(s), volume);
}

TEST(PrimitiveMeshes, CapsuleExtendsByItsRadiusBeyondTheCylinder) {
  const double r = 0.009, length = 0.025;
  const TriangleMesh c = make_capsule_mesh(r, length, 24, 6);
  expect_well_formed(c);
  expect_box(mesh_bounding_box(c), Eigen::Vector3f(-0.009f, -0.009f, -0.0215f),
             Eigen::Vector3f(0.009f, 0.009f, 0.0215f), 1e-6f);
  // Every vertex is at distance r from the segment z in [-length/2, length/2] on the axis.
  for (const Eigen::Vector3f& v : c.vertices) {
    const double z = std::clamp<double>(v.z(), -length / 2, length / 2);
    EXPECT_NEAR((v.cast<double>() - Eigen::Vector3d(0, 0, z)).norm(), r, 1e-6);
  }
  const double volume = kPi * r * r * length + 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_GT(signed_volume(c), 0.93 * volume);
  EXPECT_LT(signed_volume(c), volume);
  // Length 0 is a sphere.
  const TriangleMesh ball = make_capsule_mesh(r, 0.0, 24, 6);
  expect_well_formed(ball);
  for (const Eigen::Vector3f& v : ball.vertices) EXPECT_NEAR(v.norm(), r, 1e-6);
}

TEST(PrimitiveMeshes, RejectsNonPositiveSizes) {
  EXPECT_THROW(make_box_mesh(Eigen::Vector3d(0.1, 0.0, 0.1)), Error);
  EXPECT_THROW(make_cylinder_mesh(-0.01, 0.1), Error);
  EXPECT_THROW(make_sphere_mesh(std::nan("")), Error);
  EXPECT_THROW(make_capsule_mesh(0.01, -0.1), Error);
  try {
    make_cylinder_mesh(0.01, 0.0);
    FAIL() << "no error for a zero-length cylinder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cylinder length"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace transteleop
