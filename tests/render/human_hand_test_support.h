// Test support for the human hand tests: the fetched WebXR meshes (a missing file FAILS the test
// with the setup hint, never skips it) and an independent reader of a .glb's raw data (its JSON
// chunk through yaml-cpp, which reads JSON) to check the assimp-based loader against.
#pragma once

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "render/human_hand_model.h"

namespace transteleop::testing_support {

inline std::string generic_hand_path(HandSide side) {
  // Appended in place: GCC 12 reports a false -Warray-bounds on the chained operator+ (inlined
  // string moves) once the standard headers come from the precompiled header.
  std::string path = TT_ASSET_CACHE;
  path.append("/generic-hand/").append(hand_side_name(side)).append(".glb");
  return path;
}

// Loads once per process. Returns nullptr after recording a test failure when the file is not
// there; callers do `ASSERT_NE(model, nullptr)`.
inline const HumanHandModel* generic_hand(HandSide side) {
  static std::map<HandSide, std::unique_ptr<HumanHandModel>> cache;
  auto it = cache.find(side);
  if (it != cache.end()) return it->second.get();
  const std::string path = generic_hand_path(side);
  if (!std::filesystem::exists(path)) {
    ADD_FAILURE() << "the WebXR hand mesh " << path
                  << " is missing: run scripts/setup.sh to fetch it (npm "
                     "@webxr-input-profiles/assets)";
    return nullptr;
  }
  auto model = std::make_unique<HumanHandModel>(HumanHandModel::load(path, side));
  return cache.emplace(side, std::move(model)).first->second.get();
}

// max |m_ij| as a plain loop: Eigen's vectorised cwiseAbs().maxCoeff() on a Matrix4d trips a
// GCC 12 -Wmaybe-uninitialized false positive under -march=native (AVX-512).
inline double max_abs_entry(const Eigen::Matrix4d& m) {
  double out = 0.0;
  for (int i = 0; i < 16; ++i) out = std::max(out, std::abs(m.data()[i]));
  return out;
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// The raw content of a .glb, read without assimp: node TRS by name and the POSITION array of the
// first primitive of the first mesh (in the file's coordinates, metres).
struct RawGlb {
  std::map<std::string, Eigen::Affine3d> T_file_node;  // nodes directly under the scene root's
                                                        // armature (the WebXR hand is flat)
  std::vector<Eigen::Vector3f> positions;
};

inline RawGlb read_raw_glb(const std::string& path) {
  const std::string bytes = read_bytes(path);
  auto u32 = [&](size_t offset) {
    uint32_t v;
    std::memcpy(&v, bytes.data() + offset, 4);
    return v;
  };
  RawGlb raw;
  if (bytes.size() < 20 || u32(0) != 0x46546C67u) {  // "glTF"
    ADD_FAILURE() << path << " is not a binary glTF";
    return raw;
  }
  const uint32_t json_length = u32(12);
  const YAML::Node json = YAML::Load(bytes.substr(20, json_length));
  const size_t bin_offset = 20 + json_length + 8;  // BIN chunk header: length, type

  for (const YAML::Node& node : json["nodes"]) {
    if (!node["name"]) continue;
    Eigen::Affine3d T = Eigen::Affine3d::Identity();
    if (node["translation"]) {
      T.translation() << node["translation"][0].as<double>(), node["translation"][1].as<double>(),
          node["translation"][2].as<double>();
    }
    if (node["rotation"]) {  // glTF quaternions are (x, y, z, w)
      const Eigen::Quaterniond q(node["rotation"][3].as<double>(), node["rotation"][0].as<double>(),
                                 node["rotation"][1].as<double>(), node["rotation"][2].as<double>());
      T.linear() = q.toRotationMatrix();
    }
    if (node["scale"]) {
      T.linear() = T.linear() * Eigen::Vector3d(node["scale"][0].as<double>(),
                                                node["scale"][1].as<double>(),
                                                node["scale"][2].as<double>())
                                    .asDiagonal();
    }
    raw.T_file_node[node["name"].as<std::string>()] = T;
  }

  const int accessor_index = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as<int>();
  const YAML::Node accessor = json["accessors"][accessor_index];
  const YAML::Node view = json["bufferViews"][accessor["bufferView"].as<int>()];
  const size_t offset = bin_offset + view["byteOffset"].as<size_t>(0) +
                        accessor["byteOffset"].as<size_t>(0);
  const size_t stride = view["byteStride"].as<size_t>(12);
  const int count = accessor["count"].as<int>();
  for (int i = 0; i < count; ++i) {
    float xyz[3];
    std::memcpy(xyz, bytes.data() + offset + i * stride, sizeof xyz);
    raw.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  return raw;
}

}  // namespace transteleop::testing_support
