// The hand mapping YAML: the shipped Shadow map, and bad maps rejected with messages that name
// what is wrong and the closest valid name.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "core/error.h"
#include "dataset/hand_mapping.h"
#include "dataset/retargeter.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class HandMappingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new RobotModel(load_robot_model(kShadowBuiltinSpec));
    shipped_ = new std::string(read_text(shadow_mapping_path(TT_SOURCE_DIR)));
    ASSERT_FALSE(shipped_->empty());
  }
  static void TearDownTestSuite() {
    delete shipped_;
    delete model_;
  }
  // The shipped map with the first occurrence of `from` replaced by `to`.
  static std::string edited(const std::string& from, const std::string& to) {
    std::string text = *shipped_;
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
  }
  // The Error message of parsing `text`, or "" when it parses.
  static std::string error_of(const std::string& text) {
    try {
      parse_hand_mapping(text, "test.yaml", *model_);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  static RobotModel* model_;
  static std::string* shipped_;
};
RobotModel* HandMappingTest::model_ = nullptr;
std::string* HandMappingTest::shipped_ = nullptr;

TEST_F(HandMappingTest, ShippedShadowMapLoads) {
  const HandMapping m = load_hand_mapping(shadow_mapping_path(TT_SOURCE_DIR), *model_);
  EXPECT_EQ(m.robot, kShadowBuiltinSpec);
  EXPECT_EQ(m.human_side, HandSide::kRight);
  EXPECT_EQ(model_->link(m.palm_link).name, "rh_palm");
  ASSERT_EQ(m.fingers.size(), 5u);
  EXPECT_EQ(m.fingers[0].name, "thumb");
  EXPECT_EQ(m.fingers[4].name, "little");
  for (const FingerMapping& f : m.fingers) {
    EXPECT_EQ(f.chain.size(), 4u) << f.name;
    EXPECT_EQ(f.position_goals.size(), 2u) << f.name;  // tip (1) and middle (0.2)
    EXPECT_EQ(f.position_goals[0].chain_index, 3);
    EXPECT_EQ(f.position_goals[0].weight, 1.0);
    EXPECT_EQ(f.position_goals[1].weight, 0.2);
    for (const DirectionGoalSpec& d : f.direction_goals) EXPECT_EQ(d.weight, 0.1);
  }
  EXPECT_EQ(m.fingers[0].direction_goals.size(), 2u);  // thumb proximal and middle
  EXPECT_EQ(model_->link(m.fingers[1].robot_chain[3].link).name, "rh_fftip");
  // Every BigHand keypoint is mapped.
  for (const RobotPoint& p : m.keypoints) EXPECT_GE(p.link, 0);
  EXPECT_EQ(m.output_joint_names, shadow_release_joint_names());
  EXPECT_EQ(m.fixed_joints.size(), 2u);
  EXPECT_EQ(m.couplings.size(), 4u);
  EXPECT_EQ(m.collision.capsules.size(), 15u);
  EXPECT_EQ(m.collision.groups.size(), 5u);
  EXPECT_EQ(m.collision.group_pairs.size(), 10u);
  EXPECT_EQ(m.collision.pairs.size(), 90u);  // 15 capsules, 3 per finger: 105 - 5 * 3
  // The limits are the release's (docs/paper_facts.md section 3) within the URDF's.
  const ReleaseJointLimits release = shadow_release_joint_limits();
  for (int i = 0; i < 22; ++i) {
    const int dof = m.output_dofs[i];
    EXPECT_NEAR(m.lower_limits[dof], release.lower_rad[i], 1e-3) << m.output_joint_names[i];
    EXPECT_NEAR(m.upper_limits[dof], release.upper_rad[i], 1e-3) << m.output_joint_names[i];
    EXPECT_GE(m.lower_limits[dof], model_->lower_limits()[dof]);
    EXPECT_LE(m.upper_limits[dof], model_->upper_limits()[dof]);
  }
}

TEST_F(HandMappingTest, ShippedMapFitsTheRealShadowUrdf) {
  // A missing URDF fails the test, naming the file and how to point the build at it.
  ASSERT_TRUE(testing_support::shadow_urdf_present());
  const std::string urdf = testing_support::shadow_urdf_path();
  RobotLoadOptions options;
  options.load_meshes = false;
  const RobotModel real = load_robot_model(urdf, options);
  const HandMapping m = load_hand_mapping(shadow_mapping_path(TT_SOURCE_DIR), real);
  Retargeter retargeter(real, m);
  // The built-in and the real hand have the same kinematics: the same reference geometry.
  const HandMapping builtin_map = load_hand_mapping(shadow_mapping_path(TT_SOURCE_DIR), *model_);
  Retargeter builtin(*model_, builtin_map);
  for (size_t f = 0; f < m.fingers.size(); ++f)
    for (size_t k = 0; k < m.fingers[f].chain.size() - 1; ++k)
      EXPECT_NEAR(retargeter.reference().segment_lengths_m[f][k],
                  builtin.reference().segment_lengths_m[f][k], 1e-6);
}

TEST_F(HandMappingTest, UnknownLinkNamesTheLinkAndTheClosest) {
  const std::string e = error_of(edited("ITIP: rh_fftip", "ITIP: rh_fftp"));
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'ITIP'"), std::string::npos) << e;
  EXPECT_NE(e.find("rh_fftp"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'rh_fftip'"), std::string::npos) << e;
}

TEST_F(HandMappingTest, UnknownKeyNamesTheClosestValidKey) {
  std::string e = error_of(edited("palm_frame:", "palm_fame:"));
  EXPECT_NE(e.find("unknown key 'palm_fame'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'palm_frame'"), std::string::npos) << e;
  // Inside a section, too.
  e = error_of(edited("    chain: [IMCP, IPIP, IDIP, ITIP]", "    chian: [IMCP, IPIP, IDIP, ITIP]"));
  EXPECT_NE(e.find("fingers.index"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required key 'chain'"), std::string::npos) << e;
  e = error_of(edited("  margin_m: 0.0", "  margin: 0.0"));
  EXPECT_NE(e.find("unknown key 'margin'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'margin_m'"), std::string::npos) << e;
}

TEST_F(HandMappingTest, UnknownKeypointAndJointNamesTheClosest) {
  std::string e = error_of(edited("position_goals: {ITIP: 1.0, IPIP: 0.2}",
                                  "position_goals: {ITP: 1.0, IPIP: 0.2}"));
  EXPECT_NE(e.find("unknown BigHand keypoint 'ITP'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean"), std::string::npos) << e;
  e = error_of(edited("rh_FFJ1: rh_FFJ2", "rh_FFJ1: rh_FFJ22"));
  EXPECT_NE(e.find("rh_FFJ22"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'rh_FFJ2'"), std::string::npos) << e;
}

TEST_F(HandMappingTest, InconsistentMapsAreRejected) {
  // A limit override may only narrow the model's limits.
  std::string e = error_of(edited("rh_FFJ3: [0.0, 1.571]", "rh_FFJ3: [-1.0, 1.571]"));
  EXPECT_NE(e.find("outside the model's limits"), std::string::npos) << e;
  // A fixed joint has no value to set.
  e = error_of(edited("output_joints: [rh_FFJ4,", "output_joints: [rh_fftip,"));
  EXPECT_NE(e.find("output_joints"), std::string::npos) << e;
  EXPECT_NE(e.find("actuated joint 'rh_fftip'"), std::string::npos) << e;
  // A joint in two couplings.
  e = error_of(edited("rh_MFJ1: rh_MFJ2", "rh_MFJ1: rh_FFJ2"));
  EXPECT_NE(e.find("two couplings"), std::string::npos) << e;
  // A position goal off the finger's chain, and on the chain's base.
  e = error_of(edited("position_goals: {ITIP: 1.0, IPIP: 0.2}", "position_goals: {MTIP: 1.0}"));
  EXPECT_NE(e.find("not in this finger's chain"), std::string::npos) << e;
  e = error_of(edited("position_goals: {ITIP: 1.0, IPIP: 0.2}", "position_goals: {IMCP: 1.0}"));
  EXPECT_NE(e.find("base"), std::string::npos) << e;
  // Negative weights, a capsule with a negative radius, an unknown collision mode.
  e = error_of(edited("position_goals: {ITIP: 1.0, IPIP: 0.2}", "position_goals: {ITIP: -1.0}"));
  EXPECT_NE(e.find("must be >= 0"), std::string::npos) << e;
  e = error_of(edited("radius_m: 0.0095, group: th}", "radius_m: -0.0095, group: th}"));
  EXPECT_NE(e.find("radius_m"), std::string::npos) << e;
  e = error_of(edited("mode: when_colliding", "mode: when_coliding"));
  EXPECT_NE(e.find("did you mean 'when_colliding'"), std::string::npos) << e;
  // One keypoint in two fingers' chains.
  e = error_of(edited("chain: [MMCP, MPIP, MDIP, MTIP]\n    position_goals: {MTIP: 1.0, MPIP: 0.2}",
                      "chain: [MMCP, MPIP, MDIP, ITIP]\n    position_goals: {ITIP: 1.0, MPIP: 0.2}"));
  EXPECT_NE(e.find("in the chains of two fingers"), std::string::npos) << e;
}

TEST_F(HandMappingTest, TheRetargeterRejectsAMapThatLetsThePalmMove) {
  const HandMapping m = parse_hand_mapping(edited("fixed_joints: {rh_WRJ2: 0.0, rh_WRJ1: 0.0}",
                                                  "fixed_joints: {rh_WRJ2: 0.0}"),
                                           "test.yaml", *model_);
  try {
    Retargeter retargeter(*model_, m);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rh_WRJ1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fixed_joints"), std::string::npos) << e.what();
  }
}

TEST_F(HandMappingTest, ChainPointsOnTheSameSpotAreRejected) {
  // IPIP mapped to the proximal link's origin = the MCP: a zero-length segment.
  const HandMapping m =
      parse_hand_mapping(edited("IPIP: rh_ffmiddle", "IPIP: rh_ffproximal"), "test.yaml", *model_);
  try {
    Retargeter retargeter(*model_, m);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("IMCP and IPIP"), std::string::npos) << e.what();
  }
}

TEST_F(HandMappingTest, MissingFileIsAnError) {
  try {
    load_hand_mapping("/nonexistent/map.yaml", *model_);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/map.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace transteleop
