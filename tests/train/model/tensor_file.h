// The PyTorch side of the tests against PyTorch: run one of the reference scripts under
// tests/train/ (Debian's python3-torch) into a test's TempDir and read the tensors it dumped,
// in torch_reference.py's format: "TTT1", u32 count, then per tensor u32 name length, name,
// u32 rank, u32 dims, float32 values.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

#include "core/error.h"
#include "nn/tensor.h"
#include "tests/core/temp_dir.h"

namespace transteleop::testing {

constexpr const char* kPython = "/usr/bin/python3";  // Debian's, where python3-torch installs

inline std::map<std::string, Tensor> read_tensor_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(str("tensor file '", path, "': cannot open"));
  char magic[4];
  in.read(magic, 4);
  if (!in || std::string(magic, 4) != "TTT1")
    throw Error(str("tensor file '", path, "': expected magic TTT1"));
  auto u32 = [&] {
    uint32_t v = 0;
    in.read(reinterpret_cast<char*>(&v), 4);
    if (!in) throw Error(str("tensor file '", path, "': truncated"));
    return v;
  };
  std::map<std::string, Tensor> out;
  const uint32_t count = u32();
  for (uint32_t i = 0; i < count; ++i) {
    std::string name(u32(), '\0');
    in.read(name.data(), name.size());
    const uint32_t rank = u32();
    if (rank > 4) throw Error(str("tensor file '", path, "': tensor '", name, "' has rank ", rank));
    Shape s;
    for (uint32_t r = 0; r < rank; ++r) s.dims[s.rank++] = int(u32());
    if (rank == 0) s = Shape{1};
    Tensor t(s);
    in.read(reinterpret_cast<char*>(t.data()), t.size() * 4);
    if (!in) throw Error(str("tensor file '", path, "': tensor '", name, "' truncated"));
    out.emplace(name, std::move(t));
  }
  return out;
}

inline bool have_torch() {
  return std::system((std::string(kPython) + " -c 'import torch' > /dev/null 2>&1").c_str()) == 0;
}

// Runs `tests/train/<command> <dir>/<file> <flags>` (command: the script and any subcommand)
// and returns the tensors it wrote there.
inline std::map<std::string, Tensor> run_torch_script(const std::string& command,
                                                      const TempDir& dir, const std::string& file,
                                                      const std::string& flags) {
  const std::string path = (dir / file).string();
  const std::string cmd = std::string(kPython) + " " + TT_SOURCE_DIR + "/tests/train/" + command +
                          " " + path + " " + flags + " > /dev/null";
  if (std::system(cmd.c_str()) != 0) throw Error(str("failed: ", cmd));
  return read_tensor_file(path);
}

// |ours - ref| / |ref| in the 2-norm, over n values.
inline double rel_error(const float* ours, const float* ref, int64_t n) {
  double d = 0, r = 0;
  for (int64_t i = 0; i < n; ++i) {
    d += std::pow(double(ours[i]) - ref[i], 2);
    r += double(ref[i]) * ref[i];
  }
  return std::sqrt(d / std::max(r, 1e-60));
}

inline double rel_error(const Tensor& ours, const Tensor& ref) {
  TT_CHECK(ours.size() == ref.size(), "size mismatch: ", ours.shape(), " against ", ref.shape());
  return rel_error(ours.data(), ref.data(), ref.size());
}

// Holds each of our tensors to PyTorch's float64 result as closely as PyTorch's own fp32 result
// is (within `factor` times, or 1e-4 where that is larger): the fp32 noise of a training step
// varies from tensor to tensor (BatchNorm's cancellations at batch 2, the long random-sign sums of
// a backward), while a wrong forward or backward is off by O(1). A tensor whose PyTorch fp32 value
// is noise around an exact zero (off by more than half its norm: a bias in front of a
// training-mode BatchNorm, whose gradient vanishes) must be noise of the same size. `label`
// prefixes the failure messages.
struct PyTorchComparison {
  int tensors = 0;
  double worst_ratio = 0;  // max over tensors of (ours vs f64) / max(torch f32 vs f64, 1e-4)
  std::string worst_name;
  double worst_direct = 0;  // max over tensors of ours vs torch f32
};

inline PyTorchComparison expect_as_close_as_pytorch(const std::map<std::string, Tensor>& ours,
                                                    const std::map<std::string, Tensor>& ref32,
                                                    const std::map<std::string, Tensor>& ref64,
                                                    const std::string& label, double factor = 2) {
  PyTorchComparison c;
  for (auto& [name, t] : ours) {
    ++c.tensors;
    const double e_ours = rel_error(t, ref64.at(name));
    const double e_torch = rel_error(ref32.at(name), ref64.at(name));
    if (e_torch > 0.5) {
      double n_ours = 0, n_torch = 0;
      for (int64_t i = 0; i < t.size(); ++i) {
        n_ours += double(t[i]) * t[i];
        n_torch += double(ref32.at(name)[i]) * ref32.at(name)[i];
      }
      EXPECT_LE(std::sqrt(n_ours), 10 * std::sqrt(n_torch) + 1e-12)
          << label << " " << name << " should vanish";
      continue;
    }
    EXPECT_LE(e_ours, std::max(factor * e_torch, 1e-4))
        << label << " " << name << ": ours vs float64 " << e_ours << ", PyTorch fp32 vs float64 "
        << e_torch;
    c.worst_direct = std::max(c.worst_direct, rel_error(t, ref32.at(name)));
    const double ratio = e_ours / std::max(e_torch, 1e-4);
    if (ratio > c.worst_ratio) c.worst_ratio = ratio, c.worst_name = name;
  }
  return c;
}

// How many of the tensors are named prefix*.
inline int count_prefixed(const std::map<std::string, Tensor>& tensors, const std::string& prefix) {
  int n = 0;
  for (auto& kv : tensors) n += kv.first.rfind(prefix, 0) == 0;
  return n;
}

}  // namespace transteleop::testing
