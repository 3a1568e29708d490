// Seed-based correspondence (seed 000 §2.2), SeamPilot's own.
//
// For a seam picked in the reference view:
//  1. order its pixels (seam_graph.h);
//  2. on every scanline the seam crosses, collect the other view's edge pixels within the
//     rig's offset range (PSVS: both copies live in one image, the seam's own pixels are
//     excluded and both signs are tried, so either copy may be the one clicked) and count
//     the offsets in a histogram; up to `max_seeds` pixel pairs at the most recurrent
//     offset are the seeds;
//  3. propagate the seeds along the other view's connected edge pixels, each step keeping
//     the offset continuous, to cover the whole seam;
//  4. refine both positions to sub-pixel along the scanline on the grey images
//     (subpixel.h); where the seam runs within 30 deg of the scanline, along the columns
//     instead: the other copy's rows are fitted over a span of columns and the match is
//     where they meet the epipolar row (in a PSVS image only where no steep match reaches);
//  5. fit the offset locally along the seam (affine in (u, v), which is exact for a planar
//     surface, robust to outliers): this smooths the measurement and fills the points
//     where the seam runs nearly along the scanline and has no unique match (those are
//     flagged `interpolated`); points too far from any measurement are dropped, never
//     guessed. The window starts at fit_half_window measurements on each side and doubles
//     up to fit_max_half_window while the longer fit agrees with the shorter ones within
//     their confidence intervals (the texture's error averages out along a planar seam;
//     a curved offset or an extrapolation stops the growth).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/seam_graph.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/subpixel.h"

namespace seampilot {

enum class ViewRole { kLeft, kRight };
const char* viewRoleName(ViewRole role);

struct DepthRange {
  double min_mm = 100.0;
  double max_mm = 3000.0;
};

struct TriangulatedMatch {
  Eigen::Vector3d camera_point;  // OpenCV frame of the rig's reference camera (see docs)
  double reprojection_px = 0.0;  // RMS over both views of the point reprojected vs the pixels
};

// What the correspondence needs of a rig.
class MatchGeometry {
 public:
  virtual ~MatchGeometry() = default;
  // True when both views are in one image (PSVS complex image).
  [[nodiscard]] virtual bool sharedImage() const = 0;
  // Range [low, high] of u_other - u_ref for a reference pixel seen by `role`, over the
  // depth range.
  [[nodiscard]] virtual std::pair<double, double> offsetRange(ViewRole role, const cv::Point2d& reference) const = 0;
  // Row at which the other view sees the point (equal to reference.y for rectified pairs
  // and a PSVS without refraction terms).
  [[nodiscard]] virtual double otherRow(ViewRole role, const cv::Point2d& reference, double other_u) const = 0;
  [[nodiscard]] virtual Result<TriangulatedMatch> triangulate(ViewRole role, const cv::Point2d& reference,
                                                              const cv::Point2d& other) const = 0;
  // Depth standard deviation (mm) for a disparity standard deviation (px).
  [[nodiscard]] virtual double depthSigma(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other,
                                          double sigma_disparity_px) const = 0;
  // The depths the offset ranges were computed for.
  [[nodiscard]] virtual DepthRange depthRange() const = 0;
};

class PsvsMatchGeometry final : public MatchGeometry {
 public:
  PsvsMatchGeometry(const PsvsParameters& parameters, DepthRange range = {});
  bool sharedImage() const override { return true; }
  std::pair<double, double> offsetRange(ViewRole role, const cv::Point2d& reference) const override;
  double otherRow(ViewRole role, const cv::Point2d& reference, double other_u) const override;
  Result<TriangulatedMatch> triangulate(ViewRole role, const cv::Point2d& reference,
                                        const cv::Point2d& other) const override;
  double depthSigma(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other,
                    double sigma_disparity_px) const override;
  DepthRange depthRange() const override { return range_; }
  const PsvsModel& model() const { return model_; }

 private:
  PsvsPixelPair pair(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other) const;
  PsvsModel model_;
  DepthRange range_;
};

// A two-camera rig after rectification (cv::stereoRectify, zero disparity): rows match.
// Points are returned in the LEFT camera's (M1) frame, not the rectified one.
class RectifiedStereoGeometry final : public MatchGeometry {
 public:
  RectifiedStereoGeometry(const StereoRectification& rectification, DepthRange range = {});
  bool sharedImage() const override { return false; }
  std::pair<double, double> offsetRange(ViewRole role, const cv::Point2d& reference) const override;
  double otherRow(ViewRole, const cv::Point2d& reference, double) const override { return reference.y; }
  Result<TriangulatedMatch> triangulate(ViewRole role, const cv::Point2d& reference,
                                        const cv::Point2d& other) const override;
  double depthSigma(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other,
                    double sigma_disparity_px) const override;
  DepthRange depthRange() const override { return range_; }

 private:
  double focal_ = 0, cx_left_ = 0, cx_right_ = 0, cy_ = 0, baseline_ = 0;  // rectified P1, P2
  Eigen::Matrix3d left_from_rectified_ = Eigen::Matrix3d::Identity();      // R1^T
  DepthRange range_;
};

// The view roles a match is tried in: the one asked for; else both for a shared (PSVS) image,
// where either copy may be the one picked; else the left camera.
std::vector<ViewRole> candidateRoles(const MatchGeometry& geometry, std::optional<ViewRole> asked);

// The images the correspondence reads. For a PSVS, left and right are the same complex
// image. Edge images: 8-bit, non-zero = edge. Grey: 8-bit or 32-bit float, one channel.
struct ViewImages {
  cv::Mat reference_grey, other_grey;
  cv::Mat reference_edges, other_edges;
};

struct CorrespondenceOptions {
  int max_seeds = 20;  // 2..100 (seed 000 §3 step 6)
  SeamProfile profile = SeamProfile::kAuto;
  SubpixelOptions subpixel;
  double min_scanline_angle_deg = 30.0;   // closer to the scanline: measured along the columns
  double min_shallow_angle_deg = 4.0;     // closer still: no measurement (interpolated)
  int shallow_half_span = 8;              // columns on each side fitted for such a crossing
  int fit_half_window = 12;               // measured points on each side used by the local fit, at least
  int fit_max_half_window = 96;           // ... and at most, where longer fits agree (step 5)
  double max_extrapolation_px = 25;       // beyond the last measurement: dropped farther than this
  double max_interpolation_gap_px = 200;  // between two measurements: dropped farther than this
  double propagation_step_px = 1.5;       // offset change allowed between neighbouring edge pixels
  // A free end of the seam is followed on the reference grey image for at most this many rows
  // (or columns) where the edge image lost it (0: the seam is taken as picked).
  int follow_ends_px = 400;
  std::optional<ViewRole> reference_role;  // empty: decided by the histogram (PSVS) or Left (stereo)
  SeamOrderOptions order;
};

struct MatchedPoint {
  cv::Point2d reference;         // sub-pixel, reference view
  cv::Point2d other;             // sub-pixel, other view (after the local fit)
  double offset = 0.0;           // u_other - u_ref after the fit (px)
  double measured_offset = 0.0;  // as measured (NaN when interpolated)
  bool interpolated = false;
  double fit_residual_px = 0.0;  // |measured - fitted| (RMS of the fit for interpolated points)
  double sigma_offset_px = 0.0;  // standard error of the fitted offset
  double confidence = 0.0;       // 0..1
};

struct SeamCorrespondence {
  // kPolylines: the path runs along the polylines' points (straight between them). kArc (a
  // drawn arc, drawn_segment.h): one polyline of three points, the arc's start, a point on it
  // and its end; the path is the 3D circle through them (weld_path.h).
  enum class Shape { kPolylines, kArc };
  ViewRole reference_role = ViewRole::kLeft;
  Shape shape = Shape::kPolylines;
  std::vector<std::vector<MatchedPoint>> polylines;  // travel order (orderSeam)
  std::vector<cv::Point> other_pixels;               // the corresponding edge, by propagation
  int seed_count = 0;
  double seed_offset = 0.0;     // the histogram's peak (px)
  int followed_pixels = 0;      // added to the picked seam past its free ends (follow_ends_px)
  int matched_line_ends = 0;    // a line's free ends matched as point features (beyond the fit's reach)
  int dropped_points = 0;       // too far from any measurement
  int out_of_range_points = 0;  // fitted offset outside the rig's depth range (not output)
  size_t pointCount() const;
};

// Errors (Status): empty seam, seam off the image, images of different sizes, no edge in
// the other view within the offset range, no seed, a seam lying along the scanlines
// everywhere (no unique match anywhere), max_seeds out of 2..100, fewer direct matches
// than kMinMeasuredShare of the seam's measurable (steep) points or kMinMeasuredPoints,
// and a best match whose
// points fall outside the depth range for more than kMaxOutOfRangeShare of the seam (the
// seam's copy is not in the range: some other edge was followed).
inline constexpr double kMaxOutOfRangeShare = 0.1;
inline constexpr double kMinMeasuredShare = 0.3;
inline constexpr size_t kMinMeasuredPoints = 3;
inline constexpr double kOffsetRangeTolerancePx = 1.0;
Result<SeamCorrespondence> correspondSeam(const ViewImages& images, const std::vector<cv::Point>& seam_pixels,
                                          const MatchGeometry& geometry, const CorrespondenceOptions& options = {});

}  // namespace seampilot
