// Random cameras and stereo rigs for the triangulation, uncertainty and DLT tests.
#pragma once

#include <Eigen/Geometry>

#include "seampilot/core/triangulation.h"
#include "test_support.h"

namespace seampilot::test {

struct RandomCamera {
  Eigen::Matrix3d camera_matrix;  // K with skew, K(2,2) = 1
  Eigen::Matrix3d rotation;       // camera_from_world
  Eigen::Vector3d translation;    // camera_from_world, mm
  [[nodiscard]] ProjectionMatrix projection() const {
    ProjectionMatrix p;
    p << camera_matrix * rotation, camera_matrix * translation;
    return p;
  }
  [[nodiscard]] Eigen::Vector3d centre() const { return -rotation.transpose() * translation; }
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& world) const {
    return (camera_matrix * (rotation * world + translation)).hnormalized();
  }
  [[nodiscard]] double depth(const Eigen::Vector3d& world) const { return (rotation * world + translation).z(); }
};

inline Eigen::Matrix3d randomCameraMatrix(double max_skew = 2.0) {
  const double fx = uniform(600.0, 2500.0);
  Eigen::Matrix3d k;
  k << fx, uniform(-max_skew, max_skew), uniform(300.0, 900.0), 0.0, fx * uniform(0.9, 1.1), uniform(200.0, 700.0), 0.0,
      0.0, 1.0;
  return k;
}

inline Eigen::Vector3d randomUnitVector() {
  Eigen::Vector3d v(gaussian(1.0), gaussian(1.0), gaussian(1.0));
  return v.normalized();
}

// A camera at `centre` looking at `target`, with a random roll.
inline RandomCamera lookAtCamera(const Eigen::Matrix3d& camera_matrix, const Eigen::Vector3d& centre,
                                 const Eigen::Vector3d& target) {
  const Eigen::Vector3d z_axis = (target - centre).normalized();
  const Eigen::Vector3d x_axis = randomUnitVector().cross(z_axis).normalized();
  const Eigen::Vector3d y_axis = z_axis.cross(x_axis);
  RandomCamera camera;
  camera.camera_matrix = camera_matrix;
  camera.rotation.row(0) = x_axis.transpose();
  camera.rotation.row(1) = y_axis.transpose();
  camera.rotation.row(2) = z_axis.transpose();
  camera.translation = -camera.rotation * centre;
  return camera;
}

struct RandomRig {
  RandomCamera left;
  RandomCamera right;
  Eigen::Vector3d scene_centre;
  double scene_half_size = 150.0;  // mm, points in a cube of this half size around scene_centre

  [[nodiscard]] Eigen::Vector3d randomScenePoint() const {
    return scene_centre + Eigen::Vector3d(uniform(-scene_half_size, scene_half_size),
                                          uniform(-scene_half_size, scene_half_size),
                                          uniform(-scene_half_size, scene_half_size));
  }
};

// Two cameras 600..2000 mm from a scene somewhere in a 1 m box, 50..300 mm apart, both
// looking at it: every scene point is in front of both.
inline RandomRig randomRig() {
  RandomRig rig;
  rig.scene_centre = Eigen::Vector3d(uniform(-500, 500), uniform(-500, 500), uniform(-500, 500));
  const Eigen::Vector3d viewing_direction = randomUnitVector();
  const Eigen::Vector3d left_centre = rig.scene_centre - uniform(600.0, 2000.0) * viewing_direction;
  Eigen::Vector3d across = randomUnitVector().cross(viewing_direction).normalized();
  const Eigen::Vector3d right_centre = left_centre + uniform(50.0, 300.0) * across;
  rig.left = lookAtCamera(randomCameraMatrix(), left_centre, rig.scene_centre);
  rig.right = lookAtCamera(randomCameraMatrix(), right_centre,
                           rig.scene_centre + Eigen::Vector3d(uniform(-50, 50), uniform(-50, 50), uniform(-50, 50)));
  return rig;
}

}  // namespace seampilot::test
