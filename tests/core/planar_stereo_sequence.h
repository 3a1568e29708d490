// Header-only generator of stereo sequences of a textured plate seen by a moving, shaking
// two-camera rig (ideal pinholes, so each view is an exact homography of the texture):
// ground truth for the tracker tests and benchmark. World frame = the left camera at t = 0.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"

namespace seampilot::test {

inline StereoRig idealVergedRig(double focal_px = 700.0, double baseline_mm = 120.0, double toe_in_deg = 1.0) {
  StereoRig rig;
  for (PinholeCamera* camera : {&rig.left, &rig.right}) {
    camera->width = 640;
    camera->height = 480;
    camera->fx = camera->fy = focal_px;
    camera->cx = 319.5;
    camera->cy = 239.5;
  }
  // Right camera baseline_mm to the right, turned towards the left one.
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(-toe_in_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.right_from_left = makeIsometry(turn, turn * Eigen::Vector3d(-baseline_mm, 0, 0));
  return rig;
}

struct PlateScene {
  cv::Mat texture;  // CV_8U
  double mm_per_texel = 0.5;
  Isometry3 world_from_plate;  // plate = z = 0 plane, texture centred on the origin
  cv::Rect flat_texels;        // a uniform patch (no corners) in texture pixels

  // The plate point seen through a left pixel at pose world_from_left; none when the ray misses.
  bool intersect(const PinholeCamera& camera, const Isometry3& world_from_camera, const cv::Point2d& pixel,
                 Eigen::Vector3d& world_point) const {
    const Eigen::Vector3d ray = world_from_camera.linear() * camera.unproject(Eigen::Vector2d(pixel.x, pixel.y));
    const Eigen::Vector3d origin = world_from_camera.translation();
    const Eigen::Vector3d normal = world_from_plate.linear().col(2);
    const double denominator = normal.dot(ray);
    if (std::abs(denominator) < 1e-12) return false;
    const double s = normal.dot(world_from_plate.translation() - origin) / denominator;
    if (s <= 0) return false;
    world_point = origin + s * ray;
    return true;
  }

  cv::Mat render(const PinholeCamera& camera, const Isometry3& world_from_camera) const {
    const Isometry3 camera_from_plate = world_from_camera.inverse() * world_from_plate;
    Eigen::Matrix3d plate_to_image;
    plate_to_image.col(0) = camera_from_plate.linear().col(0);
    plate_to_image.col(1) = camera_from_plate.linear().col(1);
    plate_to_image.col(2) = camera_from_plate.translation();
    Eigen::Matrix3d texel_to_plate = Eigen::Matrix3d::Identity();
    texel_to_plate(0, 0) = texel_to_plate(1, 1) = mm_per_texel;
    texel_to_plate(0, 2) = -0.5 * (texture.cols - 1) * mm_per_texel;
    texel_to_plate(1, 2) = -0.5 * (texture.rows - 1) * mm_per_texel;
    const Eigen::Matrix3d homography = camera.cameraMatrix() * plate_to_image * texel_to_plate;
    cv::Mat h(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) h.at<double>(r, c) = homography(r, c);
    }
    cv::Mat image;
    cv::warpPerspective(texture, image, h, cv::Size(camera.width, camera.height), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                        cv::Scalar(60));
    return image;
  }
};

// A 800 x 800 mm plate of blurred noise, 1.2 m ahead, tilted 20 deg about the vertical axis.
inline PlateScene makePlateScene(std::uint64_t seed = 7) {
  PlateScene scene;
  const int size = 1600;
  // Noise at three scales (fine detail for the corners, coarse blobs for the pyramid's top
  // levels), as natural scenes have.
  cv::Mat noise(size, size, CV_32F, cv::Scalar(0));
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  for (const auto& [sigma, weight] : {std::pair{5.0, 4.0}, std::pair{20.0, 2.0}, std::pair{80.0, 2.0}}) {
    cv::Mat layer(size, size, CV_32F);
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) layer.at<float>(y, x) = uniform(random);
    }
    cv::GaussianBlur(layer, layer, cv::Size(0, 0), sigma);
    cv::normalize(layer, layer, -weight, weight, cv::NORM_MINMAX);
    noise += layer;
  }
  cv::normalize(noise, noise, 15, 240, cv::NORM_MINMAX);
  noise.convertTo(scene.texture, CV_8U);
  scene.flat_texels = cv::Rect(1000, 700, 240, 240);
  scene.texture(scene.flat_texels).setTo(cv::Scalar(128));
  scene.world_from_plate = makeIsometry(
      Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(0, 0, 1200));
  return scene;
}

// Pose of the left camera at frame k of n: a straight approach of approach_mm along z plus
// a random shake (uniform, +- shake_deg about x and y, +- shake_mm along each axis), drawn
// independently per frame.
inline std::vector<Isometry3> shakingApproach(int frames, double approach_mm, double shake_deg, double shake_mm,
                                              std::uint64_t seed = 11) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Isometry3> poses;
  for (int k = 0; k < frames; ++k) {
    const double progress = frames > 1 ? double(k) / (frames - 1) : 0.0;
    const double rx = k == 0 ? 0.0 : unit(random) * shake_deg * M_PI / 180.0;
    const double ry = k == 0 ? 0.0 : unit(random) * shake_deg * M_PI / 180.0;
    Eigen::Vector3d jitter = Eigen::Vector3d::Zero();
    if (k > 0) jitter = Eigen::Vector3d(unit(random), unit(random), unit(random)) * shake_mm;
    const Eigen::Matrix3d rotation =
        (Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    poses.push_back(makeIsometry(rotation, Eigen::Vector3d(0, 0, approach_mm * progress) + jitter));
  }
  return poses;
}

}  // namespace seampilot::test
