#include "seampilot/core/pipeline.h"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.h"

namespace seampilot {
namespace {

// A pipeline of one step.
Pipeline single(const std::string& op, std::map<std::string, double> params = {}, std::string image = {}) {
  return Pipeline({PipelineStep{op, std::move(params), std::move(image)}});
}

// Runs `pipeline` on `input` and returns the last output (fails the test on error).
cv::Mat runLast(const Pipeline& pipeline, const cv::Mat& input, const RunOptions& options = {}) {
  Result<std::vector<cv::Mat>> outputs = pipeline.run(input, options);
  EXPECT_TRUE(outputs.isOk()) << outputs.message();
  if (!outputs) return {};
  EXPECT_EQ(outputs->size(), pipeline.steps.size() + 1);
  return outputs->back();
}

// rows x cols grey image: `low` left of column `step_column`, `high` from it on.
cv::Mat verticalStep(int rows, int cols, int step_column, int low, int high) {
  cv::Mat image(rows, cols, CV_8UC1, cv::Scalar(low));
  image.colRange(step_column, cols).setTo(high);
  return image;
}

// Column indices holding `value` in row `row`.
std::vector<int> columnsWith(const cv::Mat& image, int row, int value) {
  std::vector<int> columns;
  for (int x = 0; x < image.cols; ++x) {
    if (image.at<uchar>(row, x) == value) columns.push_back(x);
  }
  return columns;
}

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void writeText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

int count8Neighbours(const cv::Mat& binary, int y, int x) {
  int count = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if ((dx != 0 || dy != 0) && y + dy >= 0 && y + dy < binary.rows && x + dx >= 0 && x + dx < binary.cols &&
          binary.at<uchar>(y + dy, x + dx) != 0) {
        ++count;
      }
    }
  }
  return count;
}

int connectedComponents8(const cv::Mat& binary) {
  cv::Mat labels;
  return cv::connectedComponents(binary, labels, 8) - 1;  // minus the background
}

bool hasFull2x2Block(const cv::Mat& binary) {
  for (int y = 0; y + 1 < binary.rows; ++y) {
    for (int x = 0; x + 1 < binary.cols; ++x) {
      if (binary.at<uchar>(y, x) && binary.at<uchar>(y + 1, x) && binary.at<uchar>(y, x + 1) &&
          binary.at<uchar>(y + 1, x + 1)) {
        return true;
      }
    }
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// Ops on synthetic images with known answers

TEST(PipelineOps, GrayscaleUsesOpenCvWeightsAndKeepsGrey) {
  const cv::Mat colour(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));  // B, G, R
  const cv::Mat grey = runLast(single("grayscale"), colour);
  ASSERT_EQ(grey.type(), CV_8UC1);
  // 0.114 B + 0.587 G + 0.299 R = 21.85
  EXPECT_EQ(cv::countNonZero(grey != 22), 0);
  const cv::Mat already(3, 3, CV_8UC1, cv::Scalar(7));
  EXPECT_EQ(cv::countNonZero(runLast(single("grayscale"), already) != 7), 0);
}

TEST(PipelineOps, ChannelSeparatesColourPlanes) {
  const cv::Mat colour(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));
  for (int index = 0; index < 3; ++index) {
    const cv::Mat plane = runLast(single("channel", {{"index", index}}), colour);
    ASSERT_EQ(plane.type(), CV_8UC1);
    EXPECT_EQ(cv::countNonZero(plane != 10 * (index + 1)), 0) << "index " << index;
  }
  const cv::Mat grey(3, 3, CV_8UC1, cv::Scalar(9));
  EXPECT_EQ(cv::countNonZero(runLast(single("channel"), grey) != 9), 0);
  const Result<std::vector<cv::Mat>> bad = single("channel", {{"index", 1}}).run(grey);
  ASSERT_FALSE(bad.isOk());
  EXPECT_EQ(bad.message(), "step 1 (channel): index = 1 but the image has 1 channel");
}

TEST(PipelineOps, MeanSpreadsAnImpulseOverItsWindow) {
  cv::Mat impulse = cv::Mat::zeros(9, 9, CV_8UC1);
  impulse.at<uchar>(4, 4) = 90;
  const cv::Mat mean = runLast(single("mean", {{"ksize", 3}}), impulse);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 9; ++x) {
      const int expected = (std::abs(y - 4) <= 1 && std::abs(x - 4) <= 1) ? 10 : 0;
      EXPECT_EQ(mean.at<uchar>(y, x), expected) << y << "," << x;
    }
  }
  // A large window takes OpenCV's box filter: a constant image stays constant.
  const cv::Mat flat(20, 20, CV_8UC1, cv::Scalar(77));
  EXPECT_EQ(cv::countNonZero(runLast(single("mean", {{"ksize", 11}}), flat) != 77), 0);
}

TEST(PipelineOps, MedianRemovesSaltAndKeepsEdges) {
  cv::Mat image = verticalStep(9, 12, 6, 20, 200);
  image.at<uchar>(4, 2) = 255;  // salt on the dark side
  const cv::Mat median = runLast(single("median", {{"ksize", 3}}), image);
  EXPECT_EQ(cv::countNonZero(median != verticalStep(9, 12, 6, 20, 200)), 0);
}

TEST(PipelineOps, GaussianIsSymmetricAndPreservesConstants) {
  cv::Mat impulse = cv::Mat::zeros(11, 11, CV_8UC1);
  impulse.at<uchar>(5, 5) = 255;
  const cv::Mat blurred = runLast(single("gaussian", {{"ksize", 5}, {"sigma", 1.0}}), impulse);
  EXPECT_GT(blurred.at<uchar>(5, 5), blurred.at<uchar>(5, 6));
  EXPECT_EQ(blurred.at<uchar>(5, 4), blurred.at<uchar>(5, 6));
  EXPECT_EQ(blurred.at<uchar>(4, 5), blurred.at<uchar>(6, 5));
  EXPECT_EQ(blurred.at<uchar>(0, 0), 0);  // outside the 5x5 window
  const cv::Mat flat(10, 10, CV_8UC1, cv::Scalar(123));
  EXPECT_EQ(cv::countNonZero(runLast(single("gaussian", {{"ksize", 0}, {"sigma", 2.0}}), flat) != 123), 0);
}

TEST(PipelineOps, EqualizeSpreadsTwoLevelsToTheExtremes) {
  const cv::Mat image = verticalStep(8, 8, 4, 10, 200);
  const cv::Mat equalized = runLast(single("equalize"), image);
  EXPECT_EQ(cv::countNonZero(equalized != verticalStep(8, 8, 4, 0, 255)), 0);
}

TEST(PipelineOps, ThresholdCountsOnARamp) {
  cv::Mat ramp(3, 256, CV_8UC1);
  for (int x = 0; x < 256; ++x) ramp.col(x).setTo(x);
  const cv::Mat binary = runLast(single("threshold", {{"T", 175}}), ramp);
  EXPECT_TRUE(isBinaryImage(binary));
  EXPECT_EQ(cv::countNonZero(binary), 3 * 80);  // 176..255
  EXPECT_EQ(cv::countNonZero(runLast(single("threshold", {{"T", 175}, {"invert", 1}}), ramp)), 3 * 176);
  EXPECT_EQ(cv::countNonZero(runLast(single("threshold", {{"T", 175.5}}), ramp)), 3 * 80);
  EXPECT_EQ(cv::countNonZero(runLast(single("threshold"), ramp)), 3 * 127);  // default T = 128
}

TEST(PipelineOps, OtsuSplitsTwoModes) {
  cv::Mat image(10, 10, CV_8UC1, cv::Scalar(50));
  image(cv::Rect(0, 0, 10, 3)).setTo(200);
  EXPECT_EQ(cv::countNonZero(runLast(single("otsu"), image)), 30);
  EXPECT_EQ(cv::countNonZero(runLast(single("otsu", {{"invert", 1}}), image)), 70);
}

TEST(PipelineOps, AdaptiveComparesWithTheLocalMean) {
  const cv::Mat flat(15, 15, CV_8UC1, cv::Scalar(100));
  EXPECT_EQ(cv::countNonZero(runLast(single("adaptive", {{"block", 5}, {"C", 2}}), flat)), 15 * 15);
  EXPECT_EQ(cv::countNonZero(runLast(single("adaptive", {{"block", 5}, {"C", -2}}), flat)), 0);
  cv::Mat spot(15, 15, CV_8UC1, cv::Scalar(100));
  spot.at<uchar>(7, 7) = 150;
  const cv::Mat binary = runLast(single("adaptive", {{"block", 5}, {"C", -10}}), spot);
  EXPECT_EQ(cv::countNonZero(binary), 1);
  EXPECT_EQ(binary.at<uchar>(7, 7), 255);
}

TEST(PipelineOps, RobertsOnAStepRespondsOnThePixelBeforeIt) {
  const cv::Mat image = verticalStep(6, 16, 8, 0, 50);
  const cv::Mat magnitude = runLast(single("roberts"), image);
  for (int y = 0; y < 6; ++y) {
    EXPECT_EQ(columnsWith(magnitude, y, 100), std::vector<int>{7}) << "row " << y;  // |Gx| + |Gy| = 2h
  }
  EXPECT_EQ(cv::countNonZero(magnitude), 6);
  const cv::Mat binary = runLast(single("roberts", {{"T", 50}}), image);
  EXPECT_TRUE(isBinaryImage(binary));
  EXPECT_EQ(cv::countNonZero(binary), 6);
  EXPECT_EQ(cv::countNonZero(runLast(single("roberts", {{"T", 100}}), image)), 0);  // strictly greater
  // Horizontal step: the row before it.
  cv::Mat transposed;
  cv::transpose(image, transposed);
  const cv::Mat rows_magnitude = runLast(single("roberts"), transposed);
  EXPECT_EQ(cv::countNonZero(rows_magnitude.row(7) == 100), 6);
  EXPECT_EQ(cv::countNonZero(rows_magnitude), 6);
  // A tall step saturates.
  EXPECT_EQ(cv::countNonZero(runLast(single("roberts"), verticalStep(6, 16, 8, 0, 200)) == 255), 6);
}

TEST(PipelineOps, SobelAndPrewittUseTheUnscaledKernels) {
  const cv::Mat image = verticalStep(8, 16, 8, 0, 50);
  const std::vector<std::pair<PipelineStep, int>> cases = {
      {{"sobel", {}, ""}, 200}, {{"sobel", {{"ksize", 1}}, ""}, 50}, {{"prewitt", {}, ""}, 150}};
  for (const auto& [step, expected] : cases) {
    const cv::Mat magnitude = runLast(Pipeline({step}), image);
    for (int y = 0; y < 8; ++y) {
      EXPECT_EQ(columnsWith(magnitude, y, expected), (std::vector<int>{7, 8})) << step.op << " row " << y;
    }
    EXPECT_EQ(cv::countNonZero(magnitude), 16) << step.op;
  }
  for (int ksize : {5, 7}) {  // wider apertures saturate on ksize - 1 columns around the step
    const cv::Mat magnitude = runLast(single("sobel", {{"ksize", ksize}}), image);
    EXPECT_EQ(cv::countNonZero(magnitude == 255), 8 * (ksize - 1)) << ksize;
    EXPECT_EQ(cv::countNonZero(magnitude.colRange(8 - ksize / 2, 8 + ksize / 2) != 255), 0) << ksize;
  }
  const cv::Mat binary = runLast(single("sobel", {{"T", 150}}), image);
  EXPECT_TRUE(isBinaryImage(binary));
  EXPECT_EQ(cv::countNonZero(binary), 16);
}

TEST(PipelineOps, LaplacianRespondsOnBothSidesOfAStep) {
  const cv::Mat image = verticalStep(5, 16, 8, 0, 50);
  const cv::Mat magnitude = runLast(single("laplacian"), image);
  for (int y = 0; y < 5; ++y) EXPECT_EQ(columnsWith(magnitude, y, 50), (std::vector<int>{7, 8}));
  EXPECT_EQ(cv::countNonZero(magnitude), 10);
  const cv::Mat wide = runLast(single("laplacian", {{"ksize", 3}}), image);
  for (int y = 0; y < 5; ++y) EXPECT_EQ(columnsWith(wide, y, 200), (std::vector<int>{7, 8}));
}

TEST(PipelineOps, EdgeOpsKeepABinaryImageBinary) {
  cv::Mat binary = cv::Mat::zeros(40, 40, CV_8UC1);
  cv::circle(binary, cv::Point(20, 20), 12, cv::Scalar(255), cv::FILLED, cv::LINE_8);
  cv::line(binary, cv::Point(2, 37), cv::Point(37, 30), cv::Scalar(255), 1, cv::LINE_8);
  for (const std::string op :
       {"roberts", "sobel", "prewitt", "laplacian", "dilate", "erode", "open", "close", "thin", "invert"}) {
    const cv::Mat out = runLast(single(op), binary);
    EXPECT_TRUE(isBinaryImage(out)) << op;
    EXPECT_GT(cv::countNonZero(out), 20) << op;
  }
  for (int ksize : {1, 5, 7}) EXPECT_TRUE(isBinaryImage(runLast(single("sobel", {{"ksize", ksize}}), binary)));
}

TEST(PipelineOps, LogMarksOneZeroCrossingPerRowOfAStep) {
  const cv::Mat image = verticalStep(40, 64, 32, 20, 220);
  const cv::Mat edges = runLast(single("log", {{"sigma", 2.0}, {"T", 20}}), image);
  ASSERT_TRUE(isBinaryImage(edges));
  for (int y = 0; y < 40; ++y) {
    const std::vector<int> columns = columnsWith(edges, y, 255);
    ASSERT_EQ(columns.size(), 1u) << "row " << y;
    EXPECT_TRUE(columns[0] == 31 || columns[0] == 32) << "row " << y << " column " << columns[0];
  }
  // The contrast is 200: a higher T keeps nothing, and a flat image has no crossing.
  EXPECT_EQ(cv::countNonZero(runLast(single("log", {{"T", 230}}), image)), 0);
  EXPECT_EQ(cv::countNonZero(runLast(single("log"), cv::Mat(30, 30, CV_8UC1, cv::Scalar(90)))), 0);
}

TEST(PipelineOps, LogTracesADiskAsAClosedContourOnItsRim) {
  cv::Mat image(80, 80, CV_8UC1, cv::Scalar(30));
  cv::circle(image, cv::Point(40, 40), 20, cv::Scalar(200), cv::FILLED, cv::LINE_AA);
  const cv::Mat edges = runLast(single("log", {{"sigma", 1.5}}), image);
  ASSERT_GT(cv::countNonZero(edges), 100);
  EXPECT_EQ(connectedComponents8(edges), 1);
  for (int y = 0; y < 80; ++y) {
    for (int x = 0; x < 80; ++x) {
      if (edges.at<uchar>(y, x)) {
        EXPECT_NEAR(std::hypot(x - 40, y - 40), 20.0, 1.5) << x << "," << y;
      }
    }
  }
}

TEST(PipelineOps, CannyGivesAOnePixelLineOnAStep) {
  const cv::Mat image = verticalStep(20, 30, 15, 0, 200);
  const cv::Mat edges = runLast(single("canny", {{"low", 50}, {"high", 150}}), image);
  ASSERT_TRUE(isBinaryImage(edges));
  for (int y = 1; y < 19; ++y) {
    const std::vector<int> columns = columnsWith(edges, y, 255);
    ASSERT_EQ(columns.size(), 1u) << "row " << y;
    EXPECT_TRUE(columns[0] == 14 || columns[0] == 15);
  }
  EXPECT_EQ(cv::countNonZero(runLast(single("canny", {{"low", 900}, {"high", 1000}}), image)), 0);
}

TEST(PipelineOps, MorphologyGrowsShrinksOpensAndCloses) {
  cv::Mat dot = cv::Mat::zeros(15, 15, CV_8UC1);
  dot.at<uchar>(7, 7) = 255;
  EXPECT_EQ(cv::countNonZero(runLast(single("dilate"), dot)), 9);
  EXPECT_EQ(cv::countNonZero(runLast(single("dilate", {{"ksize", 5}}), dot)), 25);
  EXPECT_EQ(cv::countNonZero(runLast(single("dilate", {{"iterations", 2}}), dot)), 25);

  cv::Mat block = cv::Mat::zeros(15, 15, CV_8UC1);
  block(cv::Rect(5, 5, 5, 5)).setTo(255);
  EXPECT_EQ(cv::countNonZero(runLast(single("erode"), block)), 9);

  cv::Mat block_and_dot = block.clone();
  block_and_dot.at<uchar>(1, 1) = 255;
  const cv::Mat opened = runLast(single("open"), block_and_dot);
  EXPECT_EQ(cv::countNonZero(opened != block), 0);

  cv::Mat holed = block.clone();
  holed.at<uchar>(7, 7) = 0;
  EXPECT_EQ(cv::countNonZero(runLast(single("close"), holed) != block), 0);
}

TEST(PipelineOps, ThinMakesOnePixelLines) {
  cv::Mat bar = cv::Mat::zeros(30, 60, CV_8UC1);
  bar(cv::Rect(5, 11, 50, 7)).setTo(255);
  const cv::Mat thin = runLast(single("thin"), bar);
  ASSERT_TRUE(isBinaryImage(thin));
  EXPECT_EQ(connectedComponents8(thin), 1);
  for (int x = 12; x < 48; ++x) {  // away from the ends the skeleton is one row
    EXPECT_EQ(cv::countNonZero(thin.col(x)), 1) << "column " << x;
    EXPECT_EQ(thin.at<uchar>(14, x), 255) << "column " << x;  // on the bar's middle row
  }

  cv::Mat ring = cv::Mat::zeros(60, 60, CV_8UC1);
  cv::circle(ring, cv::Point(30, 30), 20, cv::Scalar(255), 6);
  const cv::Mat thin_ring = runLast(single("thin"), ring);
  EXPECT_EQ(connectedComponents8(thin_ring), 1);
  EXPECT_FALSE(hasFull2x2Block(thin_ring));
  int pixels = 0;
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 60; ++x) {
      if (!thin_ring.at<uchar>(y, x)) continue;
      ++pixels;
      EXPECT_EQ(ring.at<uchar>(y, x), 255);  // inside the original
      EXPECT_GE(count8Neighbours(thin_ring, y, x), 2) << "a closed ring has no end at " << x << "," << y;
      EXPECT_NEAR(std::hypot(x - 30, y - 30), 20.0, 2.0);
    }
  }
  EXPECT_GT(pixels, 100);

  // A shape on the image border thins too (the image is padded with background).
  cv::Mat edge_bar = cv::Mat::zeros(20, 20, CV_8UC1);
  edge_bar(cv::Rect(0, 0, 20, 5)).setTo(255);
  const cv::Mat thin_edge = runLast(single("thin"), edge_bar);
  EXPECT_LE(cv::countNonZero(thin_edge.col(10)), 1);
}

// Zhang & Suen (1984) as published: every pixel of the image examined in each
// sub-iteration, deletions applied after it, until a whole iteration deletes nothing.
cv::Mat textbookZhangSuen(const cv::Mat& binary) {
  cv::Mat1b image = cv::Mat1b::zeros(binary.rows + 2, binary.cols + 2);
  binary.copyTo(image(cv::Rect(1, 1, binary.cols, binary.rows)));
  image.setTo(1, image);
  bool changed = true;
  while (changed) {
    changed = false;
    for (int iteration = 0; iteration < 2; ++iteration) {
      cv::Mat1b marker = cv::Mat1b::zeros(image.size());
      for (int y = 1; y + 1 < image.rows; ++y) {
        for (int x = 1; x + 1 < image.cols; ++x) {
          if (!image(y, x)) continue;
          const int p2 = image(y - 1, x), p3 = image(y - 1, x + 1), p4 = image(y, x + 1), p5 = image(y + 1, x + 1);
          const int p6 = image(y + 1, x), p7 = image(y + 1, x - 1), p8 = image(y, x - 1), p9 = image(y - 1, x - 1);
          const int b = p2 + p3 + p4 + p5 + p6 + p7 + p8 + p9;
          const int a = (!p2 && p3) + (!p3 && p4) + (!p4 && p5) + (!p5 && p6) + (!p6 && p7) + (!p7 && p8) +
                        (!p8 && p9) + (!p9 && p2);
          const bool first =
              iteration == 0 ? p2 * p4 * p6 == 0 && p4 * p6 * p8 == 0 : p2 * p4 * p8 == 0 && p2 * p6 * p8 == 0;
          if (a == 1 && b >= 2 && b <= 6 && first) marker(y, x) = 1;
        }
      }
      if (cv::countNonZero(marker) > 0) changed = true;
      image.setTo(0, marker);
    }
  }
  cv::Mat out = image(cv::Rect(1, 1, binary.cols, binary.rows)) * 255;
  return out;
}

TEST(PipelineOps, ThinIsTheTextbookZhangSuen) {
  // Random blobs of every size and density, and an Otsu-binarized textured scene.
  cv::RNG rng(20261220);
  std::vector<cv::Mat> inputs;
  for (int trial = 0; trial < 12; ++trial) {
    cv::Mat noise(80 + trial * 7, 90 + trial * 5, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.0 + 0.4 * trial);
    cv::Mat binary;
    cv::threshold(noise, binary, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    inputs.push_back(binary);
  }
  cv::Mat shapes = cv::Mat::zeros(200, 240, CV_8UC1);
  cv::circle(shapes, {60, 60}, 40, cv::Scalar(255), -1);
  cv::rectangle(shapes, cv::Rect(120, 20, 100, 30), cv::Scalar(255), -1);
  cv::line(shapes, {10, 190}, {230, 120}, cv::Scalar(255), 9);
  cv::ellipse(shapes, {170, 140}, {50, 25}, 30, 0, 360, cv::Scalar(255), 7);
  inputs.push_back(shapes);
  // Widths on either side of the 64-pixel words the thinning works in, a single row and
  // column, and an image that is all foreground.
  for (const cv::Size size : {cv::Size(63, 40), cv::Size(64, 40), cv::Size(65, 40), cv::Size(128, 30),
                              cv::Size(129, 30), cv::Size(200, 1), cv::Size(1, 50), cv::Size(7, 3)}) {
    cv::Mat noise(size, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
    cv::Mat binary;
    cv::threshold(noise, binary, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    inputs.push_back(binary);
  }
  inputs.push_back(cv::Mat(70, 130, CV_8UC1, cv::Scalar(255)));
  for (size_t i = 0; i < inputs.size(); ++i) {
    const cv::Mat expected = textbookZhangSuen(inputs[i]);
    const cv::Mat thin = runLast(single("thin"), inputs[i]);
    ASSERT_GT(cv::countNonZero(expected), 0) << "input " << i;
    EXPECT_EQ(cv::countNonZero(thin != expected), 0) << "input " << i;
  }
  // The seam graph thins masks itself: any nonzero value is foreground there.
  cv::Mat grey_levels = cv::Mat::zeros(60, 140, CV_8UC1);
  cv::rectangle(grey_levels, cv::Rect(0, 0, 140, 12), cv::Scalar(1), -1);
  cv::rectangle(grey_levels, cv::Rect(60, 0, 10, 60), cv::Scalar(128), -1);
  cv::circle(grey_levels, {110, 40}, 15, cv::Scalar(37), -1);
  cv::Mat thin;
  zhangSuenThin(grey_levels, thin);
  EXPECT_EQ(cv::countNonZero(thin != textbookZhangSuen(grey_levels)), 0);
}

TEST(PipelineOps, ThinRefusesANonBinaryInput) {
  const cv::Mat grey(10, 10, CV_8UC1, cv::Scalar(100));
  Pipeline pipeline({{"gaussian", {}, ""}, {"thin", {}, ""}});
  const Result<std::vector<cv::Mat>> result = pipeline.run(grey);
  ASSERT_FALSE(result.isOk());
  EXPECT_NE(result.message().find("step 2 (thin): the input is not binary"), std::string::npos) << result.message();
}

TEST(PipelineOps, InvertComplements) {
  const cv::Mat image = verticalStep(3, 4, 2, 0, 100);
  EXPECT_EQ(cv::countNonZero(runLast(single("invert"), image) != verticalStep(3, 4, 2, 255, 155)), 0);
}

TEST(PipelineOps, SubtractLeavesOnlyWhatWasDrawn) {
  // Seed 000 Fig. 6: the initial image subtracted from the one with the drawn lines.
  cv::Mat initial(40, 40, CV_8UC1);
  cv::randu(initial, 0, 120);
  cv::Mat drawn = initial.clone();
  cv::line(drawn, cv::Point(5, 5), cv::Point(30, 20), cv::Scalar(250), 1, cv::LINE_8);
  const cv::Mat line_mask = drawn != initial;

  RunOptions options;
  options.images["initial.png"] = initial;
  const cv::Mat difference = runLast(single("subtract", {}, "initial.png"), drawn, options);
  EXPECT_EQ(cv::countNonZero((difference != 0) != line_mask), 0);

  // The same from a file, relative to base_directory; absolute = 0 clips the negative side.
  const std::filesystem::path folder = test::tempDir();
  ASSERT_TRUE(cv::imwrite((folder / "initial.png").string(), initial));
  Pipeline from_file = single("subtract", {}, "initial.png");
  from_file.base_directory = folder;
  EXPECT_EQ(cv::countNonZero(runLast(from_file, drawn) != difference), 0);
  const cv::Mat clipped = runLast(single("subtract", {{"absolute", 0}}, "initial.png"), initial, options);
  EXPECT_EQ(cv::countNonZero(clipped), 0);

  // A colour reference is converted to the grey input's channels.
  cv::Mat colour_initial;
  cv::cvtColor(initial, colour_initial, cv::COLOR_GRAY2BGR);
  options.images["initial.png"] = colour_initial;
  EXPECT_EQ(cv::countNonZero(runLast(single("subtract", {}, "initial.png"), drawn, options) != difference), 0);
}

TEST(PipelineOps, SubtractNamesTheStepAndTheFileWhenTheImageIsMissingOrOfAnotherSize) {
  const std::filesystem::path folder = test::tempDir();
  Pipeline pipeline({{"gaussian", {}, ""}, {"subtract", {}, "missing.png"}});
  pipeline.base_directory = folder;
  const cv::Mat image(20, 20, CV_8UC1, cv::Scalar(5));
  Result<std::vector<cv::Mat>> missing = pipeline.run(image);
  ASSERT_FALSE(missing.isOk());
  EXPECT_NE(
      missing.message().find("step 2 (subtract): image 'missing.png' (" + (folder / "missing.png").string() + ")"),
      std::string::npos)
      << missing.message();

  ASSERT_TRUE(cv::imwrite((folder / "missing.png").string(), cv::Mat(10, 12, CV_8UC1, cv::Scalar(1))));
  Result<std::vector<cv::Mat>> other_size = pipeline.run(image);
  ASSERT_FALSE(other_size.isOk());
  EXPECT_EQ(other_size.message(),
            "step 2 (subtract): image 'missing.png' is 12x10 but the image it is subtracted from is 20x20");
}

TEST(PipelineOps, GreyOpsConvertAColourInput) {
  cv::Mat grey(10, 30, CV_8UC1);
  for (int x = 0; x < 30; ++x) grey.col(x).setTo(x * 8);
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  for (const std::string op :
       {"equalize", "threshold", "otsu", "adaptive", "roberts", "sobel", "prewitt", "laplacian", "log", "canny"}) {
    EXPECT_TRUE(opNeedsGrey(op)) << op;
    const cv::Mat from_colour = runLast(single(op), colour);
    ASSERT_EQ(from_colour.type(), CV_8UC1) << op;
    EXPECT_EQ(cv::countNonZero(from_colour != runLast(single(op), grey)), 0) << op;
  }
  EXPECT_TRUE(opNeedsGrey("thin"));
  for (const std::string op : {"mean", "median", "gaussian", "invert", "dilate", "erode", "open", "close"}) {
    EXPECT_FALSE(opNeedsGrey(op)) << op;
    EXPECT_EQ(runLast(single(op), colour).type(), CV_8UC3) << op;
  }
  EXPECT_FALSE(opNeedsGrey("no-such-op"));
}

// ---------------------------------------------------------------------------------------------
// Validation: every bad parameter and unknown op names the step

struct BadStep {
  PipelineStep step;
  std::string message;
};

TEST(PipelineValidate, EveryBadParameterNamesTheStepOpAndParameter) {
  const std::vector<BadStep> cases = {
      {{"median", {{"ksize", 4}}, ""}, "step 2 (median): ksize = 4 must be odd and >= 3"},
      {{"median", {{"ksize", 1}}, ""}, "step 2 (median): ksize = 1 must be odd and >= 3"},
      {{"mean", {{"ksize", 3.5}}, ""}, "step 2 (mean): ksize = 3.5 must be an integer"},
      {{"mean", {{"ksize", 257}}, ""}, "step 2 (mean): ksize = 257 must be <= 255"},
      {{"gaussian", {{"ksize", 2}}, ""}, "step 2 (gaussian): ksize = 2 must be 0 (from sigma) or odd and >= 3"},
      {{"gaussian", {{"ksize", 0}}, ""}, "step 2 (gaussian): ksize and sigma cannot both be 0"},
      {{"gaussian", {{"sigma", -1}}, ""}, "step 2 (gaussian): sigma = -1 must be in [0, 100]"},
      {{"threshold", {{"T", 256}}, ""}, "step 2 (threshold): T = 256 must be in [0, 255]"},
      {{"threshold", {{"T", std::nan("")}}, ""}, "step 2 (threshold): T = nan must be a finite number"},
      {{"threshold", {{"invert", 2}}, ""}, "step 2 (threshold): invert = 2 must be 0 or 1"},
      {{"otsu", {{"invert", 0.5}}, ""}, "step 2 (otsu): invert = 0.5 must be 0 or 1"},
      {{"adaptive", {{"block", 1}}, ""}, "step 2 (adaptive): block = 1 must be odd and >= 3"},
      {{"adaptive", {{"C", 300}}, ""}, "step 2 (adaptive): C = 300 must be in [-255, 255]"},
      {{"roberts", {{"T", -1}}, ""}, "step 2 (roberts): T = -1 must be in [0, 255]"},
      {{"sobel", {{"ksize", 2}}, ""}, "step 2 (sobel): ksize = 2 must be 1, 3, 5 or 7"},
      {{"prewitt", {{"T", 300}}, ""}, "step 2 (prewitt): T = 300 must be in [0, 255]"},
      {{"laplacian", {{"ksize", 9}}, ""}, "step 2 (laplacian): ksize = 9 must be 1, 3, 5 or 7"},
      {{"log", {{"sigma", 0.1}}, ""}, "step 2 (log): sigma = 0.1 must be in [0.5, 20]"},
      {{"log", {{"T", -3}}, ""}, "step 2 (log): T = -3 must be in [0, 255]"},
      {{"canny", {{"low", 200}, {"high", 100}}, ""}, "step 2 (canny): low = 200 must be <= high = 100"},
      {{"canny", {{"low", -1}}, ""}, "step 2 (canny): low = -1 must be in [0, 10000]"},
      {{"canny", {{"L2", 3}}, ""}, "step 2 (canny): L2 = 3 must be 0 or 1"},
      {{"dilate", {{"ksize", 0}}, ""}, "step 2 (dilate): ksize = 0 must be odd and >= 3"},
      {{"erode", {{"iterations", 0}}, ""}, "step 2 (erode): iterations = 0 must be in [1, 100]"},
      {{"open", {{"iterations", 1.5}}, ""}, "step 2 (open): iterations = 1.5 must be an integer"},
      {{"close", {{"ksize", 6}}, ""}, "step 2 (close): ksize = 6 must be odd and >= 3"},
      {{"channel", {{"index", 3}}, ""}, "step 2 (channel): index = 3 must be in [0, 2]"},
      {{"subtract", {}, ""}, "step 2 (subtract): image is missing (the file of the reference image to subtract)"},
      {{"subtract", {{"absolute", 2}}, "a.png"}, "step 2 (subtract): absolute = 2 must be 0 or 1"},
      {{"mean", {}, "a.png"}, "step 2 (mean): unknown parameter 'image' (mean takes ksize)"},
      {{"gaussian", {{"size", 3}}, ""}, "step 2 (gaussian): unknown parameter 'size' (gaussian takes ksize, sigma)"},
      {{"roberts", {{"ksize", 3}}, ""}, "step 2 (roberts): unknown parameter 'ksize' (roberts takes T)"},
      {{"thin", {{"T", 3}}, ""}, "step 2 (thin): unknown parameter 'T' (thin takes no parameters)"},
      {{"blur", {}, ""},
       "step 2: unknown op 'blur' (known ops: grayscale, mean, median, gaussian, equalize, "
       "threshold, otsu, adaptive, roberts, sobel, prewitt, laplacian, log, canny, dilate, erode, "
       "open, close, thin, invert, subtract, channel)"},
      {{"", {}, ""}, "step 2: op is missing"},
  };
  for (const BadStep& bad : cases) {
    const Pipeline pipeline({{"grayscale", {}, ""}, bad.step, {"roberts", {}, ""}});
    const Status status = pipeline.validate();
    EXPECT_FALSE(status.isOk()) << bad.message;
    EXPECT_EQ(status.message(), bad.message);
    // run() refuses before any work, with the same message.
    const Result<std::vector<cv::Mat>> run = pipeline.run(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)));
    ASSERT_FALSE(run.isOk());
    EXPECT_EQ(run.message(), bad.message);
  }
}

TEST(PipelineValidate, EveryOpWithItsDefaultsIsValidAndRuns) {
  Pipeline pipeline;
  for (const OpInfo& op : pipelineOps()) {
    pipeline.steps.push_back({op.name, {}, op.takes_image ? "reference.png" : ""});
    // Defaults are the documented ones and param() returns them.
    for (const OpParameter& p : op.parameters) EXPECT_EQ(pipeline.steps.back().param(p.name), p.default_value);
    EXPECT_EQ(findPipelineOp(op.name), &op);
  }
  EXPECT_EQ(pipelineOps().size(), 22u);
  EXPECT_EQ(findPipelineOp("nope"), nullptr);
  ASSERT_TRUE(pipeline.validate().isOk()) << pipeline.validate().message();

  // Put a threshold before thin so every op runs on a 64x64 colour image.
  auto thin = std::find_if(pipeline.steps.begin(), pipeline.steps.end(), [](auto& s) { return s.op == "thin"; });
  pipeline.steps.insert(thin, PipelineStep{"threshold", {}, ""});
  cv::Mat colour(64, 64, CV_8UC3);
  cv::randu(colour, 0, 255);
  RunOptions options;
  options.images["reference.png"] = cv::Mat(64, 64, CV_8UC1, cv::Scalar(3));
  const Result<std::vector<cv::Mat>> outputs = pipeline.run(colour, options);
  ASSERT_TRUE(outputs.isOk()) << outputs.message();
  for (const cv::Mat& output : *outputs) {
    EXPECT_EQ(output.size(), cv::Size(64, 64));
    EXPECT_EQ(output.depth(), CV_8U);
  }
}

TEST(PipelineValidate, ParamOfAnUnknownNameIsAContractError) {
  const PipelineStep step{"gaussian", {{"ksize", 5}}, ""};
  EXPECT_EQ(step.param("ksize"), 5);
  EXPECT_EQ(step.param("sigma"), 0);
  EXPECT_THROW((void)step.param("T"), ContractError);
  const PipelineStep unknown{"nope", {}, ""};
  EXPECT_THROW((void)unknown.param("T"), ContractError);
}

// ---------------------------------------------------------------------------------------------
// pipeline.yml

constexpr const char* kIssueExample =
    "steps:\n"
    "  - { op: gaussian, ksize: 3 }\n"
    "  - { op: threshold, T: 175, invert: 0 }\n"
    "  - { op: roberts }\n";

Pipeline issueExample() {
  return Pipeline(
      {{"gaussian", {{"ksize", 3}}, ""}, {"threshold", {{"T", 175}, {"invert", 0}}, ""}, {"roberts", {}, ""}});
}

TEST(PipelineFile, ReadsTheIssueExampleWithAndWithoutAYamlHeader) {
  const std::filesystem::path folder = test::tempDir();
  for (const std::string header : {"", "%YAML:1.0\n", "%YAML:1.0\n---\n", "---\n", "%YAML 1.2\n---\n"}) {
    const std::filesystem::path file = folder / "pipeline.yml";
    writeText(file, header + kIssueExample);
    const Result<Pipeline> pipeline = Pipeline::load(file);
    ASSERT_TRUE(pipeline.isOk()) << "header '" << header << "': " << pipeline.message();
    EXPECT_EQ(*pipeline, issueExample()) << "header '" << header << "'";
    EXPECT_EQ(pipeline->base_directory, folder);
  }
  // Block mappings and comments are YAML too.
  const std::filesystem::path block = folder / "block.yml";
  writeText(block,
            "# mine\nsteps:\n  - op: mean   # the seed's filter\n    ksize: 5 #odd\n  - {op: otsu}  # {x: 1}\n"
            "  - { op: subtract, image: \"a #1.png\" } # quoted '#' stays\n#  - { op: thin }\n");
  const Result<Pipeline> pipeline = Pipeline::load(block);
  ASSERT_TRUE(pipeline.isOk()) << pipeline.message();
  EXPECT_EQ(*pipeline, Pipeline({{"mean", {{"ksize", 5}}, ""}, {"otsu", {}, ""}, {"subtract", {}, "a #1.png"}}));
}

TEST(PipelineFile, RoundTripsEveryOpAndParameterExactly) {
  Pipeline pipeline;
  for (const OpInfo& op : pipelineOps()) {
    PipelineStep step{op.name, {}, op.takes_image ? "dir with space/a,b: {c}\"q\"\\.png" : ""};
    pipeline.steps.push_back(step);
  }
  pipeline.steps.push_back({"gaussian", {{"ksize", 0}, {"sigma", 1.2345678901234567}}, ""});
  pipeline.steps.push_back({"threshold", {{"T", 175.25}, {"invert", 1}}, ""});
  pipeline.steps.push_back({"adaptive", {{"block", 31}, {"C", -7.5}, {"invert", 1}}, ""});
  pipeline.steps.push_back({"log", {{"sigma", 1e-00 * 0.75}, {"T", 1e-5}}, ""});
  pipeline.steps.push_back({"canny", {{"low", 10}, {"high", 9999.5}, {"L2", 1}}, ""});
  ASSERT_TRUE(pipeline.validate().isOk()) << pipeline.validate().message();

  const std::filesystem::path file = test::tempDir() / "round.yml";
  pipeline.base_directory = file.parent_path();  // so the relative image stays as written
  ASSERT_TRUE(pipeline.save(file).isOk());
  const std::string text = readText(file);
  EXPECT_EQ(text.rfind("%YAML:1.0\n", 0), 0u);
  EXPECT_NE(text.find("  - { op: threshold, T: 175.25, invert: 1 }\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  - { op: roberts }\n"), std::string::npos) << text;
  const Result<Pipeline> loaded = Pipeline::load(file);
  ASSERT_TRUE(loaded.isOk()) << loaded.message() << "\n" << text;
  EXPECT_EQ(*loaded, pipeline);
  for (std::size_t i = 0; i < pipeline.steps.size(); ++i) {
    EXPECT_EQ(loaded->steps[i].params, pipeline.steps[i].params) << "step " << i + 1;
    EXPECT_EQ(loaded->steps[i].image_param, pipeline.steps[i].image_param) << "step " << i + 1;
  }

  const std::filesystem::path empty_file = test::tempDir() / "empty.yml";
  ASSERT_TRUE(Pipeline().save(empty_file).isOk());
  const Result<Pipeline> empty = Pipeline::load(empty_file);
  ASSERT_TRUE(empty.isOk()) << empty.message();
  EXPECT_TRUE(empty->steps.empty());
}

TEST(PipelineFile, SaveIsAtomicAndRefusesAnInvalidPipeline) {
  const std::filesystem::path folder = test::tempDir();
  const std::filesystem::path file = folder / "pipeline.yml";
  ASSERT_TRUE(issueExample().save(file).isOk());
  const std::string before = readText(file);
  const Status refused = single("median", {{"ksize", 4}}).save(file);
  ASSERT_FALSE(refused.isOk());
  EXPECT_EQ(refused.message(), file.string() + ": not saved: step 1 (median): ksize = 4 must be odd and >= 3");
  EXPECT_EQ(readText(file), before);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()), 1);
  EXPECT_FALSE(issueExample().save(folder / "no-such-folder" / "p.yml").isOk());
}

TEST(PipelineFile, RelativeSubtractImagesFollowTheFile) {
  const std::filesystem::path root = test::tempDir();
  std::filesystem::create_directories(root / "a");
  std::filesystem::create_directories(root / "b");
  const cv::Mat reference(16, 16, CV_8UC1, cv::Scalar(40));
  ASSERT_TRUE(cv::imwrite((root / "a" / "ref.png").string(), reference));
  writeText(root / "a" / "p.yml", "steps:\n  - { op: subtract, image: ref.png }\n");
  const Result<Pipeline> in_a = Pipeline::load(root / "a" / "p.yml");
  ASSERT_TRUE(in_a.isOk()) << in_a.message();
  const cv::Mat image(16, 16, CV_8UC1, cv::Scalar(100));
  EXPECT_EQ(cv::countNonZero(runLast(*in_a, image) != 60), 0);

  ASSERT_TRUE(in_a->save(root / "b" / "p.yml").isOk());
  EXPECT_NE(readText(root / "b" / "p.yml").find("image: \"../a/ref.png\""), std::string::npos);
  const Result<Pipeline> in_b = Pipeline::load(root / "b" / "p.yml");
  ASSERT_TRUE(in_b.isOk()) << in_b.message();
  EXPECT_EQ(cv::countNonZero(runLast(*in_b, image) != 60), 0);
}

struct BadFile {
  std::string text;
  std::string message;  // after "FILE: "
};

TEST(PipelineFile, ErrorsNameTheFileTheStepAndTheKey) {
  const std::vector<BadFile> cases = {
      {"steps:\n  - { op: gaussian, ksize: 3 }\n  - { op: threshold, Tx: 175 }\n",
       "step 2 (threshold): unknown key 'Tx' (threshold takes T, invert)"},
      {"steps:\n  - { op: median, ksize: 4 }\n", "step 1 (median): ksize = 4 must be odd and >= 3"},
      {"steps:\n  - { op: gaussian }\n  - { op: blur, ksize: 3 }\n",
       "step 2: unknown op 'blur' (known ops: grayscale, mean, median, gaussian, equalize, threshold, otsu, adaptive, "
       "roberts, sobel, prewitt, laplacian, log, canny, dilate, erode, open, close, thin, invert, subtract, channel)"},
      {"steps:\n  - { ksize: 3 }\n", "step 1: key 'op' is missing"},
      {"steps:\n  - { op: 5 }\n", "step 1: op must be a name such as gaussian (got 5)"},
      {"steps:\n  - { op: mean, ksize: three }\n", "step 1 (mean): ksize must be a number (got 'three')"},
      {"steps:\n  - { op: mean, ksize: [3, 3] }\n", "step 1 (mean): ksize must be a number (got a list)"},
      {"steps:\n  - { op: mean, ksize: 3, ksize: 5 }\n", "step 1: key 'ksize' appears twice"},
      {"steps:\n  - { op: mean, image: a.png }\n", "step 1 (mean): unknown key 'image' (mean takes ksize)"},
      {"steps:\n  - { op: subtract, image: [1] }\n", "step 1 (subtract): image must be a file name (got a list)"},
      {"steps:\n  - { op: subtract }\n",
       "step 1 (subtract): image is missing (the file of the reference image to subtract)"},
      {"steps:\n  - gaussian\n", "step 1: expected a map such as { op: gaussian, ksize: 3 } (got 'gaussian')"},
      {"steps: 5\n", "'steps' must be a list such as '- { op: gaussian, ksize: 3 }' (got 5)"},
      {"steps:\n", "'steps' is empty (write 'steps: []' for a pipeline without steps)"},
      {"{}\n", "key 'steps' is missing"},
      {"pipeline:\n  - { op: gaussian }\n", "unknown key 'pipeline' (a pipeline file has only 'steps')"},
      {"steps: []\nsteps: []\n", "key 'steps' appears twice"},
      {"- { op: gaussian }\n", "expected the key 'steps' at the top level"},
      {"steps:\n  - { op: gaussian, ksize: 3 }\n  - { op: mean, ksize: 3\n  - { op: roberts }\n",
       "not valid YAML: line 4: Incorrect indentation"},
      {"steps:\n  - { op: gaussian, ksize: 3x }\n", "not valid YAML: line 2: Missing , between the elements"},
      {"%YAML:1.0\nsteps:\n  - { op: gaussian, ksize: 3x }\n",
       "not valid YAML: line 3: Missing , between the elements"},
      {"  \n\n", "empty file (expected 'steps:' and a list of steps)"},
  };
  const std::filesystem::path file = test::tempDir() / "bad.yml";
  for (const BadFile& bad : cases) {
    writeText(file, bad.text);
    const Result<Pipeline> pipeline = Pipeline::load(file);
    ASSERT_FALSE(pipeline.isOk()) << bad.text;
    EXPECT_EQ(pipeline.message(), file.string() + ": " + bad.message) << bad.text;
  }
  EXPECT_EQ(Pipeline::load(file.parent_path() / "none.yml").message(),
            (file.parent_path() / "none.yml").string() + ": no such file");
  EXPECT_EQ(Pipeline::load(file.parent_path()).message(),
            file.parent_path().string() + ": is a folder, not a pipeline file");
}

TEST(PipelineFile, BundledPipelinesLoadAndProduceBinaryEdges) {
  const std::filesystem::path folder = test::sourceDir() / "config" / "pipelines";
  ASSERT_TRUE(std::filesystem::is_directory(folder));
  int count = 0;
  cv::Mat image(64, 64, CV_8UC1, cv::Scalar(200));
  cv::rectangle(image, cv::Rect(16, 16, 30, 30), cv::Scalar(40), cv::FILLED);
  cv::line(image, cv::Point(5, 58), cv::Point(58, 52), cv::Scalar(10), 2);
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() != ".yml") continue;
    ++count;
    const Result<Pipeline> pipeline = Pipeline::load(entry.path());
    ASSERT_TRUE(pipeline.isOk()) << pipeline.message();
    const cv::Mat edges = runLast(*pipeline, image);
    EXPECT_TRUE(isBinaryImage(edges)) << entry.path();
    EXPECT_GT(cv::countNonZero(edges), 40) << entry.path();
  }
  EXPECT_GE(count, 2);
  const Result<Pipeline> seed = Pipeline::load(folder / "seed_mean_threshold_roberts.yml");
  ASSERT_TRUE(seed.isOk()) << seed.message();
  ASSERT_EQ(seed->steps.size(), 3u);
  EXPECT_EQ(seed->steps[0].op, "mean");
  EXPECT_EQ(seed->steps[1].op, "threshold");
  EXPECT_EQ(seed->steps[1].param("T"), 175);
  EXPECT_EQ(seed->steps[2].op, "roberts");
}

// ---------------------------------------------------------------------------------------------
// Running

TEST(PipelineRun, KeepsEveryStepsOutputAndSharesAnEightBitInput) {
  const cv::Mat image = verticalStep(32, 32, 16, 30, 220);
  const Pipeline pipeline = issueExample();
  const Result<std::vector<cv::Mat>> outputs = pipeline.run(image);
  ASSERT_TRUE(outputs.isOk()) << outputs.message();
  ASSERT_EQ(outputs->size(), 4u);
  EXPECT_EQ((*outputs)[0].data, image.data);  // no copy
  cv::Mat previous = (*outputs)[0];
  for (std::size_t i = 0; i < pipeline.steps.size(); ++i) {
    const Result<cv::Mat> step = pipeline.runStep(i, previous);
    ASSERT_TRUE(step.isOk()) << step.message();
    EXPECT_EQ(cv::countNonZero(*step != (*outputs)[i + 1]), 0) << "step " << i + 1;
    previous = *step;
  }
  EXPECT_EQ(cv::countNonZero((*outputs)[3]), 32);  // one edge column
  EXPECT_THROW((void)pipeline.runStep(3, image), ContractError);

  const Result<std::vector<cv::Mat>> nothing = Pipeline().run(image);
  ASSERT_TRUE(nothing.isOk());
  EXPECT_EQ(nothing->size(), 1u);
}

TEST(PipelineRun, OutputsTheCallerKeepsAreNeverOverwritten) {
  const Pipeline pipeline = issueExample();
  const cv::Mat first_image = verticalStep(32, 32, 10, 30, 220);
  const Result<std::vector<cv::Mat>> first = pipeline.run(first_image);
  ASSERT_TRUE(first.isOk());
  std::vector<cv::Mat> kept;
  for (const cv::Mat& output : *first) kept.push_back(output.clone());
  const cv::Mat roi = (*first)[2](cv::Rect(0, 0, 16, 16));  // a view keeps the buffer too
  const cv::Mat roi_copy = roi.clone();
  for (int run = 0; run < 5; ++run) {
    const cv::Mat other_image = verticalStep(32, 32, 20 + run, 220, 30);
    const Result<std::vector<cv::Mat>> other = pipeline.run(other_image);
    ASSERT_TRUE(other.isOk());
    // Recycled buffers hold the same answer as a fresh pipeline's.
    const Result<std::vector<cv::Mat>> fresh = issueExample().run(other_image);
    ASSERT_TRUE(fresh.isOk());
    for (std::size_t i = 0; i < kept.size(); ++i) EXPECT_EQ(cv::countNonZero((*other)[i] != (*fresh)[i]), 0) << i;
    EXPECT_EQ(cv::countNonZero((*other)[3]), 32);
  }
  for (std::size_t i = 0; i < kept.size(); ++i) EXPECT_EQ(cv::countNonZero((*first)[i] != kept[i]), 0) << i;
  EXPECT_EQ(cv::countNonZero(roi != roi_copy), 0);
  // A copied pipeline shares nothing the caller can see either.
  const Pipeline copy = pipeline;
  const Result<std::vector<cv::Mat>> from_copy = copy.run(first_image);
  ASSERT_TRUE(from_copy.isOk());
  for (std::size_t i = 0; i < kept.size(); ++i) EXPECT_EQ(cv::countNonZero((*first)[i] != kept[i]), 0) << i;
}

TEST(PipelineRun, ConvertsInputsAndRejectsWhatItCannotRead) {
  cv::Mat deep(8, 8, CV_16UC1, cv::Scalar(256 * 200 + 100));
  const Result<std::vector<cv::Mat>> from_16 = Pipeline().run(deep);
  ASSERT_TRUE(from_16.isOk());
  EXPECT_EQ((*from_16)[0].type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero((*from_16)[0] != 200), 0);

  const cv::Mat bgra(8, 8, CV_8UC4, cv::Scalar(1, 2, 3, 4));
  const Result<std::vector<cv::Mat>> from_bgra = single("channel", {{"index", 2}}).run(bgra);
  ASSERT_TRUE(from_bgra.isOk());
  EXPECT_EQ((*from_bgra)[0].type(), CV_8UC3);
  EXPECT_EQ(cv::countNonZero((*from_bgra)[1] != 3), 0);

  EXPECT_EQ(issueExample().run(cv::Mat()).message(), "input image: the image is empty");
  EXPECT_EQ(issueExample().run(cv::Mat(4, 4, CV_32FC1)).message(),
            "input image: only 8- and 16-bit images are supported (this one has floating-point pixels)");
  EXPECT_EQ(issueExample().run(cv::Mat(4, 4, CV_8UC2)).message(),
            "input image: images with 2 channels are not supported (1, 3 or 4)");
  EXPECT_FALSE(issueExample().runStep(0, cv::Mat()).isOk());
}

TEST(PipelineRun, ReportsProgressAndStopsWhenCancelled) {
  const Pipeline pipeline = issueExample();
  const cv::Mat image = verticalStep(16, 16, 8, 0, 255);
  std::vector<std::pair<std::size_t, std::size_t>> calls;
  RunOptions options;
  options.progress = [&](std::size_t step, std::size_t count) { calls.emplace_back(step, count); };
  ASSERT_TRUE(pipeline.run(image, options).isOk());
  EXPECT_EQ(calls, (std::vector<std::pair<std::size_t, std::size_t>>{{1, 3}, {2, 3}, {3, 3}}));

  std::atomic<bool> cancel{true};
  options.cancel = &cancel;
  calls.clear();
  EXPECT_EQ(pipeline.run(image, options).message(), "cancelled before step 1 (gaussian) of 3");
  EXPECT_TRUE(calls.empty());

  cancel = false;
  options.progress = [&](std::size_t step, std::size_t count) {
    calls.emplace_back(step, count);
    if (step == 1) cancel = true;  // as a GUI's Stop button would, from another thread
  };
  EXPECT_EQ(pipeline.run(image, options).message(), "cancelled before step 2 (threshold) of 3");
  EXPECT_EQ(calls.size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Histogram and binary check

TEST(GreyHistogram, CountsTheGreyOfAnyInput) {
  cv::Mat image(10, 13, CV_8UC1, cv::Scalar(7));
  image(cv::Rect(0, 0, 13, 3)).setTo(250);
  image.at<uchar>(9, 12) = 0;
  const std::array<int, 256> histogram = greyHistogram(image);
  EXPECT_EQ(histogram[250], 39);
  EXPECT_EQ(histogram[0], 1);
  EXPECT_EQ(histogram[7], 130 - 40);
  EXPECT_EQ(std::accumulate(histogram.begin(), histogram.end(), 0), 130);

  const cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  EXPECT_EQ(greyHistogram(colour)[22], 16);
  EXPECT_EQ(greyHistogram(cv::Mat(3, 3, CV_16UC1, cv::Scalar(256 * 9)))[9], 9);
  const std::array<int, 256> none = greyHistogram(cv::Mat());
  EXPECT_EQ(std::accumulate(none.begin(), none.end(), 0), 0);
}

TEST(IsBinaryImage, AcceptsOnlyEightBitZeroAnd255) {
  cv::Mat binary = verticalStep(4, 4, 2, 0, 255);
  EXPECT_TRUE(isBinaryImage(binary));
  binary.at<uchar>(0, 0) = 1;
  EXPECT_FALSE(isBinaryImage(binary));
  EXPECT_FALSE(isBinaryImage(cv::Mat(4, 4, CV_8UC3, cv::Scalar(0))));
  EXPECT_FALSE(isBinaryImage(cv::Mat()));
}

}  // namespace
}  // namespace seampilot
