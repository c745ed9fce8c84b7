#include "render/mesh_loader.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <filesystem>

#include "core/error.h"

namespace transteleop {
namespace {

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;  // aiMatrix4x4 is row-major: a1..a4 is the first row
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

// Depth-first over the node tree; T_file_node is the product of the transforms from the root
// (which carries COLLADA's unit scale and, unless ignored, its up-axis rotation) to `node`. A mesh
// referenced by several nodes is emitted once per node, as the file instances it.
void append_node(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& T_file_parent,
                 TriangleMesh* out) {
  const Eigen::Matrix4d T_file_node = T_file_parent * to_eigen(node.mTransformation);
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[k]];
    const int base = static_cast<int>(out->vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      const Eigen::Vector4d p_file = T_file_node * Eigen::Vector4d(p.x, p.y, p.z, 1.0);
      out->vertices.push_back(p_file.head<3>().cast<float>());
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by SortByPType
      out->triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                  base + static_cast<int>(face.mIndices[1]),
                                  base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    append_node(scene, *node.mChildren[c], T_file_node, out);
  }
}

// The scale may mirror (a negative component); it must not collapse the mesh.
void check_scale(const Eigen::Vector3d& scale, const std::string& what) {
  if (!scale.allFinite() || (scale.array() == 0.0).any()) {
    throw Error(
        str(what, ": scale must be finite and non-zero per axis, got (", scale.transpose(), ")"));
  }
}

}  // namespace

TriangleMesh load_mesh_file(const std::string& path, const MeshLoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw Error(str("mesh file '", path, "' does not exist or is not a regular file"));
  }
  check_scale(options.scale, str("mesh file '", path, "'"));
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION,
                           options.ignore_collada_up_axis);
  // Drop what a depth renderer does not need before post-processing runs on it.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw Error(str("mesh file '", path,
                    "' could not be read by assimp: ", importer.GetErrorString(),
                    " (expected a mesh format assimp reads: STL, DAE, OBJ, glTF/GLB, ...)"));
  }
  TriangleMesh mesh;
  append_node(*scene, *scene->mRootNode, Eigen::Matrix4d::Identity(), &mesh);
  if (mesh.triangles.empty()) {
    throw Error(str("mesh file '", path, "' holds no triangles (", scene->mNumMeshes,
                    " meshes, none with faces): expected a surface mesh"));
  }
  if ((options.scale.array() == 1.0).all()) return mesh;
  return scale_mesh(mesh, options.scale);
}

TriangleMesh scale_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& scale) {
  check_scale(scale, "scale_mesh");
  TriangleMesh out;
  const Eigen::Vector3f s = scale.cast<float>();
  out.vertices.reserve(mesh.vertices.size());
  for (const Eigen::Vector3f& v : mesh.vertices) out.vertices.push_back(v.cwiseProduct(s));
  out.triangles = mesh.triangles;
  // A mirroring scale (negative determinant) flips the winding; swap two corners to restore it.
  if (scale.prod() < 0.0) {
    for (Eigen::Vector3i& t : out.triangles) std::swap(t.y(), t.z());
  }
  return out;
}

}  // namespace transteleop
