// `seampilot-cli disparity`: a dense disparity image of a stereo pair (issue 7 §7): our
// Birchfield-Tomasi DP or OpenCV's StereoSGBM, written as a 16-bit PNG of disparity x 16
// (0 = unknown) as OpenCV's matchers return it. With --rig the pair is rectified first.
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <ostream>
#include <string>

#include "commands.h"
#include "seampilot/core/atomic_file.h"
#include "seampilot/core/disparity.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/rectification.h"
#include "seampilot/core/rig_io.h"

namespace seampilot::cli {
namespace {

struct DisparityArguments {
  std::string left, right, rig, method = "bt", out, colour;
  BtStereoParameters bt;
  int sgbm_block = 5;
  bool no_fill = false;
};

Status writePng(const std::string& path, const cv::Mat& image) {
  return writeFileAtomically(path, [&](const std::filesystem::path& temporary) {
    try {
      if (!cv::imwrite(temporary.string(), image)) return Status::error("cv::imwrite failed");
    } catch (const cv::Exception& error) {
      return Status::error(std::string("cv::imwrite: ") + error.what());
    }
    return Status::ok();
  });
}

Status runDisparity(DisparityArguments a, std::ostream& out) {
  const DisparityMethod method = disparityMethodFromString(a.method).value();  // CLI11 checked the name
  a.bt.fill_occlusions = !a.no_fill;
  if (Status status = a.bt.validate(); !status) throw UsageError(status.message());
  SgbmParameters sgbm;
  sgbm.block_size = a.sgbm_block;
  if (Status status = sgbm.validate(); !status) throw UsageError(status.message());

  auto left_file = readImageFile(a.left, cv::IMREAD_GRAYSCALE);
  if (!left_file) return left_file.status();
  auto right_file = readImageFile(a.right, cv::IMREAD_GRAYSCALE);
  if (!right_file) return right_file.status();
  cv::Mat left = *left_file, right = *right_file;
  if (left.size() != right.size()) {
    return Status::error(detail::concat(a.left, " is ", left.cols, "x", left.rows, " but ", a.right, " is ", right.cols,
                                        "x", right.rows));
  }
  std::optional<StereoRectification> rectification;
  if (!a.rig.empty()) {
    Result<StereoRig> rig = readStereoRig(a.rig);
    if (!rig) return rig.status();
    if (rig->left.width == 0 && rig->left.height == 0) {
      for (PinholeCamera* camera : {&rig->left, &rig->right}) {
        camera->width = left.cols;
        camera->height = left.rows;
      }
    }
    if (Status status = rig->validate(); !status) return Status::error(a.rig + ": " + status.message());
    const StereoRectifier rectifier(*rig);
    Result<RectifiedPair> pair = rectifier.rectify(left, right);
    if (!pair) return pair.status();
    left = pair->left;
    right = pair->right;
    rectification = pair->rectification;
  }

  const std::unique_ptr<DisparityMatcher> matcher =
      method == DisparityMethod::kBirchfieldTomasi ? makeBtMatcher(a.bt) : makeSgbmMatcher(a.bt.max_disparity, sgbm);
  const cv::Mat disparity = matcher->compute(left, right);
  if (Status status = writePng(a.out, disparity); !status) return status;
  if (!a.colour.empty()) {
    if (Status status = writePng(a.colour, colourizeDisparity(disparity, a.bt.max_disparity)); !status) return status;
  }
  const int known = cv::countNonZero(disparity);
  out << "disparity: " << toString(method) << " " << disparity.cols << "x" << disparity.rows << ", disparities 0.."
      << a.bt.max_disparity << (rectification ? ", rectified" : "") << ", "
      << detail::concat(int(1000.0 * known / double(disparity.total()) + 0.5) / 10.0) << " % estimated\n";
  const int side = std::max(8, std::min(disparity.cols, disparity.rows) / 10);
  const cv::Rect centre(disparity.cols / 2 - side / 2, disparity.rows / 2 - side / 2, side, side);
  if (const std::optional<double> median = medianDisparity(disparity, centre)) {
    out << "disparity: " << *median << " px at the centre";
    if (rectification && *median > 0) {
      // Rectified: Z = f B / d with f = P1(0,0), B = -P2(0,3) / P2(0,0).
      const double f = rectification->P1.at<double>(0, 0);
      const double baseline = -rectification->P2.at<double>(0, 3) / rectification->P2.at<double>(0, 0);
      out << ", distance " << f * std::abs(baseline) / *median << " mm";
    }
    out << "\n";
  }
  out << "disparity: wrote " << a.out << " (16-bit PNG, disparity x 16, 0 = unknown)\n";
  return Status::ok();
}

}  // namespace

void addDisparityCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<DisparityArguments>();
  DisparityArguments& a = *args;
  CLI::App* command = app.add_subcommand(
      "disparity",
      "Dense disparity of a stereo pair (left image as reference): Birchfield-Tomasi dynamic programming (bt) or "
      "OpenCV StereoSGBM (sgbm). Writes a 16-bit PNG of disparity x 16, 0 = unknown. With --rig the pair is "
      "rectified first. See docs/pilot.md.");
  command->add_option("--left", a.left, "left image")->required();
  command->add_option("--right", a.right, "right image")->required();
  command->add_option("--rig", a.rig, "folder with intrinsics.yml + extrinsics.yml: rectify the pair first");
  command->add_option("--method", a.method, "bt or sgbm")->check(CLI::IsMember({"bt", "sgbm"}))->capture_default_str();
  command->add_option("--max-disparity", a.bt.max_disparity, "largest disparity searched (px, inclusive)")
      ->capture_default_str();
  command->add_option("--occlusion-penalty", a.bt.occlusion_penalty, "BT: per occlusion, grey levels")
      ->capture_default_str();
  command->add_option("--match-reward", a.bt.match_reward, "BT: per matched pixel, grey levels")->capture_default_str();
  command
      ->add_option("--reliability-threshold", a.bt.reliability_threshold,
                   "BT: vertical run length (px) that makes a disparity reliable")
      ->capture_default_str();
  command
      ->add_option("--reliability-buffer-factor", a.bt.reliability_buffer_factor,
                   "BT: % of a reliable run's length that protects a neighbouring run from it")
      ->capture_default_str();
  command->add_option("--cost-window", a.bt.cost_window, "BT extension: dissimilarity box 1, 3 or 5")
      ->capture_default_str();
  command->add_option("--slant-penalty", a.bt.slant_penalty, "BT extension: cost of a +-1 disparity step")
      ->capture_default_str();
  command->add_option("--median", a.bt.median_size, "BT: median filter 0, 3 or 5")->capture_default_str();
  command->add_flag("--left-right-check", a.bt.left_right_check,
                    "BT: a second pass with the right image as reference; unconfirmed matches are unknown "
                    "(or filled as occlusions). Twice the time");
  command->add_flag("--no-fill", a.no_fill, "BT: leave occluded pixels unknown (0) instead of filling them");
  command->add_option("--threads", a.bt.threads, "BT: row bands run in parallel (0 = all cores, 1 = one thread)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  command->add_option("--sgbm-block", a.sgbm_block, "SGBM block size (odd)")->capture_default_str();
  command->add_option("--out", a.out, "16-bit PNG to write")->required();
  command->add_option("--colour", a.colour, "also a colour-mapped PNG for display");
  command->callback([&action, args] { action = [args](std::ostream& out) { return runDisparity(*args, out); }; });
}

}  // namespace seampilot::cli
