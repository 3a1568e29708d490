// Pseudo stereo vision system (PSVS, seed 000 §2.1 and eqs. 7-9): one camera, a 50 %
// beam splitter and mirrors; the complex image superimposes a left and a right view.
//
// The seed's frame ("seed frame"): origin at the real camera's optical centre, z along
// the optical axis, x right and y UP (eq. 8's minus sign). That frame is left-handed, so
// nothing rigid is done in it: cameraFromSeed() flips y into the right-handed OpenCV
// camera frame (x right, y down, z forward), used everywhere else.
//
// Eq. 9 is exactly the stereo equation of two virtual pinhole cameras, both with the real
// camera's orientation and scale factors a_u, a_v:
//   right virtual camera: centre (b/2, 0, -b/2),        principal point (u_r0, v_0)
//   left virtual camera:  centre (-b/2 - m, 0, l - b/2), principal point (u_l0, v_0)
// l and m (refraction in the beam splitter) move the left centre; l = m = 0 gives the
// ordinary parallel stereo rig. forward() uses those cameras, inverse() eqs. 7-9, so the
// round trip is exact for any l, m.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "seampilot/core/error.h"

namespace seampilot {

struct PsvsParameters {
  int image_width = 0;
  int image_height = 0;
  double a_u = 0.0;   // px
  double a_v = 0.0;   // px
  double u_l0 = 0.0;  // px, left view's principal point column in the complex image
  double u_r0 = 0.0;  // px, right view's
  double v_0 = 0.0;   // px, shared row
  double b = 0.0;     // mm, baseline
  double l = 0.0;     // mm, beam-splitter refraction terms
  double m = 0.0;     // mm

  // Names the first impossible value: a_u, a_v, b <= 0, non-finite values, sizes <= 0.
  [[nodiscard]] Status validate() const;
};

// The two images of one scene point in the complex image.
struct PsvsPixelPair {
  Eigen::Vector2d left;   // (u_l, v_l)
  Eigen::Vector2d right;  // (u_r, v_r)
};

class PsvsModel {
 public:
  // Throws ContractError when `parameters` do not validate.
  explicit PsvsModel(const PsvsParameters& parameters);

  [[nodiscard]] const PsvsParameters& parameters() const { return parameters_; }

  // Seed frame (y up) <-> OpenCV camera frame (y down): the same point, y negated.
  static Eigen::Vector3d cameraFromSeed(const Eigen::Vector3d& seed_point);
  static Eigen::Vector3d seedFromCamera(const Eigen::Vector3d& camera_point);

  // Forward: a point in the OpenCV camera frame to its two pixels. Empty when the point
  // is not in front of both virtual cameras.
  [[nodiscard]] std::optional<PsvsPixelPair> project(const Eigen::Vector3d& camera_point) const;

  // Inverse, eqs. 7-9, returning the point in the OpenCV camera frame. Uses u_l, u_r and
  // v_r as the seed does (v_l is redundant for an exact pair). An error when the
  // denominator of eq. 9 (the disparity) is not positive or the point falls behind a
  // virtual camera.
  [[nodiscard]] Result<Eigen::Vector3d> triangulate(const PsvsPixelPair& pixels) const;
  // The same in the seed frame, for comparison with the paper.
  [[nodiscard]] Result<Eigen::Vector3d> triangulateSeed(const PsvsPixelPair& pixels) const;

  // Disparity of eq. 9's denominator: (u_l - u_l0) - (u_r - u_r0).
  [[nodiscard]] double disparity(const PsvsPixelPair& pixels) const;

  // The virtual cameras as 3x4 projection matrices on OpenCV camera-frame points.
  [[nodiscard]] Eigen::Matrix<double, 3, 4> leftProjection() const;
  [[nodiscard]] Eigen::Matrix<double, 3, 4> rightProjection() const;
  [[nodiscard]] Eigen::Vector3d leftCentre() const;  // OpenCV camera frame, mm
  [[nodiscard]] Eigen::Vector3d rightCentre() const;

  // Depth sigma (mm) of eq. 9 at a point for a disparity sigma in px: |dZ/dd| * sigma_d.
  [[nodiscard]] double depthSigma(const PsvsPixelPair& pixels, double sigma_disparity_px) const;

 private:
  PsvsParameters parameters_;
};

}  // namespace seampilot
