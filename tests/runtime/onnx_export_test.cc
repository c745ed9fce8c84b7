// The ONNX export against an independent forward. A small folded model with random weights (the
// layer list of expected_layers, with and without the STN) is written as ONNX, checked with the
// onnx package's checker (Debian python3-onnx, tests/runtime/check_onnx.py) and run in ONNX
// Runtime (npm onnxruntime-node, scripts/setup_onnxruntime.sh; tests/runtime/run_onnx.mjs); its
// joint angles must match, to 1e-4, a reference forward of the same weights written here from
// nn/'s layers in double (the layer semantics of runtime/inference_model.h). A missing
// python3-onnx, node or onnxruntime-node fails the test and names the setup script.
#include "runtime/engine.h"
#include "runtime/onnx_export.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "nn/layers/affine_grid.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/grid_sample.h"
#include "nn/layers/linear.h"
#include "nn/layers/max_pool2d.h"
#include "nn/layers/reflection_pad2d.h"
#include "nn/layers/tensor_ops.h"
#include "tests/core/temp_dir.h"

namespace transteleop {
namespace {

using TensorD = TensorT<double>;

constexpr double kTolerance = 1e-4;

// 32 x 32 input (the smallest the STN and the encoder's reflection pads allow: the encoder ends
// at 2 x 2), base width 2, one residual block, small embedding and joint module.
TransteleopConfig small_config(bool use_stn) {
  TransteleopConfig c;
  c.use_stn = use_stn;
  c.image_size = 32;
  c.joints = 5;
  c.base_channels = 2;
  c.residual_blocks = 1;
  c.pose_width = 16;
  c.zr_width = 12;
  c.joint_hidden = {10, 8};
  c.decoder = false;
  return resolve_widths(c);
}

// Random weights scaled by fan-in (He), so every layer's output stays of order one and the
// joints depend on the whole path; the STN's theta is a rotated, scaled, shifted frame plus a
// small input-dependent part, so the sampling points fall between pixels and partly outside.
InferenceModel random_model(const TransteleopConfig& net, uint64_t seed) {
  Rng rng(seed);
  InferenceModel m;
  m.net = net;
  m.layers = expected_layers(net);
  for (FoldedLayer& l : m.layers) {
    const int fan_in = l.in * l.kernel * l.kernel;
    if (l.kind == FoldedLayer::Kind::kConv)
      l.weight.resize({l.out, l.in, l.kernel, l.kernel});
    else
      l.weight.resize({l.out, l.in});
    l.bias.resize({l.out});
    const double scale = (l.name == "stn.fc3" ? 0.05 : 1.0) * std::sqrt(2.0 / fan_in);
    for (int64_t i = 0; i < l.weight.size(); ++i) l.weight[i] = float(rng.normal(0, scale));
    for (int64_t i = 0; i < l.bias.size(); ++i) l.bias[i] = float(rng.normal(0, 0.1));
    if (l.name == "stn.fc3") {
      const double a = 0.3, s = 0.9;
      const double theta[6] = {s * std::cos(a), -s * std::sin(a), 0.1,
                               s * std::sin(a), s * std::cos(a),  -0.15};
      for (int k = 0; k < 6; ++k) l.bias[k] = float(theta[k]);
    }
  }
  m.info.model_kind = "transteleop";
  for (int j = 0; j < net.joints; ++j) {
    m.info.joint_names.push_back(str("rh_J", j));
    m.info.lower_rad.push_back(-0.25 * (j + 1));
    m.info.upper_rad.push_back(1.5 + 0.125 * j);
  }
  m.info.config_digest = "0badc0de";
  m.info.source = "test.ckpt (crc 12345678)";
  return m;
}

// A smooth hand-like blob (near -1 in the middle, +1 background) plus noise, in [-1, 1].
std::vector<float> random_input(int S, uint64_t seed) {
  Rng rng(seed);
  const double cx = rng.uniform(0.35, 0.65) * S, cy = rng.uniform(0.35, 0.65) * S;
  std::vector<float> x(size_t(S) * S);
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S; ++j) {
      const double r2 = ((i - cy) * (i - cy) + (j - cx) * (j - cx)) / (0.1 * S * S);
      const double v = 1.0 - 1.6 * std::exp(-r2) + rng.uniform(-0.3, 0.3);
      x[size_t(i) * S + j] = float(std::clamp(v, -1.0, 1.0));
    }
  return x;
}

// The folded path in double, layer by layer as inference_model.h describes it.
class ReferenceForward {
 public:
  explicit ReferenceForward(const InferenceModel& m) : m_(m) { ctx_.training = false; }

  std::vector<double> run(const std::vector<float>& input) {
    const int S = m_.image_size();
    TensorD x({1, 1, S, S});
    for (int64_t i = 0; i < x.size(); ++i) x[i] = input[i];
    TensorD h = m_.net.use_stn ? stn(x) : x;
    size_t i = m_.net.use_stn ? 5 : 0;
    for (; m_.layers[i].name.starts_with("enc.conv"); ++i) h = conv(m_.layers[i], h);
    for (int r = 0; r < m_.net.residual_blocks; ++r) {
      const TensorD b1 = conv(m_.layer(str("enc.res", r, ".branch1")), h);
      const TensorD b2 = conv(m_.layer(str("enc.res", r, ".branch2")), b1);
      TensorD sum;
      add_forward(ctx_, h, b2, &sum);
      h = sum;
    }
    i += 2 * size_t(m_.net.residual_blocks);
    h = flatten(h);
    for (; i < m_.layers.size(); ++i) h = linear(m_.layers[i], h);
    return std::vector<double>(h.data(), h.data() + h.size());
  }

 private:
  TensorD conv(const FoldedLayer& l, const TensorD& x) {
    TensorD in = x;
    if (l.reflect_pad > 0) {
      ReflectionPad2dT<double>::Cache c;
      ReflectionPad2dT<double>(l.reflect_pad).forward(ctx_, x, &in, &c);
    }
    Conv2dT<double> layer(l.in, l.out, l.kernel, l.stride, l.pad, true);
    layer.W = tensor_cast<double>(l.weight);
    layer.b = tensor_cast<double>(l.bias);
    TensorD y;
    Conv2dT<double>::Cache c;
    layer.forward(ctx_, in, &y, &c);
    activation_forward(ctx_, l.act, &y);
    return y;
  }
  TensorD linear(const FoldedLayer& l, const TensorD& x) {
    LinearT<double> layer(l.in, l.out, true);
    layer.W = tensor_cast<double>(l.weight);
    layer.b = tensor_cast<double>(l.bias);
    TensorD y;
    LinearT<double>::Cache c;
    layer.forward(ctx_, x, &y, &c);
    activation_forward(ctx_, l.act, &y);
    return y;
  }
  TensorD pool_relu(const TensorD& x) {
    TensorD y;
    MaxPool2dT<double>::Cache c;
    MaxPool2dT<double>(2, 2).forward(ctx_, x, &y, &c);
    activation_forward(ctx_, Activation::kReLU, &y);
    return y;
  }
  TensorD flatten(const TensorD& x) {
    TensorD y;
    flatten_forward(x, &y);
    return y;
  }
  TensorD stn(const TensorD& x) {
    TensorD h = pool_relu(conv(m_.layer("stn.loc1"), x));
    h = flatten(pool_relu(conv(m_.layer("stn.loc2"), h)));
    h = linear(m_.layer("stn.fc1"), h);
    h = linear(m_.layer("stn.fc2"), h);
    const TensorD theta = linear(m_.layer("stn.fc3"), h);
    TensorD grid, y;
    AffineGridT<double>(m_.image_size(), m_.image_size()).forward(ctx_, theta, &grid);
    GridSampleT<double>::Cache c;
    GridSampleT<double>().forward(ctx_, x, grid, &y, &c);
    return y;
  }

  const InferenceModel& m_;
  ThreadPool pool_{1};
  ExecContext ctx_{&pool_};
};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

CommandResult run_command(const std::string& command, const TempDir& dir) {
  const std::filesystem::path out = dir / "command.out", err = dir / "command.err";
  const int status = std::system((command + " >" + out.string() + " 2>" + err.string()).c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// The checker's facts about a model (check_onnx.py): "opset ai.onnx" -> "16", "meta KEY" ->
// value, "op Conv" -> count, ...; empty with a test failure when the checker rejects it.
std::map<std::string, std::string> check_with_onnx(const std::filesystem::path& model,
                                                   const TempDir& dir) {
  const CommandResult r = run_command(
      str("/usr/bin/python3 ", TT_SOURCE_DIR, "/tests/runtime/check_onnx.py ", model.string()),
      dir);
  std::map<std::string, std::string> facts;
  if (r.exit_code != 0) {
    ADD_FAILURE() << "the onnx checker failed (exit " << r.exit_code << ") on " << model << ":\n"
                  << r.err << "(python3-onnx comes from scripts/setup.sh)";
    return facts;
  }
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string kind, key, value;
    words >> kind >> key;
    std::getline(words >> std::ws, value);
    facts[kind + " " + key] = value;
  }
  return facts;
}

// ONNX Runtime's outputs for `inputs` (raw float32 files through run_onnx.mjs); empty with a test
// failure when node, onnxruntime-node or the run fails.
std::vector<std::vector<float>> run_onnxruntime(const std::filesystem::path& model,
                                                const std::vector<std::vector<float>>& inputs,
                                                const TempDir& dir) {
  std::string command = str("node ", TT_SOURCE_DIR, "/tests/runtime/run_onnx.mjs ", model.string());
  for (size_t k = 0; k < inputs.size(); ++k) {
    const std::filesystem::path in = dir / str("input", k, ".f32");
    std::ofstream(in, std::ios::binary)
        .write(reinterpret_cast<const char*>(inputs[k].data()),
               std::streamsize(inputs[k].size() * sizeof(float)));
    command += str(" ", in.string(), " ", (dir / str("output", k, ".f32")).string());
  }
  const CommandResult r = run_command(command, dir);
  std::vector<std::vector<float>> outputs;
  if (r.exit_code != 0) {
    ADD_FAILURE() << "ONNX Runtime failed (exit " << r.exit_code << "): " << r.err
                  << (r.exit_code == 127
                          ? "node is not installed (Debian nodejs, scripts/setup.sh); "
                          : "")
                  << "onnxruntime-node comes from scripts/setup_onnxruntime.sh";
    return outputs;
  }
  for (size_t k = 0; k < inputs.size(); ++k) {
    const std::string bytes = slurp(dir / str("output", k, ".f32"));
    std::vector<float> y(bytes.size() / sizeof(float));
    std::memcpy(y.data(), bytes.data(), y.size() * sizeof(float));
    outputs.push_back(y);
  }
  EXPECT_EQ(r.out.find(str("output ", kOnnxOutputName, " 1,")), 0u) << r.out;
  return outputs;
}

// The largest |ONNX Runtime - reference| over all inputs and joints (infinite on a size mismatch).
double max_difference(const std::vector<std::vector<float>>& got,
                      const std::vector<std::vector<double>>& want) {
  if (got.size() != want.size()) return INFINITY;
  double worst = 0;
  for (size_t k = 0; k < got.size(); ++k) {
    if (got[k].size() != want[k].size()) return INFINITY;
    for (size_t j = 0; j < got[k].size(); ++j)
      worst = std::max(worst, std::abs(double(got[k][j]) - want[k][j]));
  }
  return worst;
}

std::vector<std::vector<double>> reference_outputs(const InferenceModel& m,
                                                   const std::vector<std::vector<float>>& inputs) {
  ReferenceForward ref(m);
  std::vector<std::vector<double>> outputs;
  for (const std::vector<float>& x : inputs) outputs.push_back(ref.run(x));
  return outputs;
}

std::vector<std::vector<float>> test_inputs(int S) {
  return {random_input(S, 11), random_input(S, 12), random_input(S, 13)};
}

// The export of `m` passes the checker with the declared interface and metadata, and ONNX
// Runtime's joints match the reference forward.
void check_export_matches_reference(const InferenceModel& m) {
  TempDir dir;
  const std::filesystem::path path = dir / "model.onnx";
  write_onnx(m, path.string());
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));

  std::map<std::string, std::string> facts = check_with_onnx(path, dir);
  const int S = m.image_size(), J = m.joints();
  EXPECT_EQ(facts["opset ai.onnx"], std::to_string(kOnnxOpset));
  EXPECT_EQ(facts[str("input ", kOnnxInputName)], str("1,1,", S, ",", S));
  EXPECT_EQ(facts[str("output ", kOnnxOutputName)], str("1,", J));
  EXPECT_EQ(facts[str("inferred ", kOnnxOutputName)], str("1,", J));
  EXPECT_EQ(facts["meta joint_names"], "rh_J0,rh_J1,rh_J2,rh_J3,rh_J4");
  EXPECT_EQ(facts["meta lower_rad"], "-0.25,-0.5,-0.75,-1,-1.25");
  EXPECT_EQ(facts["meta upper_rad"], "1.5,1.625,1.75,1.875,2");
  EXPECT_EQ(facts["meta config_digest"], "0badc0de");
  EXPECT_EQ(facts["meta source"], m.info.source);
  EXPECT_EQ(facts["meta precision"], "fp32");
  // One Conv per conv layer, one Gemm per linear layer; reflection pads on the stem and the
  // residual branches; GridSample only with the STN.
  int convs = 0, linears = 0, reflects = 0;
  for (const FoldedLayer& l : m.layers) {
    (l.kind == FoldedLayer::Kind::kConv ? convs : linears) += 1;
    reflects += l.reflect_pad > 0;
  }
  EXPECT_EQ(facts["op Conv"], std::to_string(convs));
  EXPECT_EQ(facts["op Gemm"], std::to_string(linears));
  EXPECT_EQ(facts["op Pad"], std::to_string(reflects));
  EXPECT_EQ(facts["op Add"], std::to_string(m.net.residual_blocks));
  EXPECT_EQ(facts.count("op GridSample"), m.net.use_stn ? 1u : 0u);

  const std::vector<std::vector<float>> inputs = test_inputs(S);
  const std::vector<std::vector<double>> want = reference_outputs(m, inputs);
  const std::vector<std::vector<float>> got = run_onnxruntime(path, inputs, dir);
  EXPECT_LE(max_difference(got, want), kTolerance);
  // Our engine on the same inputs: ONNX Runtime's joints match it to 1e-4 (the bound).
  InferenceEngine engine(m);
  std::vector<std::vector<double>> ours;
  for (const std::vector<float>& x : inputs) {
    std::vector<float> j(size_t(m.joints()));
    engine.run(x.data(), j.data());
    ours.emplace_back(j.begin(), j.end());
  }
  EXPECT_LE(max_difference(got, ours), 1e-4);
  // The comparison means something: the joints are of order one and differ between inputs.
  double largest = 0, spread = 0;
  for (size_t j = 0; j < want[0].size(); ++j) {
    largest = std::max(largest, std::abs(want[0][j]));
    spread = std::max(spread, std::abs(want[0][j] - want[1][j]));
  }
  EXPECT_GT(largest, 0.05);
  EXPECT_GT(spread, 1e-3);
}

TEST(OnnxExportTest, WithStnMatchesTheReferenceInOnnxRuntime) {
  check_export_matches_reference(random_model(small_config(true), 1));
}

TEST(OnnxExportTest, WithoutStnMatchesTheReferenceInOnnxRuntime) {
  check_export_matches_reference(random_model(small_config(false), 2));
}

// The comparison fails when the exported weights are not the reference's: a small change to
// the STN's theta (the sampling grid) or to one residual weight moves the joints beyond 1e-4.
TEST(OnnxExportTest, ComparisonCatchesAChangedWeight) {
  const InferenceModel m = random_model(small_config(true), 3);
  const std::vector<std::vector<float>> inputs = test_inputs(m.image_size());
  const std::vector<std::vector<double>> want = reference_outputs(m, inputs);
  for (const char* name : {"stn.fc3", "enc.res0.branch2"}) {
    SCOPED_TRACE(name);
    InferenceModel changed = m;
    FoldedLayer& l = *std::find_if(changed.layers.begin(), changed.layers.end(),
                                   [&](const FoldedLayer& f) { return f.name == name; });
    if (l.name == "stn.fc3")
      l.bias[2] += 0.02f;  // shifts the grid by 1% of the image width
    else
      l.weight[7] += 0.05f;
    TempDir dir(name);
    write_onnx(changed, (dir / "model.onnx").string());
    const std::vector<std::vector<float>> got = run_onnxruntime(dir / "model.onnx", inputs, dir);
    ASSERT_EQ(got.size(), inputs.size());
    EXPECT_GT(max_difference(got, want), 10 * kTolerance);
  }
}

TEST(OnnxExportTest, RejectsAModelThatIsNotItsConfig) {
  TempDir dir;
  const std::string path = (dir / "model.onnx").string();
  const InferenceModel good = random_model(small_config(true), 4);
  const auto expect_error = [&](const InferenceModel& m, const std::string& part) {
    try {
      write_onnx(m, path);
      ADD_FAILURE() << "no error, expected one containing '" << part << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(path));
  };
  InferenceModel m = good;
  m.layers.erase(m.layers.begin() + 6);  // enc.conv1
  expect_error(m, "the model has 16 layers");
  m = good;
  m.layers[7].stride = 1;  // enc.conv2
  expect_error(m, "layer 7 is 'enc.conv2' (conv 4 -> 8, kernel 3, stride 1");
  m = good;
  m.layers[10].weight.resize({32, 32, 3, 1});  // enc.res0.branch1
  expect_error(m, "layer 'enc.res0.branch1' has weight (32, 32, 3, 1)");
  m = good;
  m.info.upper_rad.pop_back();
  expect_error(m, "5 joint names, 5 lower and 4 upper limits");
}

TEST(OnnxExportTest, UnwritablePathNamesIt) {
  TempDir dir;
  const std::string path = (dir / "missing" / "model.onnx").string();
  try {
    write_onnx(random_model(small_config(false), 5), path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace transteleop
