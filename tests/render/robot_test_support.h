// Test support for the robot model tests: temporary directories, the shared Shadow URDF (test
// data under TT_SHARED_DIR; a missing file fails the test, never skips it), and a tiny URDF whose
// poses have a closed form.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "render/mesh.h"
#include "render/robot_model.h"
#include "tests/core/temp_dir.h"

namespace transteleop::testing_support {

// A TempDir (tests/core/temp_dir.h) with the path as a string and a file writer.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) : dir_(tag) {}

  std::string path() const { return dir_.path().string(); }
  // Writes `text` to path()/relative (creating directories) and returns the full path.
  std::string write(const std::string& relative, const std::string& text) const {
    const std::filesystem::path p = dir_.path() / relative;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary);
    out << text;
    return p.string();
  }

 private:
  transteleop::TempDir dir_;
};

inline std::string shadow_urdf_path() {
  return std::string(TT_SHARED_DIR) + "/assets/shadow_hand_e3m5/shadowhand_right_E3M5.urdf";
}

// Records a failure (with where the file should be) when the shared Shadow URDF is missing.
inline bool shadow_urdf_present() {
  if (std::filesystem::exists(shadow_urdf_path())) return true;
  ADD_FAILURE() << "test data " << shadow_urdf_path()
                << " is missing (TT_SHARED_DIR should point at the team's shared/ folder: "
                   "TT_SHARED_DIR=/path/to/shared scripts/test.sh, or cmake -DTT_SHARED_DIR=...)";
  return false;
}

// A square pyramid as a Wavefront OBJ: base 0.2 x 0.3 m in z = 0 (one quad face, which assimp
// must triangulate), apex (0.1, 0.15, 0.4); faces counter-clockwise from outside; volume
// 0.2 * 0.3 * 0.4 / 3 = 0.008 m^3; 5 vertices, 6 triangles.
inline std::string pyramid_obj() {
  return "# test pyramid\n"
         "v 0 0 0\nv 0.2 0 0\nv 0.2 0.3 0\nv 0 0.3 0\nv 0.1 0.15 0.4\n"
         "f 1 4 3 2\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
}

// Signed volume enclosed by a closed mesh (divergence theorem): sum over triangles of
// v0 . (v1 x v2) / 6; positive when every triangle is counter-clockwise seen from outside.
inline double signed_volume(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

// The tiny robot: base -shoulder(revolute z)-> arm -slide(prismatic x, in a frame turned pi/2
// about z)-> slider -follow(revolute y, mimics shoulder: 0.5 a + 0.1)-> follower -fixed-> tool,
// follower -follow2(revolute x, mimics follow: 2 v - 0.05)-> finger, base -spin(continuous,
// axis given as (0, 0, 2))-> wheel. The document lists "slide" before "shoulder", so the
// coordinates are (slide, shoulder, spin) while the tree order starts at shoulder.
inline std::string tiny_urdf(const std::string& extra_links = "") {
  return R"(<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="arm"><visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.02"/></geometry></visual></link>
  <link name="slider"/>
  <link name="follower"/>
  <link name="tool"/>
  <link name="finger"/>
  <link name="wheel"><visual><geometry><cylinder radius="0.05" length="0.01"/></geometry></visual></link>
  <joint name="slide" type="prismatic">
    <parent link="arm"/><child link="slider"/>
    <origin xyz="0.2 0 0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" effort="1" velocity="1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="follow" type="revolute">
    <parent link="slider"/><child link="follower"/>
    <origin xyz="0.05 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="shoulder" multiplier="0.5" offset="0.1"/>
  </joint>
  <joint name="follow2" type="revolute">
    <parent link="follower"/><child link="finger"/>
    <origin xyz="0 0 0.04"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="follow" multiplier="2" offset="-0.05"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="follower"/><child link="tool"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="wheel"/>
    <origin xyz="0 0.3 0"/>
    <axis xyz="0 0 2"/>
  </joint>
)" + extra_links +
         "</robot>\n";
}

// A joint vector drawn uniformly within [lower, upper] per coordinate (continuous: [-pi, pi]).
inline Eigen::VectorXd random_configuration(const Eigen::VectorXd& lower,
                                            const Eigen::VectorXd& upper, std::mt19937* rng) {
  Eigen::VectorXd q(lower.size());
  for (int i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(lower[i]) ? lower[i] : -M_PI;
    const double hi = std::isfinite(upper[i]) ? upper[i] : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(*rng);
  }
  return q;
}

}  // namespace transteleop::testing_support
