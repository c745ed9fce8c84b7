#include "runtime/inference_model.h"

#include "core/error.h"

namespace transteleop {

const char* precision_name(ModelPrecision p) { return p == ModelPrecision::kBf16 ? "bf16" : "fp32"; }

const FoldedLayer& InferenceModel::layer(const std::string& name) const {
  for (const FoldedLayer& l : layers)
    if (l.name == name) return l;
  throw Error(str("inference model: no layer '", name, "'"));
}

namespace {

FoldedLayer conv(std::string name, int in, int out, int kernel, int stride, int pad, int reflect,
                 Activation act) {
  FoldedLayer l;
  l.name = std::move(name);
  l.kind = FoldedLayer::Kind::kConv;
  l.in = in, l.out = out, l.kernel = kernel, l.stride = stride, l.pad = pad, l.reflect_pad = reflect;
  l.act = act;
  return l;
}

FoldedLayer linear(std::string name, int in, int out, Activation act) {
  FoldedLayer l;
  l.name = std::move(name);
  l.kind = FoldedLayer::Kind::kLinear;
  l.in = in, l.out = out;
  l.act = act;
  return l;
}

}  // namespace

std::vector<FoldedLayer> expected_layers(const TransteleopConfig& in) {
  const TransteleopConfig c = resolve_widths(in);
  const Activation none = Activation::kNone, relu = Activation::kReLU,
                   lrelu = Activation::kLeakyReLU;
  std::vector<FoldedLayer> layers;
  const int S = c.image_size;
  if (c.use_stn) {
    const int a = (S - 7 + 1) / 2, b = (a - 5 + 1) / 2;  // conv7 + pool 2, conv5 + pool 2
    TT_CHECK(b > 0, "STN input size ", S, " too small");
    layers.push_back(conv("stn.loc1", 1, 8, 7, 1, 0, 0, none));
    layers.push_back(conv("stn.loc2", 8, 10, 5, 1, 0, 0, none));
    layers.push_back(linear("stn.fc1", 10 * b * b, 256, relu));
    layers.push_back(linear("stn.fc2", 256, 32, relu));
    layers.push_back(linear("stn.fc3", 32, 6, none));
  }
  const int B = c.base_channels, top = 16 * B, m = S / 16;
  layers.push_back(conv("enc.conv0", 1, B, 7, 1, 0, 3, lrelu));
  int i = 1;
  for (int ch = B; ch < top; ch *= 2, ++i)
    layers.push_back(conv(str("enc.conv", i), ch, ch * 2, 3, 2, 1, 0, lrelu));
  for (int r = 0; r < c.residual_blocks; ++r) {
    layers.push_back(conv(str("enc.res", r, ".branch1"), top, top, 3, 1, 0, 1, relu));
    layers.push_back(conv(str("enc.res", r, ".branch2"), top, top, 3, 1, 0, 1, none));
  }
  layers.push_back(linear("emb.pose", top * m * m, c.pose_width, lrelu));
  layers.push_back(linear("emb.r", c.pose_width, c.zr_width, relu));
  int width = c.zr_width, k = 0;
  for (int h : c.joint_hidden) {
    layers.push_back(linear(str("joint.fc", k++), width, h, relu));
    width = h;
  }
  layers.push_back(linear(str("joint.fc", k), width, c.joints, none));
  return layers;
}

}  // namespace transteleop
