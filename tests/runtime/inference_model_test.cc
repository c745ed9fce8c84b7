#include "runtime/inference_model.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace transteleop {
namespace {

TEST(ExpectedLayersTest, CompactWithStnHasThePaperLayersInOrder) {
  const std::vector<FoldedLayer> layers = expected_layers(TransteleopConfig{});
  std::vector<std::string> names;
  for (const FoldedLayer& l : layers) names.push_back(l.name);
  const std::vector<std::string> want = {
      "stn.loc1", "stn.loc2", "stn.fc1", "stn.fc2", "stn.fc3", "enc.conv0", "enc.conv1",
      "enc.conv2", "enc.conv3", "enc.conv4", "enc.res0.branch1", "enc.res0.branch2",
      "enc.res1.branch1", "enc.res1.branch2", "enc.res2.branch1", "enc.res2.branch2", "emb.pose",
      "emb.r", "joint.fc0", "joint.fc1", "joint.fc2"};
  EXPECT_EQ(names, want);
  // The STN's flat size for 96 input: (96 - 6) / 2 = 45, (45 - 4) / 2 = 20 -> 10 x 20 x 20.
  EXPECT_EQ(layers[2].in, 4000);
  // The encoder ends at 16B = 512 channels of 6 x 6.
  EXPECT_EQ(layers[16].in, 512 * 6 * 6);
  EXPECT_EQ(layers[9].out, 512);
  EXPECT_EQ(layers[9].stride, 2);
  EXPECT_EQ(layers[5].reflect_pad, 3);
  EXPECT_EQ(layers.back().out, 22);
  EXPECT_EQ(layers.back().act, Activation::kNone);
}

TEST(ExpectedLayersTest, PaperVariantWidthsAndNoStn) {
  TransteleopConfig c;
  c.variant = TransteleopVariant::kPaper;
  c.use_stn = false;
  const std::vector<FoldedLayer> layers = expected_layers(c);
  EXPECT_EQ(layers.front().name, "enc.conv0");
  InferenceModel m;
  m.layers = layers;
  EXPECT_EQ(m.layer("emb.pose").out, 8192);
  EXPECT_EQ(m.layer("emb.r").out, 18432);  // Z = F
  EXPECT_EQ(m.layer("joint.fc0").out, 8192);
  EXPECT_THROW(m.layer("stn.loc1"), Error);
}

}  // namespace
}  // namespace transteleop
