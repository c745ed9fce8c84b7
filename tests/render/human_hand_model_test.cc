#include "render/human_hand_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/error.h"
#include "tests/render/human_hand_test_support.h"

namespace transteleop {
namespace {

using testing_support::generic_hand;
using testing_support::generic_hand_path;
using testing_support::max_abs_entry;
using testing_support::read_bytes;
using testing_support::read_raw_glb;
using testing_support::write_bytes;

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("human_hand_" + name)).string();
}

// The error message of loading `path` as `side` (empty when it loads).
std::string load_error(const std::string& path, HandSide side = HandSide::kRight) {
  try {
    HumanHandModel::load(path, side);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A copy of right.glb with `from` replaced by `to` (same length, so the GLB chunk lengths hold).
std::string patched_right_glb(const std::string& name,
                              const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string bytes = read_bytes(generic_hand_path(HandSide::kRight));
  for (const auto& [from, to] : edits) {
    EXPECT_EQ(from.size(), to.size());
    const size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos) << "'" << from << "' not in right.glb";
    if (at != std::string::npos) bytes.replace(at, from.size(), to);
  }
  const std::string path = temp_path(name);
  write_bytes(path, bytes);
  return path;
}

TEST(HumanHandModel, LoadsTheWebXrRightHand) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  EXPECT_EQ(hand->side(), HandSide::kRight);
  EXPECT_EQ(hand->num_vertices(), 1360);
  EXPECT_EQ(hand->bind_mesh().triangles.size(), 2314u);
  for (const Eigen::Vector3i& t : hand->bind_mesh().triangles) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_GE(t[c], 0);
      ASSERT_LT(t[c], hand->num_vertices());
    }
  }
  // Every vertex is skinned, weights in (0, 1] summing to 1, to valid joints.
  for (int v = 0; v < hand->num_vertices(); ++v) {
    const auto skin = hand->influences(v);
    ASSERT_FALSE(skin.empty()) << "vertex " << v;
    double sum = 0.0;
    for (const SkinInfluence& s : skin) {
      EXPECT_GT(s.weight, 0.0f);
      EXPECT_GE(s.joint, 0);
      EXPECT_LT(s.joint, kNumHumanHandJoints);
      sum += s.weight;
    }
    EXPECT_NEAR(sum, 1.0, 1e-6) << "vertex " << v;
  }
}

TEST(HumanHandModel, BindDataMatchesTheFileReadWithoutAssimp) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  const testing_support::RawGlb raw = read_raw_glb(generic_hand_path(HandSide::kRight));
  ASSERT_EQ(raw.T_file_node.count("Armature"), 1u);
  ASSERT_TRUE(raw.T_file_node.at("Armature").matrix().isIdentity(0.0))
      << "the raw reader assumes the joints' parent node has no transform";

  // Vertices: bind mesh (wrist frame) mapped back to the file = the file's POSITION array.
  ASSERT_EQ(raw.positions.size(), static_cast<size_t>(hand->num_vertices()));
  double max_error_m = 0.0;
  for (int v = 0; v < hand->num_vertices(); ++v) {
    const Eigen::Vector3d p_file = hand->T_file_wrist() * hand->bind_mesh().vertices[v].cast<double>();
    max_error_m = std::max(max_error_m, (p_file - raw.positions[v].cast<double>()).norm());
  }
  EXPECT_LT(max_error_m, 1e-6);

  // Joints: bind transforms = the node transforms of the same name; locals chain up to them.
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    const auto joint = static_cast<HumanHandJoint>(j);
    const std::string name = human_hand_joint_name(joint);
    ASSERT_EQ(raw.T_file_node.count(name), 1u) << name;
    const Eigen::Matrix4d T_file_joint = (hand->T_file_wrist() * hand->T_wrist_joint_bind(joint)).matrix();
    // assimp keeps matrices in float: agreement to float precision.
    EXPECT_LT(max_abs_entry(T_file_joint - raw.T_file_node.at(name).matrix()), 1e-6) << name;
    const auto parent = human_hand_joint_parent(joint);
    const Eigen::Affine3d T_wrist_parent =
        parent ? hand->T_wrist_joint_bind(*parent) : Eigen::Affine3d::Identity();
    EXPECT_LT(max_abs_entry((T_wrist_parent * hand->T_parent_joint_bind(joint)).matrix() -
                            hand->T_wrist_joint_bind(joint).matrix()), 1e-12) << name;
    // The file's inverse bind matrix undoes the bind transform (the file is in its bind pose).
    EXPECT_LT(max_abs_entry((hand->T_wrist_joint_bind(joint) * hand->inverse_bind(joint)).matrix() -
                            Eigen::Matrix4d::Identity()), 1e-5) << name;
  }
}

TEST(HumanHandModel, WristFrameFollowsThePalm) {
  const HumanHandModel* hand = generic_hand(HandSide::kRight);
  ASSERT_NE(hand, nullptr);
  using J = HumanHandJoint;
  auto p = [&](J j) { return Eigen::Vector3d(hand->T_wrist_joint_bind(j).translation()); };
  EXPECT_LT(p(J::kWrist).norm(), 1e-12);  // origin at the wrist joint
  // +z points at the middle MCP.
  EXPECT_LT(p(J::kMiddlePhalanxProximal).normalized().cross(Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  EXPECT_LT((hand->palm_normal_wrist() - Eigen::Vector3d::UnitY()).norm(), 1e-9);
  // Anatomy cross-checks independent of the palm-normal formula: the resting thumb is in front
  // of the palm (+y), and for a right hand +x is the little-finger side.
  EXPECT_GT(p(J::kThumbTip).y(), 0.02);
  EXPECT_GT(p(J::kPinkyPhalanxProximal).x(), p(J::kIndexPhalanxProximal).x() + 0.03);
  // The WebXR rig's own convention (-Y of the wrist joint out of the palm) agrees.
  EXPECT_GT((-hand->T_wrist_joint_bind(J::kWrist).linear().col(1)).dot(Eigen::Vector3d::UnitY()), 0.99);
}

TEST(HumanHandModel, LoadsTheLeftHandMirrored) {
  const HumanHandModel* left = generic_hand(HandSide::kLeft);
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(left->side(), HandSide::kLeft);
  EXPECT_EQ(left->num_vertices(), 1360);
  EXPECT_EQ(left->bind_mesh().triangles.size(), 2314u);
  using J = HumanHandJoint;
  auto p = [&](J j) { return Eigen::Vector3d(left->T_wrist_joint_bind(j).translation()); };
  EXPECT_GT(p(J::kThumbTip).y(), 0.02);  // thumb in front of the palm
  // Mirror image of the right hand: +x is now the thumb side.
  EXPECT_LT(p(J::kPinkyPhalanxProximal).x(), p(J::kIndexPhalanxProximal).x() - 0.03);
  EXPECT_GT((-left->T_wrist_joint_bind(J::kWrist).linear().col(1)).dot(Eigen::Vector3d::UnitY()), 0.99);
}

TEST(HumanHandModel, DefaultPathIsTheAssetCache) {
  EXPECT_EQ(default_human_hand_path(HandSide::kRight), generic_hand_path(HandSide::kRight));
  EXPECT_EQ(default_human_hand_path(HandSide::kLeft), generic_hand_path(HandSide::kLeft));
}

TEST(HumanHandModel, MissingFileNamesThePathAndTheSetupScript) {
  const std::string path = temp_path("does_not_exist.glb");
  const std::string error = load_error(path);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("scripts/setup.sh"), std::string::npos) << error;
}

TEST(HumanHandModel, UnreadableFileGivesAssimpsComplaint) {
  const std::string path = temp_path("garbage.glb");
  write_bytes(path, "this is not a glTF file at all\n");
  const std::string error = load_error(path);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("assimp could not read it"), std::string::npos) << error;
}

TEST(HumanHandModel, PlainObjMeshIsRejectedAsUnskinned) {
  const std::string path = temp_path("triangle.obj");
  write_bytes(path, "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n");
  const std::string error = load_error(path);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("expected a skinned mesh"), std::string::npos) << error;
  EXPECT_NE(error.find("no bones"), std::string::npos) << error;
}

TEST(HumanHandModel, GltfWithoutSkinIsRejected) {
  ASSERT_NE(generic_hand(HandSide::kRight), nullptr);
  // The mesh node no longer references the skin: the same file, bones gone.
  const std::string path = patched_right_glb("no_skin.glb", {{"\"skin\":0", "\"skix\":0"}});
  const std::string error = load_error(path);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("expected a skinned mesh"), std::string::npos) << error;
}

TEST(HumanHandModel, MissingJointsAreAllListed) {
  ASSERT_NE(generic_hand(HandSide::kRight), nullptr);
  const std::string path = patched_right_glb(
      "renamed_joints.glb", {{"\"name\":\"index-finger-tip\"", "\"name\":\"index-finger-tix\""},
                             {"\"name\":\"pinky-finger-metacarpal\"", "\"name\":\"pinky-finger-metacarpax\""}});
  const std::string error = load_error(path);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("lacks 2 of the 25"), std::string::npos) << error;
  EXPECT_NE(error.find("index-finger-tip"), std::string::npos) << error;
  EXPECT_NE(error.find("pinky-finger-metacarpal"), std::string::npos) << error;
  EXPECT_EQ(error.find("middle-finger-tip"), std::string::npos) << error;
}

TEST(HumanHandModel, WrongSideIsRejected) {
  ASSERT_NE(generic_hand(HandSide::kRight), nullptr);
  const std::string path = generic_hand_path(HandSide::kLeft);
  const std::string error = load_error(path, HandSide::kRight);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("expected a right hand"), std::string::npos) << error;
  EXPECT_NE(error.find("HandSide::kLeft"), std::string::npos) << error;
  EXPECT_NE(load_error(generic_hand_path(HandSide::kRight), HandSide::kLeft).find("expected a left hand"),
            std::string::npos);
}

}  // namespace
}  // namespace transteleop
