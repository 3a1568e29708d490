// Scene synthesizer (docs/synthesizer.md): anti-aliased grey images of seams with known
// 3D geometry on a textured plate, seen through a two-camera rig (with distortion and
// vergence) or a PSVS, and the ground-truth 3D centrelines every accuracy test compares to.
//
// Frames: the scene lives in the camera frame (OpenCV: x right, y down, z forward, mm) of
// the left camera (two cameras) or of the real camera (PSVS). The plate is the plane z = 0
// of its own frame, placed by `camera_from_plate`; plate coordinates (s, t) are in mm.
//
// Rendering is a box filter done by supersampling: each pixel averages S x S samples; each
// sample's ray is intersected with the plate and the plate's intensity is evaluated there
// exactly (line: distance to the polyline < width / 2; step: the side of the seam; texture:
// the sum of sinusoids at that point).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"

namespace seampilot {

// ---------------------------------------------------------------------------------------
// Scene model

enum class SeamStyle {
  kDarkLine,  // a dark line of width_mm centred on the polyline
  kStepEdge,  // the polyline is the boundary between a brighter and a darker plate
};
std::string toString(SeamStyle style);                           // "line", "step"
Result<SeamStyle> seamStyleFromString(const std::string& name);  // error names the value

struct SceneSeam {
  int id = 1;
  SeamStyle style = SeamStyle::kDarkLine;
  // Plate coordinates (s, t), mm, at least 2 (3 when closed); no zero-length segment and
  // no reversal (consecutive segments must turn by less than 179 degrees).
  std::vector<Eigen::Vector2d> points;
  // Closed: the last point joins the first (which is not repeated).
  bool closed = false;
  double width_mm = 1.5;         // dark line: full width, > 0
  double line_intensity = 40.0;  // dark line: grey level inside the line
  // Step edge: grey level added on the positive side minus the negative side; the positive
  // side is where cross(segment direction, p - segment start) > 0 in (s, t). Half is added
  // on one side and half subtracted on the other, so the plate mean stays the texture's.
  // A step seam must be closed (inside the plate) or open and cross the plate: both ends
  // on or outside the plate rectangle, one connected piece inside; it may not cross itself.
  double step_contrast = 60.0;
  std::string colour = "#e6194b";  // display colour "#rrggbb" (overlays, path files)
};

// Smooth deterministic texture: the sum of `components` sinusoids with random directions,
// wavelengths log-uniform in [min, max] mm and random phases, scaled so that its RMS about
// `mean` is `rms` grey levels. Gives dense stereo (SGBM) something to match.
struct PlateTexture {
  double mean = 150.0;              // grey level
  double rms = 15.0;                // grey levels, >= 0 (0: a flat plate)
  double min_wavelength_mm = 2.0;   // > 0
  double max_wavelength_mm = 10.0;  // >= min
  int components = 8;               // 1..64
  std::uint64_t seed = 1;

  [[nodiscard]] Status validate() const;
};

struct Scene {
  Isometry3 camera_from_plate = Isometry3::Identity();
  // The plate rectangle in plate coordinates, mm. Outside it (or where a ray misses the
  // plane) the image shows `background_intensity`.
  Eigen::Vector2d plate_min{-150.0, -120.0};
  Eigen::Vector2d plate_max{150.0, 120.0};
  PlateTexture texture;
  double background_intensity = 70.0;
  std::vector<SceneSeam> seams;  // ids unique; dark lines must lie inside the plate
  // What the scene frame is, written to ground_truth.yml ("PSVS real camera (OpenCV frame)").
  std::string frame_description = "camera (OpenCV frame: x right, y down, z forward)";

  // Names the first problem: the seam (by id) and the field, or the plate/texture value.
  [[nodiscard]] Status validate() const;
  // Plate point (s, t) in the camera frame.
  [[nodiscard]] Eigen::Vector3d cameraPoint(const Eigen::Vector2d& plate_point) const;
};

// The part of a seam that is drawn: the polyline itself for dark lines and closed steps,
// the polyline clipped to the plate rectangle for open steps. Contract: scene validates.
std::vector<Eigen::Vector2d> visibleSeamPolyline(const Scene& scene, const SceneSeam& seam);

// ---------------------------------------------------------------------------------------
// Presets

enum class SeamShape {
  kStraight,   // one straight seam, 70 mm
  kArc,        // one 120-degree arc, radius 35 mm
  kPolyline,   // one polyline with three corners
  kSquare,     // a closed 30 x 30 mm square (seed 000 Fig. 7/8)
  kTJunction,  // two seams: a 60 mm bar and a 50 mm stem starting on the bar's centreline
  kWeld,       // the bundled sample: a straight butt seam, a zig-zag and an arc
};
std::string toString(SeamShape shape);  // "straight", "arc", "polyline", "square", "tjunction", "weld"
Result<SeamShape> seamShapeFromString(const std::string& name);

// Everything the presets need, with the defaults used by `seampilot-cli synth`.
struct SceneParameters {
  SeamShape shape = SeamShape::kWeld;
  SeamStyle style = SeamStyle::kDarkLine;  // kStepEdge is not available for kTJunction
  // Plate placement in the reference frame (PSVS: the real camera; two cameras: the rig's
  // centre frame, see stereoReferenceFromLeft()): origin on the z axis at distance_mm,
  // tilted by tilt_deg about an axis in the x-y plane at tilt_axis_deg from x (towards y),
  // the shape turned by spin_deg about the plate normal. Plate s, t run along camera x, y
  // when all angles are 0.
  double distance_mm = 400.0;  // (0, 5000]
  double tilt_deg = 25.0;      // (-80, 80)
  double tilt_axis_deg = 20.0;
  double spin_deg = 8.0;
  double line_width_mm = 1.5;    // > 0
  double line_intensity = 40.0;  // [0, 255]
  double step_contrast = 60.0;   // (0, 255]
  PlateTexture texture;
  double background_intensity = 70.0;  // [0, 255]

  [[nodiscard]] Status validate() const;  // names the field
};

// Builds the preset scene. `camera_from_reference` maps the reference frame (above) into
// the camera frame the scene is expressed in: identity for a PSVS, the inverse of
// stereoReferenceFromLeft() for two cameras. Throws ContractError when the parameters do
// not validate.
Scene makePresetScene(const SceneParameters& parameters,
                      const Isometry3& camera_from_reference = Isometry3::Identity());

// ---------------------------------------------------------------------------------------
// Synthetic rigs

// Two cameras, 640 x 512, f = 1000 px, baseline 80 mm, each camera toed in by toe_in_deg
// about its y axis towards the other (axes cross at about 1.5 m for 1.5 deg), distortion
// k1 = -0.08, k2 = 0.02 (right: -0.075, 0.018) and small tangential terms, principal points
// a few pixels off centre. right_from_left has no rectification attached.
StereoRig makeSyntheticStereoRig(double toe_in_deg = 1.5);
// The rig's centre frame in the left camera frame: origin half-way between the optical
// centres, orientation half-way (slerp) between the two cameras'. Presets are placed in it.
Isometry3 stereoReferenceFromLeft(const StereoRig& rig);

// 512 x 512, a_u = a_v = 1000 px, b = 80 mm, v_0 = 256. u_l0 = 262, u_r0 = 250: both
// virtual cameras look along the real camera's axis, so a point on that axis at depth Z
// appears at u_l0 + 40000 / (Z + 40) and u_r0 - 40000 / (Z + 40) px: the two copies sit
// about 160-200 px apart for Z = 350-450 mm and a scene within about +-60 mm of the axis
// lies in both halves of the view. The 12 px asymmetry is a mirror misalignment of the
// kind a real assembly has, so that code which mixes up u_l0 and u_r0 shows it.
PsvsParameters makeSyntheticPsvs(double l_mm = 0.0, double m_mm = 0.0);

enum class PsvsView { kLeft, kRight };
// A PSVS virtual view as a pinhole camera (the real camera's orientation, a_u, a_v and
// principal point (u_l0 | u_r0, v_0), no distortion) and the transform from the real
// camera frame into that view's frame (a translation by minus the view's centre).
PinholeCamera psvsVirtualCamera(const PsvsParameters& parameters, PsvsView view);
Isometry3 psvsViewFromCamera(const PsvsParameters& parameters, PsvsView view);

// ---------------------------------------------------------------------------------------
// Rendering

struct RenderOptions {
  int supersample = 5;  // S: S x S samples per pixel, 1..16
  // k: a pixel that a seam or the plate outline crosses (decided exactly from the pixel's
  // corners and a distance field) is sampled (k S) x (k S) times for the geometry (line
  // coverage, step side, plate outline); each fine sample takes the texture of the S x S
  // sample whose cell it lies in. 1..8; 1 is plain S x S supersampling. With 25 samples a
  // box-filtered edge is only resolved to ~0.1 px in some directions; k = 4 gives < 0.02 px
  // at the cost of ~10 % more time.
  int edge_refinement = 4;
  double noise_sigma = 0.0;  // Gaussian sensor noise, grey levels, >= 0; added once to
                             // each final image (the complex image for a PSVS)
  std::uint64_t noise_seed = 1;

  [[nodiscard]] Status validate() const;
};

// Sample offsets within a pixel (OpenCV convention: the pixel centre is at integer
// coordinates, the pixel covers +-0.5) for 1 <= n <= 64: n x n stratified cells, one
// sample each, sheared so that the n^2 samples also have n^2 distinct x and n^2 distinct
// y positions ("rotated grid"): an edge near the image axes is resolved to 1 / n^2 px
// instead of 1 / n px. Sample (i, j) (index j n + i) lies in cell (i, j).
std::vector<Eigen::Vector2d> supersampleOffsets(int n);

// Undistorted normalized coordinates at the pixel centres of a distorted camera (and a
// one-pixel border: nodes at u = -1..width, v = -1..height), by PinholeCamera::undistort
// (Gauss-Newton) once per node; sub-pixel positions are interpolated bilinearly.
class UndistortionMap {
 public:
  explicit UndistortionMap(const PinholeCamera& camera);
  // Contract: -1 <= u <= width, -1 <= v <= height.
  [[nodiscard]] Eigen::Vector2d normalized(double u, double v) const;

 private:
  int nodes_u_ = 0;
  int nodes_v_ = 0;
  double width_ = 0.0;
  double height_ = 0.0;
  std::vector<Eigen::Vector2d> nodes_;
};

// A scene prepared for rendering (seam segments, a coarse distance field on the plate to
// skip pixels far from every seam). Thread-safe to render from.
class SceneRenderer {
 public:
  // Throws ContractError when the scene does not validate.
  explicit SceneRenderer(const Scene& scene);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // The image of a pinhole camera whose frame is `view_from_scene` * scene frame: CV_32F,
  // grey levels, no noise, no clamping. Throws ContractError on invalid camera or options.
  [[nodiscard]] cv::Mat render(const PinholeCamera& camera, const Isometry3& view_from_scene,
                               const RenderOptions& options) const;

 private:
  struct Compiled;
  std::unique_ptr<Compiled> compiled_;
};

// PSVS: one virtual view alone (CV_32F, no noise) and the complex image: the 50/50
// superposition 0.5 * (left + right) plus the sensor noise (CV_32F).
cv::Mat renderPsvsView(const Scene& scene, const PsvsParameters& parameters, PsvsView view,
                       const RenderOptions& options);
cv::Mat renderPsvsComplex(const Scene& scene, const PsvsParameters& parameters, const RenderOptions& options);

struct StereoImages {
  cv::Mat left;   // CV_32F
  cv::Mat right;  // CV_32F
};
// Two cameras, the scene in the left camera's frame; independent noise in each image.
StereoImages renderStereo(const Scene& scene, const StereoRig& rig, const RenderOptions& options);

// Adds N(0, sigma^2) to a CV_32F image, deterministic for a seed (cv::RNG).
void addSensorNoise(cv::Mat& image, double sigma, std::uint64_t seed);
// CV_32F grey levels to CV_8U (rounded, saturated) or CV_16U (x 257, full 16-bit range).
cv::Mat toGrey8(const cv::Mat& image);
cv::Mat toGrey16(const cv::Mat& image);

// ---------------------------------------------------------------------------------------
// Ground truth (ground_truth.yml, docs/synthesizer.md)

struct SeamGroundTruth {
  int id = 0;
  SeamStyle style = SeamStyle::kDarkLine;
  double width_mm = 0.0;  // dark line width; 0 for a step edge
  bool closed = false;    // closed: the last point joins the first (not repeated)
  std::string colour;
  // Centreline in the scene's camera frame, mm: every <= spacing mm of arc length, each
  // polyline vertex (corner) exactly.
  std::vector<Eigen::Vector3d> points;
  std::vector<int> vertex_indices;  // where the polyline's vertices are in `points`
};

struct GroundTruth {
  std::string frame;  // Scene::frame_description
  Isometry3 camera_from_plate = Isometry3::Identity();
  std::string command_line;  // how the scene was made, when known (key "command")
  std::vector<SeamGroundTruth> seams;
};

// Contract: the scene validates, spacing_mm > 0.
GroundTruth computeGroundTruth(const Scene& scene, double spacing_mm = 0.1);
Status writeGroundTruth(const std::filesystem::path& file, const GroundTruth& ground_truth);
// Errors name the file and the key (seams[2].points: ...).
Result<GroundTruth> readGroundTruth(const std::filesystem::path& file);

// ---------------------------------------------------------------------------------------
// Whole scenes, as `seampilot-cli synth` makes them

enum class SynthRig { kPsvs, kStereo };
std::string toString(SynthRig rig);  // "psvs", "stereo"

struct SynthesisOptions {
  SynthRig rig = SynthRig::kPsvs;
  SceneParameters scene;
  double l_mm = 0.0;  // PSVS refraction terms (makeSyntheticPsvs)
  double m_mm = 0.0;
  double toe_in_deg = 1.5;  // two cameras (makeSyntheticStereoRig)
  RenderOptions render;
  int bit_depth = 8;         // of the written PNGs: 8 or 16
  std::string command_line;  // recorded in ground_truth.yml when not empty

  [[nodiscard]] Status validate() const;
};

struct SynthesizedScene {
  SynthesisOptions options;
  Scene scene;
  std::optional<PsvsParameters> psvs;  // rig kPsvs
  std::optional<StereoRig> stereo;     // rig kStereo
  cv::Mat complex;                     // PSVS, CV_32F
  cv::Mat left, right;                 // two cameras, CV_32F
  GroundTruth ground_truth;
  Isometry3 flange_from_camera = Isometry3::Identity();
  Isometry3 world_from_flange = Isometry3::Identity();
  double render_seconds = 0.0;
  // Ground-truth points that fall outside an image (or behind a camera): 0 for a good scene.
  int points_outside_images = 0;
};

// Hand-eye of the synthetic tool: the camera about 100 mm off the flange axis, looking
// along the flange's approach (z) axis, turned by -90 deg about it.
Isometry3 syntheticFlangeFromCamera();
// A PUMA-like flange pose: about 700 mm out, 640 mm above the base, approach axis down.
Isometry3 syntheticWorldFromFlange();

// Throws ContractError when the options do not validate.
SynthesizedScene synthesize(const SynthesisOptions& options);

// Ground-truth points of `scene` outside an image of its rig (or behind a camera).
int countPointsOutsideImages(const SynthesizedScene& scene);

// Writes the scene into `folder` (created if missing), each file atomically:
//   PSVS:        complex.png, psvs.yml, handeye.yml, flange.yml, ground_truth.yml
//   two cameras: left.png, right.png, intrinsics.yml, extrinsics.yml, handeye.yml,
//                flange.yml, ground_truth.yml
// The error names the folder or the file.
Status writeSynthesizedScene(const std::filesystem::path& folder, const SynthesizedScene& scene);

}  // namespace seampilot
