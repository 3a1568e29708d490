// Hand-eye calibration on synthesized robot poses and board detections (0.1 px noise).
#include "seampilot/core/hand_eye.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <limits>
#include <random>

#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

PinholeCamera handEyeCamera() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 530.0;
  camera.cx = 322.0;
  camera.cy = 238.0;
  camera.distortion = {-0.05, 0.01, 0, 0, 0, 0, 0, 0};
  return camera;
}

struct Scenario {
  BoardSpec board;
  PinholeCamera camera;
  Isometry3 flange_from_camera;
  Isometry3 world_from_board;
  std::vector<HandEyeSample> samples;
};

// The camera looks at the board centre from 400-600 mm, tilted up to `max_tilt_deg` off the
// board normal, rolled by up to +-`max_roll_deg`; the robot pose follows from F_T_C.
Scenario makeScenario(std::mt19937_64& rng, int poses, double noise_px, double max_tilt_deg = 35.0,
                      double max_roll_deg = 90.0) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  Scenario s;
  s.board = parseBoardSpec("chessboard:9x6:25").value();
  s.camera = handEyeCamera();
  s.flange_from_camera = syntheticFlangeFromCamera();
  s.world_from_board =
      makeIsometry(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(700, -50, 20));
  const Eigen::Vector3d centre(s.board.gridWidthMm() / 2, s.board.gridHeightMm() / 2, 0);
  const auto object = s.board.objectPointsEigen();
  while (static_cast<int>(s.samples.size()) < poses) {
    const double tilt = degToRad(max_tilt_deg * std::sqrt(unit(rng)));
    const double azimuth = 2 * M_PI * unit(rng);
    const double distance = 400 + 200 * unit(rng);
    const Eigen::Vector3d direction(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth),
                                    -std::cos(tilt));
    const Eigen::Vector3d position = centre + distance * direction;
    const Eigen::Vector3d z = (centre - position).normalized();
    Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
    x.normalize();
    const Eigen::Matrix3d look = (Eigen::Matrix3d() << x, z.cross(x), z).finished();
    const Eigen::Matrix3d rotation =
        look *
        Eigen::AngleAxisd(degToRad(max_roll_deg * (2 * unit(rng) - 1)), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Isometry3 board_from_camera = makeIsometry(rotation, position);
    const Isometry3 camera_from_board = board_from_camera.inverse();
    HandEyeSample sample;
    bool inside = true;
    for (const auto& p : object) {
      const Eigen::Vector2d pixel = s.camera.project(camera_from_board * p);
      if (pixel.x() < 5 || pixel.y() < 5 || pixel.x() > 634 || pixel.y() > 474) inside = false;
      sample.image_points.emplace_back(static_cast<float>(pixel.x() + noise(rng)),
                                       static_cast<float>(pixel.y() + noise(rng)));
    }
    if (!inside) continue;
    sample.world_from_flange = s.world_from_board * board_from_camera * s.flange_from_camera.inverse();
    sample.image = "pose" + std::to_string(s.samples.size()) + ".png";
    s.samples.push_back(sample);
  }
  return s;
}

double rotationErrorDeg(const Isometry3& a, const Isometry3& b) {
  return radToDeg(rotationDistance(a.rotation(), b.rotation()));
}
double translationErrorMm(const Isometry3& a, const Isometry3& b) {
  return (a.translation() - b.translation()).norm();
}

// What a weld path feels: RMS displacement of points in the camera's working volume (a
// 5 x 5 x 3 grid filling the view at 400-600 mm) mapped into the flange frame by a and by b.
double workingVolumeErrorMm(const Isometry3& a, const Isometry3& b, const PinholeCamera& camera) {
  double sum = 0.0;
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const double z = 400.0 + 100.0 * k;
    for (int j = 0; j < 5; ++j) {
      for (int i = 0; i < 5; ++i) {
        const double u = camera.width * (0.1 + 0.2 * i), v = camera.height * (0.1 + 0.2 * j);
        const Eigen::Vector3d p((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
        sum += (a * p - b * p).squaredNorm();
        ++n;
      }
    }
  }
  return std::sqrt(sum / n);
}

TEST(HandEye, FifteenPosesAtATenthOfAPixelMeetTheTargets) {
  Scenario s = makeScenario(test::rng(), 15, 0.1);
  auto result = calibrateHandEye(s.camera, s.board, s.samples);
  ASSERT_TRUE(result) << result.message();
  ASSERT_EQ(result->methods.size(), 5u);
  for (const auto& m : result->methods) EXPECT_TRUE(m.ok) << m.method << ": " << m.failure;
  const double rotation = rotationErrorDeg(result->refined.flange_from_camera, s.flange_from_camera);
  const double translation = translationErrorMm(result->refined.flange_from_camera, s.flange_from_camera);
  EXPECT_LE(rotation, 0.05);
  EXPECT_LE(translation, 0.5);
  EXPECT_TRUE(result->refined_at_least_as_good);
  EXPECT_NEAR(result->refined.reprojection_rms_px, 0.1 * std::sqrt(2.0), 0.02);
  ASSERT_EQ(result->per_pose.size(), 15u);
  for (const auto& p : result->per_pose) {
    EXPECT_LT(p.rotation_deg, 0.2);
    EXPECT_LT(p.translation_mm, 2.0);
  }
  // The reported uncertainty is an honest indicator: the true error is within 4 sigma, and
  // sigma is small.
  EXPECT_LE(translation, 4 * result->translation_sigma_mm + 1e-9);
  EXPECT_LE(rotation, 4 * result->rotation_sigma_deg + 1e-9);
  EXPECT_LT(result->translation_sigma_mm, 0.5);
  EXPECT_GT(result->diversity.score, 0.5);
  EXPECT_TRUE(result->diversity.warnings.empty()) << result->diversity.warnings.front();
  const std::string text = handEyeReportText(*result);
  EXPECT_NE(text.find("at least as good"), std::string::npos);
  std::printf("[ hand-eye ] refined: %.4f deg %.4f mm (sigma %.4f deg %.4f mm), best OpenCV %s\n", rotation,
              translation, result->rotation_sigma_deg, result->translation_sigma_mm, result->best_method.c_str());
}

struct SeedOutcome {
  int seed = 0;
  bool solved = false;
  double rotation_deg = 0.0, translation_mm = 0.0;  // refined vs truth
  double volume_mm = 0.0;                           // refined, workingVolumeErrorMm
  double best_volume_mm = 0.0;                      // best of the five OpenCV methods
  std::string best_volume_method;
  double best_rotation_deg = 0.0, best_translation_mm = 0.0;  // best of the five, each metric
  bool reprojection_at_least_as_good = false;                 // what the report states
  // Maximum-likelihood check (the synthesis: exact robot poses and camera, i.i.d. Gaussian
  // pixel noise, so the MLE minimises the plain sum of squared pixel residuals over F_T_C and
  // W_T_B): the cost at the refined solution, at the truth, and the lowest cost found by
  // stepping each of the 12 parameters either way from the refined solution.
  double cost_refined = 0.0, cost_truth = 0.0, cost_perturbed_min = 0.0;
};

// Sum of squared pixel residuals of every corner in every sample.
double reprojectionCost(const Scenario& s, const Isometry3& flange_from_camera, const Isometry3& world_from_board) {
  const auto object = s.board.objectPointsEigen();
  double cost = 0.0;
  for (const auto& sample : s.samples) {
    const Isometry3 camera_from_board = (sample.world_from_flange * flange_from_camera).inverse() * world_from_board;
    for (size_t j = 0; j < object.size(); ++j) {
      const Eigen::Vector2d pixel = s.camera.project(camera_from_board * object[j]);
      cost += (pixel - Eigen::Vector2d(sample.image_points[j].x, sample.image_points[j].y)).squaredNorm();
    }
  }
  return cost;
}

// Lowest cost after stepping one of the 12 parameters (rotation 1e-5 rad, translation 1e-3 mm,
// each way) from (x, b).
double lowestNeighbourCost(const Scenario& s, const Isometry3& x, const Isometry3& b) {
  double lowest = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 12; ++c) {
    for (double sign : {-1.0, 1.0}) {
      Isometry3 xs = x, bs = b;
      Isometry3& target = c < 6 ? xs : bs;
      const int k = c % 6;
      if (k < 3) {
        target.linear() =
            Eigen::AngleAxisd(sign * 1e-5, Eigen::Vector3d::Unit(k)).toRotationMatrix() * target.rotation();
      } else {
        target.translation()(k - 3) += sign * 1e-3;
      }
      lowest = std::min(lowest, reprojectionCost(s, xs, bs));
    }
  }
  return lowest;
}

std::vector<SeedOutcome> runSweep(int first_seed, int last_seed) {
  std::vector<SeedOutcome> all;
  for (int seed = first_seed; seed <= last_seed; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    Scenario s = makeScenario(rng, 15, 0.1);
    SeedOutcome outcome;
    outcome.seed = seed;
    auto result = calibrateHandEye(s.camera, s.board, s.samples);
    if (result) {
      const HandEyeEstimate& refined = result->refined;
      outcome.solved = true;
      outcome.rotation_deg = rotationErrorDeg(refined.flange_from_camera, s.flange_from_camera);
      outcome.translation_mm = translationErrorMm(refined.flange_from_camera, s.flange_from_camera);
      outcome.volume_mm = workingVolumeErrorMm(refined.flange_from_camera, s.flange_from_camera, s.camera);
      outcome.best_volume_mm = outcome.best_rotation_deg = outcome.best_translation_mm = 1e9;
      for (const auto& m : result->methods) {
        if (!m.ok) continue;
        const double volume = workingVolumeErrorMm(m.flange_from_camera, s.flange_from_camera, s.camera);
        if (volume < outcome.best_volume_mm) {
          outcome.best_volume_mm = volume;
          outcome.best_volume_method = m.method;
        }
        outcome.best_rotation_deg =
            std::min(outcome.best_rotation_deg, rotationErrorDeg(m.flange_from_camera, s.flange_from_camera));
        outcome.best_translation_mm =
            std::min(outcome.best_translation_mm, translationErrorMm(m.flange_from_camera, s.flange_from_camera));
      }
      outcome.reprojection_at_least_as_good = result->refined_at_least_as_good;
      outcome.cost_refined = reprojectionCost(s, refined.flange_from_camera, refined.world_from_board);
      outcome.cost_truth = reprojectionCost(s, s.flange_from_camera, s.world_from_board);
      outcome.cost_perturbed_min = lowestNeighbourCost(s, refined.flange_from_camera, refined.world_from_board);
    }
    all.push_back(outcome);
  }
  return all;
}

// The 20-run sweep (15 poses, 0.1 px), once per test binary.
const std::vector<SeedOutcome>& sweep() {
  static const std::vector<SeedOutcome> outcomes = runSweep(1, 20);
  return outcomes;
}

TEST(HandEye, RefinementIsTheMaximumLikelihoodEstimateOnEverySeed) {
  // The refinement ends at a minimum of the likelihood's cost (no single-parameter step lowers
  // it), below the cost of the ground truth itself. Expected cost at the truth: 2 x 54 x 15 x
  // 0.1^2 = 16.2 px^2; the MLE sits sigma^2 chi^2(12) below it: mean 0.12 px^2, 98 % of draws
  // under 0.24 px^2 (measured on seeds 1-20: 0.043 to 0.188).
  for (const auto& o : sweep()) {
    ASSERT_TRUE(o.solved) << "seed " << o.seed;
    EXPECT_LT(o.cost_refined, o.cost_truth) << "seed " << o.seed;
    EXPECT_GE(o.cost_perturbed_min, o.cost_refined - 1e-9) << "seed " << o.seed;
    EXPECT_NEAR(o.cost_truth - o.cost_refined, 0.12, 0.12) << "seed " << o.seed;
  }
}

TEST(HandEye, TwentySeedSweepMeetsTheTargetsAndTheReportsClaim) {
  int wins = 0;
  double sum_refined = 0.0, sum_best = 0.0;
  for (const auto& o : sweep()) {
    ASSERT_TRUE(o.solved) << "seed " << o.seed;
    EXPECT_LE(o.rotation_deg, 0.05) << "seed " << o.seed;
    EXPECT_LE(o.translation_mm, 0.5) << "seed " << o.seed;
    EXPECT_TRUE(o.reprojection_at_least_as_good) << "seed " << o.seed;
    wins += o.volume_mm <= o.best_volume_mm ? 1 : 0;
    sum_refined += o.volume_mm;
    sum_best += o.best_volume_mm;
    std::printf(
        "[ hand-eye ] seed %2d: refined %.4f deg %.4f mm, working-volume error %.4f mm vs best OpenCV %.4f mm (%s)\n",
        o.seed, o.rotation_deg, o.translation_mm, o.volume_mm, o.best_volume_mm, o.best_volume_method.c_str());
  }
  // Against ground truth the refinement (the maximum-likelihood estimate, test above) wins on 19
  // of the 20 seeds and has a third of the mean error; seed 5 loses by 0.0015 mm (DISABLED test
  // below; the 200-seed sweep puts the chance of such a loss at 7 in 200 seeds).
  EXPECT_GE(wins, 19);
  EXPECT_LT(sum_refined, 0.5 * sum_best);
}

// The strict form against ground truth: at least as good as the best of the five on
// every seed. Fails on seed 5 (0.0427 mm against Park's 0.0412 mm): a single draw where one
// closed-form method lands closer to the truth than the maximum-likelihood estimate (which the
// refinement is: RefinementIsTheMaximumLikelihoodEstimateOnEverySeed). The best of five is
// picked per seed with the truth in hand, so no estimator can promise to beat it every time.
TEST(HandEye, DISABLED_RefinedBeatsTheBestOpenCvMethodOnEverySeedAgainstGroundTruth) {
  for (const auto& o : sweep()) EXPECT_LE(o.volume_mm, o.best_volume_mm) << "seed " << o.seed;
}

// Seeds 1-200 (about 15 s): how often the MLE loses to the per-seed best of the five, per
// metric; run with --gtest_also_run_disabled_tests. Measured: working volume 7 of 200, rotation
// 38, translation 6; against one fixed method: Park 7, Tsai 6, Horaud 5, Andreff and Daniilidis 0.
TEST(HandEye, DISABLED_TwoHundredSeedSweep) {
  const std::vector<SeedOutcome> outcomes = runSweep(1, 200);
  int volume_losses = 0, rotation_losses = 0, translation_losses = 0, target_misses = 0;
  double sum_refined = 0.0, sum_best = 0.0;
  for (const auto& o : outcomes) {
    ASSERT_TRUE(o.solved) << "seed " << o.seed;
    EXPECT_LT(o.cost_refined, o.cost_truth) << "seed " << o.seed;
    EXPECT_GE(o.cost_perturbed_min, o.cost_refined - 1e-9) << "seed " << o.seed;
    volume_losses += o.volume_mm > o.best_volume_mm ? 1 : 0;
    rotation_losses += o.rotation_deg > o.best_rotation_deg ? 1 : 0;
    translation_losses += o.translation_mm > o.best_translation_mm ? 1 : 0;
    target_misses += o.rotation_deg > 0.05 || o.translation_mm > 0.5 ? 1 : 0;
    sum_refined += o.volume_mm;
    sum_best += o.best_volume_mm;
    if (o.volume_mm > o.best_volume_mm) {
      std::printf("[ hand-eye ] seed %3d: refined %.4f mm vs best OpenCV %.4f mm (%s)\n", o.seed, o.volume_mm,
                  o.best_volume_mm, o.best_volume_method.c_str());
    }
  }
  std::printf(
      "[ hand-eye ] 200 seeds: the refinement loses to the per-seed best of five on %d (working volume), %d "
      "(rotation), %d (translation); misses 0.05 deg / 0.5 mm on %d; mean working-volume error %.4f vs %.4f mm\n",
      volume_losses, rotation_losses, translation_losses, target_misses, sum_refined / 200, sum_best / 200);
  EXPECT_LE(volume_losses, 20);  // a loss is a rare draw (<= 10 %), not a systematic bias
  EXPECT_LT(sum_refined, 0.5 * sum_best);
}

// Partial ChArUco-style views: each sample keeps a random rectangle of the board's corners,
// at least 6 x 4 of the 9 x 6 (a board partly out of view or occluded; 24 to 54 corners), with
// their point ids, as BoardDetection gives them.
void keepPartialViews(Scenario& s, std::mt19937_64& rng) {
  for (auto& sample : s.samples) {
    std::uniform_int_distribution<int> first_col(0, s.board.cols - 6), first_row(0, s.board.rows - 4);
    const int c0 = first_col(rng), r0 = first_row(rng);
    const int c1 = std::uniform_int_distribution<int>(c0 + 5, s.board.cols - 1)(rng);
    const int r1 = std::uniform_int_distribution<int>(r0 + 3, s.board.rows - 1)(rng);
    std::vector<cv::Point2f> kept;
    std::vector<int> ids;
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        ids.push_back(r * s.board.cols + c);
        kept.push_back(sample.image_points[static_cast<size_t>(ids.back())]);
      }
    }
    sample.image_points = kept;
    sample.point_ids = ids;
  }
}

TEST(HandEye, PartialViewsWithPointIdsMeetTheTargets) {
  Scenario s = makeScenario(test::rng(), 15, 0.1);
  keepPartialViews(s, test::rng());
  auto result = calibrateHandEye(s.camera, s.board, s.samples);
  ASSERT_TRUE(result) << result.message();
  EXPECT_TRUE(result->skipped.empty());
  const double rotation = rotationErrorDeg(result->refined.flange_from_camera, s.flange_from_camera);
  const double translation = translationErrorMm(result->refined.flange_from_camera, s.flange_from_camera);
  std::printf("[ hand-eye ] partial views: refined %.4f deg %.4f mm, %.3f px\n", rotation, translation,
              result->refined.reprojection_rms_px);
  EXPECT_LE(rotation, 0.05);
  EXPECT_LE(translation, 0.5);
  EXPECT_LT(result->refined.reprojection_rms_px, 0.2);  // 0.1 px noise on each coordinate
  ASSERT_EQ(result->per_pose.size(), s.samples.size());
  for (const auto& pose : result->per_pose) EXPECT_LT(pose.reprojection_rms_px, 0.3) << pose.image;

  // The point ids are saved and read back; re-solving gives the same result.
  const auto file = test::tempDir() / "samples.yml";
  ASSERT_TRUE(writeHandEyeSamples(file, {s.board.toString(), s.samples}));
  auto read = readHandEyeSamples(file);
  ASSERT_TRUE(read) << read.message();
  for (size_t i = 0; i < s.samples.size(); ++i) EXPECT_EQ(read->samples[i].point_ids, s.samples[i].point_ids);
  auto again = calibrateHandEye(s.camera, s.board, read->samples);
  ASSERT_TRUE(again) << again.message();
  EXPECT_MATRIX_NEAR(again->refined.flange_from_camera.matrix(), result->refined.flange_from_camera.matrix(), 1e-4);
}

TEST(HandEye, BadPointIdsAreErrorsAndTooFewPointsSkipTheSample) {
  Scenario s = makeScenario(test::rng(), 6, 0.1);
  keepPartialViews(s, test::rng());
  auto bad = s.samples;
  bad[2].point_ids.pop_back();
  auto mismatch = calibrateHandEye(s.camera, s.board, bad);
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.message().find("point ids"), std::string::npos) << mismatch.message();
  bad = s.samples;
  bad[1].point_ids.back() = s.board.pointCount();
  auto out_of_range = calibrateHandEye(s.camera, s.board, bad);
  ASSERT_FALSE(out_of_range);
  EXPECT_NE(out_of_range.message().find("out of range"), std::string::npos) << out_of_range.message();
  // One row of corners: the board pose is not determined in that view, so it is skipped.
  auto one_row = s.samples;
  one_row[0].point_ids = {0, 1, 2, 3, 4, 5, 6, 7};
  one_row[0].image_points.resize(8);
  auto skipped = calibrateHandEye(s.camera, s.board, one_row);
  ASSERT_TRUE(skipped) << skipped.message();
  ASSERT_EQ(skipped->skipped.size(), 1u);
  EXPECT_NE(skipped->skipped[0].find("on one line"), std::string::npos) << skipped->skipped[0];
}

TEST(HandEye, SamplesAreSavedAndReSolvedIdentically) {
  Scenario s = makeScenario(test::rng(), 10, 0.1);
  auto first = calibrateHandEye(s.camera, s.board, s.samples);
  ASSERT_TRUE(first) << first.message();
  const auto dir = test::tempDir();
  ASSERT_TRUE(writeHandEyeSamples(dir / "samples.yml", {s.board.toString(), s.samples}));
  auto read = readHandEyeSamples(dir / "samples.yml");
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->board, "chessboard:9x6:25");
  ASSERT_EQ(read->samples.size(), 10u);
  EXPECT_EQ(read->samples[3].image, "pose3.png");
  auto again = calibrateHandEye(s.camera, parseBoardSpec(read->board).value(), read->samples);
  ASSERT_TRUE(again) << again.message();
  EXPECT_MATRIX_NEAR(again->refined.flange_from_camera.matrix(), first->refined.flange_from_camera.matrix(), 1e-4);
  // handeye.yml as the system panel reads it.
  ASSERT_TRUE(writeHandEye(dir / "handeye.yml", again->refined.flange_from_camera));
  auto loaded = readHandEye(dir / "handeye.yml");
  ASSERT_TRUE(loaded) << loaded.message();
  EXPECT_MATRIX_NEAR(loaded->matrix(), again->refined.flange_from_camera.matrix(), 1e-9);
}

TEST(HandEye, SampleFileErrorsNameTheKey) {
  const auto dir = test::tempDir();
  HandEyeSampleSet set;
  set.samples.resize(2);
  ASSERT_TRUE(writeHandEyeSamples(dir / "s.yml", set));
  auto ok = readHandEyeSamples(dir / "s.yml");
  ASSERT_TRUE(ok) << ok.message();
  {
    cv::FileStorage fs((dir / "bad.yml").string(), cv::FileStorage::WRITE);
    fs << "sample_count" << 1;
  }
  auto bad = readHandEyeSamples(dir / "bad.yml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("bad.yml"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("sample_0_world_from_flange"), std::string::npos) << bad.message();
}

TEST(HandEyeDiversity, WarnsAboutLittleRotationAndParallelAxes) {
  // Rotations about one axis only.
  std::vector<Isometry3> parallel;
  for (int i = 0; i < 10; ++i) {
    parallel.push_back(makeIsometry(Eigen::AngleAxisd(degToRad(8.0 * i), Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                    Eigen::Vector3d(600 + 10 * i, 0, 500)));
  }
  const PoseDiversity one_axis = assessPoseDiversity(parallel);
  EXPECT_NEAR(one_axis.axis_spread_deg, 0.0, 1e-6);
  EXPECT_LT(one_axis.score, 0.05);
  ASSERT_FALSE(one_axis.warnings.empty());
  EXPECT_NE(one_axis.warnings.back().find("nearly parallel"), std::string::npos) << one_axis.warnings.back();

  // Small rotations about varied axes; two poses almost the same.
  std::vector<Isometry3> small;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(i), std::sin(i), 0.5).normalized();
    small.push_back(makeIsometry(Eigen::AngleAxisd(degToRad(4.0 + 0.1 * i), axis).toRotationMatrix(),
                                 Eigen::Vector3d(600, 10 * i, 500)));
  }
  const PoseDiversity little = assessPoseDiversity(small);
  std::string all;
  for (const auto& w : little.warnings) all += w + "\n";
  EXPECT_NE(all.find("too little rotation"), std::string::npos) << all;
  EXPECT_GT(little.degenerate_pairs, 0);
  EXPECT_NE(all.find("carry no rotation information"), std::string::npos) << all;
}

TEST(HandEye, DegenerateInputsAreClearErrors) {
  Scenario s = makeScenario(test::rng(), 6, 0.1);
  // Identical poses.
  auto same = s.samples;
  same[4].world_from_flange = same[1].world_from_flange;
  auto identical = calibrateHandEye(s.camera, s.board, same);
  ASSERT_FALSE(identical);
  EXPECT_NE(identical.message().find("identical robot poses"), std::string::npos) << identical.message();
  EXPECT_NE(identical.message().find("pose1.png"), std::string::npos) << identical.message();
  EXPECT_NE(identical.message().find("pose4.png"), std::string::npos) << identical.message();
  // Too few poses (board not detected in the others).
  auto few = s.samples;
  for (size_t i = 2; i < few.size(); ++i) few[i].image_points.clear();
  auto too_few = calibrateHandEye(s.camera, s.board, few);
  ASSERT_FALSE(too_few);
  EXPECT_NE(too_few.message().find("too few poses: 2"), std::string::npos) << too_few.message();
  EXPECT_NE(too_few.message().find("board not detected"), std::string::npos) << too_few.message();
  // Point count mismatch.
  auto short_points = s.samples;
  short_points[0].image_points.resize(10);
  auto mismatch = calibrateHandEye(s.camera, s.board, short_points);
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.message().find("10 image points"), std::string::npos) << mismatch.message();
}

}  // namespace
}  // namespace seampilot
