#include "train/loop/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <vector>

#include "core/crc32.h"
#include "core/error.h"

namespace transteleop {

namespace {

constexpr char kMagic[8] = {'T', 'T', 'C', 'K', 'P', 'T', '0', '1'};
enum RecordType : uint8_t { kEnd = 0, kString = 1, kInt = 2, kDouble = 3, kTensor = 4 };

// Every tensor of the model, under the names a checkpoint stores them by.
struct NamedTensor {
  std::string name;
  Tensor* tensor;
};
std::vector<NamedTensor> model_tensors(Model& model) {
  std::vector<NamedTensor> out;
  for (auto& p : model.params()) out.push_back({"param/" + p.name, p.value});
  for (auto& b : model.buffers()) out.push_back({"buffer/" + b.name, b.value});
  auto opts = model.optimizers();
  for (size_t k = 0; k < opts.size(); ++k)
    for (auto& s : opts[k]->state()) out.push_back({"optim" + std::to_string(k) + "/" + s.name, s.tensor});
  return out;
}

// Buffered writer that keeps the running CRC.
class Writer {
 public:
  Writer(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd_ < 0) throw Error(str("checkpoint '", path, "': cannot create: ", std::strerror(errno)));
    buf_.reserve(kBuf);
  }
  ~Writer() {
    if (fd_ >= 0) ::close(fd_);
  }
  void bytes(const void* p, size_t n) {
    crc_ = crc32_update(crc_, static_cast<const uint8_t*>(p), n);
    raw(p, n);
  }
  template <typename T>
  void pod(T v) { bytes(&v, sizeof v); }
  void header(RecordType t, const std::string& name) {
    pod<uint8_t>(t);
    pod<uint32_t>(uint32_t(name.size()));
    bytes(name.data(), name.size());
  }
  void finish() {
    const uint32_t crc = crc_;
    raw(&crc, sizeof crc);
    flush();
    if (::fsync(fd_) != 0) fail("fsync");
    if (::close(fd_) != 0) {
      fd_ = -1;
      fail("close");
    }
    fd_ = -1;
  }

 private:
  static constexpr size_t kBuf = 1 << 22;
  void raw(const void* p, size_t n) {
    const char* c = static_cast<const char*>(p);
    if (buf_.size() + n > kBuf) flush();
    if (n >= kBuf) {
      write_all(c, n);
      return;
    }
    buf_.insert(buf_.end(), c, c + n);
  }
  void flush() {
    write_all(buf_.data(), buf_.size());
    buf_.clear();
  }
  void write_all(const char* p, size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) fail("write");
      p += w;
      n -= size_t(w);
    }
  }
  [[noreturn]] void fail(const char* what) {
    throw Error(str("checkpoint '", path_, "': ", what, " failed: ", std::strerror(errno),
                    " (is the disk full?)"));
  }
  std::string path_;
  int fd_ = -1;
  std::vector<char> buf_;
  uint32_t crc_ = 0;
};

// A record as found in the file; tensor values stay in the file (offset) until loaded.
struct Record {
  RecordType type;
  std::string text;
  int64_t i = 0;
  double d = 0;
  Shape shape;
  int64_t offset = 0;  // of a tensor's first value
};

struct Parsed {
  std::vector<std::pair<std::string, Record>> records;  // file order
  std::map<std::string, size_t> index;
};

// Reads the whole file once: checks the magic and the CRC, and lists the records.
Parsed parse(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(str("checkpoint '", path, "': cannot open: ", std::strerror(errno)));
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  std::vector<uint8_t> buf(1 << 22);
  std::fseek(f, 0, SEEK_END);
  const int64_t file_size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  auto bad = [&](const std::string& why) -> Error {
    return Error(str("checkpoint '", path, "': ", why));
  };
  if (file_size < int64_t(sizeof kMagic) + 5)
    throw bad(str("truncated: ", file_size, " bytes, a checkpoint has at least 13"));
  // Pass 1: the CRC of everything but the last 4 bytes.
  uint32_t crc = 0;
  for (int64_t left = file_size - 4; left > 0;) {
    const size_t n = size_t(std::min<int64_t>(left, int64_t(buf.size())));
    if (std::fread(buf.data(), 1, n, f) != n) throw bad("read failed");
    crc = crc32_update(crc, buf.data(), n);
    left -= int64_t(n);
  }
  uint32_t stored = 0;
  if (std::fread(&stored, 1, 4, f) != 4) throw bad("read failed");
  // Pass 2: the records (seeking over tensor values).
  std::fseek(f, 0, SEEK_SET);
  char magic[8];
  if (std::fread(magic, 1, 8, f) != 8 || std::memcmp(magic, kMagic, 8) != 0)
    throw bad("not a transteleop checkpoint (the file does not start with TTCKPT01)");
  if (crc != stored)
    throw bad(str("corrupt: CRC-32 ", std::hex, crc, " of the contents, ", stored,
                  " stored (the file was damaged or cut short)"));
  const int64_t end = file_size - 4;
  auto get = [&](void* p, size_t n) {
    if (std::ftell(f) + int64_t(n) > end || std::fread(p, 1, n, f) != n)
      throw bad("truncated record");
  };
  Parsed out;
  for (;;) {
    uint8_t type;
    get(&type, 1);
    if (type == kEnd) break;
    uint32_t name_len;
    get(&name_len, 4);
    if (name_len > 4096) throw bad("bad record name length");
    std::string name(name_len, '\0');
    get(name.data(), name_len);
    Record r{RecordType(type), {}, 0, 0, {}, 0};
    if (type == kString) {
      uint64_t n;
      get(&n, 8);
      if (int64_t(n) > end) throw bad("bad string length in record '" + name + "'");
      r.text.resize(n);
      get(r.text.data(), n);
    } else if (type == kInt) {
      get(&r.i, 8);
    } else if (type == kDouble) {
      get(&r.d, 8);
    } else if (type == kTensor) {
      uint32_t rank;
      get(&rank, 4);
      if (rank > 4) throw bad(str("tensor '", name, "' has rank ", rank, " (at most 4)"));
      for (uint32_t k = 0; k < rank; ++k) {
        int32_t d;
        get(&d, 4);
        if (d < 0) throw bad(str("tensor '", name, "' has a negative dimension"));
        r.shape.dims[r.shape.rank++] = d;
      }
      r.offset = std::ftell(f);
      const int64_t bytes = r.shape.numel() * int64_t(sizeof(float));
      if (r.offset + bytes > end) throw bad(str("tensor '", name, "' runs past the end"));
      std::fseek(f, long(bytes), SEEK_CUR);
    } else {
      throw bad(str("unknown record type ", int(type)));
    }
    out.index[name] = out.records.size();
    out.records.emplace_back(std::move(name), std::move(r));
  }
  return out;
}

CheckpointMeta meta_of(const Parsed& p, const std::string& path) {
  auto find = [&](const std::string& name, RecordType t) -> const Record& {
    auto it = p.index.find(name);
    if (it == p.index.end() || p.records[it->second].second.type != t)
      throw Error(str("checkpoint '", path, "': missing field '", name, "'"));
    return p.records[it->second].second;
  };
  CheckpointMeta m;
  m.model_kind = find("meta/model_kind", kString).text;
  m.config_text = find("meta/config", kString).text;
  m.data_fingerprint = find("meta/data_fingerprint", kString).text;
  m.epoch = find("meta/epoch", kInt).i;
  m.step_in_epoch = find("meta/step_in_epoch", kInt).i;
  m.global_step = find("meta/global_step", kInt).i;
  m.rng_state = find("meta/rng", kString).text;
  m.best_val_error_rad = find("meta/best_val_error_rad", kDouble).d;
  m.best_epoch = find("meta/best_epoch", kInt).i;
  return m;
}

}  // namespace

void write_checkpoint(const std::string& path, const CheckpointMeta& meta, Model& model) {
  const std::string tmp = path + ".partial";
  {
    Writer w(tmp);
    w.bytes(kMagic, 8);
    auto text = [&](const std::string& name, const std::string& v) {
      w.header(kString, name);
      w.pod<uint64_t>(v.size());
      w.bytes(v.data(), v.size());
    };
    auto integer = [&](const std::string& name, int64_t v) {
      w.header(kInt, name);
      w.pod<int64_t>(v);
    };
    text("meta/model_kind", meta.model_kind);
    text("meta/config", meta.config_text);
    text("meta/data_fingerprint", meta.data_fingerprint);
    integer("meta/epoch", meta.epoch);
    integer("meta/step_in_epoch", meta.step_in_epoch);
    integer("meta/global_step", meta.global_step);
    text("meta/rng", meta.rng_state);
    w.header(kDouble, "meta/best_val_error_rad");
    w.pod<double>(meta.best_val_error_rad);
    integer("meta/best_epoch", meta.best_epoch);
    auto opts = model.optimizers();
    for (size_t k = 0; k < opts.size(); ++k) {
      integer("optim" + std::to_string(k) + "/steps", opts[k]->steps());
      w.header(kDouble, "optim" + std::to_string(k) + "/lr");
      w.pod<double>(opts[k]->lr());
    }
    for (auto& t : model_tensors(model)) {
      w.header(kTensor, t.name);
      const Shape& s = t.tensor->shape();
      w.pod<uint32_t>(uint32_t(s.rank));
      for (int k = 0; k < s.rank; ++k) w.pod<int32_t>(s[k]);
      w.bytes(t.tensor->data(), size_t(t.tensor->size()) * sizeof(float));
    }
    w.pod<uint8_t>(kEnd);
    w.finish();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error(str("checkpoint '", path, "': rename from ", tmp, " failed: ", ec.message()));
  // The rename itself is durable once the directory is synced.
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

CheckpointMeta read_checkpoint_meta(const std::string& path) { return meta_of(parse(path), path); }

CheckpointMeta load_checkpoint(const std::string& path, Model& model) {
  const Parsed p = parse(path);
  CheckpointMeta meta = meta_of(p, path);
  if (meta.model_kind != model.kind())
    throw Error(str("checkpoint '", path, "' is of a '", meta.model_kind, "' model; the config "
                    "builds a '", model.kind(), "' model"));
  // Every tensor present with the right shape, and nothing extra, before anything is copied.
  const auto tensors = model_tensors(model);
  size_t tensors_in_file = 0;
  for (auto& [name, r] : p.records) tensors_in_file += r.type == kTensor;
  for (auto& t : tensors) {
    auto it = p.index.find(t.name);
    if (it == p.index.end() || p.records[it->second].second.type != kTensor)
      throw Error(str("checkpoint '", path, "': no tensor '", t.name, "' (the checkpoint is of "
                      "another model structure than the config's)"));
    const Record& r = p.records[it->second].second;
    if (r.shape != t.tensor->shape())
      throw Error(str("checkpoint '", path, "': tensor '", t.name, "' has shape ", r.shape,
                      ", the config's model has ", t.tensor->shape(),
                      " (another model structure: widths or variant differ)"));
  }
  if (tensors_in_file != tensors.size())
    throw Error(str("checkpoint '", path, "' holds ", tensors_in_file, " tensors, the config's model ",
                    tensors.size(), " (another model structure)"));
  auto opts = model.optimizers();
  for (size_t k = 0; k < opts.size(); ++k)
    for (const char* f : {"/steps", "/lr"})
      if (!p.index.count("optim" + std::to_string(k) + f))
        throw Error(str("checkpoint '", path, "': missing optimizer ", k, " state"));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(str("checkpoint '", path, "': cannot open: ", std::strerror(errno)));
  for (auto& t : tensors) {
    const Record& r = p.records[p.index.at(t.name)].second;
    std::fseek(f, long(r.offset), SEEK_SET);
    const size_t n = size_t(t.tensor->size());
    if (std::fread(t.tensor->data(), sizeof(float), n, f) != n) {
      std::fclose(f);
      throw Error(str("checkpoint '", path, "': read failed (the file changed while loading?)"));
    }
  }
  std::fclose(f);
  for (size_t k = 0; k < opts.size(); ++k) {
    const std::string pre = "optim" + std::to_string(k);
    opts[k]->set_steps(p.records[p.index.at(pre + "/steps")].second.i);
    opts[k]->set_lr(p.records[p.index.at(pre + "/lr")].second.d);
  }
  return meta;
}

}  // namespace transteleop
