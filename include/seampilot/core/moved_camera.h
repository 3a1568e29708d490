// "One camera moved by the robot between two captures" (seed 000: "one or two cameras"):
// the camera on the flange takes the left image at W_T_F1 and the right image at W_T_F2.
// With the hand-eye F_T_C the two camera poses are W_T_C1 = W_T_F1 F_T_C and
// W_T_C2 = W_T_F2 F_T_C, so the rig's right_from_left (OpenCV R, T: x_right = R x_left + T)
// is C2_T_W W_T_C1 = (W_T_F2 F_T_C)^-1 W_T_F1 F_T_C. Both views share the intrinsics.
#pragma once

#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"

namespace seampilot {

// right_from_left of the two captures (the formula above). Pure algebra, no checks.
Isometry3 movedCameraRightFromLeft(const Isometry3& world_from_flange_first, const Isometry3& world_from_flange_second,
                                   const Isometry3& flange_from_camera);

struct MovedCameraRig {
  StereoRig rig;                     // left = the first capture; points come out in its frame
  Isometry3 world_from_left_camera;  // W_T_F1 F_T_C: maps the rig's points to the world
};

// Errors: a pose whose rotation is not orthonormal (named: "first flange pose W_T_F1",
// "second flange pose W_T_F2", "hand-eye F_T_C"), a baseline below `min_baseline_mm` (the
// robot did not move the camera far enough), a camera that does not validate.
Result<MovedCameraRig> movedCameraRig(const PinholeCamera& camera, const Isometry3& world_from_flange_first,
                                      const Isometry3& world_from_flange_second, const Isometry3& flange_from_camera,
                                      double min_baseline_mm = 1.0);

}  // namespace seampilot
