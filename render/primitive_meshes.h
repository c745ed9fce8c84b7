// URDF primitive shapes (and a capsule) tessellated into triangle meshes, in metres, centred at
// the shape's own origin as URDF defines them: box centred, cylinder and capsule along z.
#pragma once

#include <Eigen/Core>

#include "render/mesh.h"

namespace transteleop {

// size_m = (x, y, z) edge lengths: 8 vertices, 12 triangles.
TriangleMesh make_box_mesh(const Eigen::Vector3d& size_m);

// Axis along z from -length/2 to +length/2, closed by two caps. `segments` >= 3 around the axis.
// The polygon is inscribed: its vertices lie on the circle of `radius_m`.
TriangleMesh make_cylinder_mesh(double radius_m, double length_m, int segments = 24);

// UV sphere: `segments` >= 3 around z, `rings` >= 2 from pole to pole.
TriangleMesh make_sphere_mesh(double radius_m, int segments = 24, int rings = 12);

// A cylinder of `length_m` along z (between the two hemisphere centres, z = +-length/2) closed by
// hemispheres, so the total extent along z is length + 2 radius. `rings` counts the latitude
// bands of each hemisphere (>= 1).
TriangleMesh make_capsule_mesh(double radius_m, double length_m, int segments = 24, int rings = 6);

// Axis-aligned bounding box of the vertices (empty box for an empty mesh).
Eigen::AlignedBox3f mesh_bounding_box(const TriangleMesh& mesh);

}  // namespace transteleop
