#include "train/model/model_config.h"

#include <utility>

#include "core/config_reader.h"
#include "core/text_match.h"

namespace transteleop {

namespace {

template <typename E>
using Choices = std::vector<std::pair<std::string, E>>;

// A string key restricted to a few names, e.g. recon_norm: l2 | l1.
template <typename E>
E read_choice(ConfigReader& r, const std::string& key, E fallback, const Choices<E>& choices) {
  std::string fallback_name;
  std::vector<std::string> names;
  for (auto& [name, value] : choices) {
    names.push_back(name);
    if (value == fallback) fallback_name = name;
  }
  const std::string v = r.get<std::string>(key, fallback_name);
  for (auto& [name, value] : choices)
    if (name == v) return value;
  std::string list;
  for (auto& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
  throw Error(str(r.where(), ": key '", key, "' expects one of ", list, ", found '", v, "'",
                  did_you_mean(v, names)));
}

[[noreturn]] void bad_value(const ConfigReader& r, const std::string& key, const std::string& expected,
                            const std::string& found) {
  throw Error(str(r.where(), ": key '", key, "' expects ", expected, ", found ", found));
}

int read_positive_int(ConfigReader& r, const std::string& key, int fallback) {
  const int v = r.get<int>(key, fallback);
  if (v <= 0) bad_value(r, key, "an integer > 0", std::to_string(v));
  return v;
}

double read_positive(ConfigReader& r, const std::string& key, double fallback) {
  const double v = r.get<double>(key, fallback);
  if (!(v > 0)) bad_value(r, key, "a number > 0", str(v));
  return v;
}

double read_non_negative(ConfigReader& r, const std::string& key, double fallback) {
  const double v = r.get<double>(key, fallback);
  if (!(v >= 0)) bad_value(r, key, "a number >= 0", str(v));
  return v;
}

std::vector<int> read_widths(ConfigReader& r, const std::string& key, std::vector<int> fallback,
                             bool allow_empty) {
  const std::vector<int> v = r.get<std::vector<int>>(key, fallback);
  std::string found = "[";
  bool ok = allow_empty || !v.empty();
  for (size_t i = 0; i < v.size(); ++i) {
    found += (i ? ", " : "") + std::to_string(v[i]);
    ok = ok && v[i] > 0;
  }
  if (!ok) bad_value(r, key, allow_empty ? "a list of widths > 0" : "a non-empty list of widths > 0",
                     found + "]");
  return v;
}

JointOutput read_joint_output(ConfigReader& m, JointOutput fallback) {
  return read_choice<JointOutput>(m, "joint_output", fallback,
                                  {{"normalized", JointOutput::kNormalized},
                                   {"radians", JointOutput::kRadians}});
}

// The Transteleop structure keys (Transteleop, Robotonly, GANteleop's generator).
void read_transteleop_structure(ConfigReader& m, TransteleopConfig* net) {
  TransteleopConfig c = *net;
  c.variant = read_choice<TransteleopVariant>(
      m, "variant", c.variant,
      {{"compact", TransteleopVariant::kCompact}, {"paper", TransteleopVariant::kPaper}});
  c.base_channels = read_positive_int(m, "base_channels", c.base_channels);
  // The variant's widths (for this base width) are the defaults of the width keys.
  c.pose_width = c.zr_width = 0;
  c.joint_hidden.clear();
  c = resolve_widths(c);
  c.use_stn = m.get("stn", c.use_stn);
  c.stn_identity_init = m.get("stn_identity_init", c.stn_identity_init);
  c.residual_blocks = m.get("residual_blocks", c.residual_blocks);
  if (c.residual_blocks < 0) bad_value(m, "residual_blocks", "an integer >= 0", std::to_string(c.residual_blocks));
  c.dropout = m.get("dropout", c.dropout);
  if (!(c.dropout >= 0 && c.dropout < 1)) bad_value(m, "dropout", "a probability in [0, 1)", str(c.dropout));
  c.pose_width = read_positive_int(m, "pose_width", c.pose_width);
  c.zr_width = read_positive_int(m, "zr_width", c.zr_width);
  c.joint_hidden = read_widths(m, "joint_hidden", c.joint_hidden, false);
  *net = c;
}

void read_model_section(ConfigReader m, ModelConfig* c) {
  switch (c->kind) {
    case ModelKind::kTransteleop:
    case ModelKind::kRobotonly:
      read_transteleop_structure(m, &c->net);
      break;
    case ModelKind::kGanteleop: {
      read_transteleop_structure(m, &c->net);
      ConfigReader d = m.section("discriminator");
      c->discriminator.channels = read_positive_int(d, "channels", c->discriminator.channels);
      c->discriminator.layers = read_positive_int(d, "layers", c->discriminator.layers);
      c->discriminator.conditional = d.get("conditional", c->discriminator.conditional);
      d.finish();
      break;
    }
    case ModelKind::kTeachNet:
      c->teachnet.stem_channels = read_positive_int(m, "stem_channels", c->teachnet.stem_channels);
      c->teachnet.stage_channels = read_widths(m, "stage_channels", c->teachnet.stage_channels, false);
      c->teachnet.fc_widths = read_widths(m, "fc_widths", c->teachnet.fc_widths, false);
      break;
  }
  c->joint_output = read_joint_output(m, c->joint_output);
  m.finish();
}

void read_loss_section(ConfigReader l, ModelConfig* c) {
  LossConfig& w = c->loss;
  auto recon = [&] {
    w.recon_weight = read_non_negative(l, "recon_weight", w.recon_weight);
    w.recon_norm = read_choice<ReconstructionNorm>(
        l, "recon_norm", w.recon_norm, {{"l2", ReconstructionNorm::kL2}, {"l1", ReconstructionNorm::kL1}});
  };
  switch (c->kind) {
    case ModelKind::kTransteleop:
      recon();
      w.joint_weight = read_non_negative(l, "joint_weight", w.joint_weight);
      break;
    case ModelKind::kRobotonly:
      w.joint_weight = read_positive(l, "joint_weight", w.joint_weight);
      break;
    case ModelKind::kGanteleop:
      recon();
      w.joint_weight = read_non_negative(l, "joint_weight", w.joint_weight);
      w.gan_weight = read_non_negative(l, "gan_weight", w.gan_weight);
      w.discriminator_weight = read_positive(l, "discriminator_weight", w.discriminator_weight);
      break;
    case ModelKind::kTeachNet:
      w.robot_weight = read_non_negative(l, "robot_weight", w.robot_weight);
      w.human_weight = read_non_negative(l, "human_weight", w.human_weight);
      w.consistency_weight = read_non_negative(l, "consistency_weight", w.consistency_weight);
      w.joint_limit_weight = read_non_negative(l, "joint_limit_weight", w.joint_limit_weight);
      break;
  }
  l.finish();
}

// type, then that type's keys; the schedule keys for both.
OptimizerConfig read_optimizer_keys(ConfigReader& o, OptimizerConfig c) {
  c.type = read_choice<OptimizerType>(o, "type", c.type,
                                      {{"adam", OptimizerType::kAdam}, {"sgd", OptimizerType::kSgd}});
  if (c.type == OptimizerType::kAdam) {
    c.adam.lr = read_positive(o, "lr", c.adam.lr);
    const std::vector<double> betas = o.get<std::vector<double>>("betas", {c.adam.beta1, c.adam.beta2});
    if (betas.size() != 2 || !(betas[0] >= 0 && betas[0] < 1 && betas[1] >= 0 && betas[1] < 1))
      bad_value(o, "betas", "two numbers in [0, 1), e.g. [0.5, 0.999]",
                str("a list of ", betas.size(), betas.size() == 2 ? " out of range" : ""));
    c.adam.beta1 = betas[0];
    c.adam.beta2 = betas[1];
    c.adam.eps = read_positive(o, "eps", c.adam.eps);
    c.adam.weight_decay = read_non_negative(o, "weight_decay", c.adam.weight_decay);
  } else {
    c.sgd.lr = read_positive(o, "lr", c.sgd.lr);
    c.sgd.momentum = o.get("momentum", c.sgd.momentum);
    if (!(c.sgd.momentum >= 0 && c.sgd.momentum < 1))
      bad_value(o, "momentum", "a number in [0, 1)", str(c.sgd.momentum));
    c.sgd.weight_decay = read_non_negative(o, "weight_decay", c.sgd.weight_decay);
  }
  c.step_epochs = read_positive_int(o, "step_epochs", c.step_epochs);
  c.gamma = read_positive(o, "gamma", c.gamma);
  return c;
}

void read_optimizer_section(ConfigReader o, ModelConfig* c) {
  c->optimizer = read_optimizer_keys(o, c->optimizer);
  if (c->kind == ModelKind::kGanteleop) {
    // The discriminator's optimizer: the generator's settings unless its subsection says more.
    ConfigReader d = o.section("discriminator");
    c->discriminator_optimizer = read_optimizer_keys(d, c->optimizer);
    d.finish();
  }
  o.finish();
}

}  // namespace

const char* model_kind_name(ModelKind kind) {
  switch (kind) {
    case ModelKind::kTransteleop: return "transteleop";
    case ModelKind::kRobotonly: return "robotonly";
    case ModelKind::kTeachNet: return "teachnet";
    case ModelKind::kGanteleop: return "ganteleop";
  }
  return "?";
}

std::unique_ptr<Optimizer> OptimizerConfig::make(std::vector<ParamRef> params) const {
  if (type == OptimizerType::kAdam) return std::make_unique<Adam>(std::move(params), adam);
  return std::make_unique<Sgd>(std::move(params), sgd);
}

ModelConfig default_model_config(ModelKind kind) {
  ModelConfig c;
  c.kind = kind;
  c.net = resolve_widths(c.net);
  if (kind == ModelKind::kRobotonly) {
    c.net.decoder = false;  // encoder + embedding + joint module
    c.net.use_stn = false;  // the robot images come from one fixed frontal camera
  }
  if (kind == ModelKind::kTeachNet) c.joint_output = JointOutput::kRadians;  // the release's
  if (kind == ModelKind::kGanteleop) {
    // docs/paper_facts.md §1, the release's GAN settings: lr 2e-4 for both, lambda_L1 150 on an L1
    // reconstruction, lambda_GAN 1.
    c.loss.recon_weight = 150;
    c.loss.recon_norm = ReconstructionNorm::kL1;
    c.optimizer.adam.lr = 2e-4;
    c.discriminator_optimizer = c.optimizer;
  }
  return c;
}

ModelConfig read_model_config(ConfigReader& root) {
  ConfigReader m = root.section("model");
  const ModelKind kind = read_choice<ModelKind>(m, "kind", ModelKind::kTransteleop,
                                                {{"transteleop", ModelKind::kTransteleop},
                                                 {"robotonly", ModelKind::kRobotonly},
                                                 {"teachnet", ModelKind::kTeachNet},
                                                 {"ganteleop", ModelKind::kGanteleop}});
  if (!m.has("kind"))
    throw Error(str(m.where(), ": missing required key 'kind' (transteleop, robotonly, teachnet "
                               "or ganteleop)"));
  ModelConfig c = default_model_config(kind);
  read_model_section(m, &c);
  read_loss_section(root.section("loss"), &c);
  read_optimizer_section(root.section("optimizer"), &c);
  return c;
}

}  // namespace transteleop
