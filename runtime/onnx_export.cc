#include "runtime/onnx_export.h"

#include <onnx/onnx_pb.h>

#include <bit>
#include <charconv>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"

namespace transteleop {

namespace {

static_assert(std::endian::native == std::endian::little, "ONNX raw_data is little-endian");

// The graph under construction: nodes, initializers and the constants shared between nodes.
// Every value is named after what makes it ("enc.conv0", "enc.conv0.pad", "stn.grid"), and each
// node after its output, so a runtime's error or profile names the layer.
class GraphWriter {
 public:
  explicit GraphWriter(onnx::GraphProto* graph) : graph_(graph) {}

  void add_floats(const std::string& name, const std::vector<int64_t>& dims, const float* data) {
    onnx::TensorProto* t = graph_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    int64_t n = 1;
    for (int64_t d : dims) t->add_dims(d), n *= d;
    t->set_raw_data(data, size_t(n) * sizeof(float));
  }
  // A 1-D int64 constant (pads, shapes), made once per value.
  std::string int64_constant(const std::string& name, const std::vector<int64_t>& values) {
    if (!constants_.insert(name).second) return name;
    onnx::TensorProto* t = graph_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::INT64);
    t->add_dims(int64_t(values.size()));
    t->set_raw_data(values.data(), values.size() * sizeof(int64_t));
    return name;
  }
  onnx::NodeProto* node(const std::string& op, const std::vector<std::string>& inputs,
                        const std::string& output) {
    onnx::NodeProto* n = graph_->add_node();
    n->set_op_type(op);
    n->set_name(output);
    for (const std::string& in : inputs) n->add_input(in);
    n->add_output(output);
    return n;
  }

 private:
  onnx::GraphProto* graph_;
  std::set<std::string> constants_;
};

void set_int(onnx::NodeProto* n, const char* name, int64_t v) {
  onnx::AttributeProto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::INT);
  a->set_i(v);
}
void set_ints(onnx::NodeProto* n, const char* name, const std::vector<int64_t>& v) {
  onnx::AttributeProto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::INTS);
  for (int64_t x : v) a->add_ints(x);
}
void set_float(onnx::NodeProto* n, const char* name, float v) {
  onnx::AttributeProto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::FLOAT);
  a->set_f(v);
}
void set_string(onnx::NodeProto* n, const char* name, const std::string& v) {
  onnx::AttributeProto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::STRING);
  a->set_s(v);
}

// out = act(x); kNone names x itself `out` through an Identity only when the names differ.
std::string activation(GraphWriter& w, Activation act, const std::string& x,
                       const std::string& out) {
  switch (act) {
    case Activation::kNone:
      if (x != out) w.node("Identity", {x}, out);
      return out;
    case Activation::kReLU:
      w.node("Relu", {x}, out);
      return out;
    case Activation::kLeakyReLU:
      set_float(w.node("LeakyRelu", {x}, out), "alpha", float(kLeakyReLUSlope));
      return out;
    case Activation::kTanh:
      w.node("Tanh", {x}, out);
      return out;
  }
  return out;
}

// x (1, in, H, W) -> [Pad reflect] -> Conv (zero pads, stride) -> activation, named `out`.
std::string conv(GraphWriter& w, const FoldedLayer& l, const std::string& x,
                 const std::string& out) {
  const int64_t k = l.kernel, p = l.pad, r = l.reflect_pad;
  w.add_floats(l.name + ".weight", {l.out, l.in, k, k}, l.weight.data());
  w.add_floats(l.name + ".bias", {l.out}, l.bias.data());
  std::string in = x;
  if (r > 0) {
    // ONNX pads: the begins of every axis, then the ends; N and C are not padded.
    const std::string pads = w.int64_constant(str("const.pads_hw", r), {0, 0, r, r, 0, 0, r, r});
    in = l.name + ".pad";
    set_string(w.node("Pad", {x, pads}, in), "mode", "reflect");
  }
  const std::string conv_out = l.act == Activation::kNone ? out : l.name + ".conv";
  onnx::NodeProto* n = w.node("Conv", {in, l.name + ".weight", l.name + ".bias"}, conv_out);
  set_ints(n, "kernel_shape", {k, k});
  set_ints(n, "strides", {l.stride, l.stride});
  set_ints(n, "pads", {p, p, p, p});
  return activation(w, l.act, conv_out, out);
}

// x (1, in) -> Gemm x W^T + b -> activation, named `out`.
std::string linear(GraphWriter& w, const FoldedLayer& l, const std::string& x,
                   const std::string& out) {
  w.add_floats(l.name + ".weight", {l.out, l.in}, l.weight.data());
  w.add_floats(l.name + ".bias", {l.out}, l.bias.data());
  const std::string gemm_out = l.act == Activation::kNone ? out : l.name + ".gemm";
  set_int(w.node("Gemm", {x, l.name + ".weight", l.name + ".bias"}, gemm_out), "transB", 1);
  return activation(w, l.act, gemm_out, out);
}

// conv -> MaxPool 2x2 stride 2 -> ReLU, the STN's localisation step.
std::string conv_pool_relu(GraphWriter& w, const FoldedLayer& l, const std::string& x) {
  const std::string c = conv(w, l, x, l.name + ".conv");
  onnx::NodeProto* pool = w.node("MaxPool", {c}, l.name + ".pool");
  set_ints(pool, "kernel_shape", {2, 2});
  set_ints(pool, "strides", {2, 2});
  w.node("Relu", {l.name + ".pool"}, l.name);
  return l.name;
}

// The spatial transformer: theta from the localisation network, the affine grid of
// nn/layers/affine_grid.h as a MatMul, and bilinear sampling of x at it (grid_sample.h).
std::string stn(GraphWriter& w, const InferenceModel& m, const std::string& x) {
  const int S = m.image_size();
  std::string h = conv_pool_relu(w, m.layer("stn.loc1"), x);
  h = conv_pool_relu(w, m.layer("stn.loc2"), h);
  set_int(w.node("Flatten", {h}, "stn.flat"), "axis", 1);
  h = linear(w, m.layer("stn.fc1"), "stn.flat", "stn.fc1");
  h = linear(w, m.layer("stn.fc2"), h, "stn.fc2");
  h = linear(w, m.layer("stn.fc3"), h, "stn.theta");  // (1, 6), theta row-major 2x3
  // grid (S*S, 2) = base (S*S, 3) theta^T: row i*S + j of base is (u_j, v_i, 1) with
  // u = (2j + 1)/S - 1, v = (2i + 1)/S - 1 (align_corners false), so grid row = theta (u, v, 1).
  std::vector<float> base(size_t(S) * S * 3);
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S; ++j) {
      float* row = &base[(size_t(i) * S + j) * 3];
      row[0] = float(2 * j + 1) / float(S) - 1.0f;
      row[1] = float(2 * i + 1) / float(S) - 1.0f;
      row[2] = 1.0f;
    }
  w.add_floats("stn.base_grid", {int64_t(S) * S, 3}, base.data());
  w.node("Reshape", {"stn.theta", w.int64_constant("const.shape_2x3", {2, 3})}, "stn.theta_2x3");
  set_ints(w.node("Transpose", {"stn.theta_2x3"}, "stn.theta_t"), "perm", {1, 0});
  w.node("MatMul", {"stn.base_grid", "stn.theta_t"}, "stn.grid_flat");
  w.node("Reshape",
         {"stn.grid_flat", w.int64_constant(str("const.shape_1x", S, "x", S, "x2"), {1, S, S, 2})},
         "stn.grid");
  onnx::NodeProto* sample = w.node("GridSample", {x, "stn.grid"}, "stn.warped");
  set_string(sample, "mode", "bilinear");
  set_string(sample, "padding_mode", "zeros");
  set_int(sample, "align_corners", 0);
  return "stn.warped";
}

const char* kind_name(FoldedLayer::Kind k) { return k == FoldedLayer::Kind::kConv ? "conv" : "fc"; }
const char* activation_name(Activation a) {
  switch (a) {
    case Activation::kNone:
      return "none";
    case Activation::kReLU:
      return "relu";
    case Activation::kLeakyReLU:
      return "leaky_relu";
    case Activation::kTanh:
      return "tanh";
  }
  return "?";
}

std::string describe(const FoldedLayer& l) {
  return str("'", l.name, "' (", kind_name(l.kind), " ", l.in, " -> ", l.out, ", kernel ", l.kernel,
             ", stride ", l.stride, ", pad ", l.pad, ", reflect pad ", l.reflect_pad,
             ", activation ", activation_name(l.act), ")");
}

// The model must be the graph its net config describes, with weights of those shapes, and
// carry one name and one pair of limits per joint.
void check_model(const InferenceModel& m) {
  const std::vector<FoldedLayer> want = expected_layers(m.net);
  if (m.layers.size() != want.size())
    throw Error(str("ONNX export: the model has ", m.layers.size(), " layers, its net config (",
                    m.net.use_stn ? "with" : "without", " STN, ", m.net.residual_blocks,
                    " residual blocks) has ", want.size()));
  for (size_t i = 0; i < want.size(); ++i) {
    const FoldedLayer &got = m.layers[i], &w = want[i];
    if (got.name != w.name || got.kind != w.kind || got.in != w.in || got.out != w.out ||
        got.kernel != w.kernel || got.stride != w.stride || got.pad != w.pad ||
        got.reflect_pad != w.reflect_pad || got.act != w.act)
      throw Error(str("ONNX export: layer ", i, " is ", describe(got), ", the net config expects ",
                      describe(w)));
    const Shape weight = w.kind == FoldedLayer::Kind::kConv ? Shape{w.out, w.in, w.kernel, w.kernel}
                                                            : Shape{w.out, w.in};
    if (got.weight.shape() != weight || got.bias.shape() != Shape{w.out})
      throw Error(str("ONNX export: layer '", w.name, "' has weight ", got.weight.shape(),
                      " and bias ", got.bias.shape(), ", expected ", weight, " and (", w.out, ")"));
  }
  const size_t J = size_t(want.back().out);
  if (m.info.joint_names.size() != J || m.info.lower_rad.size() != J ||
      m.info.upper_rad.size() != J)
    throw Error(str("ONNX export: the model outputs ", J, " joints but its info has ",
                    m.info.joint_names.size(), " joint names, ", m.info.lower_rad.size(),
                    " lower and ", m.info.upper_rad.size(), " upper limits"));
}

// Comma-separated, shortest round-trip decimal form of each value.
std::string join(const std::vector<double>& values) {
  std::string s;
  for (size_t i = 0; i < values.size(); ++i) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, values[i]);
    if (i) s += ',';
    s.append(buf, r.ptr);
  }
  return s;
}
std::string join(const std::vector<std::string>& values) {
  std::string s;
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) s += ',';
    s += values[i];
  }
  return s;
}

void add_metadata(onnx::ModelProto* model, const std::string& key, const std::string& value) {
  onnx::StringStringEntryProto* e = model->add_metadata_props();
  e->set_key(key);
  e->set_value(value);
}

void set_tensor_type(onnx::ValueInfoProto* v, const std::string& name,
                     const std::vector<int64_t>& dims, const std::string& doc) {
  v->set_name(name);
  v->set_doc_string(doc);
  onnx::TypeProto_Tensor* t = v->mutable_type()->mutable_tensor_type();
  t->set_elem_type(onnx::TensorProto::FLOAT);
  for (int64_t d : dims) t->mutable_shape()->add_dim()->set_dim_value(d);
}

onnx::ModelProto build_model(const InferenceModel& m) {
  onnx::ModelProto model;
  model.set_ir_version(onnx::IR_VERSION);
  model.set_producer_name("transteleop");
  model.set_doc_string(
      "Transteleop inference path (STN, encoder, embedding, joint module; BatchNorm folded): "
      "the hand crop of a depth frame in [-1, 1] to the robot hand's joint angles in radians.");
  onnx::OperatorSetIdProto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(kOnnxOpset);

  add_metadata(&model, "model_kind", m.info.model_kind);
  add_metadata(&model, "joint_names", join(m.info.joint_names));
  add_metadata(&model, "lower_rad", join(m.info.lower_rad));
  add_metadata(&model, "upper_rad", join(m.info.upper_rad));
  add_metadata(&model, "config_digest", m.info.config_digest);
  add_metadata(&model, "source", m.info.source);
  add_metadata(&model, "precision", precision_name(m.precision));
  add_metadata(&model, "image_size", std::to_string(m.image_size()));

  onnx::GraphProto* graph = model.mutable_graph();
  graph->set_name(m.info.model_kind.empty() ? "transteleop" : m.info.model_kind);
  const int S = m.image_size(), J = m.joints();
  set_tensor_type(graph->add_input(), kOnnxInputName, {1, 1, S, S},
                  "the network input: crop_hand's (S, S) crop, near -1, background +1");
  set_tensor_type(graph->add_output(), kOnnxOutputName, {1, J},
                  "joint angles in radians, in the order of metadata joint_names");

  GraphWriter w(graph);
  std::string x = kOnnxInputName;
  if (m.net.use_stn) x = stn(w, m, x);
  // The encoder: the stem, the stride-2 convolutions, then the residual blocks (the layer list
  // is expected_layers', checked: the STN's five layers come first).
  size_t i = m.net.use_stn ? 5 : 0;
  for (; i < m.layers.size() && m.layers[i].name.starts_with("enc.conv"); ++i)
    x = conv(w, m.layers[i], x, m.layers[i].name);
  for (int r = 0; r < m.net.residual_blocks; ++r) {
    const std::string block = str("enc.res", r);
    const std::string b1 = conv(w, m.layer(block + ".branch1"), x, block + ".branch1");
    const std::string b2 = conv(w, m.layer(block + ".branch2"), b1, block + ".branch2");
    w.node("Add", {x, b2}, block);
    x = block;
  }
  // Channel-major flatten of (1, 16B, S/16, S/16), as the trainer's.
  set_int(w.node("Flatten", {x}, "enc.flat"), "axis", 1);
  x = "enc.flat";
  i += 2 * size_t(m.net.residual_blocks);
  for (; i < m.layers.size(); ++i) {
    const bool last = i + 1 == m.layers.size();
    x = linear(w, m.layers[i], x, last ? std::string(kOnnxOutputName) : m.layers[i].name);
  }
  return model;
}

}  // namespace

void write_onnx(const InferenceModel& model, const std::string& path) {
  check_model(model);
  const onnx::ModelProto proto = build_model(model);
  const size_t bytes = proto.ByteSizeLong();
  if (bytes > size_t(INT_MAX))
    throw Error(str("ONNX export to '", path, "': the model is ", bytes,
                    " bytes, beyond protobuf's 2 GiB message limit"));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(str("ONNX export: cannot write '", tmp, "' (does its folder exist?)"));
    if (!proto.SerializeToOstream(&out) || !out.flush()) {
      out.close();
      std::remove(tmp.c_str());
      throw Error(str("ONNX export: writing ", bytes, " bytes to '", tmp, "' failed (disk full?)"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error(str("ONNX export: cannot rename '", tmp, "' to '", path, "': ", ec.message()));
  }
}

}  // namespace transteleop
