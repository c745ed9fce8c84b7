#include "runtime/model_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include "core/config_reader.h"
#include "core/crc32.h"
#include "core/error.h"
#include "render/render_config.h"

namespace transteleop {

namespace {

constexpr uint8_t kMagic[8] = {0x89, 'T', 'T', 'M', '\r', '\n', 0x1a, '\n'};
constexpr int64_t kPrefixBytes = 16;  // magic, version, header length
constexpr int64_t kAlign = 64;
// Far beyond any real network, small enough that no product of two of them overflows.
constexpr int kMaxWidth = 1 << 20;

int64_t align_up(int64_t n) { return (n + kAlign - 1) / kAlign * kAlign; }

bool weight_is_bf16(const InferenceModel& m) { return m.precision == ModelPrecision::kBf16; }

struct TensorEntry {
  std::string name;
  const Tensor* tensor;  // write side
  bool bf16;
  int64_t offset = 0;
  int64_t bytes() const { return tensor->size() * (bf16 ? 2 : 4); }
};

std::vector<TensorEntry> tensor_entries(const InferenceModel& m) {
  std::vector<TensorEntry> e;
  for (const FoldedLayer& l : m.layers) {
    e.push_back({l.name + ".weight", &l.weight, weight_is_bf16(m)});
    e.push_back({l.name + ".bias", &l.bias, false});
  }
  return e;
}

void emit_shape(YAML::Emitter& y, const Shape& s) {
  y << YAML::Flow << YAML::BeginSeq;
  for (int k = 0; k < s.rank; ++k) y << s[k];
  y << YAML::EndSeq;
}

std::string make_header(const InferenceModel& m, const std::vector<TensorEntry>& entries) {
  const TransteleopConfig& n = m.net;
  const HandCropOptions& c = m.info.crop;
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << "transteleop model";
  y << YAML::Key << "version" << YAML::Value << kModelFormatVersion;
  y << YAML::Key << "model_kind" << YAML::Value << m.info.model_kind;
  y << YAML::Key << "precision" << YAML::Value << precision_name(m.precision);
  y << YAML::Key << "source" << YAML::Value << m.info.source;
  y << YAML::Key << "config_digest" << YAML::Value << m.info.config_digest;
  y << YAML::Key << "net" << YAML::Value << YAML::Flow << YAML::BeginMap;
  y << YAML::Key << "variant" << YAML::Value << (n.variant == TransteleopVariant::kPaper ? "paper" : "compact");
  y << YAML::Key << "use_stn" << YAML::Value << n.use_stn;
  y << YAML::Key << "image_size" << YAML::Value << n.image_size;
  y << YAML::Key << "joints" << YAML::Value << n.joints;
  y << YAML::Key << "base_channels" << YAML::Value << n.base_channels;
  y << YAML::Key << "residual_blocks" << YAML::Value << n.residual_blocks;
  y << YAML::Key << "pose_width" << YAML::Value << n.pose_width;
  y << YAML::Key << "zr_width" << YAML::Value << n.zr_width;
  y << YAML::Key << "joint_hidden" << YAML::Value << YAML::Flow << n.joint_hidden;
  y << YAML::EndMap;
  y << YAML::Key << "input" << YAML::Value << YAML::Flow << YAML::BeginMap;
  y << YAML::Key << "shape" << YAML::Value;
  emit_shape(y, Shape{1, 1, n.image_size, n.image_size});
  y << YAML::Key << "range" << YAML::Value << YAML::Flow << std::vector<int>{-1, 1};
  y << YAML::Key << "background" << YAML::Value << 1;
  y << YAML::EndMap;
  y << YAML::Key << "joint_names" << YAML::Value << YAML::Flow << m.info.joint_names;
  y << YAML::Key << "lower_rad" << YAML::Value << YAML::Flow << m.info.lower_rad;
  y << YAML::Key << "upper_rad" << YAML::Value << YAML::Flow << m.info.upper_rad;
  y << YAML::Key << "crop" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "output_size_px" << YAML::Value << c.output_size_px;
  y << YAML::Key << "max_depth_mm" << YAML::Value << c.max_depth_mm;
  y << YAML::Key << "cube_size_mm" << YAML::Value << c.cube_size_mm;
  y << YAML::Key << "padding_px" << YAML::Value << c.padding_px;
  y << YAML::Key << "segment_gap_mm" << YAML::Value << c.segment_gap_mm;
  y << YAML::Key << "segment_extent_mm" << YAML::Value << c.segment_extent_mm;
  y << YAML::Key << "min_hand_pixels" << YAML::Value << c.min_hand_pixels;
  y << YAML::Key << "max_seeds" << YAML::Value << c.max_seeds;
  y << YAML::Key << "cut_forearm" << YAML::Value << c.cut_forearm;
  y << YAML::Key << "forearm_direction_rad" << YAML::Value << c.forearm_direction_rad;
  y << YAML::Key << "wrist_widening" << YAML::Value << c.wrist_widening;
  y << YAML::Key << "wrist_margin" << YAML::Value << c.wrist_margin;
  y << YAML::Key << "keep_only_hand" << YAML::Value << c.keep_only_hand;
  y << YAML::EndMap;
  y << YAML::Key << "tensors" << YAML::Value << YAML::BeginMap;
  for (const TensorEntry& e : entries) {
    y << YAML::Key << e.name << YAML::Value << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "dtype" << YAML::Value << (e.bf16 ? "bf16" : "f32");
    y << YAML::Key << "shape" << YAML::Value;
    emit_shape(y, e.tensor->shape());
    y << YAML::Key << "offset" << YAML::Value << e.offset;
    y << YAML::EndMap;
  }
  y << YAML::EndMap << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

// Sequential writer with a running CRC.
class FileWriter {
 public:
  FileWriter(std::string path, std::string tmp) : path_(std::move(path)), tmp_(std::move(tmp)) {
    f_ = std::fopen(tmp_.c_str(), "wb");
    if (!f_) fail("cannot create");
  }
  ~FileWriter() {
    if (f_) {
      std::fclose(f_);
      std::remove(tmp_.c_str());
    }
  }
  void bytes(const void* p, size_t n) {
    crc_ = crc32_update(crc_, static_cast<const uint8_t*>(p), n);
    if (n && std::fwrite(p, 1, n, f_) != n) fail("write failed");
    pos_ += int64_t(n);
  }
  void pad_to(int64_t offset) {
    static const uint8_t zeros[kAlign] = {};
    while (pos_ < offset) bytes(zeros, size_t(std::min<int64_t>(kAlign, offset - pos_)));
  }
  template <typename T>
  void pod(T v) { bytes(&v, sizeof v); }
  void finish() {
    const uint32_t crc = crc_;
    if (std::fwrite(&crc, 1, 4, f_) != 4 || std::fflush(f_) != 0 || ::fsync(fileno(f_)) != 0)
      fail("write failed");
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0) fail("close failed");
    std::error_code ec;
    std::filesystem::rename(tmp_, path_, ec);
    if (ec) throw Error(str("model file '", path_, "': rename from ", tmp_, " failed: ", ec.message()));
  }
  int64_t pos() const { return pos_; }

 private:
  [[noreturn]] void fail(const char* what) {
    throw Error(str("model file '", path_, "': ", what, " (", tmp_, ": ", std::strerror(errno), ")"));
  }
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  uint32_t crc_ = 0;
  int64_t pos_ = 0;
};

// A read-only map of the whole file.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) throw Error(str("model file '", path, "': cannot open (", std::strerror(errno), ")"));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      throw Error(str("model file '", path, "': not a regular file"));
    }
    size_ = int64_t(st.st_size);
    if (size_ > 0) {
      void* p = ::mmap(nullptr, size_t(size_), PROT_READ, MAP_PRIVATE, fd, 0);
      if (p == MAP_FAILED) {
        ::close(fd);
        throw Error(str("model file '", path, "': cannot map (", std::strerror(errno), ")"));
      }
      data_ = static_cast<const uint8_t*>(p);
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<uint8_t*>(data_), size_t(size_));
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  const uint8_t* data() const { return data_; }
  int64_t size() const { return size_; }

 private:
  const uint8_t* data_ = nullptr;
  int64_t size_ = 0;
};

template <typename T>
T load_pod(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// Checks magic, version, lengths and the CRC; returns the header text.
std::string checked_header(const MappedFile& f, const std::string& path) {
  const auto bad = [&](const std::string& what) { return Error(str("model file '", path, "': ", what)); };
  if (f.size() < int64_t(sizeof kMagic) || std::memcmp(f.data(), kMagic, sizeof kMagic) != 0)
    throw bad(f.size() < int64_t(sizeof kMagic)
                  ? str("truncated or not a model file: ", f.size(), " bytes")
                  : std::string("not a transteleop model file (wrong magic; expected a .ttm written by "
                                "`transteleop export`)"));
  if (f.size() < kPrefixBytes + 4) throw bad(str("truncated: ", f.size(), " bytes"));
  const uint32_t version = load_pod<uint32_t>(f.data() + 8);
  if (version == 0 || version > kModelFormatVersion)
    throw bad(str("format version ", version, ", this build reads versions 1..", kModelFormatVersion,
                  version > kModelFormatVersion ? " (written by a newer transteleop)" : ""));
  const uint32_t header_len = load_pod<uint32_t>(f.data() + 12);
  if (int64_t(header_len) > f.size() - kPrefixBytes - 4)
    throw bad(str("truncated: the header says ", header_len, " bytes, the file has ", f.size()));
  const uint32_t stored = load_pod<uint32_t>(f.data() + f.size() - 4);
  const uint32_t actual = crc32_update(0, f.data(), size_t(f.size() - 4));
  if (stored != actual)
    throw bad(str("checksum mismatch (stored ", std::hex, stored, ", computed ", actual, std::dec,
                  "): the file is corrupt or truncated"));
  return std::string(reinterpret_cast<const char*>(f.data() + kPrefixBytes), header_len);
}

Shape read_shape(ConfigReader& r, const std::string& key) {
  const std::vector<int64_t> dims = r.require<std::vector<int64_t>>(key);
  if (dims.empty() || dims.size() > 4) throw Error(str(r.where(), ": ", key, " has ", dims.size(), " dims"));
  std::vector<int> d;
  for (int64_t v : dims) {
    if (v <= 0 || v > kMaxWidth) throw Error(str(r.where(), ": ", key, " dim ", v, " out of range"));
    d.push_back(int(v));
  }
  Shape s;
  s.rank = int(d.size());
  for (int k = 0; k < s.rank; ++k) s.dims[k] = d[k];
  return s;
}

TransteleopConfig read_net(ConfigReader r) {
  TransteleopConfig n;
  const std::string variant = r.require<std::string>("variant");
  if (variant != "compact" && variant != "paper")
    throw Error(str(r.where(), ": variant '", variant, "', expected compact or paper"));
  n.variant = variant == "paper" ? TransteleopVariant::kPaper : TransteleopVariant::kCompact;
  n.use_stn = r.require<bool>("use_stn");
  n.image_size = r.require<int>("image_size");
  n.joints = r.require<int>("joints");
  n.base_channels = r.require<int>("base_channels");
  n.residual_blocks = r.require<int>("residual_blocks");
  n.pose_width = r.require<int>("pose_width");
  n.zr_width = r.require<int>("zr_width");
  n.joint_hidden = r.require<std::vector<int>>("joint_hidden");
  r.finish();
  const auto in_range = [&](const char* key, int v, int lo, int hi) {
    if (v < lo || v > hi) throw Error(str(r.where(), ": ", key, " = ", v, ", expected ", lo, "..", hi));
  };
  in_range("image_size", n.image_size, n.use_stn ? 32 : 16, 4096);
  if (n.image_size % 16) throw Error(str(r.where(), ": image_size ", n.image_size, " is not a multiple of 16"));
  in_range("joints", n.joints, 1, 1024);
  in_range("base_channels", n.base_channels, 1, 4096);
  in_range("residual_blocks", n.residual_blocks, 0, 64);
  in_range("pose_width", n.pose_width, 1, kMaxWidth);
  in_range("zr_width", n.zr_width, 1, kMaxWidth);
  if (n.joint_hidden.empty() || n.joint_hidden.size() > 16)
    throw Error(str(r.where(), ": joint_hidden has ", n.joint_hidden.size(), " widths, expected 1..16"));
  for (int h : n.joint_hidden) in_range("joint_hidden", h, 1, kMaxWidth);
  n.decoder = false;
  return n;
}

}  // namespace

void write_model_file(const std::string& path, const InferenceModel& m) {
  const std::vector<FoldedLayer> want = expected_layers(m.net);
  if (want.size() != m.layers.size())
    throw Error(str("model file '", path, "': the model has ", m.layers.size(), " layers, its structure ",
                    want.size()));
  for (size_t i = 0; i < want.size(); ++i) {
    const FoldedLayer& l = m.layers[i];
    const Shape ws = l.kind == FoldedLayer::Kind::kConv ? Shape{l.out, l.in, l.kernel, l.kernel}
                                                        : Shape{l.out, l.in};
    if (l.name != want[i].name || l.weight.shape() != ws || l.bias.shape() != Shape{l.out})
      throw Error(str("model file '", path, "': layer ", i, " '", l.name, "' does not match the structure's '",
                      want[i].name, "'"));
  }
  std::vector<TensorEntry> entries = tensor_entries(m);
  // Two passes: the header holds the offsets, which depend on the header's own length.
  std::string header = make_header(m, entries);
  for (int pass = 0; pass < 3; ++pass) {
    int64_t at = align_up(kPrefixBytes + int64_t(header.size()));
    for (TensorEntry& e : entries) {
      e.offset = at;
      at = align_up(at + e.bytes());
    }
    const std::string next = make_header(m, entries);
    if (next == header) break;
    header = next;
  }
  FileWriter w(path, path + ".partial");
  w.bytes(kMagic, sizeof kMagic);
  w.pod<uint32_t>(kModelFormatVersion);
  w.pod<uint32_t>(uint32_t(header.size()));
  w.bytes(header.data(), header.size());
  std::vector<uint16_t> half;
  for (const TensorEntry& e : entries) {
    w.pad_to(e.offset);
    if (w.pos() != e.offset) throw Error(str("model file '", path, "': internal offset error at ", e.name));
    if (!e.bf16) {
      w.bytes(e.tensor->data(), size_t(e.tensor->size()) * 4);
      continue;
    }
    half.resize(size_t(e.tensor->size()));
    for (int64_t i = 0; i < e.tensor->size(); ++i) {
      uint32_t u;
      std::memcpy(&u, e.tensor->data() + i, 4);
      if (u & 0xffffu)
        throw Error(str("model file '", path, "': ", e.name, " [", i, "] is not a bf16 value (round the ",
                        "weights first: round_weights_to_bf16)"));
      half[size_t(i)] = uint16_t(u >> 16);
    }
    w.bytes(half.data(), half.size() * 2);
  }
  w.finish();
}

std::string read_model_header(const std::string& path) {
  const MappedFile f(path);
  return checked_header(f, path);
}

InferenceModel read_model_file(const std::string& path) {
  const MappedFile f(path);
  const std::string header_text = checked_header(f, path);
  const std::string origin = str("model file '", path, "' header");
  ConfigReader root = ConfigReader::parse(header_text, origin);
  InferenceModel m;
  const std::string format = root.require<std::string>("format");
  if (format != "transteleop model")
    throw Error(str(origin, ": format '", format, "', expected 'transteleop model'"));
  const int version = root.require<int>("version");
  if (version != int(load_pod<uint32_t>(f.data() + 8)))
    throw Error(str(origin, ": version ", version, " differs from the file's version field"));
  m.info.model_kind = root.require<std::string>("model_kind");
  const std::string precision = root.require<std::string>("precision");
  if (precision != "fp32" && precision != "bf16")
    throw Error(str(origin, ": precision '", precision, "', expected fp32 or bf16"));
  m.precision = precision == "bf16" ? ModelPrecision::kBf16 : ModelPrecision::kFp32;
  m.info.source = root.get<std::string>("source", "");
  m.info.config_digest = root.get<std::string>("config_digest", "");
  m.net = read_net(root.section("net"));
  {
    ConfigReader in = root.section("input");
    const Shape s = read_shape(in, "shape");
    if (s != Shape{1, 1, m.net.image_size, m.net.image_size})
      throw Error(str(in.where(), ": shape ", s, " does not match image_size ", m.net.image_size));
    const std::vector<double> range = in.require<std::vector<double>>("range");
    if (range != std::vector<double>{-1, 1} || in.require<double>("background") != 1)
      throw Error(str(in.where(), ": this build reads inputs in [-1, 1] with background 1 only"));
    in.finish();
  }
  m.info.joint_names = root.require<std::vector<std::string>>("joint_names");
  m.info.lower_rad = root.require<std::vector<double>>("lower_rad");
  m.info.upper_rad = root.require<std::vector<double>>("upper_rad");
  const size_t J = size_t(m.net.joints);
  if (m.info.joint_names.size() != J || m.info.lower_rad.size() != J || m.info.upper_rad.size() != J)
    throw Error(str(origin, ": ", m.info.joint_names.size(), " joint names, ", m.info.lower_rad.size(), " and ",
                    m.info.upper_rad.size(), " limits for a network of ", J, " joints"));
  for (size_t j = 0; j < J; ++j)
    if (!std::isfinite(m.info.lower_rad[j]) || !std::isfinite(m.info.upper_rad[j]) ||
        m.info.lower_rad[j] > m.info.upper_rad[j])
      throw Error(str(origin, ": joint '", m.info.joint_names[j], "' limits [", m.info.lower_rad[j], ", ",
                      m.info.upper_rad[j], "] are not an interval"));
  m.info.crop = read_hand_crop_options(root.section("crop"));
  if (m.info.crop.output_size_px != m.net.image_size)
    throw Error(str(origin, ": crop output_size_px ", m.info.crop.output_size_px, " differs from image_size ",
                    m.net.image_size));

  ConfigReader tensors = root.section("tensors");
  m.layers = expected_layers(m.net);
  const int64_t data_end = f.size() - 4;
  const bool bf16 = m.precision == ModelPrecision::kBf16;
  for (FoldedLayer& l : m.layers) {
    for (int which = 0; which < 2; ++which) {
      const std::string name = l.name + (which == 0 ? ".weight" : ".bias");
      if (!tensors.has(name)) throw Error(str(origin, ": no tensor '", name, "' (the structure needs it)"));
      ConfigReader t = tensors.section(name);
      const Shape want = which == 1 ? Shape{l.out}
                         : l.kind == FoldedLayer::Kind::kConv ? Shape{l.out, l.in, l.kernel, l.kernel}
                                                               : Shape{l.out, l.in};
      const Shape shape = read_shape(t, "shape");
      if (shape != want)
        throw Error(str(origin, ": tensor '", name, "' has shape ", shape, ", the structure needs ", want));
      const std::string dtype = t.require<std::string>("dtype");
      const bool is_bf16 = which == 0 && bf16;
      if (dtype != (is_bf16 ? "bf16" : "f32"))
        throw Error(str(origin, ": tensor '", name, "' has dtype '", dtype, "', a ", precision_name(m.precision),
                        " model stores it as ", is_bf16 ? "bf16" : "f32"));
      const int64_t offset = t.require<int64_t>("offset");
      t.finish();
      const int64_t bytes = want.numel() * (is_bf16 ? 2 : 4);
      if (offset < kPrefixBytes + int64_t(header_text.size()) || offset % kAlign || offset > data_end ||
          bytes > data_end - offset)
        throw Error(str(origin, ": tensor '", name, "' at offset ", offset, " (", bytes,
                        " bytes) lies outside the data (", data_end, " bytes)"));
      Tensor& dst = which == 0 ? l.weight : l.bias;
      dst.resize(want);
      const uint8_t* src = f.data() + offset;
      for (int64_t i = 0; i < dst.size(); ++i) {
        float v;
        if (is_bf16) {
          const uint32_t u = uint32_t(load_pod<uint16_t>(src + 2 * i)) << 16;
          std::memcpy(&v, &u, 4);
        } else {
          v = load_pod<float>(src + 4 * i);
        }
        if (!std::isfinite(v))
          throw Error(str("model file '", path, "': tensor '", name, "' holds a non-finite value at index ", i));
        dst[i] = v;
      }
    }
  }
  tensors.finish();
  root.finish();
  return m;
}

}  // namespace transteleop
