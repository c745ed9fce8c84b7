#include "render/mesh_loader.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "render/primitive_meshes.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

using testing_support::signed_volume;
using testing_support::TempDir;

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) chunk |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) chunk |= static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[(chunk >> 18) & 63];
    out += kAlphabet[(chunk >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(chunk >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[chunk & 63] : '=';
  }
  return out;
}

// A glTF 2.0 file with one triangle (0,0,0), (1,0,0), (0,1,0) in a child node scaled by 2, under
// a parent node rotated 90 degrees about z and translated by (1, 2, 3).
std::string nested_triangle_gltf() {
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t indices[3] = {0, 1, 2};
  std::string buffer(reinterpret_cast<const char*>(positions), sizeof(positions));
  buffer.append(reinterpret_cast<const char*>(indices), sizeof(indices));
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"children": [1], "translation": [1, 2, 3], "rotation": [0, 0, 0.70710678, 0.70710678]},
            {"mesh": 0, "scale": [2, 2, 2]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"byteLength": 42, "uri": "data:application/octet-stream;base64,)" +
         base64(buffer) + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                  {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
}

// A COLLADA file declaring Z_UP, one triangle (0,0,0), (1,0,0), (0,0,2) in a node translated by
// (0, 0, 5).
std::string z_up_triangle_dae() {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri">
      <mesh>
        <source id="tri-pos">
          <float_array id="tri-pos-array" count="9">0 0 0 1 0 0 0 0 2</float_array>
          <technique_common>
            <accessor source="#tri-pos-array" count="3" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
        <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="n" name="n"><translate>0 0 5</translate><instance_geometry url="#tri"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

// The vertices of the mesh's triangles (in triangle order), for formats free to reorder them.
std::vector<Eigen::Vector3f> triangle_corners(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> out;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) out.push_back(mesh.vertices[t[k]]);
  }
  return out;
}

bool contains(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& p) {
  for (const Eigen::Vector3f& q : points) {
    if ((q - p).norm() < 1e-5f) return true;
  }
  return false;
}

// Checks that mesh is one triangle with each of points among its corners.
void expect_one_triangle_with(const TriangleMesh& mesh, const std::vector<Eigen::Vector3f>& points) {
  ASSERT_EQ(mesh.triangles.size(), 1u);
  const std::vector<Eigen::Vector3f> corners = triangle_corners(mesh);
  for (const Eigen::Vector3f& p : points) EXPECT_TRUE(contains(corners, p)) << p.transpose();
}

TEST(MeshLoader, ObjQuadIsTriangulatedAndWindingKept) {
  TempDir dir("obj");
  const std::string path = dir.write("pyramid.obj", testing_support::pyramid_obj());
  const TriangleMesh mesh = load_mesh_file(path);
  EXPECT_EQ(mesh.triangles.size(), 6u);
  EXPECT_EQ(mesh.vertices.size(), 5u);  // identical corners joined
  const Eigen::AlignedBox3f box = mesh_bounding_box(mesh);
  EXPECT_LT((box.min() - Eigen::Vector3f(0, 0, 0)).norm(), 1e-6f);
  EXPECT_LT((box.max() - Eigen::Vector3f(0.2f, 0.3f, 0.4f)).norm(), 1e-6f);
  EXPECT_NEAR(signed_volume(mesh), 0.008, 1e-8);
}

TEST(MeshLoader, ScaleIsAppliedPerAxisAndMirroringKeepsWinding) {
  TempDir dir("scale");
  const std::string path = dir.write("pyramid.obj", testing_support::pyramid_obj());
  MeshLoadOptions options;
  options.scale = Eigen::Vector3d(0.001, 0.002, 0.003);
  const TriangleMesh mm = load_mesh_file(path, options);
  const Eigen::AlignedBox3f box = mesh_bounding_box(mm);
  EXPECT_LT((box.max() - Eigen::Vector3f(0.0002f, 0.0006f, 0.0012f)).norm(), 1e-9f);
  EXPECT_NEAR(signed_volume(mm), 0.008 * 0.001 * 0.002 * 0.003, 1e-15);
  // A mirror (x -> -x) must not turn the mesh inside out.
  options.scale = Eigen::Vector3d(-1, 1, 1);
  const TriangleMesh mirrored = load_mesh_file(path, options);
  EXPECT_NEAR(mesh_bounding_box(mirrored).min().x(), -0.2f, 1e-6f);
  EXPECT_NEAR(signed_volume(mirrored), 0.008, 1e-8);
  options.scale = Eigen::Vector3d(1, 0, 1);
  EXPECT_THROW(load_mesh_file(path, options), Error);
}

TEST(MeshLoader, AsciiStl) {
  TempDir dir("stl");
  const std::string path = dir.write("tri.stl",
                                     "solid t\n facet normal 0 0 1\n  outer loop\n"
                                     "   vertex 0 0 0\n   vertex 0.01 0 0\n   vertex 0 0.02 0\n"
                                     "  endloop\n endfacet\nendsolid t\n");
  expect_one_triangle_with(load_mesh_file(path), {{0.01f, 0, 0}, {0, 0.02f, 0}});
}

TEST(MeshLoader, GltfNodeTransformsAreComposedParentFirst) {
  TempDir dir("gltf");
  const std::string path = dir.write("tri.gltf", nested_triangle_gltf());
  // v -> t + Rz(90) * (2 v):  (0,0,0) -> (1,2,3), (1,0,0) -> (1,4,3), (0,1,0) -> (-1,2,3).
  expect_one_triangle_with(load_mesh_file(path), {{1, 2, 3}, {1, 4, 3}, {-1, 2, 3}});
}

TEST(MeshLoader, ColladaZUpStaysInTheFileFrame) {
  TempDir dir("dae");
  const std::string path = dir.write("tri.dae", z_up_triangle_dae());
  // The node's translation applies, the declared up axis does not.
  expect_one_triangle_with(load_mesh_file(path), {{0, 0, 5}, {1, 0, 5}, {0, 0, 7}});
  // What assimp does without the setting: Z_UP rotated into Y up, so z turns into y.
  MeshLoadOptions options;
  options.ignore_collada_up_axis = false;
  const Eigen::AlignedBox3f rotated = mesh_bounding_box(load_mesh_file(path, options));
  EXPECT_NEAR(rotated.max().y(), 7.0f, 1e-5f);
  EXPECT_NEAR(rotated.max().z() - rotated.min().z(), 0.0f, 1e-5f);
}

TEST(MeshLoader, MissingAndUnreadableFilesNameThePath) {
  TempDir dir("bad");
  const std::string missing = dir.path() + "/nothing.stl";
  try {
    load_mesh_file(missing);
    FAIL() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string garbage = dir.write("garbage.dae", "this is not COLLADA");
  try {
    load_mesh_file(garbage);
    FAIL() << "no error for an unreadable file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("assimp"), std::string::npos) << e.what();
  }
}

// The real Shadow meshes (test data): modelled in mm, the URDF scales by 0.001; five declare
// Z_UP and must stay in the link frame, where the fingers and the palm extend along +z.
TEST(MeshLoader, ShadowMeshesInTheLinkFrame) {
  ASSERT_TRUE(testing_support::shadow_urdf_present());
  const std::string components =
      std::string(TT_SHARED_DIR) + "/assets/shadow_hand_e3m5/sr_description/meshes/components/";
  MeshLoadOptions mm;
  mm.scale = Eigen::Vector3d::Constant(0.001);
  struct Expected {
    const char* file;
    bool z_up;
    float min_z, max_z;  // m, link frame
    float max_width;     // m, larger of the x and y extents
  };
  const Expected expected[] = {
      {"palm/palm_E3M5.dae", true, -0.03f, 0.11f, 0.09f},
      {"forearm/forearm_E3M5.dae", true, -0.01f, 0.24f, 0.14f},
      {"f_distal/pst/f_distal_pst.dae", true, 0.0f, 0.035f, 0.02f},
      {"th_distal/pst/th_distal_pst.dae", true, 0.0f, 0.036f, 0.022f},
      {"f_proximal/f_proximal_E3M5.dae", false, -0.01f, 0.055f, 0.021f},
      {"f_middle/f_middle_E3M5.dae", false, -0.01f, 0.035f, 0.02f},
      {"th_middle/th_middle_E3M5.dae", false, -0.012f, 0.045f, 0.023f},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.file);
    const TriangleMesh mesh = load_mesh_file(components + e.file, mm);
    EXPECT_GT(mesh.vertices.size(), 100u);
    EXPECT_GT(mesh.triangles.size(), 100u);
    const Eigen::AlignedBox3f box = mesh_bounding_box(mesh);
    const Eigen::Vector3f size = box.sizes();
    EXPECT_GE(box.min().z(), e.min_z) << box.min().transpose();
    EXPECT_LE(box.max().z(), e.max_z) << box.max().transpose();
    EXPECT_LE(std::max(size.x(), size.y()), e.max_width) << size.transpose();
    // Each part is longest along its link's z axis (along the finger, the palm, the forearm).
    EXPECT_GT(size.z(), std::max(size.x(), size.y())) << size.transpose();
    if (e.z_up) {
      // Rotated into Y up by assimp, z and y swap roles: the long axis would be y.
      MeshLoadOptions rotated = mm;
      rotated.ignore_collada_up_axis = false;
      const Eigen::Vector3f rotated_size =
          mesh_bounding_box(load_mesh_file(components + e.file, rotated)).sizes();
      EXPECT_NEAR(rotated_size.y(), size.z(), 1e-5f);
      EXPECT_NEAR(rotated_size.z(), size.y(), 1e-5f);
    }
  }
}

}  // namespace
}  // namespace transteleop
