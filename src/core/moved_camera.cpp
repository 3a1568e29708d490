#include "seampilot/core/moved_camera.h"

namespace seampilot {
namespace {

Status checkRigid(const Isometry3& pose, const char* name) {
  if (!pose.matrix().allFinite()) return Status::error(std::string(name) + " is not finite");
  if (!isRotation(pose.linear(), 1e-6))
    return Status::error(std::string(name) + ": rotation is not orthonormal (det +1)");
  return Status::ok();
}

}  // namespace

Isometry3 movedCameraRightFromLeft(const Isometry3& world_from_flange_first, const Isometry3& world_from_flange_second,
                                   const Isometry3& flange_from_camera) {
  const Isometry3 world_from_left = world_from_flange_first * flange_from_camera;
  const Isometry3 world_from_right = world_from_flange_second * flange_from_camera;
  return world_from_right.inverse(Eigen::Isometry) * world_from_left;
}

Result<MovedCameraRig> movedCameraRig(const PinholeCamera& camera, const Isometry3& world_from_flange_first,
                                      const Isometry3& world_from_flange_second, const Isometry3& flange_from_camera,
                                      double min_baseline_mm) {
  SP_CHECK(min_baseline_mm > 0.0, "min_baseline_mm ", min_baseline_mm);
  if (Status s = checkRigid(world_from_flange_first, "first flange pose W_T_F1"); !s) return s;
  if (Status s = checkRigid(world_from_flange_second, "second flange pose W_T_F2"); !s) return s;
  if (Status s = checkRigid(flange_from_camera, "hand-eye F_T_C"); !s) return s;
  MovedCameraRig moved;
  moved.rig.left = camera;
  moved.rig.right = camera;
  moved.rig.right_from_left =
      movedCameraRightFromLeft(world_from_flange_first, world_from_flange_second, flange_from_camera);
  // Re-orthonormalise: the product of three rotations drifts by ~1e-16 per step.
  moved.rig.right_from_left.linear() = nearestRotation(moved.rig.right_from_left.linear());
  moved.world_from_left_camera = world_from_flange_first * flange_from_camera;
  if (moved.rig.baseline() < min_baseline_mm) {
    return Status::error(detail::concat("the two flange poses move the camera by ", moved.rig.baseline(),
                                        " mm, below the minimum baseline of ", min_baseline_mm, " mm"));
  }
  if (Status s = moved.rig.validate(); !s) return Status::error("moved-camera rig: " + s.message());
  return moved;
}

}  // namespace seampilot
