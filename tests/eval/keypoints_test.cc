#include "eval/keypoints.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "render/shadow_builtin.h"
#include "tests/eval/eval_test_support.h"

namespace transteleop {
namespace {

// Displacements given by hand: (3, -4, 0) mm on one keypoint and (0, 0, 1) mm on another.
TEST(KeypointErrorsTest, AxisAndEuclideanFormsOfKnownDisplacements) {
  Keypoints truth, pred;
  for (int k = 0; k < kNumEvalKeypoints; ++k)
    truth[size_t(k)] = Eigen::Vector3d(0.01 * k, 0.02, -0.03 * k);
  pred = truth;
  pred[4] += Eigen::Vector3d(0.003, -0.004, 0.0);
  pred[9] += Eigen::Vector3d(0.0, 0.0, 0.001);
  const KeypointErrors e = keypoint_errors(pred, truth);
  EXPECT_NEAR(e.max_axis_mm, 4.0, 1e-9);
  EXPECT_NEAR(e.max_euclidean_mm, 5.0, 1e-9);
  EXPECT_NEAR(e.mean_euclidean_mm, 6.0 / 16, 1e-9);
}

// With the first finger straight (every joint 0), its middle and distal frames are parallel to
// the forearm frame (z along the finger, J1 about x; render/shadow_builtin.h). Bending J1 by
// theta turns the tip, 26 mm beyond the J1 axis, on a circle: it moves by the chord
// 2 L sin(theta / 2), by L sin(theta) along y and L (1 - cos(theta)) along z; nothing else moves.
TEST(KeypointModelTest, DistalJointBendMovesOnlyTheTipByTheChord) {
  const KeypointModel model(kShadowBuiltinSpec);
  double truth[kTestJoints] = {}, pred[kTestJoints] = {};
  const double theta = 0.3, L = 0.026;
  pred[joint_index_of("FFJ1")] = theta;
  KeypointScratch scratch;
  Keypoints kt, kp;
  model.keypoints(truth, &scratch, &kt);
  model.keypoints(pred, &scratch, &kp);
  const std::vector<std::string> links = shadow_keypoint_link_names();
  for (int k = 0; k < kNumEvalKeypoints; ++k) {
    const double moved = (kp[size_t(k)] - kt[size_t(k)]).norm();
    if (links[size_t(k)] == "rh_fftip") {
      EXPECT_NEAR(moved, 2 * L * std::sin(theta / 2), 1e-12);
    } else {
      EXPECT_NEAR(moved, 0.0, 1e-15) << links[size_t(k)];
    }
  }
  const KeypointErrors e = keypoint_errors(kp, kt);
  EXPECT_NEAR(e.max_euclidean_mm, 1000 * 2 * L * std::sin(theta / 2), 1e-9);
  EXPECT_NEAR(e.max_axis_mm, 1000 * L * std::sin(theta), 1e-9);
  EXPECT_NEAR(e.mean_euclidean_mm, 1000 * 2 * L * std::sin(theta / 2) / 16, 1e-9);
}

// The thumb's distal link: 27.5 mm from THJ1 to the tip.
TEST(KeypointModelTest, ThumbDistalBendMovesTheThumbTipByTheChord) {
  const KeypointModel model(kShadowBuiltinSpec);
  double truth[kTestJoints] = {}, pred[kTestJoints] = {};
  truth[joint_index_of("THJ4")] = pred[joint_index_of("THJ4")] = 0.5;
  truth[joint_index_of("THJ1")] = 0.2;
  pred[joint_index_of("THJ1")] = 0.2 + 0.4;
  KeypointScratch scratch;
  Keypoints kt, kp;
  model.keypoints(truth, &scratch, &kt);
  model.keypoints(pred, &scratch, &kp);
  const KeypointErrors e = keypoint_errors(kp, kt);
  EXPECT_NEAR(e.max_euclidean_mm, 1000 * 2 * 0.0275 * std::sin(0.4 / 2), 1e-9);
}

TEST(KeypointModelTest, UnknownRobotIsAnError) {
  EXPECT_THROW(KeypointModel("builtin:no_such_hand"), Error);
}

}  // namespace
}  // namespace transteleop
