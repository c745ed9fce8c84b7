#include "runtime/model_file.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "core/crc32.h"
#include "core/error.h"
#include "tests/core/temp_dir.h"
#include "tests/runtime/test_models.h"

namespace transteleop {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}
void write_bytes(const std::string& path, const Bytes& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
// Recomputes the trailing CRC, so that a test reaches the check after it.
void fix_crc(Bytes* b) {
  const uint32_t crc = crc32_update(0, b->data(), b->size() - 4);
  std::memcpy(b->data() + b->size() - 4, &crc, 4);
}

class ModelFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto g = testing_models::random_generator(testing_models::small_net(true), 31);
    model_ = fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info);
    path_ = (dir_.path() / "model.ttm").string();
    write_model_file(path_, model_);
    bytes_ = read_bytes(path_);
  }
  // The error message of reading `b` as a model file.
  std::string error_of(const Bytes& b) {
    write_bytes(path_, b);
    try {
      read_model_file(path_);
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  }
  std::string header() const {
    uint32_t len;
    std::memcpy(&len, bytes_.data() + 12, 4);
    return std::string(reinterpret_cast<const char*>(bytes_.data() + 16), len);
  }
  TempDir dir_;  // one per test: ctest runs this fixture's tests as parallel processes
  InferenceModel model_;
  std::string path_;
  Bytes bytes_;
};

TEST_F(ModelFileTest, RoundTripKeepsEverything) {
  const InferenceModel r = read_model_file(path_);
  EXPECT_EQ(r.info.joint_names, model_.info.joint_names);
  EXPECT_EQ(r.info.lower_rad, model_.info.lower_rad);  // 17 significant digits: exact
  EXPECT_EQ(r.info.upper_rad, model_.info.upper_rad);
  EXPECT_EQ(r.info.config_digest, "0badc0de");
  EXPECT_EQ(r.info.crop.cube_size_mm, model_.info.crop.cube_size_mm);
  EXPECT_EQ(r.info.crop.cut_forearm, model_.info.crop.cut_forearm);
  EXPECT_EQ(r.net.joint_hidden, model_.net.joint_hidden);
  ASSERT_EQ(r.layers.size(), model_.layers.size());
  for (size_t i = 0; i < r.layers.size(); ++i) {
    const FoldedLayer &a = r.layers[i], &b = model_.layers[i];
    ASSERT_EQ(a.weight.shape(), b.weight.shape()) << a.name;
    EXPECT_EQ(std::memcmp(a.weight.data(), b.weight.data(), size_t(a.weight.size()) * 4), 0) << a.name;
    EXPECT_EQ(std::memcmp(a.bias.data(), b.bias.data(), size_t(a.bias.size()) * 4), 0) << a.name;
  }
  EXPECT_EQ(read_model_header(path_), header());
}

TEST_F(ModelFileTest, Bf16StoresHalfTheWeightBytesAndRoundTrips) {
  InferenceModel m16 = model_;
  round_weights_to_bf16(&m16);
  const std::string p16 = path_ + ".bf16";
  write_model_file(p16, m16);
  const InferenceModel r = read_model_file(p16);
  EXPECT_EQ(r.precision, ModelPrecision::kBf16);
  for (size_t i = 0; i < r.layers.size(); ++i)
    EXPECT_EQ(std::memcmp(r.layers[i].weight.data(), m16.layers[i].weight.data(),
                          size_t(r.layers[i].weight.size()) * 4), 0);
  EXPECT_LT(read_bytes(p16).size(), bytes_.size());
  // A weight that is not bf16-exact cannot be written as bf16.
  InferenceModel bad = model_;
  bad.precision = ModelPrecision::kBf16;
  EXPECT_THROW(write_model_file(p16, bad), Error);
}

TEST_F(ModelFileTest, RejectsAWrongMagic) {
  Bytes b = bytes_;
  b[1] = 'X';
  EXPECT_NE(error_of(b).find("wrong magic"), std::string::npos) << error_of(b);
  EXPECT_NE(error_of(b).find(path_), std::string::npos);
}

TEST_F(ModelFileTest, RejectsANewerVersionSayingWhichItReads) {
  Bytes b = bytes_;
  const uint32_t v = kModelFormatVersion + 1;
  std::memcpy(b.data() + 8, &v, 4);
  fix_crc(&b);
  const std::string e = error_of(b);
  EXPECT_NE(e.find("format version 2"), std::string::npos) << e;
  EXPECT_NE(e.find("newer transteleop"), std::string::npos) << e;
}

TEST_F(ModelFileTest, RejectsTruncationAndCorruption) {
  EXPECT_NE(error_of(Bytes(bytes_.begin(), bytes_.begin() + 10)).find("truncated"), std::string::npos);
  const std::string half = error_of(Bytes(bytes_.begin(), bytes_.begin() + bytes_.size() / 2));
  EXPECT_NE(half.find("checksum mismatch"), std::string::npos) << half;
  Bytes flipped = bytes_;
  flipped[bytes_.size() - 100] ^= 0x10;
  EXPECT_NE(error_of(flipped).find("checksum mismatch"), std::string::npos);
  EXPECT_NE(error_of(Bytes{}).find("truncated"), std::string::npos);
}

TEST_F(ModelFileTest, RejectsAShapeThatDoesNotMatchTheStructure) {
  const std::string h = header();
  const std::string from = "enc.conv0.weight: {dtype: f32, shape: [16, 1, 7, 7]";
  const size_t at = h.find(from);
  ASSERT_NE(at, std::string::npos) << h;
  Bytes b = bytes_;
  b[16 + at + from.find("[16") + 2] = '7';
  fix_crc(&b);
  const std::string e = error_of(b);
  EXPECT_NE(e.find("'enc.conv0.weight' has shape (17, 1, 7, 7), the structure needs (16, 1, 7, 7)"),
            std::string::npos) << e;
}

TEST_F(ModelFileTest, RejectsANonFiniteValueNamingTheTensor) {
  const YAML::Node h = YAML::Load(header());
  const int64_t offset = h["tensors"]["emb.r.weight"]["offset"].as<int64_t>();
  Bytes b = bytes_;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(b.data() + offset + 4 * 7, &nan, 4);
  fix_crc(&b);
  const std::string e = error_of(b);
  EXPECT_NE(e.find("'emb.r.weight' holds a non-finite value at index 7"), std::string::npos) << e;
}

TEST_F(ModelFileTest, RejectsAMissingFileAndAnUnknownHeaderKey) {
  try {
    read_model_file(path_ + ".missing");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  const std::string h = header();
  const size_t at = h.find("config_digest:");
  ASSERT_NE(at, std::string::npos);
  Bytes b = bytes_;
  std::memcpy(b.data() + 16 + at, "config_digesT:", 14);
  fix_crc(&b);
  EXPECT_NE(error_of(b).find("config_digesT"), std::string::npos) << error_of(b);
}

TEST(ModelExportTest, FoldingChecksTheTensors) {
  auto g = testing_models::random_generator(testing_models::small_net(false), 32);
  NamedTensors missing = g.tensors;
  missing.erase("enc.res1.branch2.bn.running_var");
  try {
    fold_transteleop(g.net->config(), missing, g.joint_map, g.info);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'enc.res1.branch2.bn.running_var'"), std::string::npos) << e.what();
  }
  Tensor nan_copy;
  nan_copy.copy_from(*g.tensors.at("emb.pose.fc.weight"));
  nan_copy[3] = std::numeric_limits<float>::infinity();
  NamedTensors bad = g.tensors;
  bad["emb.pose.fc.weight"] = &nan_copy;
  EXPECT_THROW(fold_transteleop(g.net->config(), bad, g.joint_map, g.info), Error);
}

}  // namespace
}  // namespace transteleop
