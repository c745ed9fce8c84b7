// Reads the tensor dump written by tests/train/torch_reference.py:
// "TTT1", u32 count, then per tensor u32 name length, name, u32 rank, u32 dims, float32 values.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <string>

#include "core/error.h"
#include "nn/tensor.h"

namespace transteleop::testing {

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

}  // namespace transteleop::testing
