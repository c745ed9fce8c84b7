// Triangle meshes: the common currency of the robot model, the human hand and the renderer.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace transteleop {

// Vertices in metres in the mesh's own frame; triangles index into vertices, counter-clockwise
// seen from outside (the renderer does not cull, so winding only matters for normals).
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;   // (V) metres
  std::vector<Eigen::Vector3i> triangles;  // (T) vertex indices

  bool empty() const { return triangles.empty(); }
};

// A mesh placed in the world: what the renderer draws.
struct MeshInstance {
  const TriangleMesh* mesh = nullptr;
  Eigen::Isometry3f T_world_mesh = Eigen::Isometry3f::Identity();
};

}  // namespace transteleop
