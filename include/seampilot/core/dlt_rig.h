// The DLT calibration rig of seed 001 §3.2-3.4 (docs/calibration.md): a non-planar rig of
// circular targets (30 by default) whose layout is a YAML file; targets found with the LoG
// filter of eq. 16 and sub-pixel template matching; a DLT per camera (dlt.h); triangulation
// (triangulation.h); and the 3D error against measurement distance (seed Fig. 9).
//
// Detection: R = -sigma^2 (LoG_sigma * I) with the kernel of eq. 16 made zero-sum (a constant
// and a linear brightness change give exactly 0), sigma = r / sqrt(2) for targets of radius
// r px (the scale where a disc's response peaks). Peaks of R above a threshold are candidates;
// each is located by normalised cross-correlation of R with the LoG of an ideal disc (robust
// to contrast), iterated with the template re-rendered at the current sub-pixel offset so the
// estimate does not lock to pixel centres.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/dlt.h"
#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"
#include "seampilot/core/transform.h"

namespace seampilot {

struct DltRigLayout {
  std::vector<Eigen::Vector3d> targets;     // rig frame, mm (disc centres; discs face -z)
  std::vector<double> target_diameters_mm;  // one per target
  // Approximate target pixels in each camera's image (from a previous calibration or picked
  // once by hand; the rig stands in a fixed place): used to number the detections. NaN: unknown.
  std::vector<Eigen::Vector2d> left_guess_px, right_guess_px;

  [[nodiscard]] Status validate() const;  // names the target and the field
};

// 30 targets on three depth layers at 500, 1000 and 1500 mm in front of a camera at the rig
// origin looking along +z (the distances of seed §3.4), in a 6 x 5 pattern of viewing
// directions spanning +-0.45 x +-0.34 of the normalised image (fills a 640 x 480, f = 530 px
// view), layers alternating so that no target hides another; diameters 10 mm per 500 mm of
// depth (about 10 px wide at f = 530).
DltRigLayout defaultDltRigLayout();

// dlt_rig.yml: target_count, targets (Nx3), target_diameters_mm (1xN), optional
// left_guess_px / right_guess_px (Nx2, -1 -1 for unknown).
Status writeDltRigLayout(const std::filesystem::path& file, const DltRigLayout& layout);
Result<DltRigLayout> readDltRigLayout(const std::filesystem::path& file);

// Eq. 16 sampled on a (2 ceil(4 sigma) + 1)^2 grid, shifted to sum 0. CV_64F.
cv::Mat logKernel(double sigma);

struct LogTargetOptions {
  double target_radius_px = 5.0;        // expected radius in the image
  bool bright_targets = true;           // bright discs on a dark ground (false: dark on bright)
  double min_response_fraction = 0.25;  // of the strongest peak
  double min_correlation = 0.8;         // NCC of the LoG responses
  int max_targets = 200;
};

struct DetectedTarget {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double response = 0.0;     // LoG peak
  double correlation = 0.0;  // template match
};

// An error for an unusable image or options; no targets is an empty list.
Result<std::vector<DetectedTarget>> detectLogTargets(const cv::Mat& image, const LogTargetOptions& options = {});

// Numbers detections by the nearest guess within max_distance_px (each detection used once).
std::vector<std::optional<Eigen::Vector2d>> matchTargets(const std::vector<DetectedTarget>& detections,
                                                         const std::vector<Eigen::Vector2d>& guesses,
                                                         double max_distance_px);

// Synthetic image of the rig (tests, CLI demos): a dark ground, bright discs facing the
// camera, supersampled; plus an optional linear brightness ramp (grey levels per px, in x)
// and Gaussian noise. No distortion: the DLT model is distortion-free. CV_32F.
struct DltRigRenderOptions {
  int supersample = 8;
  double ground = 40.0;
  double target = 200.0;
  double ramp_per_px = 0.0;
  double noise_sigma = 0.0;
  std::uint64_t noise_seed = 1;
};
cv::Mat renderDltRig(const DltRigLayout& layout, const PinholeCamera& camera, const Isometry3& camera_from_rig,
                     const DltRigRenderOptions& options = {});

struct DltDistanceBin {
  double distance_mm = 0.0;       // depth along the left camera's axis
  double predicted_rms_mm = 0.0;  // noise propagation at the measured pixel noise
  double bound_mm = 0.0;          // Z^2 sigma_d / (f B)
  int measured_count = 0;         // leave-one-out targets within +-250 mm
  double measured_rms_mm = 0.0;
};

struct DltRigCalibration {
  DltCalibration left, right;
  std::vector<int> used_targets;               // seen in both images
  std::vector<double> target_depth_mm;         // per used target, left camera depth
  std::vector<double> leave_one_out_error_mm;  // per used target: triangulated with both cameras calibrated without it
  double sigma_pixel = 0.0;                    // per-coordinate pixel noise estimated from the DLT residuals
  double baseline_mm = 0.0;
  double focal_px = 0.0;             // mean of alpha, beta over both cameras
  std::vector<DltDistanceBin> bins;  // 500 .. 1500 mm in 100 mm steps
  std::vector<std::string> skipped;  // targets missing in one image
};

// pixels[i]: target i in the image, or nullopt. Errors: layout invalid, sizes not matching
// the layout, and every calibrateDlt error (fewer than 6 targets, collinear or coplanar
// targets, ...), naming the camera.
Result<DltRigCalibration> calibrateDltRig(const DltRigLayout& layout,
                                          const std::vector<std::optional<Eigen::Vector2d>>& left_pixels,
                                          const std::vector<std::optional<Eigen::Vector2d>>& right_pixels);

std::string dltReportJson(const DltRigCalibration& calibration);
std::string dltReportText(const DltRigCalibration& calibration);
// The plot of seed Fig. 9: 3D error against distance (predicted curve, bound, measured
// leave-one-out targets). Written atomically.
Status writeDltAccuracyPlot(const std::filesystem::path& file, const DltRigCalibration& calibration);

}  // namespace seampilot
