// Mesh files (STL, COLLADA, OBJ, glTF/GLB, anything assimp reads) as one TriangleMesh in the
// file's root frame: every node transform of the file applied, then a per-axis scale.
#pragma once

#include <Eigen/Core>
#include <string>

#include "render/mesh.h"

namespace transteleop {

struct MeshLoadOptions {
  // Per-axis scale applied after the file's node transforms (URDF <mesh scale>); e.g. 0.001 for
  // meshes modelled in millimetres.
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  // assimp rotates COLLADA files that declare <up_axis>Z_UP</up_axis> into its Y-up convention.
  // URDF meshes are authored in the link frame whatever they declare (docs/paper_facts.md section 7), so
  // by default the declared up axis is ignored. False only to see what assimp would do.
  bool ignore_collada_up_axis = true;
};

// Reads every triangle of every mesh in the file (points and lines are dropped; polygons are
// triangulated). Throws Error naming the file and assimp's complaint when the file is missing,
// unreadable or holds no triangles.
TriangleMesh load_mesh_file(const std::string& path, const MeshLoadOptions& options = {});

// Vertices multiplied per axis by `scale` (finite, non-zero); a mirroring scale (negative
// product) also reverses each triangle so the winding stays counter-clockwise from outside.
TriangleMesh scale_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& scale);

}  // namespace transteleop
