// The operator's forearm in the human render: the real forearm camera sees the wrist and the
// forearm below the hand, so the synthetic frames carry one too.
//
// Frame F, the forearm frame (= the hand's wrist frame W at zero wrist angles, HandSample in
// dataset/pose_sampler.h): origin at the wrist joint, +z distal (toward the middle-finger MCP),
// +y palmar, +x = y cross z. The forearm camera is fixed to F (camera.h forearm_human_camera with
// T_world_wrist = identity), so the forearm is rigid with the camera and the wrist angles turn
// only the hand.
//
// Shape: a truncated elliptic cone along -z, from the wrist section (z = 0; semi-axes
// wrist_width / 2 along x, wrist_thickness / 2 along y) to the elbow end (z = -length;
// elbow_width / 2, elbow_thickness / 2), closed distally by a half-ellipsoid dome reaching
// dome_m beyond the wrist joint (inside the hand, so the WebXR hand's open wrist is plugged for
// every wrist angle) and proximally by a flat cap. Every size is multiplied by the hand scale
// (the scale is about the wrist joint, as the hand's, human_hand_skinning.h). The mesh is closed
// and wound counter-clockwise seen from outside, so back-face culling never changes its image.
#pragma once

#include <string>

#include "render/mesh.h"

namespace transteleop {

// Metres at hand scale 1 (the WebXR hand); the defaults are an adult forearm (docs/dataset.md).
struct ForearmShape {
  double length_m = 0.25;            // wrist joint to the elbow end
  double wrist_width_m = 0.050;      // radial-ulnar breadth at the wrist joint
  double wrist_thickness_m = 0.036;  // palmar-dorsal depth at the wrist joint
  double elbow_width_m = 0.075;      // breadth at the elbow end
  double elbow_thickness_m = 0.060;  // depth at the elbow end
  double dome_m = 0.020;  // the distal dome's reach beyond the wrist joint, inside the hand
};

// Throws Error naming `where` and the field when a size is not finite and positive.
void validate_forearm_shape(const ForearmShape& shape, const std::string& where = "forearm");

// The forearm mesh in F, metres, every size times `scale`: `segments` (>= 3) vertices around each
// section, `rings` (>= 2) sections along the cone and 4 latitude bands in the dome. Reuses the
// mesh's storage.
void make_forearm_mesh(const ForearmShape& shape, double scale, TriangleMesh* mesh,
                       int segments = 24, int rings = 8);

}  // namespace transteleop
