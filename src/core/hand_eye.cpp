#include "seampilot/core/hand_eye.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "seampilot/core/yaml_io.h"

namespace seampilot {
namespace {

constexpr double kDegeneratePairDeg = 2.0;

std::string fixed(double value, int digits = 3) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

std::string sampleLabel(const std::vector<HandEyeSample>& samples, size_t i) {
  return "sample " + std::to_string(i) + (samples[i].image.empty() ? "" : " ('" + samples[i].image + "')");
}

Eigen::Matrix3d expRotation(const Eigen::Vector3d& omega) {
  const double angle = omega.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
}

Isometry3 averagePose(const std::vector<Isometry3>& poses) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  for (const auto& p : poses) {
    sum += p.rotation();
    translation += p.translation();
  }
  Isometry3 average = Isometry3::Identity();
  average.linear() = nearestRotation(sum);
  average.translation() = translation / static_cast<double>(poses.size());
  return average;
}

cv::Mat toCv(const Eigen::Matrix3d& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}
cv::Mat toCv(const Eigen::Vector3d& v) {
  cv::Mat out;
  cv::eigen2cv(v, out);
  return out;
}

// Everything the reprojection cost needs.
struct Problem {
  const PinholeCamera* camera = nullptr;
  std::vector<std::vector<Eigen::Vector3d>> objects;  // per sample: the board points it sees
  std::vector<Isometry3> world_from_flange;
  std::vector<const std::vector<cv::Point2f>*> pixels;
  std::vector<int> first_residual;  // per sample, and the total at the end
  [[nodiscard]] int residualCount() const { return first_residual.empty() ? 0 : first_residual.back(); }
};

// Residuals (projected - measured) for flange_from_camera and world_from_board; a point
// behind the camera costs 1000 px per coordinate.
void residuals(const Problem& problem, const Isometry3& flange_from_camera, const Isometry3& world_from_board,
               Eigen::VectorXd& out) {
  out.resize(problem.residualCount());
  int k = 0;
  for (size_t i = 0; i < problem.world_from_flange.size(); ++i) {
    const Isometry3 camera_from_board =
        (problem.world_from_flange[i] * flange_from_camera).inverse() * world_from_board;
    const auto& measured = *problem.pixels[i];
    const auto& object = problem.objects[i];
    for (size_t j = 0; j < object.size(); ++j) {
      const Eigen::Vector3d p = camera_from_board * object[j];
      if (p.z() <= 1e-6) {
        out(k++) = 1000.0;
        out(k++) = 1000.0;
        continue;
      }
      const Eigen::Vector2d pixel = problem.camera->project(p);
      out(k++) = pixel.x() - measured[j].x;
      out(k++) = pixel.y() - measured[j].y;
    }
  }
}

Isometry3 perturb(const Isometry3& pose, const Eigen::Matrix<double, 6, 1>& delta) {
  Isometry3 result = Isometry3::Identity();
  result.linear() = expRotation(delta.head<3>()) * pose.rotation();
  result.translation() = pose.translation() + delta.tail<3>();
  return result;
}

struct Refinement {
  Isometry3 flange_from_camera;
  Isometry3 world_from_board;
  double rms_px = 0.0;
  Eigen::Matrix<double, 12, 12> covariance = Eigen::Matrix<double, 12, 12>::Zero();
};

Eigen::MatrixXd numericJacobian(const Problem& problem, const Isometry3& x, const Isometry3& b) {
  Eigen::MatrixXd jacobian(problem.residualCount(), 12);
  Eigen::VectorXd plus, minus;
  for (int c = 0; c < 12; ++c) {
    const double h = (c % 6) < 3 ? 1e-7 : 1e-5;
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
    delta(c % 6) = h;
    if (c < 6) {
      residuals(problem, perturb(x, delta), b, plus);
      residuals(problem, perturb(x, -delta), b, minus);
    } else {
      residuals(problem, x, perturb(b, delta), plus);
      residuals(problem, x, perturb(b, -delta), minus);
    }
    jacobian.col(c) = (plus - minus) / (2 * h);
  }
  return jacobian;
}

Refinement refine(const Problem& problem, Isometry3 x, Isometry3 b, int max_iterations) {
  Eigen::VectorXd r;
  residuals(problem, x, b, r);
  double cost = r.squaredNorm();
  double lambda = -1.0;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    const Eigen::MatrixXd jacobian = numericJacobian(problem, x, b);
    const Eigen::Matrix<double, 12, 12> jtj = jacobian.transpose() * jacobian;
    const Eigen::Matrix<double, 12, 1> jtr = jacobian.transpose() * r;
    if (lambda < 0) lambda = 1e-4 * jtj.diagonal().maxCoeff();
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, 12, 12> damped = jtj;
      damped.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 12, 1> step = damped.ldlt().solve(-jtr);
      const Isometry3 x_new = perturb(x, step.head<6>());
      const Isometry3 b_new = perturb(b, step.tail<6>());
      Eigen::VectorXd r_new;
      residuals(problem, x_new, b_new, r_new);
      const double cost_new = r_new.squaredNorm();
      if (cost_new < cost) {
        const double decrease = cost - cost_new;
        x = x_new;
        b = b_new;
        r = r_new;
        cost = cost_new;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        if (decrease < 1e-12 * cost || step.norm() < 1e-12) iteration = max_iterations;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  Refinement result;
  result.flange_from_camera = x;
  result.world_from_board = b;
  result.rms_px = std::sqrt(cost / (problem.residualCount() / 2));
  const Eigen::MatrixXd jacobian = numericJacobian(problem, x, b);
  const Eigen::Matrix<double, 12, 12> jtj = jacobian.transpose() * jacobian;
  const double dof = std::max(1, problem.residualCount() - 12);
  result.covariance = (cost / dof) * jtj.ldlt().solve(Eigen::Matrix<double, 12, 12>::Identity());
  return result;
}

void scoreEstimate(const Problem& problem, const std::vector<Isometry3>& camera_from_board, HandEyeEstimate& estimate,
                   std::vector<HandEyePoseResidual>* per_pose, const std::vector<HandEyeSample>* used) {
  Eigen::VectorXd r;
  residuals(problem, estimate.flange_from_camera, estimate.world_from_board, r);
  estimate.reprojection_rms_px = std::sqrt(r.squaredNorm() / (problem.residualCount() / 2));
  double sum_rotation = 0.0, sum_translation = 0.0;
  for (size_t i = 0; i < problem.world_from_flange.size(); ++i) {
    const Isometry3 predicted =
        (problem.world_from_flange[i] * estimate.flange_from_camera).inverse() * estimate.world_from_board;
    const double rotation = radToDeg(rotationDistance(predicted.rotation(), camera_from_board[i].rotation()));
    const double translation = (predicted.translation() - camera_from_board[i].translation()).norm();
    sum_rotation += rotation * rotation;
    sum_translation += translation * translation;
    if (per_pose) {
      HandEyePoseResidual residual;
      residual.image = (*used)[i].image;
      residual.rotation_deg = rotation;
      residual.translation_mm = translation;
      const int first = problem.first_residual[i], count = problem.first_residual[i + 1] - first;
      residual.reprojection_rms_px = std::sqrt(r.segment(first, count).squaredNorm() / (count / 2));
      per_pose->push_back(residual);
    }
  }
  const double n = static_cast<double>(problem.world_from_flange.size());
  estimate.rotation_residual_deg = std::sqrt(sum_rotation / n);
  estimate.translation_residual_mm = std::sqrt(sum_translation / n);
}

}  // namespace

PoseDiversity assessPoseDiversity(const std::vector<Isometry3>& world_from_flange) {
  PoseDiversity diversity;
  diversity.pose_count = static_cast<int>(world_from_flange.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Vector3d min_t = Eigen::Vector3d::Constant(1e300), max_t = Eigen::Vector3d::Constant(-1e300);
  for (const auto& pose : world_from_flange) {
    min_t = min_t.cwiseMin(pose.translation());
    max_t = max_t.cwiseMax(pose.translation());
  }
  if (!world_from_flange.empty()) diversity.translation_range_mm = (max_t - min_t).norm();
  for (size_t i = 0; i < world_from_flange.size(); ++i) {
    for (size_t j = i + 1; j < world_from_flange.size(); ++j) {
      const Isometry3 motion = world_from_flange[i].inverse() * world_from_flange[j];
      const Eigen::AngleAxisd axis_angle(motion.rotation());
      const double angle_deg = radToDeg(std::abs(axis_angle.angle()));
      ++diversity.pair_count;
      diversity.max_rotation_deg = std::max(diversity.max_rotation_deg, angle_deg);
      if (angle_deg < kDegeneratePairDeg) {
        ++diversity.degenerate_pairs;
        continue;
      }
      const Eigen::Vector3d axis = axis_angle.axis();
      scatter += axis * axis.transpose();
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const Eigen::Vector3d values = eigen.eigenvalues();  // ascending
  if (values(2) > 0) diversity.axis_spread_deg = radToDeg(std::atan(std::sqrt(std::max(0.0, values(1)) / values(2))));
  const double degenerate_share =
      diversity.pair_count > 0 ? static_cast<double>(diversity.degenerate_pairs) / diversity.pair_count : 1.0;
  diversity.score = std::min(1.0, diversity.max_rotation_deg / 30.0) * std::min(1.0, diversity.axis_spread_deg / 20.0) *
                    std::min(1.0, diversity.pose_count / 10.0) * (1.0 - degenerate_share / 2.0);
  if (diversity.pose_count < 3) {
    diversity.warnings.push_back("only " + std::to_string(diversity.pose_count) +
                                 " poses: at least 3 are needed, 10-20 recommended");
  } else if (diversity.pose_count < 8) {
    diversity.warnings.push_back(std::to_string(diversity.pose_count) + " poses: 10-20 give a repeatable result");
  }
  if (diversity.pose_count >= 2 && diversity.max_rotation_deg < 15.0) {
    diversity.warnings.push_back("too little rotation: the largest rotation between two poses is " +
                                 fixed(diversity.max_rotation_deg, 1) + " deg (want 30 deg or more)");
  }
  if (diversity.pose_count >= 3 && diversity.axis_spread_deg < 10.0) {
    diversity.warnings.push_back("rotation axes are nearly parallel (spread " + fixed(diversity.axis_spread_deg, 1) +
                                 " deg): tilt the tool about at least two different axes");
  }
  if (diversity.degenerate_pairs > 0) {
    diversity.warnings.push_back(std::to_string(diversity.degenerate_pairs) + " of " +
                                 std::to_string(diversity.pair_count) + " pose pairs rotate by less than " +
                                 fixed(kDegeneratePairDeg, 0) + " deg and carry no rotation information (discarded)");
  }
  return diversity;
}

Result<HandEyeResult> calibrateHandEye(const PinholeCamera& camera, const BoardSpec& board,
                                       const std::vector<HandEyeSample>& samples, const HandEyeOptions& options) {
  if (Status status = camera.validate(); !status) return Status::error("camera: " + status.message());
  HandEyeResult result;
  std::vector<HandEyeSample> used;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].image_points.empty()) {
      result.skipped.push_back(sampleLabel(samples, i) + ": board not detected");
      continue;
    }
    const auto& ids = samples[i].point_ids;
    if (ids.empty() && static_cast<int>(samples[i].image_points.size()) != board.pointCount()) {
      return Status::error(sampleLabel(samples, i) + ": " + std::to_string(samples[i].image_points.size()) +
                           " image points, board " + board.toString() + " has " + std::to_string(board.pointCount()));
    }
    if (!ids.empty()) {
      // A partial view: as many ids as points, ascending board indices, enough of them and
      // not all on one line (else the board pose in that view is not determined).
      if (ids.size() != samples[i].image_points.size()) {
        return Status::error(sampleLabel(samples, i) + ": " + std::to_string(samples[i].image_points.size()) +
                             " image points but " + std::to_string(ids.size()) + " point ids");
      }
      for (size_t k = 0; k < ids.size(); ++k) {
        if (ids[k] < 0 || ids[k] >= board.pointCount() || (k > 0 && ids[k] <= ids[k - 1])) {
          return Status::error(sampleLabel(samples, i) + ": point id " + std::to_string(ids[k]) +
                               " is out of range or not ascending (board " + board.toString() + ", ids 0.." +
                               std::to_string(board.pointCount() - 1) + ")");
        }
      }
      if (static_cast<int>(ids.size()) < kMinPartialBoardPoints || boardPointsCollinear(board.objectPointsOf(ids))) {
        result.skipped.push_back(sampleLabel(samples, i) + ": only " + std::to_string(ids.size()) +
                                 " board points, or all on one line (at least " +
                                 std::to_string(kMinPartialBoardPoints) + " not on a line are needed)");
        continue;
      }
    }
    if (!isRotation(samples[i].world_from_flange.rotation(), 1e-6))
      return Status::error(sampleLabel(samples, i) + ": world_from_flange is not a rigid transform");
    used.push_back(samples[i]);
  }
  if (static_cast<int>(used.size()) < std::max(options.min_poses, 3)) {
    std::string message = "too few poses: " + std::to_string(used.size()) +
                          " samples with the board detected, at least " +
                          std::to_string(std::max(options.min_poses, 3)) + " are needed";
    for (const auto& s : result.skipped) message += "; " + s;
    return Status::error(message);
  }
  for (size_t i = 0; i < used.size(); ++i) {
    for (size_t j = i + 1; j < used.size(); ++j) {
      const Isometry3 motion = used[i].world_from_flange.inverse() * used[j].world_from_flange;
      if (rotationDistance(Eigen::Matrix3d::Identity(), motion.rotation()) < 1e-5 &&
          motion.translation().norm() < 1e-3) {
        return Status::error("identical robot poses: " + sampleLabel(used, i) + " and " + sampleLabel(used, j) +
                             " (a pair that does not move says nothing about F_T_C; remove one)");
      }
    }
  }
  std::vector<Isometry3> flange_poses;
  for (const auto& s : used) flange_poses.push_back(s.world_from_flange);
  result.diversity = assessPoseDiversity(flange_poses);

  // Board pose in each image.
  const cv::Mat k = camera.cameraMatrixCv(), d = camera.distortionCv();
  std::vector<Isometry3> camera_from_board;
  std::vector<cv::Mat> r_gripper, t_gripper, r_target, t_target;
  for (size_t i = 0; i < used.size(); ++i) {
    cv::Mat rvec, tvec;
    bool ok = false;
    const std::vector<cv::Point3f> object =
        used[i].point_ids.empty() ? board.objectPoints() : board.objectPointsOf(used[i].point_ids);
    try {
      ok = cv::solvePnP(object, used[i].image_points, k, d, rvec, tvec, false, cv::SOLVEPNP_IPPE);
      if (ok) cv::solvePnPRefineLM(object, used[i].image_points, k, d, rvec, tvec);
    } catch (const cv::Exception& e) {
      return Status::error(sampleLabel(used, i) + ": cv::solvePnP failed: " + e.msg);
    }
    if (!ok) return Status::error(sampleLabel(used, i) + ": cv::solvePnP found no board pose");
    cv::Mat rotation;
    cv::Rodrigues(rvec, rotation);
    Eigen::Matrix3d r;
    cv::cv2eigen(rotation, r);
    Isometry3 pose = Isometry3::Identity();
    pose.linear() = nearestRotation(r);
    pose.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    camera_from_board.push_back(pose);
    r_gripper.push_back(toCv(Eigen::Matrix3d(used[i].world_from_flange.rotation())));
    t_gripper.push_back(toCv(Eigen::Vector3d(used[i].world_from_flange.translation())));
    r_target.push_back(toCv(Eigen::Matrix3d(pose.rotation())));
    t_target.push_back(toCv(Eigen::Vector3d(pose.translation())));
  }

  Problem problem;
  problem.camera = &camera;
  problem.world_from_flange = flange_poses;
  const std::vector<Eigen::Vector3d> all_points = board.objectPointsEigen();
  problem.first_residual.push_back(0);
  for (const auto& s : used) {
    std::vector<Eigen::Vector3d> seen;
    if (s.point_ids.empty()) {
      seen = all_points;
    } else {
      for (int id : s.point_ids) seen.push_back(all_points[static_cast<size_t>(id)]);
    }
    problem.first_residual.push_back(problem.first_residual.back() + 2 * static_cast<int>(seen.size()));
    problem.objects.push_back(std::move(seen));
    problem.pixels.push_back(&s.image_points);
  }

  const std::vector<std::pair<cv::HandEyeCalibrationMethod, std::string>> methods = {
      {cv::CALIB_HAND_EYE_TSAI, "Tsai"},
      {cv::CALIB_HAND_EYE_PARK, "Park"},
      {cv::CALIB_HAND_EYE_HORAUD, "Horaud"},
      {cv::CALIB_HAND_EYE_ANDREFF, "Andreff"},
      {cv::CALIB_HAND_EYE_DANIILIDIS, "Daniilidis"}};
  const HandEyeEstimate* best = nullptr;
  for (const auto& [method, name] : methods) {
    HandEyeEstimate estimate;
    estimate.method = name;
    try {
      cv::Mat r_cam, t_cam;
      cv::calibrateHandEye(r_gripper, t_gripper, r_target, t_target, r_cam, t_cam, method);
      Eigen::Matrix3d r;
      Eigen::Vector3d t;
      cv::cv2eigen(r_cam, r);
      cv::cv2eigen(t_cam, t);
      if (!r.allFinite() || !t.allFinite() || !isRotation(r, 1e-3)) {
        estimate.failure = "no finite rotation (degenerate poses?)";
      } else {
        estimate.flange_from_camera = Isometry3::Identity();
        estimate.flange_from_camera.linear() = nearestRotation(r);
        estimate.flange_from_camera.translation() = t;
        std::vector<Isometry3> boards;
        for (size_t i = 0; i < used.size(); ++i)
          boards.push_back(flange_poses[i] * estimate.flange_from_camera * camera_from_board[i]);
        estimate.world_from_board = averagePose(boards);
        estimate.ok = true;
        scoreEstimate(problem, camera_from_board, estimate, nullptr, nullptr);
      }
    } catch (const cv::Exception& e) {
      estimate.failure = e.msg;
    }
    result.methods.push_back(estimate);
  }
  for (const auto& estimate : result.methods) {
    if (estimate.ok && (!best || estimate.reprojection_rms_px < best->reprojection_rms_px)) best = &estimate;
  }
  if (!best) return Status::error("every cv::calibrateHandEye method failed (degenerate poses?)");
  result.best_method = best->method;

  const Refinement refined = refine(problem, best->flange_from_camera, best->world_from_board, options.max_iterations);
  result.refined.method = "refined";
  result.refined.ok = true;
  result.refined.flange_from_camera = refined.flange_from_camera;
  result.refined.world_from_board = refined.world_from_board;
  scoreEstimate(problem, camera_from_board, result.refined, &result.per_pose, &used);
  result.refined_at_least_as_good = result.refined.reprojection_rms_px <= best->reprojection_rms_px + 1e-12;
  result.rotation_sigma_deg = radToDeg(std::sqrt(refined.covariance.block<3, 3>(0, 0).trace()));
  result.translation_sigma_mm = std::sqrt(refined.covariance.block<3, 3>(3, 3).trace());
  return result;
}

// ---- Samples file ----

Status writeHandEyeSamples(const std::filesystem::path& file, const HandEyeSampleSet& set) {
  return writeYamlFile(file, [&](cv::FileStorage& fs) -> Status {
    fs << "board" << set.board;
    fs << "sample_count" << static_cast<int>(set.samples.size());
    for (size_t i = 0; i < set.samples.size(); ++i) {
      const std::string prefix = "sample_" + std::to_string(i) + "_";
      const HandEyeSample& s = set.samples[i];
      fs << prefix + "image" << s.image;
      fs << prefix + "world_from_flange" << toCvMat(s.world_from_flange.matrix());
      if (!s.image_points.empty()) {
        cv::Mat points(static_cast<int>(s.image_points.size()), 2, CV_64F);
        for (size_t k = 0; k < s.image_points.size(); ++k) {
          points.at<double>(static_cast<int>(k), 0) = s.image_points[k].x;
          points.at<double>(static_cast<int>(k), 1) = s.image_points[k].y;
        }
        fs << prefix + "image_points" << points;
      }
      if (!s.point_ids.empty()) fs << prefix + "point_ids" << cv::Mat(cv::Mat(s.point_ids, true).t());
    }
    return Status::ok();
  });
}

Result<HandEyeSampleSet> readHandEyeSamples(const std::filesystem::path& file) {
  auto yaml = YamlReader::open(file);
  if (!yaml) return yaml.status();
  HandEyeSampleSet set;
  auto board = yaml->readOptionalString("board");
  if (!board) return board.status();
  if (board->has_value()) set.board = **board;
  auto count = yaml->readInt("sample_count");
  if (!count) return count.status();
  if (*count < 0) return yaml->error("sample_count", "must be >= 0", std::to_string(*count));
  for (int i = 0; i < *count; ++i) {
    const std::string prefix = "sample_" + std::to_string(i) + "_";
    HandEyeSample sample;
    auto image = yaml->readOptionalString(prefix + "image");
    if (!image) return image.status();
    if (image->has_value()) sample.image = **image;
    auto pose = yaml->readRigidTransform(prefix + "world_from_flange");
    if (!pose) return pose.status();
    sample.world_from_flange = *pose;
    if (yaml->has(prefix + "image_points")) {
      cv::Mat points;
      try {
        yaml->node(prefix + "image_points") >> points;
      } catch (const cv::Exception&) {
        return yaml->error(prefix + "image_points", "is not a matrix");
      }
      if (points.empty() || points.cols != 2 || points.channels() != 1)
        return yaml->error(prefix + "image_points", "must be an N x 2 matrix",
                           std::to_string(points.rows) + "x" + std::to_string(points.cols));
      points.convertTo(points, CV_64F);
      for (int r = 0; r < points.rows; ++r) {
        const double x = points.at<double>(r, 0), y = points.at<double>(r, 1);
        if (!std::isfinite(x) || !std::isfinite(y))
          return yaml->error(prefix + "image_points", "holds a non-finite value");
        sample.image_points.emplace_back(static_cast<float>(x), static_cast<float>(y));
      }
    }
    if (yaml->has(prefix + "point_ids")) {
      // Checked against the board when solving (the file may name no board).
      cv::Mat ids;
      try {
        yaml->node(prefix + "point_ids") >> ids;
      } catch (const cv::Exception&) {
        return yaml->error(prefix + "point_ids", "is not a matrix");
      }
      if (ids.empty() || ids.rows != 1 || ids.channels() != 1 || ids.depth() != CV_32S)
        return yaml->error(prefix + "point_ids", "must be a 1 x N integer matrix");
      if (ids.cols != static_cast<int>(sample.image_points.size())) {
        return yaml->error(
            prefix + "point_ids", "must hold one id per image point",
            std::to_string(ids.cols) + " ids, " + std::to_string(sample.image_points.size()) + " points");
      }
      sample.point_ids.assign(ids.ptr<int>(0), ids.ptr<int>(0) + ids.cols);
    }
    set.samples.push_back(std::move(sample));
  }
  return set;
}

// ---- Reports ----

namespace {

nlohmann::json poseJson(const Isometry3& pose) {
  const Eigen::Quaterniond q(pose.rotation());
  const Eigen::Vector3d t = pose.translation();
  return {{"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}, {"translation_mm", {t.x(), t.y(), t.z()}}};
}

nlohmann::json estimateJson(const HandEyeEstimate& e) {
  nlohmann::json j = {{"method", e.method}, {"ok", e.ok}};
  if (!e.ok) {
    j["failure"] = e.failure;
    return j;
  }
  j["flange_from_camera"] = poseJson(e.flange_from_camera);
  j["world_from_board"] = poseJson(e.world_from_board);
  j["reprojection_rms_px"] = e.reprojection_rms_px;
  j["rotation_residual_deg"] = e.rotation_residual_deg;
  j["translation_residual_mm"] = e.translation_residual_mm;
  return j;
}

}  // namespace

std::string handEyeReportJson(const HandEyeResult& result) {
  nlohmann::json j;
  j["kind"] = "handeye";
  j["methods"] = nlohmann::json::array();
  for (const auto& m : result.methods) j["methods"].push_back(estimateJson(m));
  j["refined"] = estimateJson(result.refined);
  j["best_opencv_method"] = result.best_method;
  j["refined_at_least_as_good_as_best"] = result.refined_at_least_as_good;
  j["rotation_sigma_deg"] = result.rotation_sigma_deg;
  j["translation_sigma_mm"] = result.translation_sigma_mm;
  j["per_pose"] = nlohmann::json::array();
  for (const auto& p : result.per_pose) {
    j["per_pose"].push_back({{"image", p.image},
                             {"rotation_deg", p.rotation_deg},
                             {"translation_mm", p.translation_mm},
                             {"reprojection_rms_px", p.reprojection_rms_px}});
  }
  const PoseDiversity& d = result.diversity;
  j["pose_diversity"] = {{"score", d.score},
                         {"poses", d.pose_count},
                         {"max_rotation_deg", d.max_rotation_deg},
                         {"axis_spread_deg", d.axis_spread_deg},
                         {"degenerate_pairs", d.degenerate_pairs},
                         {"translation_range_mm", d.translation_range_mm},
                         {"warnings", d.warnings}};
  j["skipped"] = result.skipped;
  return j.dump(2) + "\n";
}

std::string handEyeReportText(const HandEyeResult& result) {
  std::ostringstream out;
  out << "Hand-eye calibration (eye in hand, F_T_C): " << result.per_pose.size() << " poses\n";
  const PoseDiversity& d = result.diversity;
  out << "  pose diversity " << fixed(d.score, 2) << " (largest rotation " << fixed(d.max_rotation_deg, 1)
      << " deg, axis spread " << fixed(d.axis_spread_deg, 1) << " deg, " << d.degenerate_pairs
      << " degenerate pairs)\n";
  for (const auto& w : d.warnings) out << "  warning: " << w << "\n";
  out << "  method        reprojection   rotation   translation residuals\n";
  auto line = [&](const HandEyeEstimate& e) {
    out << "  " << std::left << std::setw(12) << e.method << std::right;
    if (!e.ok) {
      out << "  failed: " << e.failure << "\n";
      return;
    }
    out << "  " << fixed(e.reprojection_rms_px) << " px     " << fixed(e.rotation_residual_deg) << " deg  "
        << fixed(e.translation_residual_mm) << " mm\n";
  };
  for (const auto& m : result.methods) line(m);
  line(result.refined);
  out << "  refined vs best OpenCV method (" << result.best_method
      << "): " << (result.refined_at_least_as_good ? "at least as good (lower or equal reprojection error)" : "WORSE")
      << "\n";
  const Eigen::Vector3d t = result.refined.flange_from_camera.translation();
  out << "  F_T_C translation (" << fixed(t.x(), 2) << ", " << fixed(t.y(), 2) << ", " << fixed(t.z(), 2)
      << ") mm, 1-sigma " << fixed(result.translation_sigma_mm, 3) << " mm / " << fixed(result.rotation_sigma_deg, 4)
      << " deg\n";
  out << "  per pose (rotation deg, translation mm, reprojection px):\n";
  for (size_t i = 0; i < result.per_pose.size(); ++i) {
    const auto& p = result.per_pose[i];
    out << "    " << i << " " << p.image << "  " << fixed(p.rotation_deg, 4) << "  " << fixed(p.translation_mm, 3)
        << "  " << fixed(p.reprojection_rms_px) << "\n";
  }
  for (const auto& s : result.skipped) out << "  skipped: " << s << "\n";
  return out.str();
}

}  // namespace seampilot
