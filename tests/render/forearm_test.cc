#include "render/forearm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <utility>

#include "core/error.h"
#include "render/human_hand_skinning.h"
#include "tests/render/human_hand_test_support.h"

namespace transteleop {
namespace {

// Signed volume of a closed mesh (divergence theorem): positive when every triangle is wound
// counter-clockwise seen from outside.
double signed_volume(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(),
                          b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

TEST(Forearm, MeshIsClosedAndConsistentlyWound) {
  TriangleMesh mesh;
  make_forearm_mesh(ForearmShape{}, 1.0, &mesh);
  // Every directed edge appears once and its reverse once: closed, one orientation.
  std::map<std::pair<int, int>, int> directed;
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1) << edge.first << "->" << edge.second;
    EXPECT_EQ(directed.count({edge.second, edge.first}), 1u)
        << "open edge " << edge.first << "-" << edge.second;
  }
  EXPECT_GT(signed_volume(mesh), 0.0) << "triangles wound inward";
}

TEST(Forearm, VolumeAndExtentsFollowTheShapeAndTheScale) {
  ForearmShape shape;
  TriangleMesh mesh;
  const int segments = 96;
  make_forearm_mesh(shape, 1.0, &mesh, segments, 40);
  // Truncated elliptic cone with linearly varying semi-axes a(t), b(t):
  //   V = pi L (a0 b0 + (a0 b1 + a1 b0) / 2 + a1 b1) / 3,  plus the half-ellipsoid 2/3 pi a0 b0
  //   dome.
  const double a0 = shape.wrist_width_m / 2, b0 = shape.wrist_thickness_m / 2;
  const double a1 = shape.elbow_width_m / 2, b1 = shape.elbow_thickness_m / 2;
  const double cone =
      std::numbers::pi * shape.length_m * (a0 * b0 + (a0 * b1 + a1 * b0) / 2 + a1 * b1) / 3;
  const double dome = 2.0 / 3.0 * std::numbers::pi * a0 * b0 * shape.dome_m;
  // The inscribed polygon and the 4-band dome lose a little: within 2%.
  EXPECT_NEAR(signed_volume(mesh), cone + dome, 0.02 * (cone + dome));
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& v : mesh.vertices) box.extend(v);
  EXPECT_NEAR(box.max().z(), shape.dome_m, 1e-6);
  EXPECT_NEAR(box.min().z(), -shape.length_m, 1e-6);
  EXPECT_NEAR(box.max().x(), a1, 1e-6);
  EXPECT_NEAR(box.max().y(), b1, 1e-3);
  // A scale multiplies every length: the volume by scale^3.
  TriangleMesh scaled;
  make_forearm_mesh(shape, 1.1, &scaled, segments, 40);
  EXPECT_NEAR(signed_volume(scaled), std::pow(1.1, 3) * signed_volume(mesh), 1e-9);
}

TEST(Forearm, WristEndStaysInsideTheWebXRHandAtTheWristJoint) {
  // At the wrist joint (z = 0 of the wrist frame) the forearm's section must lie inside the hand
  // mesh's section there (the hand's skin covers the joint between them), and the dome must end
  // before the palm does.
  const HumanHandModel* model = testing_support::generic_hand(HandSide::kRight);
  ASSERT_NE(model, nullptr);
  Eigen::AlignedBox2f hand_at_wrist;
  for (const Eigen::Vector3f& v : model->bind_mesh().vertices)
    if (std::abs(v.z()) < 0.003f) hand_at_wrist.extend(Eigen::Vector2f(v.x(), v.y()));
  const ForearmShape shape;
  EXPECT_LE(hand_at_wrist.min().x(), -shape.wrist_width_m / 2 + 0.001);
  EXPECT_GE(hand_at_wrist.max().x(), shape.wrist_width_m / 2 - 0.001);
  EXPECT_LE(hand_at_wrist.min().y(), -shape.wrist_thickness_m / 2 + 0.001);
  EXPECT_GE(hand_at_wrist.max().y(), shape.wrist_thickness_m / 2 - 0.001);
}

TEST(Forearm, BadSizesNameTheField) {
  ForearmShape shape;
  shape.elbow_width_m = -0.01;
  try {
    validate_forearm_shape(shape, "human.forearm");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("human.forearm: elbow_width_m = -0.01"), std::string::npos)
        << e.what();
  }
  shape = ForearmShape{};
  shape.length_m = std::nan("");
  EXPECT_THROW(validate_forearm_shape(shape), Error);
}

}  // namespace
}  // namespace transteleop
