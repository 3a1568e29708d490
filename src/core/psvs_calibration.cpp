#include "seampilot/core/psvs_calibration.h"

#include <Eigen/Dense>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <sstream>

namespace seampilot {
namespace {

std::string fixed(double value, int digits = 3) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

}  // namespace

Result<PsvsCalibration> calibratePsvs(const BoardSpec& board, const std::vector<PsvsBoardPose>& poses,
                                      const IntrinsicsOptions& options) {
  std::vector<CalibrationView> left_views, right_views;
  std::vector<double> depths;
  std::vector<std::string> names;
  std::vector<std::string> skipped;
  for (const auto& pose : poses) {
    if (!(pose.board_depth_mm > 0) || !std::isfinite(pose.board_depth_mm)) {
      return Status::error("pose '" + pose.name + "': board depth must be > 0 mm (got " +
                           std::to_string(pose.board_depth_mm) + ")");
    }
    if (!pose.left_view.found || !pose.right_view.found) {
      skipped.push_back(pose.name);
      continue;
    }
    left_views.push_back({pose.name, pose.left_view});
    right_views.push_back({pose.name, pose.right_view});
    depths.push_back(pose.board_depth_mm);
    names.push_back(pose.name);
  }
  if (static_cast<int>(names.size()) < std::max(3, options.min_views)) {
    std::string message = "too few poses: the board was found in both views of " + std::to_string(names.size()) +
                          " of " + std::to_string(poses.size()) + " poses, at least " +
                          std::to_string(std::max(3, options.min_views)) + " are needed";
    for (const auto& s : skipped) message += "; not in both views: " + s;
    return Status::error(message);
  }
  auto left = calibrateIntrinsics(board, left_views, options);
  if (!left) return Status::error("left view: " + left.message());
  auto right = calibrateIntrinsics(board, right_views, options);
  if (!right) return Status::error("right view: " + right.message());

  PsvsCalibration result;
  result.left_view = *left;
  result.right_view = *right;
  PsvsParameters& p = result.parameters;
  p.image_width = left->camera.width;
  p.image_height = left->camera.height;
  p.a_u = 0.5 * (left->camera.fx + right->camera.fx);
  p.a_v = 0.5 * (left->camera.fy + right->camera.fy);
  p.v_0 = 0.5 * (left->camera.cy + right->camera.cy);
  p.u_l0 = left->camera.cx;
  p.u_r0 = right->camera.cx;
  result.a_u_disagreement_px = std::abs(left->camera.fx - right->camera.fx);
  result.a_v_disagreement_px = std::abs(left->camera.fy - right->camera.fy);
  result.v_0_disagreement_px = std::abs(left->camera.cy - right->camera.cy);

  // Board poses again with the shared a_u, a_v, v_0: a focal length that differs between the
  // two Zhang solutions scales the two depths differently and would go straight into l.
  const size_t n = names.size();
  std::vector<Eigen::Vector3d> left_t(n), right_t(n);
  for (int view = 0; view < 2; ++view) {
    const IntrinsicsCalibration& c = view == 0 ? *left : *right;
    cv::Mat k = (cv::Mat_<double>(3, 3) << p.a_u, 0, view == 0 ? p.u_l0 : p.u_r0, 0, p.a_v, p.v_0, 0, 0, 1);
    for (size_t i = 0; i < n; ++i) {
      cv::Mat rvec, tvec;
      const Eigen::Matrix3d r0 = c.camera_from_board[i].rotation();
      cv::Mat rotation(3, 3, CV_64F);
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) rotation.at<double>(row, col) = r0(row, col);
      cv::Rodrigues(rotation, rvec);
      const Eigen::Vector3d t0 = c.camera_from_board[i].translation();
      tvec = (cv::Mat_<double>(3, 1) << t0.x(), t0.y(), t0.z());
      // The view's own board points (a partial ChArUco view holds a subset).
      cv::solvePnP(board.objectPointsOf(c.point_ids[i]), c.image_points[i], k, c.camera.distortionCv(), rvec, tvec,
                   true, cv::SOLVEPNP_ITERATIVE);
      (view == 0 ? left_t : right_t)[i] = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    }
  }
  Eigen::MatrixXd a(3 * n, 3);
  Eigen::VectorXd y(3 * n);
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d& t_left = left_t[k];
    const Eigen::Vector3d& t_right = right_t[k];
    const auto row = static_cast<Eigen::Index>(3 * k);
    a.row(row) << 0.5, 0.0, 0.0;
    y(row) = t_right.z() - depths[k];
    a.row(row + 1) << 0.5, -1.0, 0.0;
    y(row + 1) = t_left.z() - depths[k];
    a.row(row + 2) << 1.0, 0.0, 1.0;
    y(row + 2) = t_left.x() - t_right.x();
  }
  const Eigen::Vector3d blm = a.colPivHouseholderQr().solve(y);
  p.b = blm(0);
  p.l = blm(1);
  p.m = blm(2);
  if (!(p.b > 0))
    return Status::error("the estimated baseline b = " + fixed(p.b) + " mm is not positive (check the depths)");
  if (Status status = p.validate(); !status) return Status::error("estimated parameters: " + status.message());
  const Eigen::VectorXd residual = a * blm - y;
  for (size_t k = 0; k < n; ++k) {
    PsvsPoseResidual r;
    r.name = names[k];
    r.b_equation_mm = residual(static_cast<Eigen::Index>(3 * k));
    r.l_equation_mm = residual(static_cast<Eigen::Index>(3 * k + 1));
    r.m_equation_mm = residual(static_cast<Eigen::Index>(3 * k + 2));
    r.view_rotation_deg =
        radToDeg(rotationDistance(left->camera_from_board[k].rotation(), right->camera_from_board[k].rotation()));
    r.y_offset_mm = left_t[k].y() - right_t[k].y();
    if (r.view_rotation_deg > 0.5) {
      result.warnings.push_back("pose '" + r.name + "': the two views see the board turned by " +
                                fixed(r.view_rotation_deg, 2) +
                                " deg from each other; the PSVS model assumes parallel virtual cameras (mirror "
                                "misalignment, or the board moved between the two images)");
    }
    result.poses.push_back(r);
  }
  if (result.a_u_disagreement_px > 0.01 * p.a_u) {
    result.warnings.push_back("a_u differs by " + fixed(result.a_u_disagreement_px, 1) +
                              " px between the views: the two light paths have different magnification");
  }
  return result;
}

std::string psvsReportJson(const PsvsCalibration& c) {
  const PsvsParameters& p = c.parameters;
  nlohmann::json j;
  j["kind"] = "psvs";
  j["parameters"] = {{"image_width", p.image_width},
                     {"image_height", p.image_height},
                     {"a_u", p.a_u},
                     {"a_v", p.a_v},
                     {"u_l0", p.u_l0},
                     {"u_r0", p.u_r0},
                     {"v_0", p.v_0},
                     {"b", p.b},
                     {"l", p.l},
                     {"m", p.m}};
  j["left_view_rms_px"] = c.left_view.rms_px;
  j["right_view_rms_px"] = c.right_view.rms_px;
  j["a_u_disagreement_px"] = c.a_u_disagreement_px;
  j["a_v_disagreement_px"] = c.a_v_disagreement_px;
  j["v_0_disagreement_px"] = c.v_0_disagreement_px;
  j["poses"] = nlohmann::json::array();
  for (const auto& r : c.poses) {
    j["poses"].push_back({{"name", r.name},
                          {"b_equation_mm", r.b_equation_mm},
                          {"l_equation_mm", r.l_equation_mm},
                          {"m_equation_mm", r.m_equation_mm},
                          {"view_rotation_deg", r.view_rotation_deg},
                          {"y_offset_mm", r.y_offset_mm}});
  }
  j["warnings"] = c.warnings;
  return j.dump(2) + "\n";
}

std::string psvsReportText(const PsvsCalibration& c) {
  const PsvsParameters& p = c.parameters;
  std::ostringstream out;
  out << "PSVS calibration: " << c.poses.size() << " board poses\n";
  out << "  a_u " << fixed(p.a_u, 2) << "  a_v " << fixed(p.a_v, 2) << "  u_l0 " << fixed(p.u_l0, 2) << "  u_r0 "
      << fixed(p.u_r0, 2) << "  v_0 " << fixed(p.v_0, 2) << " px\n";
  out << "  b " << fixed(p.b, 3) << "  l " << fixed(p.l, 3) << "  m " << fixed(p.m, 3) << " mm\n";
  out << "  view RMS: left " << fixed(c.left_view.rms_px) << " px, right " << fixed(c.right_view.rms_px) << " px\n";
  out << "  per pose residuals (b, l, m equations in mm; view rotation deg):\n";
  for (const auto& r : c.poses) {
    out << "    " << r.name << "  " << fixed(r.b_equation_mm) << "  " << fixed(r.l_equation_mm) << "  "
        << fixed(r.m_equation_mm) << "  " << fixed(r.view_rotation_deg, 3) << "\n";
  }
  for (const auto& w : c.warnings) out << "  warning: " << w << "\n";
  return out.str();
}

}  // namespace seampilot
