#include "render/human_hand_model.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "core/error.h"

namespace transteleop {
namespace {

// A file whose nodes and inverse bind matrices disagree by more than this (max abs entry of
// G_bind * IBM - I) was not saved in its bind pose; the WebXR hand agrees to 3e-7.
constexpr double kBindPoseTolerance = 1e-4;

Eigen::Affine3d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) e(r, c) = m[r][c];  // aiMatrix4x4 is row-major: m[row][col]
  }
  return Eigen::Affine3d(e);
}

// Global transforms of the joint nodes (product of node transforms from the root), by joint.
// Non-joint nodes (the armature, the mesh node) are walked through but not recorded.
void collect_joint_nodes(const aiNode* node, const Eigen::Affine3d& T_file_parent,
                         std::array<std::optional<Eigen::Affine3d>, kNumHumanHandJoints>* joints,
                         std::vector<std::string>* duplicates) {
  const Eigen::Affine3d T_file_node = T_file_parent * to_eigen(node->mTransformation);
  if (auto joint = human_hand_joint_from_name(node->mName.C_Str())) {
    auto& slot = (*joints)[static_cast<int>(*joint)];
    if (slot) duplicates->push_back(node->mName.C_Str());
    slot = T_file_node;
  }
  for (unsigned i = 0; i < node->mNumChildren; ++i) {
    collect_joint_nodes(node->mChildren[i], T_file_node, joints, duplicates);
  }
}

// max |m_ij| (a plain loop: Eigen's vectorised cwiseAbs().maxCoeff() on a Matrix4d trips a GCC 12
// -Wmaybe-uninitialized false positive under AVX-512).
double max_abs_entry(const Eigen::Matrix4d& m) {
  double out = 0.0;
  for (int i = 0; i < 16; ++i) out = std::max(out, std::abs(m.data()[i]));
  return out;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

std::string default_human_hand_path(HandSide side) {
  return str(TT_ASSET_CACHE, "/generic-hand/", hand_side_name(side), ".glb");
}

HumanHandModel HumanHandModel::load(const std::string& path, HandSide side) {
  const auto fail = [&path](const std::string& what) -> Error {
    return Error(str("human hand '", path, "': ", what));
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw fail(
        "file not found; expected the rigged WebXR generic-hand glTF (npm "
        "@webxr-input-profiles/assets, dist/profiles/generic-hand/{right,left}.glb); run "
        "scripts/setup.sh, which fetches it into .cache/assets/generic-hand/");
  }

  // Triangulate, merge duplicate vertices, keep at most 4 weights a vertex (the 4 largest,
  // renormalised; glTF's JOINTS_0 has 4 already). No PreTransformVertices (it would bake node
  // transforms into the vertices and drop the bones) and no unit or axis conversion (glTF is in
  // metres and stays so).
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_LBW_MAX_WEIGHTS, kMaxSkinInfluences);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_LimitBoneWeights |
                aiProcess_ValidateDataStructure);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw fail(str("assimp could not read it: ", importer.GetErrorString()));
  }

  // The one skinned mesh.
  const aiMesh* mesh = nullptr;
  int num_skinned = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    if (scene->mMeshes[i]->mNumBones > 0) {
      mesh = scene->mMeshes[i];
      ++num_skinned;
    }
  }
  if (num_skinned == 0) {
    throw fail(str("expected a skinned mesh (a glTF skin binding the ", kNumHumanHandJoints,
                   " WebXR hand joints, with per-vertex joint weights), found ", scene->mNumMeshes,
                   " mesh(es) and no bones; a plain mesh cannot be posed"));
  }
  if (num_skinned > 1) {
    throw fail(str("expected one skinned mesh, found ", num_skinned));
  }

  // Skeleton: every WebXR joint must be a node.
  std::array<std::optional<Eigen::Affine3d>, kNumHumanHandJoints> joint_nodes;
  std::vector<std::string> duplicates;
  collect_joint_nodes(scene->mRootNode, Eigen::Affine3d::Identity(), &joint_nodes, &duplicates);
  std::vector<std::string> missing;
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    if (!joint_nodes[j]) missing.push_back(human_hand_joint_name(static_cast<HumanHandJoint>(j)));
  }
  if (!missing.empty()) {
    throw fail(str("the skeleton lacks ", missing.size(), " of the ", kNumHumanHandJoints,
                   " WebXR hand joints: ", join(missing),
                   " (expected nodes named by the WebXR hand-input spec)"));
  }
  if (!duplicates.empty()) {
    throw fail(str("joint names used by more than one node: ", join(duplicates)));
  }

  HumanHandModel model;
  model.side_ = side;
  model.source_path_ = path;
  model.identity_token_ = std::make_shared<int>(0);
  std::array<Eigen::Affine3d, kNumHumanHandJoints> T_file_joint;
  for (int j = 0; j < kNumHumanHandJoints; ++j) T_file_joint[j] = *joint_nodes[j];
  model.anatomy_ = derive_hand_anatomy(T_file_joint, side, path);
  const Eigen::Isometry3d& T_file_wrist = model.anatomy_.T_file_wrist;
  const Eigen::Isometry3d T_wrist_file = T_file_wrist.inverse();

  // Joints in the wrist frame; locals relative to the spec parent.
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    model.T_wrist_joint_bind_[j] = T_wrist_file * T_file_joint[j];
    model.inverse_bind_[j] = model.T_wrist_joint_bind_[j].inverse();
  }
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    const auto parent = human_hand_joint_parent(static_cast<HumanHandJoint>(j));
    model.T_parent_joint_bind_[j] =
        parent ? model.T_wrist_joint_bind_[static_cast<int>(*parent)].inverse() *
                     model.T_wrist_joint_bind_[j]
               : model.T_wrist_joint_bind_[j];
  }

  // Bones: names, inverse bind matrices, weights.
  const int num_vertices = static_cast<int>(mesh->mNumVertices);
  std::vector<std::vector<SkinInfluence>> per_vertex(num_vertices);
  std::vector<std::string> unknown_bones;
  for (unsigned b = 0; b < mesh->mNumBones; ++b) {
    const aiBone* bone = mesh->mBones[b];
    const auto joint = human_hand_joint_from_name(bone->mName.C_Str());
    if (!joint) {
      unknown_bones.push_back(bone->mName.C_Str());
      continue;
    }
    const int j = static_cast<int>(*joint);
    // mOffsetMatrix maps the file's mesh coordinates to the joint frame; ours take wrist-frame
    // points: T_joint_wrist = T_joint_file * T_file_wrist.
    model.inverse_bind_[j] = to_eigen(bone->mOffsetMatrix) * T_file_wrist;
    const double bind_error = max_abs_entry(
        (model.T_wrist_joint_bind_[j] * model.inverse_bind_[j]).matrix() - Eigen::Matrix4d::Identity());
    if (bind_error > kBindPoseTolerance) {
      throw fail(str("joint '", bone->mName.C_Str(), "': its node transform and its inverse bind ",
                     "matrix disagree (max |G * IBM - I| = ", bind_error, ", tolerance ",
                     kBindPoseTolerance, "); expected the file saved in its bind pose"));
    }
    for (unsigned w = 0; w < bone->mNumWeights; ++w) {
      const aiVertexWeight& vw = bone->mWeights[w];
      if (vw.mWeight <= 0.0f) continue;  // assimp gives weightless bones one zero-weight entry
      TT_CHECK(static_cast<int>(vw.mVertexId) < num_vertices, "assimp vertex id out of range");
      per_vertex[vw.mVertexId].push_back({j, vw.mWeight});
    }
  }
  if (!unknown_bones.empty()) {
    throw fail(str("bones that are not WebXR hand joints: ", join(unknown_bones),
                   " (expected only the ", kNumHumanHandJoints, " joint names of the spec)"));
  }

  model.skin_.resize(num_vertices);
  model.num_influences_.resize(num_vertices);
  for (int v = 0; v < num_vertices; ++v) {
    // LimitBoneWeights has already cut every vertex to the 4 largest weights.
    TT_CHECK(per_vertex[v].size() <= static_cast<size_t>(kMaxSkinInfluences),
             "vertex ", v, " has ", per_vertex[v].size(), " weights after LimitBoneWeights");
    double sum = 0.0;
    for (const SkinInfluence& s : per_vertex[v]) sum += s.weight;
    if (sum <= 1e-6) {
      throw fail(str("vertex ", v, " has no skin weight (sum ", sum,
                     "); expected every vertex bound to at least one joint"));
    }
    model.skin_[v].fill(SkinInfluence{0, 0.0f});
    for (size_t i = 0; i < per_vertex[v].size(); ++i) {
      model.skin_[v][i] = {per_vertex[v][i].joint, static_cast<float>(per_vertex[v][i].weight / sum)};
    }
    model.num_influences_[v] = static_cast<uint8_t>(per_vertex[v].size());
  }

  // Mesh in the wrist frame. The mesh node's own transform is not applied: a glTF skinned mesh
  // is placed by its joints alone.
  model.bind_mesh_.vertices.reserve(num_vertices);
  for (int v = 0; v < num_vertices; ++v) {
    const aiVector3D& p = mesh->mVertices[v];
    model.bind_mesh_.vertices.push_back((T_wrist_file * Eigen::Vector3d(p.x, p.y, p.z)).cast<float>());
  }
  model.bind_mesh_.triangles.reserve(mesh->mNumFaces);
  for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
    const aiFace& face = mesh->mFaces[f];
    if (face.mNumIndices != 3) {
      throw fail(str("face ", f, " has ", face.mNumIndices,
                     " vertices after triangulation; expected a triangle mesh (no points or lines)"));
    }
    model.bind_mesh_.triangles.emplace_back(face.mIndices[0], face.mIndices[1], face.mIndices[2]);
  }
  return model;
}

}  // namespace transteleop
