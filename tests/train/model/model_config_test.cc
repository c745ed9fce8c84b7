// The model/loss/optimizer sections of a training YAML: the shipped configs, the presets, and the
// errors (unknown keys with the closest valid one; bad values naming file, key, expected, found).
#include "train/model/model_config.h"

#include <gtest/gtest.h>

#include "core/config_reader.h"

namespace transteleop {
namespace {

ModelConfig parse(const std::string& yaml) {
  ConfigReader root = ConfigReader::parse(yaml, "test.yaml");
  ModelConfig c = read_model_config(root);
  root.finish();
  return c;
}

ModelConfig load(const std::string& name) {
  ConfigReader root = ConfigReader::load(std::string(TT_SOURCE_DIR) + "/configs/train/" + name);
  ModelConfig c = read_model_config(root);
  root.finish();
  return c;
}

// The message of the Error that parsing `yaml` throws ("" if none).
std::string error_of(const std::string& yaml) {
  try {
    parse(yaml);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << text

TEST(ModelConfigTest, CompactConfigIsTheCompactPreset) {
  const ModelConfig c = load("transteleop_compact.yaml");
  EXPECT_EQ(c.kind, ModelKind::kTransteleop);
  const TransteleopConfig preset = resolve_widths(TransteleopConfig{});
  EXPECT_EQ(c.net.variant, TransteleopVariant::kCompact);
  EXPECT_TRUE(c.net.use_stn);
  EXPECT_EQ(c.net.base_channels, 32);
  EXPECT_EQ(c.net.pose_width, 512);
  EXPECT_EQ(c.net.zr_width, 512);
  EXPECT_EQ(c.net.joint_hidden, (std::vector<int>{512, 128}));
  EXPECT_EQ(c.net.residual_blocks, preset.residual_blocks);
  EXPECT_EQ(c.net.dropout, 0.5);
  EXPECT_EQ(c.joint_output, JointOutput::kNormalized);
  EXPECT_EQ(c.loss.recon_weight, 1);
  EXPECT_EQ(c.loss.joint_weight, 10);
  EXPECT_EQ(c.loss.recon_norm, ReconstructionNorm::kL2);
  EXPECT_EQ(c.optimizer.type, OptimizerType::kAdam);
  EXPECT_DOUBLE_EQ(c.optimizer.adam.lr, 0.002);
  EXPECT_DOUBLE_EQ(c.optimizer.adam.beta1, 0.5);
  EXPECT_DOUBLE_EQ(c.optimizer.adam.beta2, 0.999);
  EXPECT_EQ(c.optimizer.step_epochs, 30);
  EXPECT_DOUBLE_EQ(c.optimizer.schedule().lr(30), 0.0002);
  // The compact parameter count of docs/paper_facts.md §1 (about 37.9M).
  TransteleopNet net(c.net);
  EXPECT_NEAR(double(net.num_params()), 37.9e6, 0.1e6);
}

TEST(ModelConfigTest, PaperAndNoStnConfigs) {
  const ModelConfig p = load("transteleop_paper.yaml");
  EXPECT_EQ(p.net.variant, TransteleopVariant::kPaper);
  EXPECT_EQ(p.net.pose_width, 8192);
  EXPECT_EQ(p.net.zr_width, 18432);
  EXPECT_EQ(p.net.joint_hidden, (std::vector<int>{8192, 128}));
  TransteleopConfig paper;
  paper.variant = TransteleopVariant::kPaper;
  EXPECT_EQ(resolve_widths(paper).zr_width, 18432);
  const ModelConfig n = load("transteleop_nostn.yaml");
  EXPECT_FALSE(n.net.use_stn);
  EXPECT_EQ(n.net.zr_width, 512);
}

TEST(ModelConfigTest, WidthsComeFromTheConfig) {
  const ModelConfig c = parse(
      "model: {kind: transteleop, variant: paper, base_channels: 8, residual_blocks: 1,\n"
      "        dropout: 0.1, joint_hidden: [64, 32, 16], joint_output: radians}\n");
  // The paper preset follows the base width: Z_R = 16 * 8 * 6 * 6.
  EXPECT_EQ(c.net.zr_width, 128 * 36);
  EXPECT_EQ(c.net.pose_width, 8192);
  EXPECT_EQ(c.net.residual_blocks, 1);
  EXPECT_DOUBLE_EQ(c.net.dropout, 0.1);
  EXPECT_EQ(c.net.joint_hidden, (std::vector<int>{64, 32, 16}));
  EXPECT_EQ(c.joint_output, JointOutput::kRadians);
  TransteleopNet net(c.net);
  int joint_layers = 0;
  for (auto& p : net.params()) joint_layers += p.name.rfind("joint.", 0) == 0 && p.name.ends_with("fc.weight");
  EXPECT_EQ(joint_layers, 4);
}

TEST(ModelConfigTest, OptimizerSection) {
  const ModelConfig s = parse(
      "model: {kind: transteleop}\n"
      "optimizer: {type: sgd, lr: 0.05, momentum: 0.8, step_epochs: 10, gamma: 0.5}\n");
  EXPECT_EQ(s.optimizer.type, OptimizerType::kSgd);
  EXPECT_DOUBLE_EQ(s.optimizer.sgd.lr, 0.05);
  EXPECT_DOUBLE_EQ(s.optimizer.sgd.momentum, 0.8);
  EXPECT_DOUBLE_EQ(s.optimizer.schedule().lr(25), 0.05 * 0.25);
  // Adam's keys do not belong to sgd.
  EXPECT_HAS(error_of("model: {kind: transteleop}\noptimizer: {type: sgd, betas: [0.5, 0.9]}\n"),
             "unknown key 'betas'");
}

TEST(ModelConfigTest, UnknownKeysNameTheClosestValidKey) {
  const std::string e = error_of("model: {kind: transteleop, dropuot: 0.2}\n");
  EXPECT_HAS(e, "test.yaml");
  EXPECT_HAS(e, "section model");
  EXPECT_HAS(e, "unknown key 'dropuot'");
  EXPECT_HAS(e, "did you mean 'dropout'");
  EXPECT_HAS(error_of("model: {kind: transteleop}\nloss: {joint_wieght: 5}\n"),
             "did you mean 'joint_weight'");
  // A key of another kind is unknown here: TeachNet's consistency weight on Transteleop.
  EXPECT_HAS(error_of("model: {kind: transteleop}\nloss: {consistency_weight: 1}\n"),
             "unknown key 'consistency_weight'");
  EXPECT_HAS(error_of("model: {kind: transteleop}\noptimizer: {lr: 0.1, beats: [0.5, 0.9]}\n"),
             "did you mean 'betas'");
}

TEST(ModelConfigTest, BadValuesNameKeyExpectedAndFound) {
  std::string e = error_of("model: {kind: transteleop}\noptimizer: {lr: -0.1}\n");
  EXPECT_HAS(e, "test.yaml");
  EXPECT_HAS(e, "section optimizer");
  EXPECT_HAS(e, "'lr' expects a number > 0, found -0.1");
  e = error_of("model: {kind: transteleop}\noptimizer: {lr: fast}\n");
  EXPECT_HAS(e, "'lr' expects a number, found 'fast'");
  e = error_of("model: {kind: transtelop}\n");
  EXPECT_HAS(e, "'kind' expects one of");
  EXPECT_HAS(e, "found 'transtelop'");
  EXPECT_HAS(e, "did you mean 'transteleop'");
  EXPECT_HAS(error_of("model: {variant: compact}\n"), "missing required key 'kind'");
  EXPECT_HAS(error_of("model: {kind: transteleop, variant: large}\n"), "found 'large'");
  EXPECT_HAS(error_of("model: {kind: transteleop, dropout: 1.5}\n"), "'dropout' expects a probability in [0, 1)");
  EXPECT_HAS(error_of("model: {kind: transteleop, joint_hidden: [64, 0]}\n"),
             "'joint_hidden' expects a non-empty list of widths > 0, found [64, 0]");
  EXPECT_HAS(error_of("model: {kind: transteleop, joint_output: degrees}\n"), "'normalized', 'radians'");
  EXPECT_HAS(error_of("model: {kind: transteleop}\nloss: {recon_norm: l3}\n"), "found 'l3'");
  EXPECT_HAS(error_of("model: {kind: transteleop}\noptimizer: {betas: [0.5]}\n"),
             "'betas' expects two numbers in [0, 1)");
  EXPECT_HAS(error_of("model: {kind: transteleop}\noptimizer: {step_epochs: 0}\n"),
             "'step_epochs' expects an integer > 0, found 0");
}

TEST(ModelConfigTest, KindDefaults) {
  const ModelConfig r = parse("model: {kind: robotonly}\n");
  EXPECT_FALSE(r.net.decoder);
  EXPECT_FALSE(r.net.use_stn);
  const ModelConfig g = parse("model: {kind: ganteleop}\n");
  EXPECT_DOUBLE_EQ(g.optimizer.adam.lr, 2e-4);
  EXPECT_DOUBLE_EQ(g.discriminator_optimizer.adam.lr, 2e-4);
  EXPECT_EQ(g.loss.recon_weight, 150);
  EXPECT_EQ(g.loss.recon_norm, ReconstructionNorm::kL1);
  EXPECT_EQ(g.discriminator.channels, 32);
  EXPECT_EQ(g.discriminator.layers, 2);
  const ModelConfig g2 = parse(
      "model: {kind: ganteleop, discriminator: {channels: 16, conditional: true}}\n"
      "optimizer: {lr: 0.001, discriminator: {lr: 0.0005}}\n");
  EXPECT_EQ(g2.discriminator.channels, 16);
  EXPECT_TRUE(g2.discriminator.conditional);
  EXPECT_DOUBLE_EQ(g2.optimizer.adam.lr, 0.001);
  EXPECT_DOUBLE_EQ(g2.discriminator_optimizer.adam.lr, 0.0005);
  EXPECT_DOUBLE_EQ(g2.discriminator_optimizer.adam.beta1, 0.5);
  const ModelConfig t = parse("model: {kind: teachnet, stage_channels: [16, 32]}\n");
  EXPECT_EQ(t.teachnet.stage_channels, (std::vector<int>{16, 32}));
  EXPECT_EQ(t.joint_output, JointOutput::kRadians);
  EXPECT_HAS(error_of("model: {kind: teachnet, pose_width: 5}\n"), "unknown key 'pose_width'");
}

}  // namespace
}  // namespace transteleop
