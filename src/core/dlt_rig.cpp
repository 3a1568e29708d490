#include "seampilot/core/dlt_rig.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/core/triangulation.h"
#include "seampilot/core/uncertainty.h"
#include "seampilot/core/yaml_io.h"

namespace seampilot {
namespace {

std::string fixed(double value, int digits = 3) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

// Response of the detector: -sigma^2 LoG * I (bright blobs positive), or its negative.
cv::Mat logResponse(const cv::Mat& image, double sigma, bool bright) {
  cv::Mat kernel;
  logKernel(sigma).convertTo(kernel, CV_32F, (bright ? -1.0 : 1.0) * sigma * sigma);
  cv::Mat response;
  cv::filter2D(image, response, CV_32F, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  return response;
}

// The detector's response to an ideal bright disc of `radius` centred at (half + offset) in a
// (2 half + 1)^2 patch.
cv::Mat discTemplate(double radius, double sigma, const Eigen::Vector2d& offset, int half) {
  const int margin = static_cast<int>(std::ceil(4 * sigma)) + 1;
  const int size = 2 * (half + margin) + 1;
  const double centre_x = half + margin + offset.x(), centre_y = half + margin + offset.y();
  cv::Mat disc(size, size, CV_32F);
  constexpr int kSamples = 8;
  for (int v = 0; v < size; ++v) {
    for (int u = 0; u < size; ++u) {
      const double dx = u - centre_x, dy = v - centre_y;
      const double d = std::hypot(dx, dy);
      float value = 0.0f;
      if (d < radius - 1.0) {
        value = 1.0f;
      } else if (d < radius + 1.0) {
        int inside = 0;
        for (int j = 0; j < kSamples; ++j)
          for (int i = 0; i < kSamples; ++i) {
            const double sx = dx - 0.5 + (i + 0.5) / kSamples, sy = dy - 0.5 + (j + 0.5) / kSamples;
            inside += sx * sx + sy * sy <= radius * radius ? 1 : 0;
          }
        value = static_cast<float>(inside) / (kSamples * kSamples);
      }
      disc.at<float>(v, u) = value;
    }
  }
  const cv::Mat response = logResponse(disc, sigma, true);
  return response(cv::Rect(margin, margin, 2 * half + 1, 2 * half + 1)).clone();
}

// Sub-pixel peak of a 3x3 neighbourhood by separable parabolas.
Eigen::Vector2d parabolicPeak(const cv::Mat& score, cv::Point peak) {
  auto offset = [](double left, double centre, double right) {
    const double denominator = left - 2 * centre + right;
    return std::abs(denominator) < 1e-12 ? 0.0 : std::clamp(0.5 * (left - right) / denominator, -0.5, 0.5);
  };
  double dx = 0, dy = 0;
  if (peak.x > 0 && peak.x < score.cols - 1)
    dx = offset(score.at<float>(peak.y, peak.x - 1), score.at<float>(peak.y, peak.x),
                score.at<float>(peak.y, peak.x + 1));
  if (peak.y > 0 && peak.y < score.rows - 1)
    dy = offset(score.at<float>(peak.y - 1, peak.x), score.at<float>(peak.y, peak.x),
                score.at<float>(peak.y + 1, peak.x));
  return Eigen::Vector2d(peak.x + dx, peak.y + dy);
}

Result<cv::Mat> readNx2(const YamlReader& yaml, const std::string& key, int rows) {
  auto matrix = yaml.readMatrix(key, rows, 2);
  if (!matrix) return matrix.status();
  return *matrix;
}

}  // namespace

Status DltRigLayout::validate() const {
  if (targets.size() < 6)
    return Status::error("targets: at least 6 are needed (got " + std::to_string(targets.size()) + ")");
  if (target_diameters_mm.size() != targets.size())
    return Status::error("target_diameters_mm: " + std::to_string(target_diameters_mm.size()) + " values for " +
                         std::to_string(targets.size()) + " targets");
  for (size_t i = 0; i < targets.size(); ++i) {
    if (!targets[i].allFinite()) return Status::error("targets[" + std::to_string(i) + "]: not finite");
    if (!(target_diameters_mm[i] > 0) || !std::isfinite(target_diameters_mm[i]))
      return Status::error("target_diameters_mm[" + std::to_string(i) + "]: must be > 0");
  }
  for (const auto* guesses : {&left_guess_px, &right_guess_px}) {
    if (!guesses->empty() && guesses->size() != targets.size())
      return Status::error(std::string(guesses == &left_guess_px ? "left" : "right") +
                           "_guess_px: " + std::to_string(guesses->size()) + " rows for " +
                           std::to_string(targets.size()) + " targets");
  }
  return Status::ok();
}

DltRigLayout defaultDltRigLayout() {
  DltRigLayout layout;
  const double depths[3] = {500.0, 1000.0, 1500.0};
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 6; ++i) {
      const double x = -0.45 + 0.18 * i;
      const double y = -0.34 + 0.17 * j;
      const double depth = depths[(i + 2 * j) % 3];
      layout.targets.emplace_back(x * depth, y * depth, depth);
      layout.target_diameters_mm.push_back(10.0 * depth / 500.0);
    }
  }
  return layout;
}

Status writeDltRigLayout(const std::filesystem::path& file, const DltRigLayout& layout) {
  if (Status status = layout.validate(); !status)
    return Status::error(file.string() + ": " + status.message() + "; nothing written");
  return writeYamlFile(file, [&](cv::FileStorage& fs) -> Status {
    const int n = static_cast<int>(layout.targets.size());
    cv::Mat targets(n, 3, CV_64F), diameters(1, n, CV_64F);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) targets.at<double>(i, k) = layout.targets[static_cast<size_t>(i)](k);
      diameters.at<double>(0, i) = layout.target_diameters_mm[static_cast<size_t>(i)];
    }
    fs << "target_count" << n << "targets" << targets << "target_diameters_mm" << diameters;
    for (const auto* guesses : {&layout.left_guess_px, &layout.right_guess_px}) {
      if (guesses->empty()) continue;
      cv::Mat m(n, 2, CV_64F);
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d g = (*guesses)[static_cast<size_t>(i)];
        m.at<double>(i, 0) = g.allFinite() ? g.x() : -1.0;
        m.at<double>(i, 1) = g.allFinite() ? g.y() : -1.0;
      }
      fs << (guesses == &layout.left_guess_px ? "left_guess_px" : "right_guess_px") << m;
    }
    return Status::ok();
  });
}

Result<DltRigLayout> readDltRigLayout(const std::filesystem::path& file) {
  auto yaml = YamlReader::open(file);
  if (!yaml) return yaml.status();
  auto count = yaml->readInt("target_count");
  if (!count) return count.status();
  if (*count < 6) return yaml->error("target_count", "at least 6 targets are needed", std::to_string(*count));
  auto targets = yaml->readMatrix("targets", *count, 3);
  if (!targets) return targets.status();
  auto diameters = yaml->readVector("target_diameters_mm", {*count});
  if (!diameters) return diameters.status();
  DltRigLayout layout;
  for (int i = 0; i < *count; ++i) {
    layout.targets.emplace_back(targets->at<double>(i, 0), targets->at<double>(i, 1), targets->at<double>(i, 2));
    const double d = diameters->at<double>(i);
    if (!(d > 0)) return yaml->error("target_diameters_mm", "every diameter must be > 0", formatNumber(d));
    layout.target_diameters_mm.push_back(d);
  }
  for (const std::string key : {"left_guess_px", "right_guess_px"}) {
    if (!yaml->has(key)) continue;
    auto m = readNx2(*yaml, key, *count);
    if (!m) return m.status();
    auto& guesses = key == "left_guess_px" ? layout.left_guess_px : layout.right_guess_px;
    for (int i = 0; i < *count; ++i) {
      const double x = m->at<double>(i, 0), y = m->at<double>(i, 1);
      guesses.emplace_back(x < 0 || y < 0 ? Eigen::Vector2d::Constant(std::nan("")) : Eigen::Vector2d(x, y));
    }
  }
  if (Status status = layout.validate(); !status) return Status::error(file.string() + ": " + status.message());
  return layout;
}

cv::Mat logKernel(double sigma) {
  SP_CHECK(sigma > 0 && std::isfinite(sigma), "sigma must be > 0");
  const int half = static_cast<int>(std::ceil(4 * sigma));
  cv::Mat kernel(2 * half + 1, 2 * half + 1, CV_64F);
  const double s2 = sigma * sigma;
  for (int v = -half; v <= half; ++v) {
    for (int u = -half; u <= half; ++u) {
      const double r2 = u * u + v * v;
      kernel.at<double>(v + half, u + half) =
          -1.0 / (M_PI * s2 * s2) * (1.0 - r2 / (2 * s2)) * std::exp(-r2 / (2 * s2));
    }
  }
  kernel -= cv::mean(kernel)[0];  // zero-sum: constant and linear brightness give 0
  return kernel;
}

Result<std::vector<DetectedTarget>> detectLogTargets(const cv::Mat& image, const LogTargetOptions& options) {
  if (image.empty()) return Status::error("empty image");
  if (image.channels() != 1)
    return Status::error("image must be grey (got " + std::to_string(image.channels()) + " channels)");
  if (!(options.target_radius_px >= 1.0 && options.target_radius_px <= 100.0))
    return Status::error("target radius " + formatNumber(options.target_radius_px) + " px: must be in [1, 100]");
  cv::Mat grey;
  image.convertTo(grey, CV_32F);
  const double radius = options.target_radius_px;
  const double sigma = radius / std::sqrt(2.0);
  const cv::Mat response = logResponse(grey, sigma, options.bright_targets);
  double max_response = 0.0;
  cv::minMaxLoc(response, nullptr, &max_response);
  std::vector<DetectedTarget> targets;
  if (!(max_response > 0)) return targets;
  const int suppression = std::max(3, static_cast<int>(2 * radius) | 1);
  cv::Mat dilated;
  cv::dilate(response, dilated, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(suppression, suppression)));
  const int half = static_cast<int>(std::ceil(radius + 2 * sigma));
  const int search = 2;
  std::vector<std::pair<float, cv::Point>> peaks;
  for (int v = half + search + 1; v < response.rows - half - search - 1; ++v) {
    for (int u = half + search + 1; u < response.cols - half - search - 1; ++u) {
      const float r = response.at<float>(v, u);
      if (r >= dilated.at<float>(v, u) && r > options.min_response_fraction * max_response)
        peaks.push_back({r, {u, v}});
    }
  }
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [strength, peak] : peaks) {
    if (static_cast<int>(targets.size()) >= options.max_targets) break;
    Eigen::Vector2d centre(peak.x, peak.y);
    double correlation = 0.0;
    bool ok = true;
    for (int iteration = 0; iteration < 4 && ok; ++iteration) {
      const cv::Point base(static_cast<int>(std::lround(centre.x())), static_cast<int>(std::lround(centre.y())));
      const Eigen::Vector2d offset = centre - Eigen::Vector2d(base.x, base.y);
      const cv::Rect window(base.x - half - search, base.y - half - search, 2 * (half + search) + 1,
                            2 * (half + search) + 1);
      if (window.x < 0 || window.y < 0 || window.x + window.width > response.cols ||
          window.y + window.height > response.rows) {
        ok = false;
        break;
      }
      const cv::Mat templ = discTemplate(radius, sigma, offset, half);
      cv::Mat score;
      cv::matchTemplate(response(window), templ, score, cv::TM_CCOEFF_NORMED);
      cv::Point best;
      double best_score = 0.0;
      cv::minMaxLoc(score, nullptr, &best_score, nullptr, &best);
      const Eigen::Vector2d sub = parabolicPeak(score, best);
      const Eigen::Vector2d moved = sub - Eigen::Vector2d(search, search);
      centre = Eigen::Vector2d(base.x, base.y) + offset + moved;
      correlation = best_score;
      if (moved.norm() < 1e-3) break;
    }
    if (!ok || correlation < options.min_correlation) continue;
    DetectedTarget target;
    target.pixel = centre;
    target.response = strength;
    target.correlation = correlation;
    targets.push_back(target);
  }
  return targets;
}

std::vector<std::optional<Eigen::Vector2d>> matchTargets(const std::vector<DetectedTarget>& detections,
                                                         const std::vector<Eigen::Vector2d>& guesses,
                                                         double max_distance_px) {
  std::vector<std::optional<Eigen::Vector2d>> matched(guesses.size());
  std::vector<bool> taken(detections.size(), false);
  // Closest pairs first, so a detection goes to the guess it is nearest to.
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t g = 0; g < guesses.size(); ++g) {
    if (!guesses[g].allFinite()) continue;
    for (size_t d = 0; d < detections.size(); ++d) {
      const double distance = (detections[d].pixel - guesses[g]).norm();
      if (distance <= max_distance_px) pairs.emplace_back(distance, g, d);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  for (const auto& [distance, g, d] : pairs) {
    if (matched[g] || taken[d]) continue;
    matched[g] = detections[d].pixel;
    taken[d] = true;
  }
  return matched;
}

cv::Mat renderDltRig(const DltRigLayout& layout, const PinholeCamera& camera, const Isometry3& camera_from_rig,
                     const DltRigRenderOptions& options) {
  SP_CHECK(layout.validate().isOk(), layout.validate().message());
  SP_CHECK(camera.validate().isOk(), camera.validate().message());
  cv::Mat image(camera.height, camera.width, CV_32F);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u)
      image.at<float>(v, u) = static_cast<float>(options.ground + options.ramp_per_px * (u - camera.width / 2.0));
  const Eigen::Matrix3d rotation = camera_from_rig.rotation();
  const Eigen::Vector3d normal = rotation.col(2);  // disc normal (rig z) in the camera frame
  const int n = options.supersample;
  for (size_t t = 0; t < layout.targets.size(); ++t) {
    const Eigen::Vector3d centre = camera_from_rig * layout.targets[t];
    const double radius = layout.target_diameters_mm[t] / 2;
    if (centre.z() <= radius) continue;
    const Eigen::Vector2d pixel = camera.project(centre);
    const double extent = camera.fx * radius / (centre.z() - radius) + 2;
    const int u0 = std::max(0, static_cast<int>(pixel.x() - extent)),
              u1 = std::min(camera.width - 1, static_cast<int>(pixel.x() + extent));
    const int v0 = std::max(0, static_cast<int>(pixel.y() - extent)),
              v1 = std::min(camera.height - 1, static_cast<int>(pixel.y() + extent));
    const double offset = normal.dot(centre);
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        int inside = 0;
        for (int b = 0; b < n; ++b) {
          for (int a = 0; a < n; ++a) {
            const Eigen::Vector3d ray =
                camera.unproject(Eigen::Vector2d(u - 0.5 + (a + 0.5) / n, v - 0.5 + (b + 0.5) / n));
            const double s = offset / normal.dot(ray);
            inside += (ray * s - centre).norm() <= radius ? 1 : 0;
          }
        }
        if (inside == 0) continue;
        const double share = static_cast<double>(inside) / (n * n);
        float& value = image.at<float>(v, u);
        value = static_cast<float>(value * (1 - share) +
                                   (options.target + options.ramp_per_px * (u - camera.width / 2.0)) * share);
      }
    }
  }
  if (options.noise_sigma > 0) addSensorNoise(image, options.noise_sigma, options.noise_seed);
  return image;
}

Result<DltRigCalibration> calibrateDltRig(const DltRigLayout& layout,
                                          const std::vector<std::optional<Eigen::Vector2d>>& left_pixels,
                                          const std::vector<std::optional<Eigen::Vector2d>>& right_pixels) {
  if (Status status = layout.validate(); !status) return Status::error("rig layout: " + status.message());
  const size_t n = layout.targets.size();
  if (left_pixels.size() != n || right_pixels.size() != n) {
    return Status::error("pixels for " + std::to_string(left_pixels.size()) + " (left) and " +
                         std::to_string(right_pixels.size()) + " (right) targets, the layout has " + std::to_string(n));
  }
  DltRigCalibration result;
  std::vector<Eigen::Vector3d> world[2];
  std::vector<Eigen::Vector2d> pixels[2];
  for (size_t i = 0; i < n; ++i) {
    if (left_pixels[i]) {
      world[0].push_back(layout.targets[i]);
      pixels[0].push_back(*left_pixels[i]);
    }
    if (right_pixels[i]) {
      world[1].push_back(layout.targets[i]);
      pixels[1].push_back(*right_pixels[i]);
    }
    if (left_pixels[i] && right_pixels[i]) {
      result.used_targets.push_back(static_cast<int>(i));
    } else if (left_pixels[i] || right_pixels[i]) {
      result.skipped.push_back("target " + std::to_string(i) + " not found in the " +
                               (left_pixels[i] ? "right" : "left") + " image");
    } else {
      result.skipped.push_back("target " + std::to_string(i) + " not found in either image");
    }
  }
  for (int c = 0; c < 2; ++c) {
    auto calibration = calibrateDlt(world[c], pixels[c]);
    if (!calibration)
      return Status::error(std::string(c == 0 ? "left" : "right") + " camera: " + calibration.message());
    (c == 0 ? result.left : result.right) = *calibration;
  }
  auto sigmaOf = [](const DltCalibration& d) {
    const double count = static_cast<double>(d.per_point_error_px.size());
    return std::sqrt(count * d.rms_reprojection_px * d.rms_reprojection_px / std::max(1.0, 2 * count - 11));
  };
  result.sigma_pixel = std::sqrt(0.5 * (std::pow(sigmaOf(result.left), 2) + std::pow(sigmaOf(result.right), 2)));
  const Eigen::Vector3d left_centre = -result.left.rotation.transpose() * result.left.translation;
  const Eigen::Vector3d right_centre = -result.right.rotation.transpose() * result.right.translation;
  result.baseline_mm = (left_centre - right_centre).norm();
  result.focal_px = 0.25 * (result.left.camera_matrix(0, 0) + result.left.camera_matrix(1, 1) +
                            result.right.camera_matrix(0, 0) + result.right.camera_matrix(1, 1));

  // Leave one out: the target is triangulated by cameras calibrated without it.
  for (int index : result.used_targets) {
    const size_t i = static_cast<size_t>(index);
    result.target_depth_mm.push_back((result.left.rotation * layout.targets[i] + result.left.translation).z());
    std::vector<Eigen::Vector3d> w[2];
    std::vector<Eigen::Vector2d> p[2];
    for (size_t k = 0; k < n; ++k) {
      if (k == i) continue;
      if (left_pixels[k]) {
        w[0].push_back(layout.targets[k]);
        p[0].push_back(*left_pixels[k]);
      }
      if (right_pixels[k]) {
        w[1].push_back(layout.targets[k]);
        p[1].push_back(*right_pixels[k]);
      }
    }
    auto l = calibrateDlt(w[0], p[0]);
    auto r = calibrateDlt(w[1], p[1]);
    double error = std::nan("");
    if (l && r) {
      auto point = triangulate(l->projection, r->projection, *left_pixels[i], *right_pixels[i]);
      if (point) error = (point->position - layout.targets[i]).norm();
    }
    result.leave_one_out_error_mm.push_back(error);
  }

  // Error against distance: noise propagation at the measured pixel noise over a 7 x 5 grid
  // of viewing directions (+-0.3 x +-0.2 normalised) at each depth, the stereo bound, and the
  // leave-one-out targets near that depth.
  const double sigma_d = std::sqrt(2.0) * result.sigma_pixel;
  for (int step = 0; step <= 10; ++step) {
    DltDistanceBin bin;
    bin.distance_mm = 500.0 + 100.0 * step;
    bin.bound_mm = result.sigma_pixel > 0
                       ? depthSigmaFromDisparity(bin.distance_mm, result.focal_px, result.baseline_mm, sigma_d)
                       : 0.0;
    double sum = 0.0;
    int count = 0;
    for (int j = 0; j < 5 && result.sigma_pixel > 0; ++j) {
      for (int k = 0; k < 7; ++k) {
        const Eigen::Vector3d in_left((-0.3 + 0.1 * k) * bin.distance_mm, (-0.2 + 0.1 * j) * bin.distance_mm,
                                      bin.distance_mm);
        const Eigen::Vector3d x = result.left.rotation.transpose() * (in_left - result.left.translation);
        const Eigen::Vector3d hl = result.left.projection * x.homogeneous();
        const Eigen::Vector3d hr = result.right.projection * x.homogeneous();
        if (hl.z() <= 0 || hr.z() <= 0) continue;
        auto covariance = triangulationCovariance(result.left.projection, result.right.projection, hl.hnormalized(),
                                                  hr.hnormalized(), result.sigma_pixel);
        if (!covariance) continue;
        sum += covariance->trace();
        ++count;
      }
    }
    bin.predicted_rms_mm = count > 0 ? std::sqrt(sum / count) : 0.0;
    double measured = 0.0;
    for (size_t t = 0; t < result.target_depth_mm.size(); ++t) {
      if (std::abs(result.target_depth_mm[t] - bin.distance_mm) <= 250.0 &&
          std::isfinite(result.leave_one_out_error_mm[t])) {
        measured += result.leave_one_out_error_mm[t] * result.leave_one_out_error_mm[t];
        ++bin.measured_count;
      }
    }
    bin.measured_rms_mm = bin.measured_count > 0 ? std::sqrt(measured / bin.measured_count) : 0.0;
    result.bins.push_back(bin);
  }
  return result;
}

std::string dltReportJson(const DltRigCalibration& c) {
  nlohmann::json j;
  j["kind"] = "dlt";
  auto cameraJson = [](const DltCalibration& d) {
    nlohmann::json cj;
    std::vector<double> p(d.projection.data(), d.projection.data() + 12);
    cj["projection_column_major"] = p;
    cj["alpha_px"] = d.camera_matrix(0, 0);
    cj["beta_px"] = d.camera_matrix(1, 1);
    cj["u0_px"] = d.camera_matrix(0, 2);
    cj["v0_px"] = d.camera_matrix(1, 2);
    cj["rms_reprojection_px"] = d.rms_reprojection_px;
    return cj;
  };
  j["left"] = cameraJson(c.left);
  j["right"] = cameraJson(c.right);
  j["used_targets"] = c.used_targets;
  j["skipped"] = c.skipped;
  j["sigma_pixel"] = c.sigma_pixel;
  j["baseline_mm"] = c.baseline_mm;
  j["focal_px"] = c.focal_px;
  j["targets"] = nlohmann::json::array();
  for (size_t i = 0; i < c.used_targets.size(); ++i) {
    j["targets"].push_back({{"index", c.used_targets[i]},
                            {"depth_mm", c.target_depth_mm[i]},
                            {"leave_one_out_error_mm", c.leave_one_out_error_mm[i]}});
  }
  j["error_vs_distance"] = nlohmann::json::array();
  for (const auto& b : c.bins) {
    j["error_vs_distance"].push_back({{"distance_mm", b.distance_mm},
                                      {"predicted_rms_mm", b.predicted_rms_mm},
                                      {"bound_mm", b.bound_mm},
                                      {"measured_count", b.measured_count},
                                      {"measured_rms_mm", b.measured_rms_mm}});
  }
  return j.dump(2) + "\n";
}

std::string dltReportText(const DltRigCalibration& c) {
  std::ostringstream out;
  out << "DLT rig calibration: " << c.used_targets.size() << " targets in both images\n";
  out << "  reprojection RMS left " << fixed(c.left.rms_reprojection_px) << " px, right "
      << fixed(c.right.rms_reprojection_px) << " px (pixel noise ~" << fixed(c.sigma_pixel) << " px per coordinate)\n";
  out << "  baseline " << fixed(c.baseline_mm, 2) << " mm, focal length " << fixed(c.focal_px, 1) << " px\n";
  out << "  3D error against distance (predicted at the measured noise | Z^2 sigma_d / (f B) | leave-one-out "
         "targets):\n";
  for (const auto& b : c.bins) {
    out << "    " << fixed(b.distance_mm, 0) << " mm: " << fixed(b.predicted_rms_mm, 2) << " mm | "
        << fixed(b.bound_mm, 2) << " mm | ";
    if (b.measured_count > 0) {
      out << fixed(b.measured_rms_mm, 2) << " mm (" << b.measured_count << " targets)\n";
    } else {
      out << "-\n";
    }
  }
  for (const auto& s : c.skipped) out << "  skipped: " << s << "\n";
  return out.str();
}

Status writeDltAccuracyPlot(const std::filesystem::path& file, const DltRigCalibration& c) {
  const int width = 720, height = 480, left = 80, right = 30, top = 40, bottom = 60;
  cv::Mat plot(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double max_error = 1e-6;
  for (const auto& b : c.bins) max_error = std::max({max_error, b.predicted_rms_mm, b.bound_mm, b.measured_rms_mm});
  for (size_t i = 0; i < c.used_targets.size(); ++i)
    if (std::isfinite(c.leave_one_out_error_mm[i])) max_error = std::max(max_error, c.leave_one_out_error_mm[i]);
  max_error *= 1.15;
  auto toPixel = [&](double distance, double error) {
    const double x = left + (distance - 400.0) / 1200.0 * (width - left - right);
    const double y = height - bottom - error / max_error * (height - top - bottom);
    return cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  };
  const cv::Scalar black(0, 0, 0), grey(150, 150, 150), blue(200, 80, 0), red(0, 0, 220);
  cv::line(plot, toPixel(400, 0), toPixel(1600, 0), black, 1);
  cv::line(plot, toPixel(400, 0), toPixel(400, max_error), black, 1);
  for (int d = 500; d <= 1500; d += 250) {
    cv::line(plot, toPixel(d, 0), toPixel(d, 0) + cv::Point(0, 5), black);
    cv::putText(plot, std::to_string(d), toPixel(d, 0) + cv::Point(-18, 22), cv::FONT_HERSHEY_SIMPLEX, 0.45, black);
  }
  for (int k = 0; k <= 4; ++k) {
    const double e = max_error * k / 4.0;
    cv::putText(plot, fixed(e, 2), toPixel(400, e) + cv::Point(-60, 5), cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
  }
  cv::putText(plot, "measurement distance [mm]", cv::Point(width / 2 - 110, height - 15), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              black);
  cv::putText(plot, "3D error [mm]", cv::Point(10, 16), cv::FONT_HERSHEY_SIMPLEX, 0.5, black);
  for (size_t i = 1; i < c.bins.size(); ++i) {
    cv::line(plot, toPixel(c.bins[i - 1].distance_mm, c.bins[i - 1].bound_mm),
             toPixel(c.bins[i].distance_mm, c.bins[i].bound_mm), grey, 2, cv::LINE_AA);
    cv::line(plot, toPixel(c.bins[i - 1].distance_mm, c.bins[i - 1].predicted_rms_mm),
             toPixel(c.bins[i].distance_mm, c.bins[i].predicted_rms_mm), blue, 2, cv::LINE_AA);
  }
  for (size_t i = 0; i < c.used_targets.size(); ++i) {
    if (std::isfinite(c.leave_one_out_error_mm[i]))
      cv::circle(plot, toPixel(c.target_depth_mm[i], c.leave_one_out_error_mm[i]), 4, red, 1, cv::LINE_AA);
  }
  cv::putText(plot, "blue: predicted RMS   grey: Z^2 sd/(fB)   red: leave-one-out targets",
              cv::Point(left + 10, top - 4), cv::FONT_HERSHEY_SIMPLEX, 0.42, black);
  return writeFileAtomically(file, [&](const std::filesystem::path& temporary) -> Status {
    try {
      if (!cv::imwrite(temporary.string(), plot)) return Status::error(file.string() + ": cannot write the plot");
    } catch (const cv::Exception& e) {
      return Status::error(file.string() + ": cannot write the plot: " + e.msg);
    }
    return Status::ok();
  });
}

}  // namespace seampilot
