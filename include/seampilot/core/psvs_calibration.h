// Estimating the PSVS parameters a_u, a_v, u_l0, u_r0, v_0, b, l, m (seed 000 eqs. 7-9;
// docs/calibration.md, "PSVS"). The procedure:
//   1. For each of N board poses take two images without moving the board: one with the left
//      light path covered (the right virtual view alone) and one with the right path covered.
//      Measure the depth d_k of the board's first corner in the real camera frame (z along the
//      optical axis from the optical centre, e.g. with the board on a rail).
//   2. Zhang (calibrateIntrinsics) on each view's images: a_u, a_v, v_0 from both (averaged),
//      u_r0 from the right view, u_l0 from the left view.
//   3. The board pose in each view by the same calibration. A view's frame is the real
//      camera's translated to the view's centre (the model of psvs.h), so the first corner's
//      position in view V is t_V = X - C_V with C_R = (b/2, 0, -b/2), C_L = (-b/2 - m, 0,
//      l - b/2) and X.z = d_k. That gives three linear equations per pose in (b, l, m):
//        t_R.z - d_k = b/2,   t_L.z - d_k = b/2 - l,   t_L.x - t_R.x = b + m
//      solved by least squares over all poses.
// Only relative positions of the two views are seen in images (b + m and l); b itself comes
// from the measured depths, so an error e in every d_k moves b by -2e.
#pragma once

#include <opencv2/calib3d.hpp>
#include <string>
#include <vector>

#include "seampilot/core/calibration.h"
#include "seampilot/core/psvs.h"

namespace seampilot {

struct PsvsBoardPose {
  std::string name;
  BoardDetection left_view;     // right path covered
  BoardDetection right_view;    // left path covered
  double board_depth_mm = 0.0;  // d_k: first corner's depth in the real camera frame
};

struct PsvsPoseResidual {
  std::string name;
  double b_equation_mm = 0.0;  // residuals of the three equations at the solution
  double l_equation_mm = 0.0;
  double m_equation_mm = 0.0;
  double view_rotation_deg = 0.0;  // the two views' board rotations differ by this (model: 0)
  double y_offset_mm = 0.0;        // t_L.y - t_R.y (model: 0)
};

struct PsvsCalibration {
  PsvsParameters parameters;
  IntrinsicsCalibration left_view, right_view;
  std::vector<PsvsPoseResidual> poses;
  double a_u_disagreement_px = 0.0;  // |left - right| estimate before averaging
  double a_v_disagreement_px = 0.0;
  double v_0_disagreement_px = 0.0;
  std::vector<std::string> warnings;
};

// The PSVS model (eqs. 7-9) has no lens distortion, so Zhang runs distortion-free by default:
// with free k1 k2 p1 p2 k3 the narrow view (f = 1000 px on 512 px) trades the principal point
// against tangential terms (u_r0 off by 16 px, m by 10 mm in the synthetic test).
inline IntrinsicsOptions psvsIntrinsicsOptions() {
  IntrinsicsOptions options;
  options.flags = cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
  return options;
}

// Errors: fewer than 3 poses with the board in both views, non-positive depths, the
// calibrations' errors; a non-positive b.
Result<PsvsCalibration> calibratePsvs(const BoardSpec& board, const std::vector<PsvsBoardPose>& poses,
                                      const IntrinsicsOptions& options = psvsIntrinsicsOptions());

std::string psvsReportJson(const PsvsCalibration& calibration);
std::string psvsReportText(const PsvsCalibration& calibration);

}  // namespace seampilot
