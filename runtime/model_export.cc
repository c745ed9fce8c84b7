#include "runtime/model_export.h"

#include <cmath>
#include <vector>

#include "core/error.h"
#include "runtime/bf16.h"

namespace transteleop {

namespace {

class TensorLookup {
 public:
  explicit TensorLookup(const NamedTensors& t) : tensors_(t) {}
  // The tensor `name` with `shape`; Error naming it when absent, misshapen or not finite.
  const Tensor& get(const std::string& name, const Shape& shape) const {
    const auto it = tensors_.find(name);
    if (it == tensors_.end() || !it->second)
      throw Error(str("export: the model has no tensor '", name, "' (is it a Transteleop generator ",
                      "of this structure?)"));
    const Tensor& t = *it->second;
    if (t.shape() != shape)
      throw Error(str("export: tensor '", name, "' has shape ", t.shape(), ", the structure needs ", shape));
    for (int64_t i = 0; i < t.size(); ++i)
      if (!std::isfinite(t[i]))
        throw Error(str("export: tensor '", name, "' holds a non-finite value (", t[i], ") at index ", i));
    return t;
  }
  bool has(const std::string& name) const { return tensors_.count(name) > 0; }

 private:
  const NamedTensors& tensors_;
};

// Where a folded layer's tensors live in the generator: its layer prefix ("enc.conv0.conv."), and
// the BatchNorm prefix ("enc.conv0.bn.") when it has one.
struct Source {
  std::string layer, bn;
};

Source source_of(const FoldedLayer& l) {
  const std::string& n = l.name;
  if (n.rfind("stn.loc", 0) == 0) return {n + ".", ""};
  if (n.rfind("stn.fc", 0) == 0) return {n + ".fc.", ""};
  if (l.kind == FoldedLayer::Kind::kConv) return {n + ".conv.", n + ".bn."};
  // The joint module's last layer has no BatchNorm; every other block of the generator has one.
  const bool last_joint = n.rfind("joint.fc", 0) == 0 && l.act == Activation::kNone;
  return {n + ".fc.", last_joint ? "" : n + ".bn."};
}

}  // namespace

InferenceModel fold_transteleop(const TransteleopConfig& net_in, const NamedTensors& tensors,
                                const JointOutputMap& joint_map, ModelInfo info,
                                const ExportOptions& options) {
  InferenceModel m;
  m.net = resolve_widths(net_in);
  m.net.decoder = false;
  if (joint_map.joints() != m.net.joints)
    throw Error(str("export: the joint map has ", joint_map.joints(), " joints, the network ", m.net.joints));
  if (int(info.joint_names.size()) != m.net.joints || int(info.lower_rad.size()) != m.net.joints ||
      int(info.upper_rad.size()) != m.net.joints)
    throw Error(str("export: ", info.joint_names.size(), " joint names and ", info.lower_rad.size(),
                    " limits for a network of ", m.net.joints, " joints"));
  m.info = std::move(info);
  m.layers = expected_layers(m.net);
  const TensorLookup lookup(tensors);
  for (FoldedLayer& l : m.layers) {
    const Source src = source_of(l);
    const int64_t fan_in = l.kind == FoldedLayer::Kind::kConv ? int64_t(l.in) * l.kernel * l.kernel : l.in;
    const Shape wshape = l.kind == FoldedLayer::Kind::kConv ? Shape{l.out, l.in, l.kernel, l.kernel}
                                                            : Shape{l.out, l.in};
    const Tensor& W = lookup.get(src.layer + "weight", wshape);
    // Encoder convs have no bias (the BatchNorm's beta plays it); the STN's and the linears' do.
    const Tensor* b = lookup.has(src.layer + "bias") ? &lookup.get(src.layer + "bias", {l.out}) : nullptr;
    std::vector<double> scale(l.out, 1.0), shift(l.out, 0.0);
    for (int o = 0; o < l.out; ++o) shift[o] = b ? (*b)[o] : 0.0;
    if (!src.bn.empty()) {
      const Tensor& gamma = lookup.get(src.bn + "weight", {l.out});
      const Tensor& beta = lookup.get(src.bn + "bias", {l.out});
      const Tensor& mean = lookup.get(src.bn + "running_mean", {l.out});
      const Tensor& var = lookup.get(src.bn + "running_var", {l.out});
      for (int o = 0; o < l.out; ++o) {
        if (!(var[o] >= 0))
          throw Error(str("export: '", src.bn, "running_var' [", o, "] = ", var[o], " is negative"));
        scale[o] = double(gamma[o]) / std::sqrt(double(var[o]) + options.bn_eps);
        shift[o] = scale[o] * (shift[o] - double(mean[o])) + double(beta[o]);
      }
    }
    if (&l == &m.layers.back() && joint_map.mode == JointOutput::kNormalized) {
      for (int o = 0; o < l.out; ++o) {
        const double range = double(joint_map.upper_rad[o]) - double(joint_map.lower_rad[o]);
        scale[o] *= range;
        shift[o] = shift[o] * range + double(joint_map.lower_rad[o]);
      }
    }
    l.weight.resize(wshape);
    l.bias.resize({l.out});
    for (int o = 0; o < l.out; ++o) {
      for (int64_t i = 0; i < fan_in; ++i)
        l.weight[o * fan_in + i] = float(scale[o] * double(W[o * fan_in + i]));
      l.bias[o] = float(shift[o]);
    }
  }
  if (options.precision == ModelPrecision::kBf16) round_weights_to_bf16(&m);
  return m;
}

void round_weights_to_bf16(InferenceModel* model) {
  std::vector<uint16_t> bits;
  for (FoldedLayer& l : model->layers) {
    bits.resize(size_t(l.weight.size()));
    round_to_bf16_in_place(l.weight.data(), l.weight.size(), bits.data());
  }
  model->precision = ModelPrecision::kBf16;
}

}  // namespace transteleop
