#include "render/human_hand_skinning.h"

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <string>

#include "core/error.h"
#include "tests/render/human_hand_test_support.h"

namespace transteleop {
namespace {

using testing_support::generic_hand;
using testing_support::generic_hand_path;
using K = BigHandKeypoint;
using J = HumanHandJoint;

PosedHand pose(const HumanHandModel& model, const HandPose& hand_pose) {
  PosedHand posed;
  pose_human_hand(model, hand_pose, &posed);
  return posed;
}

const Eigen::Vector3d& kp(const PosedHand& posed, K k) {
  return posed.keypoints_world_m[static_cast<int>(k)];
}

// A seeded pose with every angle drawn inside its limits.
HandPose random_pose(std::mt19937* rng) {
  HandPose p;
  for (int i = 0; i < kNumHandDofs; ++i) {
    const AngleRange r = hand_dof_limits(static_cast<HandDof>(i));
    p.angles_rad[i] = std::uniform_real_distribution<double>(r.lower_rad, r.upper_rad)(*rng);
  }
  return p;
}

Eigen::Isometry3d random_rigid(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(n(*rng), n(*rng), n(*rng), n(*rng)).normalized().toRotationMatrix();
  T.translation() << 0.3 * n(*rng), 0.3 * n(*rng), 0.5 + 0.1 * n(*rng);
  return T;
}

double max_vertex_distance(const TriangleMesh& a, const std::vector<Eigen::Vector3f>& b) {
  double d = 0.0;
  for (size_t v = 0; v < a.vertices.size(); ++v) {
    d = std::max(d, static_cast<double>((a.vertices[v] - b[v]).norm()));
  }
  return d;
}

TEST(HumanHandSkinning, ZeroPoseReproducesTheBindMesh) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  const PosedHand posed = pose(*hand, HandPose{});
  ASSERT_EQ(posed.mesh.vertices.size(), hand->bind_mesh().vertices.size());
  EXPECT_LT(max_vertex_distance(posed.mesh, hand->bind_mesh().vertices), 1e-5);
  EXPECT_EQ(posed.mesh.triangles, hand->bind_mesh().triangles);
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    EXPECT_LT((posed.joints_world_m[j] - hand->T_wrist_joint_bind(static_cast<J>(j)).translation()).norm(),
              1e-12);
  }
}

TEST(HumanHandSkinning, ZeroPoseAtTheFileWristPoseReproducesTheFile) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  const testing_support::RawGlb raw = testing_support::read_raw_glb(generic_hand_path(HandSide::kRight));
  HandPose at_file;
  at_file.T_world_wrist = hand->T_file_wrist();
  const PosedHand posed = pose(*hand, at_file);
  ASSERT_EQ(raw.positions.size(), posed.mesh.vertices.size());
  EXPECT_LT(max_vertex_distance(posed.mesh, raw.positions), 1e-5);
  // Keypoints are the file's joint node positions by the documented BigHand <- WebXR mapping.
  const std::array<const char*, kNumBigHandKeypoints> expected_node = {
      "wrist",
      "thumb-metacarpal", "index-finger-phalanx-proximal", "middle-finger-phalanx-proximal",
      "ring-finger-phalanx-proximal", "pinky-finger-phalanx-proximal",
      "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip",
      "index-finger-phalanx-intermediate", "index-finger-phalanx-distal", "index-finger-tip",
      "middle-finger-phalanx-intermediate", "middle-finger-phalanx-distal", "middle-finger-tip",
      "ring-finger-phalanx-intermediate", "ring-finger-phalanx-distal", "ring-finger-tip",
      "pinky-finger-phalanx-intermediate", "pinky-finger-phalanx-distal", "pinky-finger-tip"};
  for (int k = 0; k < kNumBigHandKeypoints; ++k) {
    const Eigen::Vector3d node = raw.T_file_node.at(expected_node[k]).translation();
    EXPECT_LT((posed.keypoints_world_m[k] - node).norm(), 1e-9)
        << bighand_keypoint_name(static_cast<K>(k)) << " vs " << expected_node[k];
  }
}

// Each DoF moves exactly the keypoints distal to its joint (written out, not derived).
TEST(HumanHandSkinning, EachDofMovesExactlyTheKeypointsBeyondItsJoint) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  const std::vector<std::pair<HandDof, std::set<K>>> expected = {
      {HandDof::kThumbCmcFlexion, {K::kTPIP, K::kTDIP, K::kTTIP}},
      {HandDof::kThumbCmcAbduction, {K::kTPIP, K::kTDIP, K::kTTIP}},
      {HandDof::kThumbMcpFlexion, {K::kTDIP, K::kTTIP}},
      {HandDof::kThumbIpFlexion, {K::kTTIP}},
      {HandDof::kIndexMcpFlexion, {K::kIPIP, K::kIDIP, K::kITIP}},
      {HandDof::kIndexMcpAbduction, {K::kIPIP, K::kIDIP, K::kITIP}},
      {HandDof::kIndexPipFlexion, {K::kIDIP, K::kITIP}},
      {HandDof::kIndexDipFlexion, {K::kITIP}},
      {HandDof::kMiddleMcpFlexion, {K::kMPIP, K::kMDIP, K::kMTIP}},
      {HandDof::kMiddleMcpAbduction, {K::kMPIP, K::kMDIP, K::kMTIP}},
      {HandDof::kMiddlePipFlexion, {K::kMDIP, K::kMTIP}},
      {HandDof::kMiddleDipFlexion, {K::kMTIP}},
      {HandDof::kRingMcpFlexion, {K::kRPIP, K::kRDIP, K::kRTIP}},
      {HandDof::kRingMcpAbduction, {K::kRPIP, K::kRDIP, K::kRTIP}},
      {HandDof::kRingPipFlexion, {K::kRDIP, K::kRTIP}},
      {HandDof::kRingDipFlexion, {K::kRTIP}},
      {HandDof::kPinkyMcpFlexion, {K::kPPIP, K::kPDIP, K::kPTIP}},
      {HandDof::kPinkyMcpAbduction, {K::kPPIP, K::kPDIP, K::kPTIP}},
      {HandDof::kPinkyPipFlexion, {K::kPDIP, K::kPTIP}},
      {HandDof::kPinkyDipFlexion, {K::kPTIP}},
  };
  ASSERT_EQ(expected.size(), static_cast<size_t>(kNumHandDofs));
  const PosedHand rest = pose(*hand, HandPose{});
  for (const auto& [dof, moving] : expected) {
    HandPose p;
    p[dof] = 0.8 * hand_dof_limits(dof).upper_rad;
    const PosedHand posed = pose(*hand, p);
    for (int k = 0; k < kNumBigHandKeypoints; ++k) {
      const double moved_m = (kp(posed, static_cast<K>(k)) - kp(rest, static_cast<K>(k))).norm();
      if (moving.count(static_cast<K>(k))) {
        EXPECT_GT(moved_m, 1e-3) << hand_dof_name(dof) << " should move "
                                 << bighand_keypoint_name(static_cast<K>(k));
      } else {
        EXPECT_LT(moved_m, 1e-12) << hand_dof_name(dof) << " should not move "
                                  << bighand_keypoint_name(static_cast<K>(k));
      }
    }
  }
}

TEST(HumanHandSkinning, VerticesMoveOnlyWithTheirBones) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  // Index PIP flexion moves the intermediate, distal and tip bones of the index finger only.
  const std::set<int> moved_bones = {static_cast<int>(J::kIndexPhalanxIntermediate),
                                     static_cast<int>(J::kIndexPhalanxDistal),
                                     static_cast<int>(J::kIndexTip)};
  HandPose p;
  p[HandDof::kIndexPipFlexion] = 1.2;
  const PosedHand posed = pose(*hand, p);
  int still = 0, carried = 0;
  for (int v = 0; v < hand->num_vertices(); ++v) {
    const auto skin = hand->influences(v);
    bool any_moved = false, all_moved = true;
    for (const SkinInfluence& s : skin) {
      const bool m = moved_bones.count(s.joint) > 0;
      any_moved |= m;
      all_moved &= m;
    }
    const double d = (posed.mesh.vertices[v] - hand->bind_mesh().vertices[v]).norm();
    if (!any_moved) {
      EXPECT_LT(d, 1e-6) << "vertex " << v << " is not bound to the index's distal bones";
      ++still;
    } else if (all_moved && skin.size() == 1 && skin[0].joint == static_cast<int>(J::kIndexPhalanxDistal)) {
      EXPECT_GT(d, 5e-3) << "vertex " << v << " is bound to the index distal phalanx only";
      ++carried;
    }
  }
  EXPECT_GT(still, 1000);  // most of the hand
  EXPECT_GT(carried, 10);  // the index fingertip
}

TEST(HumanHandSkinning, FingerFlexionCurlsTowardThePalm) {
  for (HandSide side : {HandSide::kRight, HandSide::kLeft}) {
    const HumanHandModel* hand = generic_hand(side);
    ASSERT_NE(hand, nullptr);
    const Eigen::Vector3d palmar = hand->palm_normal_wrist();
    const PosedHand rest = pose(*hand, HandPose{});
    const std::array<K, 4> tips = {K::kITIP, K::kMTIP, K::kRTIP, K::kPTIP};
    for (int f = 0; f < 4; ++f) {
      const auto finger = static_cast<LongFinger>(f);
      for (HandDof dof : {mcp_flexion_dof(finger), pip_flexion_dof(finger), dip_flexion_dof(finger)}) {
        HandPose p;
        p[dof] = 0.5;
        const Eigen::Vector3d moved = kp(pose(*hand, p), tips[f]) - kp(rest, tips[f]);
        EXPECT_GT(moved.dot(palmar), 0.5 * moved.norm())
            << hand_side_name(side) << " " << hand_dof_name(dof) << " moves the tip by "
            << moved.transpose() << ", palm normal " << palmar.transpose();
        if (hand_dof_limits(dof).lower_rad < 0.0) {  // extension goes the other way
          p[dof] = hand_dof_limits(dof).lower_rad;
          EXPECT_LT((kp(pose(*hand, p), tips[f]) - kp(rest, tips[f])).dot(palmar), 0.0)
              << hand_side_name(side) << " " << hand_dof_name(dof);
        }
      }
    }
  }
}

TEST(HumanHandSkinning, FistPutsFingertipsAgainstThePalm) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  HandPose fist;
  fist.couple_dip_to_pip = true;
  for (int f = 0; f < 4; ++f) {
    fist[mcp_flexion_dof(static_cast<LongFinger>(f))] = 1.4;
    fist[pip_flexion_dof(static_cast<LongFinger>(f))] = 1.6;
  }
  const PosedHand rest = pose(*hand, HandPose{});
  const PosedHand posed = pose(*hand, fist);
  for (auto [mcp, tip] : {std::pair{K::kIMCP, K::kITIP}, {K::kMMCP, K::kMTIP},
                          {K::kRMCP, K::kRTIP}, {K::kPMCP, K::kPTIP}}) {
    // Curled: the tip is on the palmar side, much closer to the wrist than when straight, and
    // much closer to its own knuckle (the finger folded up).
    EXPECT_GT(kp(posed, tip).y(), 0.0) << bighand_keypoint_name(tip);
    EXPECT_LT(kp(posed, tip).norm(), 0.6 * kp(rest, tip).norm()) << bighand_keypoint_name(tip);
    EXPECT_LT((kp(posed, tip) - kp(posed, mcp)).norm(), 0.65 * (kp(rest, tip) - kp(rest, mcp)).norm())
        << bighand_keypoint_name(tip);
  }
}

TEST(HumanHandSkinning, ThumbFlexionCrossesThePalmAndAbductionLiftsIt) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  const PosedHand rest = pose(*hand, HandPose{});
  const double rest_to_pinky = (kp(rest, K::kTTIP) - kp(rest, K::kPMCP)).norm();
  for (HandDof dof : {HandDof::kThumbCmcFlexion, HandDof::kThumbMcpFlexion, HandDof::kThumbIpFlexion}) {
    HandPose p;
    p[dof] = 0.6;
    EXPECT_LT((kp(pose(*hand, p), K::kTTIP) - kp(rest, K::kPMCP)).norm(), rest_to_pinky - 0.003)
        << hand_dof_name(dof) << " should bring the thumb tip toward the little finger's base";
  }
  HandPose abducted;
  abducted[HandDof::kThumbCmcAbduction] = 0.6;
  const Eigen::Vector3d moved = kp(pose(*hand, abducted), K::kTTIP) - kp(rest, K::kTTIP);
  EXPECT_GT(moved.dot(hand->palm_normal_wrist()), 0.5 * moved.norm()) << moved.transpose();
}

TEST(HumanHandSkinning, AbductionSpreadsAwayFromTheMiddleFinger) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  const PosedHand rest = pose(*hand, HandPose{});
  auto tip_gap = [&](const PosedHand& p, K a, K b) { return (kp(p, a) - kp(p, b)).norm(); };
  HandPose p;
  p[HandDof::kIndexMcpAbduction] = 0.3;
  EXPECT_GT(tip_gap(pose(*hand, p), K::kITIP, K::kMTIP), tip_gap(rest, K::kITIP, K::kMTIP) + 0.01);
  p = HandPose{};
  p[HandDof::kRingMcpAbduction] = 0.25;
  EXPECT_GT(tip_gap(pose(*hand, p), K::kRTIP, K::kMTIP), tip_gap(rest, K::kRTIP, K::kMTIP) + 0.01);
  p = HandPose{};
  p[HandDof::kPinkyMcpAbduction] = 0.4;
  EXPECT_GT(tip_gap(pose(*hand, p), K::kPTIP, K::kRTIP), tip_gap(rest, K::kPTIP, K::kRTIP) + 0.01);
  p = HandPose{};
  p[HandDof::kMiddleMcpAbduction] = 0.25;  // toward the thumb side: closer to the index
  EXPECT_LT(tip_gap(pose(*hand, p), K::kMTIP, K::kITIP), tip_gap(rest, K::kMTIP, K::kITIP) - 0.01);
  // Abduction stays in the palm plane (no curl).
  const Eigen::Vector3d moved = kp(pose(*hand, p), K::kMTIP) - kp(rest, K::kMTIP);
  EXPECT_LT(std::abs(moved.dot(hand->palm_normal_wrist())), 0.3 * moved.norm());
}

// MCP = universal joint, abduction outside flexion (R = R_abd R_flex): abduction turns the flexed
// finger about the parent-fixed abduction axis, so the proximal bone's component along that
// axis depends on flexion only. With the other order the flexed finger would twist instead.
TEST(HumanHandSkinning, McpAbductionTurnsTheFlexedFingerAboutTheParentFixedAxis) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  for (auto [finger, mcp, pip] : {std::tuple{LongFinger::kIndex, K::kIMCP, K::kIPIP},
                                  {LongFinger::kPinky, K::kPMCP, K::kPPIP}}) {
    const HandDofAxis& abduction = hand->dof_axis(mcp_abduction_dof(finger));
    const Eigen::Vector3d axis_wrist =
        (hand->T_wrist_joint_bind(abduction.joint).linear() * abduction.axis_joint).normalized();
    HandPose flexed;
    flexed[mcp_flexion_dof(finger)] = 0.8;
    HandPose flexed_abducted = flexed;
    flexed_abducted[mcp_abduction_dof(finger)] = 0.3;
    const PosedHand a = pose(*hand, flexed);
    const PosedHand b = pose(*hand, flexed_abducted);
    const Eigen::Vector3d bone_a = kp(a, pip) - kp(a, mcp);
    const Eigen::Vector3d bone_b = kp(b, pip) - kp(b, mcp);
    EXPECT_GT((bone_b - bone_a).norm(), 5e-3);  // abduction did move it
    EXPECT_NEAR(bone_a.dot(axis_wrist), bone_b.dot(axis_wrist), 1e-9);
  }
}

TEST(HumanHandSkinning, ScaleScalesAboutTheWrist) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  std::mt19937 rng(7);
  HandPose p = random_pose(&rng);
  p.T_world_wrist = random_rigid(&rng);
  const PosedHand unit = pose(*hand, p);
  p.scale = 1.12;
  const PosedHand scaled = pose(*hand, p);
  const Eigen::Vector3d wrist = kp(unit, K::kWrist);
  EXPECT_LT((kp(scaled, K::kWrist) - wrist).norm(), 1e-12);
  for (int k = 1; k < kNumBigHandKeypoints; ++k) {
    const Eigen::Vector3d a = unit.keypoints_world_m[k] - wrist;
    const Eigen::Vector3d b = scaled.keypoints_world_m[k] - wrist;
    EXPECT_NEAR(b.norm(), 1.12 * a.norm(), 1e-12);
    EXPECT_LT((b - 1.12 * a).norm(), 1e-12);
  }
  for (int v = 0; v < hand->num_vertices(); ++v) {
    const Eigen::Vector3d a = unit.mesh.vertices[v].cast<double>() - wrist;
    const Eigen::Vector3d b = scaled.mesh.vertices[v].cast<double>() - wrist;
    ASSERT_LT((b - 1.12 * a).norm(), 1e-5) << "vertex " << v;
  }
}

TEST(HumanHandSkinning, WristPoseMovesEverythingRigidly) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    HandPose p = random_pose(&rng);
    p.scale = 0.9;
    const PosedHand local = pose(*hand, p);
    p.T_world_wrist = random_rigid(&rng);
    const PosedHand world = pose(*hand, p);
    for (int k = 0; k < kNumBigHandKeypoints; ++k) {
      EXPECT_LT((world.keypoints_world_m[k] - p.T_world_wrist * local.keypoints_world_m[k]).norm(), 1e-12);
    }
    double max_error_m = 0.0;
    for (int v = 0; v < hand->num_vertices(); ++v) {
      const Eigen::Vector3d expected = p.T_world_wrist * local.mesh.vertices[v].cast<double>();
      max_error_m = std::max(max_error_m, (world.mesh.vertices[v].cast<double>() - expected).norm());
    }
    EXPECT_LT(max_error_m, 1e-5);
  }
}

TEST(HumanHandSkinning, DipCouplingPosesLikeTheExplicitDip) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  HandPose coupled;
  coupled.couple_dip_to_pip = true;
  coupled[HandDof::kRingPipFlexion] = 0.9;
  coupled[HandDof::kRingDipFlexion] = 1.3;  // ignored
  HandPose explicit_dip;
  explicit_dip[HandDof::kRingPipFlexion] = 0.9;
  explicit_dip[HandDof::kRingDipFlexion] = 0.6;
  HandPose straight_dip;
  straight_dip[HandDof::kRingPipFlexion] = 0.9;
  const PosedHand a = pose(*hand, coupled);
  const PosedHand b = pose(*hand, explicit_dip);
  const PosedHand c = pose(*hand, straight_dip);
  EXPECT_LT((kp(a, K::kRTIP) - kp(b, K::kRTIP)).norm(), 1e-12);
  EXPECT_GT((kp(a, K::kRTIP) - kp(c, K::kRTIP)).norm(), 3e-3);
  EXPECT_LT(max_vertex_distance(a.mesh, b.mesh.vertices), 1e-6);
}

TEST(HumanHandSkinning, OutOfRangePoseIsRejected) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  HandPose p;
  p[HandDof::kIndexMcpFlexion] = 2.0;
  PosedHand posed;
  try {
    pose_human_hand(*hand, p, &posed);
    FAIL() << "index_mcp_flexion = 2 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index_mcp_flexion = 2 rad is outside its range [-0.35, 1.57]"),
              std::string::npos)
        << e.what();
  }
  std::array<Eigen::Vector3d, kNumBigHandKeypoints> keypoints;
  EXPECT_THROW(pose_human_hand_keypoints(*hand, p, &keypoints), Error);
}

TEST(HumanHandSkinning, KeypointsOnlyPathAgreesAndBuffersAreReused) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  std::mt19937 rng(3);
  PosedHand posed;
  HandPose p = random_pose(&rng);
  pose_human_hand(*hand, p, &posed);
  const Eigen::Vector3f* vertices = posed.mesh.vertices.data();
  const Eigen::Vector3i* triangles = posed.mesh.triangles.data();
  for (int i = 0; i < 5; ++i) {
    p = random_pose(&rng);
    p.T_world_wrist = random_rigid(&rng);
    pose_human_hand(*hand, p, &posed);
    EXPECT_EQ(posed.mesh.vertices.data(), vertices);   // no reallocation after the first pose
    EXPECT_EQ(posed.mesh.triangles.data(), triangles);  // triangles not copied again
    std::array<Eigen::Vector3d, kNumBigHandKeypoints> keypoints;
    std::array<Eigen::Vector3d, kNumHumanHandJoints> joints;
    pose_human_hand_keypoints(*hand, p, &keypoints, &joints);
    EXPECT_EQ(keypoints, posed.keypoints_world_m);
    EXPECT_EQ(joints, posed.joints_world_m);
  }
  // Switching models swaps the triangles in.
  const HumanHandModel* left = generic_hand(HandSide::kLeft);
  ASSERT_NE(left, nullptr);
  pose_human_hand(*left, HandPose{}, &posed);
  EXPECT_EQ(posed.mesh.triangles, left->bind_mesh().triangles);
}

}  // namespace
}  // namespace transteleop
