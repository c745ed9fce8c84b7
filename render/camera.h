// Pinhole depth cameras: intrinsics, pose, projection, and the two cameras of the system
// (the frontal simulated camera that looks at the robot hand, and the forearm-mounted SR300-like
// camera that looks at the human hand).
//
// Frames. Every camera frame is the OpenCV optical frame: x right, y down, z forward (the depth
// axis). T_world_camera maps camera coordinates to world coordinates.
//
// Pixel convention (OpenCV): pixel (u, v) is the unit square centred on (u, v), i.e. it covers
// [u - 0.5, u + 0.5) x [v - 0.5, v + 0.5). A camera point (x, y, z) projects to
// (fx x / z + cx, fy y / z + cy); it lands in the pixel (round(u), round(v)). The renderer samples
// each pixel at its centre, so pixel (u, v) shows the surface hit by the ray through (u, v).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace transteleop {

struct CameraIntrinsics {
  double fx_px = 0.0, fy_px = 0.0;  // focal lengths, pixels
  double cx_px = 0.0, cy_px = 0.0;  // principal point, OpenCV pixel-centre coordinates
  int width_px = 0, height_px = 0;  // sensor size
};

struct Camera {
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  // optical frame -> world
};

// Throws Error naming `what`, the field and the value when a focal length is not positive, a size
// is not positive, or any value (intrinsics or pose) is not finite, or the pose's rotation is not
// orthonormal (tolerance 1e-6).
void validate_camera(const Camera& camera, const std::string& what = "camera");
void validate_intrinsics(const CameraIntrinsics& intrinsics, const std::string& what = "camera");

// (u, v) in OpenCV pixel coordinates of a camera-frame point (metres, z > 0 expected).
Eigen::Vector2d project_px(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& p_camera_m);
// Projects a world point; z_camera_m (if not null) receives its depth along the optical axis.
Eigen::Vector2d project_world_px(const Camera& camera, const Eigen::Vector3d& p_world_m,
                                 double* z_camera_m = nullptr);
// The camera-frame point at depth z_m on the ray through pixel coordinates (u, v).
Eigen::Vector3d unproject_m(const CameraIntrinsics& intrinsics, const Eigen::Vector2d& uv_px,
                            double z_m);

// T_world_camera of a camera at `eye` looking at `target` with the image's up direction as close
// to `up` as possible (camera y = down = -up projected onto the image plane). Throws Error when
// eye == target or up is parallel to the viewing direction.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye_world, const Eigen::Vector3d& target_world,
                          const Eigen::Vector3d& up_world);

// Gazebo cameras look along their link's +x with z up. T_link_optical rotates the OpenCV optical
// frame into the link frame: optical z = link x, optical x = -link y, optical y = -link z.
Eigen::Isometry3d T_gazebo_link_optical();
// Gazebo/URDF pose: position then roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d pose_from_xyz_rpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad);

// The frontal simulated robot camera (docs/paper_facts.md section 4): Gazebo camera link at world
// (0, -0.5, 0.35), rpy (0, 0, 1.57), 640x480, horizontal FOV 1.0472 rad (f = 554.255 px),
// c = (320.5, 240.5). World frame: robot forearm at the origin pointing up (+z); the Shadow hand
// (palm z ~0.25, fingertips ~0.44) is in view. The principal point is taken as published by the
// Gazebo plugin (320.5, 240.5), used here in the OpenCV convention.
Camera frontal_robot_camera();

// SR300 depth intrinsics used for BigHand (docs/paper_facts.md section 4): 640x480,
// fx = fy = 475.066, cx = 315.945, cy = 245.287.
CameraIntrinsics sr300_depth_intrinsics();

// Where the forearm camera holder puts the camera, relative to the human hand's wrist frame W
// (human_hand_anatomy.h, HandPose::T_world_wrist; metres): origin at the wrist joint, +z from the
// wrist toward the middle-finger MCP (distal), +y out of the palm (palmar), x = y cross z.
//
// The camera sits on a rod fixed to the forearm, `distance_m` from `target_wrist_m` (about the
// middle of the hand), looking back at the hand. Its direction from the target is the distal axis
// tilted by `elevation_rad` toward the palmar side (0: straight out beyond the fingertips, pi/2:
// straight in front of the palm), then turned by `azimuth_rad` about the distal axis (positive
// toward +x). The image's up direction is the hand's distal direction for a frontal (pi/2) view,
// blending to the dorsal direction (-y) as the elevation goes to 0, so the fingers point up in the
// image; `roll_rad` then turns the camera frame about its optical axis (positive turns camera x
// toward camera y, so the scene appears turned counter-clockwise in the image).
struct ForearmCameraMount {
  Eigen::Vector3d target_wrist_m{0.0, 0.01, 0.07};  // between the palm centre and the fingers
  double distance_m = 0.35;   // SR300 works from 0.2 m; the paper's holder keeps ~0.3-0.4 m
  double elevation_rad = 1.0472;  // 60 deg: in front of the palm, from the fingertip side
  double azimuth_rad = 0.0;
  double roll_rad = 0.0;
};

// Throws Error naming the field when distance is not positive or a value is not finite.
void validate_mount(const ForearmCameraMount& mount);
// The camera pose in the wrist frame for a mount.
Eigen::Isometry3d T_wrist_camera(const ForearmCameraMount& mount);
// The forearm camera: SR300 intrinsics, pose T_world_wrist * T_wrist_camera(mount).
Camera forearm_human_camera(const Eigen::Isometry3d& T_world_wrist,
                            const ForearmCameraMount& mount = {});

}  // namespace transteleop
