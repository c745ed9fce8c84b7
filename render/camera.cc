#include "render/camera.h"

#include <cmath>

#include "core/error.h"

namespace transteleop {
namespace {

void require_finite(double value, const std::string& what, const char* field) {
  if (!std::isfinite(value))
    throw Error(str(what, ": ", field, " must be finite, found ", value));
}

void require_positive(double value, const std::string& what, const char* field,
                      const char* unit) {
  require_finite(value, what, field);
  if (!(value > 0.0))
    throw Error(str(what, ": ", field, " must be > 0 ", unit, ", found ", value));
}

}  // namespace

void validate_intrinsics(const CameraIntrinsics& k, const std::string& what) {
  require_positive(k.fx_px, what, "fx_px", "px");
  require_positive(k.fy_px, what, "fy_px", "px");
  require_finite(k.cx_px, what, "cx_px");
  require_finite(k.cy_px, what, "cy_px");
  if (k.width_px <= 0)
    throw Error(str(what, ": width_px must be > 0, found ", k.width_px));
  if (k.height_px <= 0)
    throw Error(str(what, ": height_px must be > 0, found ", k.height_px));
}

void validate_camera(const Camera& camera, const std::string& what) {
  validate_intrinsics(camera.intrinsics, what);
  const Eigen::Matrix4d& m = camera.T_world_camera.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(m(r, c)))
        throw Error(str(what, ": T_world_camera(", r, ",", c, ") must be finite, found ", m(r, c)));
  const Eigen::Matrix3d R = camera.T_world_camera.linear();
  const double orthonormality_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality_error > 1e-6 || R.determinant() < 0.0)
    throw Error(str(what, ": T_world_camera rotation must be a proper rotation, found |R^T R - I| = ",
                    orthonormality_error, ", det = ", R.determinant()));
}

Eigen::Vector2d project_px(const CameraIntrinsics& k, const Eigen::Vector3d& p_camera_m) {
  return {k.fx_px * p_camera_m.x() / p_camera_m.z() + k.cx_px,
          k.fy_px * p_camera_m.y() / p_camera_m.z() + k.cy_px};
}

Eigen::Vector2d project_world_px(const Camera& camera, const Eigen::Vector3d& p_world_m,
                                 double* z_camera_m) {
  const Eigen::Vector3d p_camera = camera.T_world_camera.inverse() * p_world_m;
  if (z_camera_m) *z_camera_m = p_camera.z();
  return project_px(camera.intrinsics, p_camera);
}

Eigen::Vector3d unproject_m(const CameraIntrinsics& k, const Eigen::Vector2d& uv_px, double z_m) {
  return {(uv_px.x() - k.cx_px) / k.fx_px * z_m, (uv_px.y() - k.cy_px) / k.fy_px * z_m, z_m};
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye_world, const Eigen::Vector3d& target_world,
                          const Eigen::Vector3d& up_world) {
  const Eigen::Vector3d forward = target_world - eye_world;
  if (!(forward.norm() > 1e-12))
    throw Error(str("look_at: eye and target must differ, both are (", eye_world.transpose(), ")"));
  const Eigen::Vector3d z = forward.normalized();
  // Right = forward x up; down = forward x right (right-handed x, y, z = right, down, forward).
  const Eigen::Vector3d right = z.cross(up_world);
  if (!(right.norm() > 1e-9 * std::max(1.0, up_world.norm())))
    throw Error(str("look_at: up (", up_world.transpose(),
                    ") must not be parallel to the viewing direction (", z.transpose(), ")"));
  const Eigen::Vector3d x = right.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  T_world_camera.linear().col(0) = x;
  T_world_camera.linear().col(1) = y;
  T_world_camera.linear().col(2) = z;
  T_world_camera.translation() = eye_world;
  return T_world_camera;
}

Eigen::Isometry3d T_gazebo_link_optical() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = Eigen::Vector3d(0, -1, 0);  // optical x (right) = -link y
  T.linear().col(1) = Eigen::Vector3d(0, 0, -1);  // optical y (down)  = -link z
  T.linear().col(2) = Eigen::Vector3d(1, 0, 0);   // optical z (ahead) = link x
  return T;
}

Eigen::Isometry3d pose_from_xyz_rpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = xyz_m;
  return T;
}

Camera frontal_robot_camera() {
  Camera camera;
  camera.intrinsics.width_px = 640;
  camera.intrinsics.height_px = 480;
  const double hfov_rad = 1.0472;
  // Gazebo: f = (width / 2) / tan(hfov / 2) = 554.255 px for 640 px and 60 deg.
  camera.intrinsics.fx_px = camera.intrinsics.fy_px = 0.5 * 640 / std::tan(0.5 * hfov_rad);
  camera.intrinsics.cx_px = 320.5;
  camera.intrinsics.cy_px = 240.5;
  camera.T_world_camera =
      pose_from_xyz_rpy({0.0, -0.5, 0.35}, {0.0, 0.0, 1.57}) * T_gazebo_link_optical();
  return camera;
}

CameraIntrinsics sr300_depth_intrinsics() {
  CameraIntrinsics k;
  k.fx_px = k.fy_px = 475.066;
  k.cx_px = 315.945;
  k.cy_px = 245.287;
  k.width_px = 640;
  k.height_px = 480;
  return k;
}

void validate_mount(const ForearmCameraMount& mount) {
  const char* what = "forearm camera mount";
  for (int i = 0; i < 3; ++i) require_finite(mount.target_wrist_m[i], what, "target_wrist_m");
  require_positive(mount.distance_m, what, "distance_m", "m");
  require_finite(mount.elevation_rad, what, "elevation_rad");
  require_finite(mount.azimuth_rad, what, "azimuth_rad");
  require_finite(mount.roll_rad, what, "roll_rad");
}

Eigen::Isometry3d T_wrist_camera(const ForearmCameraMount& mount) {
  validate_mount(mount);
  const Eigen::Vector3d distal(0, 0, 1);
  // Palmar direction (+y) turned by the azimuth about the distal axis (positive toward +x).
  const Eigen::Vector3d palmar =
      std::cos(mount.azimuth_rad) * Eigen::Vector3d(0, 1, 0) +
      std::sin(mount.azimuth_rad) * Eigen::Vector3d(1, 0, 0);
  const double ce = std::cos(mount.elevation_rad), se = std::sin(mount.elevation_rad);
  const Eigen::Vector3d direction = ce * distal + se * palmar;  // target -> eye, unit
  // Image up: in the (distal, palmar) plane, perpendicular to the view: distal at elevation pi/2,
  // dorsal (-palmar) at elevation 0.
  const Eigen::Vector3d up = se * distal - ce * palmar;
  const Eigen::Vector3d eye = mount.target_wrist_m + mount.distance_m * direction;
  Eigen::Isometry3d T = look_at(eye, mount.target_wrist_m, up);
  T.linear() = T.linear() * Eigen::AngleAxisd(mount.roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

Camera forearm_human_camera(const Eigen::Isometry3d& T_world_wrist,
                            const ForearmCameraMount& mount) {
  Camera camera;
  camera.intrinsics = sr300_depth_intrinsics();
  camera.T_world_camera = T_world_wrist * T_wrist_camera(mount);
  return camera;
}

}  // namespace transteleop
