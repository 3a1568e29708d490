// The bad-input battery (docs/reliability.md): seampilot-cli run in process on broken images,
// rig files, pipelines, picks, options, folders and outputs. Every case must exit 1 (failure)
// or 2 (usage) with a message naming the cause, within a time limit (no hang), and leave its
// output folder empty (no partial file, no temporary). Conversions the application makes by
// design (16-bit and colour images where grey is processed) are checked separately: same
// result as the 8-bit grey input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_runner.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeText(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

// Replaces the data list of an !!opencv-matrix `key` in a YAML file.
void replaceMatrixData(const fs::path& file, const std::string& key, const std::string& data) {
  std::string text = readText(file);
  const auto at = text.find("\n" + key + ":");
  ASSERT_NE(at, std::string::npos) << key;
  const auto begin = text.find("data:", at);
  const auto end = text.find(']', begin);
  text.replace(begin, end + 1 - begin, "data: " + data);
  writeText(file, text);
}

void replaceLine(const fs::path& file, const std::string& key, const std::string& line) {
  std::string text = readText(file);
  const auto at = text.find("\n" + key + ":");
  ASSERT_NE(at, std::string::npos) << key;
  const auto end = text.find('\n', at + 1);
  text.replace(at + 1, end - at - 1, line);
  writeText(file, text);
}

// CRC-32 (PNG chunks).
std::uint32_t crc32Of(const std::string& bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char byte : bytes) {
    crc ^= byte;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// A real 2x2 PNG whose header then claims width x height: the data runs out while decoding.
std::string pngClaiming(std::uint32_t width, std::uint32_t height, int type) {
  std::vector<uchar> encoded;
  cv::imencode(".png", cv::Mat(2, 2, type, cv::Scalar::all(128)), encoded);
  std::string png(encoded.begin(), encoded.end());
  const auto put32 = [&](std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) png[at + i] = static_cast<char>(v >> (24 - 8 * i));
  };
  put32(16, width);  // IHDR data starts at 16: width, height
  put32(20, height);
  put32(29, crc32Of(png.substr(12, 17)));  // CRC over "IHDR" and its 13 bytes
  return png;
}

// Files every case draws on, made once: a PSVS and a stereo scene, broken copies of their
// images and rig files, broken pipelines and path files.
struct Inputs {
  fs::path root, psvs, stereo;
  std::string seam_click;  // on the PSVS scene's seam (right view)

  fs::path operator/(const std::string& name) const { return root / name; }
};

// Makes every input file in the empty folder `root`.
void makeInputs(const fs::path& root) {
  Inputs in;
  in.root = root;
  in.psvs = root / "psvs";
  in.stereo = root / "stereo";
  auto synth = test::runCli({"synth", "--rig", "psvs", "--shape", "straight", "--out", in.psvs.string()});
  EXPECT_EQ(synth.code, 0) << synth.err;
  synth = test::runCli({"synth", "--rig", "stereo", "--shape", "straight", "--out", in.stereo.string()});
  EXPECT_EQ(synth.code, 0) << synth.err;
  synth = test::runCli(
      {"synth", "--rig", "psvs", "--shape", "straight", "--bit-depth", "16", "--out", (in / "psvs16").string()});
  EXPECT_EQ(synth.code, 0) << synth.err;

  // Images.
  const std::string png = readText(in.psvs / "complex.png");
  writeText(in / "truncated.png", png.substr(0, png.size() / 2));
  std::string corrupt = png;
  for (std::size_t i = 64; i < corrupt.size(); i += 7) corrupt[i] = static_cast<char>(corrupt[i] ^ 0x5A);
  writeText(in / "corrupt.png", corrupt);
  writeText(in / "empty.png", "");
  writeText(in / "text.png", "not an image\n");
  cv::imwrite((in / "small.png").string(), cv::Mat(200, 300, CV_8UC1, cv::Scalar(128)));
  cv::imwrite((in / "thin.png").string(), cv::Mat(100000, 1, CV_8UC1, cv::Scalar(128)));
  writeText(in / "huge_grey.png", pngClaiming(30000, 30000, CV_8UC1));
  writeText(in / "huge_colour.png", pngClaiming(30000, 30000, CV_8UC3));
  cv::Mat grey = cv::imread((in.psvs / "complex.png").string(), cv::IMREAD_UNCHANGED), colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  cv::imwrite((in / "colour.png").string(), colour);
  fs::create_directories(in / "corrupt_frames");
  fs::copy_file(in / "corrupt.png", in / "corrupt_frames/frame_000.png");
  fs::copy_file(in / "truncated.png", in / "corrupt_frames/frame_001.png");
  fs::create_symlink("loop", in / "loop");  // unreadable for every user, root included

  // PSVS rig files.
  for (const char* name : {"nan", "b0", "bneg", "av0", "nokey"})
    fs::copy_file(in.psvs / "psvs.yml", in / (std::string(name) + ".yml"));
  replaceLine(in / "nan.yml", "a_u", "a_u: .nan");
  replaceLine(in / "b0.yml", "b", "b: 0.");
  replaceLine(in / "bneg.yml", "b", "b: -80.");
  replaceLine(in / "av0.yml", "a_v", "a_v: 0.");
  replaceLine(in / "nokey.yml", "v_0", "# v_0 removed");
  writeText(in / "empty.yml", "");
  writeText(in / "garbage.yml", "%YAML:1.0\n---\na_u: [1, 2\n  b: {{{\n");

  // Stereo rigs.
  for (const char* name : {"st_m1", "st_d1", "st_r", "st_t", "st_noext"})
    fs::copy(in.stereo, in / name, fs::copy_options::recursive);
  replaceMatrixData(in / "st_m1/intrinsics.yml", "M1", "[ 0., 0., 0., 0., 0., 0., 0., 0., 0. ]");
  replaceMatrixData(in / "st_d1/intrinsics.yml", "D1", "[ .nan, 0., 0., 0., 0. ]");
  replaceMatrixData(in / "st_r/extrinsics.yml", "R", "[ 0., 0., 0., 0., 0., 0., 0., 0., 0. ]");
  replaceMatrixData(in / "st_t/extrinsics.yml", "T", "[ 0., 0., 0. ]");
  fs::remove(in / "st_noext/extrinsics.yml");

  // Hand-eye and flange.
  fs::copy_file(in.psvs / "handeye.yml", in / "handeye_singular.yml");
  replaceMatrixData(in / "handeye_singular.yml", "F_T_C",
                    "[ 0., 0., 0., 1., 0., 0., 0., 2., 0., 0., 0., 3., 0., 0., 0., 1. ]");
  fs::copy_file(in.psvs / "handeye.yml", in / "handeye_nan.yml");
  replaceMatrixData(in / "handeye_nan.yml", "F_T_C",
                    "[ 1., 0., 0., .nan, 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]");
  fs::copy_file(in.psvs / "flange.yml", in / "flange_scaled.yml");
  replaceMatrixData(in / "flange_scaled.yml", "W_T_F",
                    "[ 2., 0., 0., 1., 0., 2., 0., 2., 0., 0., 2., 3., 0., 0., 0., 1. ]");

  // Pipelines.
  writeText(in / "pl_unknown.yml", "steps:\n  - { op: blur }\n");
  writeText(in / "pl_even.yml", "steps:\n  - { op: median, ksize: 4 }\n");
  writeText(in / "pl_nan.yml", "steps:\n  - { op: gaussian, sigma: .nan }\n");

  // Path files for send.
  writeText(in / "p_nan.txt", "1 2 nan 0 0 0\n");
  writeText(in / "p_empty.txt", "# nothing\n");
  writeText(in / "p_far.txt", "5000 0 0 0 0 0\n");
  writeText(in / "p_short.txt", "500 0 300\n");
}

// ctest runs each case in a process of its own: the first one makes the inputs (three
// synthesized scenes and the broken copies, several seconds under ASan) and the others reuse
// them. The folder is named after this binary's path, size and time, so a rebuilt binary makes
// its own; it is built under a temporary name and renamed when complete (a process that loses
// the race uses the winner's). Folders of earlier builds are removed after a day.
fs::path sharedInputFolder() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  const auto size = fs::file_size(exe, error);
  const auto time = fs::last_write_time(exe, error).time_since_epoch().count();
  const std::string key = exe.string() + ":" + std::to_string(size) + ":" + std::to_string(time);
  const std::string prefix = "seampilot-bad-input-";
  const fs::path root = fs::temp_directory_path() / (prefix + std::to_string(std::hash<std::string>{}(key)));
  if (fs::exists(root / "complete", error)) return root;
  const fs::path building = root.string() + ".tmp-" + std::to_string(::getpid());
  fs::remove_all(building, error);
  fs::create_directories(building);
  makeInputs(building);
  writeText(building / "complete", key + "\n");
  fs::rename(building, root, error);
  if (error) fs::remove_all(building, error);  // another process renamed its copy first
  const auto now = fs::file_time_type::clock::now();
  for (const auto& entry : fs::directory_iterator(fs::temp_directory_path(), error)) {
    const std::string name = entry.path().filename().string();
    std::error_code age_error;
    if (name.rfind(prefix, 0) == 0 && entry.path() != root &&
        now - fs::last_write_time(entry.path(), age_error) > std::chrono::hours(24) && !age_error) {
      fs::remove_all(entry.path(), age_error);
    }
  }
  return root;
}

const Inputs& inputs() {
  static const Inputs made = [] {
    Inputs in;
    in.root = sharedInputFolder();
    in.psvs = in.root / "psvs";
    in.stereo = in.root / "stereo";
    auto truth = readGroundTruth(in.psvs / "ground_truth.yml");
    auto rig = readPsvsRig(in.psvs / "psvs.yml");
    EXPECT_TRUE(truth && rig);
    const auto& seam = truth->seams.at(0);
    const auto pixels = PsvsModel(*rig).project(seam.points[seam.points.size() / 2]);
    in.seam_click = std::to_string(static_cast<int>(std::lround(pixels->right.x()))) + "," +
                    std::to_string(static_cast<int>(std::lround(pixels->right.y())));

    return in;
  }();
  return made;
}

std::string s(const fs::path& path) {
  return path.string();
}

// Every case writes (if anything) into `out`, an empty folder of its own.
struct Case {
  std::string name;
  std::function<std::vector<std::string>(const Inputs&, const fs::path& out)> args;
  std::vector<int> codes;             // allowed exit codes (1 and/or 2)
  std::vector<std::string> messages;  // substrings of stderr naming the cause
  // Set up around the run (a limit, a permission) and undone after.
  std::function<void()> before = nullptr, after = nullptr;
  // Files in `out` written completely before the failure: name and line count.
  std::vector<std::pair<std::string, int>> complete = {};
};

std::vector<std::string> psvsPath(const Inputs& in, const fs::path& out, std::vector<std::string> extra) {
  std::vector<std::string> args{
      "path",        "--rig", s(in.psvs / "psvs.yml"), "--complex", s(in.psvs / "complex.png"), "--seam",
      in.seam_click, "--out", s(out / "path.txt")};
  for (auto& e : extra) args.push_back(std::move(e));
  return args;
}
// The PSVS path command with option `key` replaced by (or added as) `value`.
std::vector<std::string> psvsWith(const Inputs& in, const fs::path& out, const std::string& key, std::string value) {
  auto args = psvsPath(in, out, {});
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == key) {
      args[i + 1] = std::move(value);
      return args;
    }
  }
  args.push_back(key);
  args.push_back(std::move(value));
  return args;
}
std::vector<std::string> stereoPath(const Inputs& in, const fs::path& out, const fs::path& rig, const fs::path& right) {
  return {"path",   "--rig",  s(rig),    "--left", s(in.stereo / "left.png"), "--right",
          s(right), "--seam", "320,256", "--out",  s(out / "path.txt")};
}

// Full disk: files may not grow beyond 512 bytes (RLIMIT_FSIZE; writes fail with EFBIG).
rlimit saved_limit;
void diskFull() {
  std::signal(SIGXFSZ, SIG_IGN);
  getrlimit(RLIMIT_FSIZE, &saved_limit);
  rlimit limit = saved_limit;
  limit.rlim_cur = 512;
  setrlimit(RLIMIT_FSIZE, &limit);
}
void diskBack() {
  setrlimit(RLIMIT_FSIZE, &saved_limit);
}

// A read-only output folder: chmod 0555 for a normal user; root writes anywhere, so for root
// a folder of /proc, where nobody can create files.
fs::path readOnlyFolder(const fs::path& out) {
  if (::geteuid() == 0) return "/proc/self";
  fs::create_directories(out / "locked");
  fs::permissions(out / "locked", fs::perms::owner_read | fs::perms::owner_exec);
  return out / "locked";
}

const std::vector<Case>& cases() {
  static const std::vector<Case> all = {
      // ---- images ----
      {"TruncatedPng",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "truncated.png")); },
       {1},
       {"truncated.png", "not a readable image"}},
      {"CorruptPng",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "corrupt.png")); },
       {1},
       {"corrupt.png", "not a readable image"}},
      {"EmptyImageFile",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "empty.png")); },
       {1},
       {"empty.png", "empty file, not an image"}},
      {"TextAsImage",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "text.png")); },
       {1},
       {"text.png", "not a PNG, JPEG, TIFF, BMP, PNM or WebP image"}},
      {"MissingImage",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "nothere.png")); },
       {1},
       {"nothere.png", "no such file"}},
      {"FolderAsImage",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in.psvs)); },
       {1},
       {"psvs", "is a folder, not an image file"}},
      {"ImageSizeNotTheRigs",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "small.png")); },
       {1},
       {"small.png", "300x200", "512x512"}},
      {"Image1x100000",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "thin.png")); },
       {1},
       {"thin.png", "1x100000"}},
      {"HugeGreyHeader",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "huge_grey.png")); },
       {1},
       {"huge_grey.png", "not a readable image"}},
      {"HugeColourHeader",
       [](auto& in, auto& out) { return psvsWith(in, out, "--complex", s(in / "huge_colour.png")); },
       {1},
       {"huge_colour.png", "not a readable image"}},
      {"StereoPairSizesDiffer",
       [](auto& in, auto& out) { return stereoPath(in, out, in.stereo, in / "small.png"); },
       {1},
       {"640x512", "300x200"}},
      {"StereoRightMissing",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"path",   "--rig", s(in.stereo), "--left",           s(in.stereo / "left.png"),
                                         "--seam", "10,10", "--out",      s(out / "path.txt")};
       },
       {2},
       {"--right"}},
      // ---- PSVS rig ----
      {"RigNaN",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "nan.yml")); },
       {1},
       {"nan.yml", "key 'a_u'", "finite"}},
      {"RigZeroBaseline",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "b0.yml")); },
       {1},
       {"b0.yml", "key 'b'"}},
      {"RigNegativeBaseline",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "bneg.yml")); },
       {1},
       {"bneg.yml", "key 'b'", "-80"}},
      {"RigZeroFocalLength",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "av0.yml")); },
       {1},
       {"av0.yml", "key 'a_v'"}},
      {"RigMissingKey",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "nokey.yml")); },
       {1},
       {"nokey.yml", "v_0"}},
      {"RigEmptyFile",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "empty.yml")); },
       {1},
       {"empty.yml"}},
      {"RigNotYaml",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "garbage.yml")); },
       {1},
       {"garbage.yml"}},
      {"RigMissingFile",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in / "nothere.yml")); },
       {1},
       {"nothere.yml"}},
      {"PsvsRigIsAFolder",
       [](auto& in, auto& out) { return psvsWith(in, out, "--rig", s(in.psvs)); },
       {1},
       {"psvs.yml file, not a folder"}},
      // ---- stereo rig ----
      {"StereoSingularCameraMatrix",
       [](auto& in, auto& out) { return stereoPath(in, out, in / "st_m1", in.stereo / "right.png"); },
       {1},
       {"intrinsics.yml", "key 'M1'"}},
      {"StereoNaNDistortion",
       [](auto& in, auto& out) { return stereoPath(in, out, in / "st_d1", in.stereo / "right.png"); },
       {1},
       {"intrinsics.yml", "key 'D1'", "finite"}},
      {"StereoSingularRotation",
       [](auto& in, auto& out) { return stereoPath(in, out, in / "st_r", in.stereo / "right.png"); },
       {1},
       {"extrinsics.yml", "key 'R'", "det = 0"}},
      {"StereoZeroBaseline",
       [](auto& in, auto& out) { return stereoPath(in, out, in / "st_t", in.stereo / "right.png"); },
       {1},
       {"extrinsics.yml", "key 'T'", "baseline"}},
      {"StereoMissingExtrinsics",
       [](auto& in, auto& out) { return stereoPath(in, out, in / "st_noext", in.stereo / "right.png"); },
       {1},
       {"extrinsics.yml"}},
      // ---- hand-eye and flange ----
      {"HandEyeSingular",
       [](auto& in, auto& out) {
         return psvsPath(in, out, {"--handeye", s(in / "handeye_singular.yml"), "--flange", s(in.psvs / "flange.yml")});
       },
       {1},
       {"handeye_singular.yml", "key 'F_T_C'", "not a rotation"}},
      {"HandEyeNaN",
       [](auto& in, auto& out) {
         return psvsPath(in, out, {"--handeye", s(in / "handeye_nan.yml"), "--flange", s(in.psvs / "flange.yml")});
       },
       {1},
       {"handeye_nan.yml", "F_T_C"}},
      {"FlangeNotRigid",
       [](auto& in, auto& out) {
         return psvsPath(in, out, {"--handeye", s(in.psvs / "handeye.yml"), "--flange", s(in / "flange_scaled.yml")});
       },
       {1},
       {"flange_scaled.yml", "key 'W_T_F'"}},
      {"HandEyeWithoutFlange",
       [](auto& in, auto& out) {
         return psvsPath(in, out, {"--handeye", s(in.psvs / "handeye.yml")});
       },
       {1, 2},
       {"--flange"}},
      // ---- pipeline ----
      {"PipelineUnknownOp",
       [](auto& in, auto& out) { return psvsWith(in, out, "--pipeline", s(in / "pl_unknown.yml")); },
       {1},
       {"pl_unknown.yml", "unknown op 'blur'"}},
      {"PipelineEvenKernel",
       [](auto& in, auto& out) { return psvsWith(in, out, "--pipeline", s(in / "pl_even.yml")); },
       {1},
       {"pl_even.yml", "ksize = 4"}},
      {"PipelineNaNParameter",
       [](auto& in, auto& out) { return psvsWith(in, out, "--pipeline", s(in / "pl_nan.yml")); },
       {1},
       {"pl_nan.yml", "sigma"}},
      {"PipelineMissingFile",
       [](auto& in, auto& out) { return psvsWith(in, out, "--pipeline", s(in / "none.yml")); },
       {1},
       {"none.yml"}},
      // ---- picks and parameters ----
      {"SeamOffTheImage",
       [](auto& in, auto& out) { return psvsWith(in, out, "--seam", "5000,5000"); },
       {1},
       {"--seam 5000,5000", "outside"}},
      {"SeamNegativePixel",
       [](auto& in, auto& out) { return psvsWith(in, out, "--seam", "-3,10"); },
       {1},
       {"--seam -3,10", "outside"}},
      {"AreaOffTheImage",
       [](auto& in, auto& out) { return psvsWith(in, out, "--area", "5000,5000,10,10"); },
       {1},
       {"--area 5000,5000,10,10"}},
      {"AreaEmpty",
       [](auto& in, auto& out) { return psvsWith(in, out, "--area", "10,10,0,0"); },
       {2},
       {"--area 10,10,0,0"}},
      {"AbsurdPointCount",
       [](auto& in, auto& out) { return psvsWith(in, out, "--points", "100000"); },
       {2},
       {"--points 100000"}},
      {"ZeroPointCount", [](auto& in, auto& out) { return psvsWith(in, out, "--points", "0"); }, {2}, {"--points 0"}},
      {"AbsurdSeedCount",
       [](auto& in, auto& out) { return psvsWith(in, out, "--max-seeds", "1000"); },
       {2},
       {"--max-seeds 1000"}},
      {"NegativeMinDepth",
       [](auto& in, auto& out) { return psvsWith(in, out, "--min-depth", "-5"); },
       {2},
       {"--min-depth"}},
      {"InvertedDepthRange",
       [](auto& in, auto& out) {
         auto args = psvsWith(in, out, "--min-depth", "500");
         args.insert(args.end(), {"--max-depth", "100"});
         return args;
       },
       {2},
       {"--max-depth"}},
      {"UnknownFormat",
       [](auto& in, auto& out) { return psvsWith(in, out, "--format", "xml"); },
       {2},
       {"--format", "xml"}},
      // ---- outputs ----
      {"OutputFolderMissing",
       [](auto& in, auto& out) { return psvsWith(in, out, "--out", s(out / "nothere/path.txt")); },
       {1},
       {"nothere", "does not exist"}},
      {"OutputFolderReadOnly",
       [](auto& in, auto& out) { return psvsWith(in, out, "--out", s(readOnlyFolder(out) / "path.txt")); },
       {1},
       {"path.txt", "cannot open for writing"}},
      {"OutputIsAFolder",
       [](auto& in, auto& out) {
         fs::create_directories(out / "taken");
         return psvsWith(in, out, "--out", s(out / "taken"));
       },
       {1},
       {"taken"}},
      {"DiskFullPath",
       [](auto& in, auto& out) { return psvsPath(in, out, {}); },
       {1},
       {"path.txt", "disk full"},
       diskFull,
       diskBack},
      // The path (3 points, under the limit) is written first and complete; the overlay fails.
      {"DiskFullOverlayPng",
       [](auto& in, auto& out) {
         return psvsPath(in, out, {"--points", "3", "--overlay", s(out / "overlay.png")});
       },
       {1},
       {"overlay.png", "cannot write"},
       diskFull,
       diskBack,
       {{"path.txt", 3}}},
      {"DiskFullSynth",
       [](auto&, auto& out) {
         return std::vector<std::string>{"synth", "--rig", "stereo", "--shape", "straight", "--out", s(out)};
       },
       {1},
       {"cannot write"},
       diskFull,
       diskBack},
      // ---- disparity ----
      {"DisparitySizesDiffer",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"disparity",         "--left", s(in.stereo / "left.png"), "--right",
                                         s(in / "small.png"), "--out",  s(out / "d.png")};
       },
       {1},
       {"640x512", "300x200"}},
      {"DisparityAbsurdRange",
       [](auto& in, auto& out) {
         return std::vector<std::string>{
             "disparity", "--left", s(in.stereo / "left.png"), "--right", s(in.stereo / "right.png"), "--max-disparity",
             "100000",    "--out",  s(out / "d.png")};
       },
       {2},
       {"max_disparity", "100000"}},
      {"DisparityCorruptImage",
       [](auto& in, auto& out) {
         return std::vector<std::string>{
             "disparity", "--left",        s(in / "corrupt.png"), "--right", s(in.stereo / "right.png"),
             "--out",     s(out / "d.png")};
       },
       {1},
       {"corrupt.png"}},
      // ---- calibrate ----
      {"CalibrateUnreadableFolder",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"calibrate", "intrinsics",        "--images", s(in / "loop"),
                                         "--board",   "chessboard:9x6:25", "--out",    s(out)};
       },
       {1},
       {"loop"}},
      {"CalibrateCorruptImages",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"calibrate", "intrinsics",        "--images", s(in / "corrupt_frames/*.png"),
                                         "--board",   "chessboard:9x6:25", "--out",    s(out)};
       },
       {1},
       {"corrupt_frames/frame_00", "not a readable image (corrupt or truncated)"}},
      {"CalibrateNoMatch",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"calibrate", "intrinsics",        "--images", s(in / "none/*.png"),
                                         "--board",   "chessboard:9x6:25", "--out",    s(out)};
       },
       {1},
       {"matches no file"}},
      // ---- track ----
      {"TrackUnreadableFolder",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"track",      "--left",   s(in / "loop"), "--right", s(in / "loop"),   "--rig",
                                         s(in.stereo), "--target", "10,10",        "--out",   s(out / "t.json")};
       },
       {1},
       {"loop"}},
      {"TrackMissingSequence",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"track",      "--left",   s(in / "none"), "--right", s(in / "none"),   "--rig",
                                         s(in.stereo), "--target", "10,10",        "--out",   s(out / "t.json")};
       },
       {1},
       {"none", "no such file"}},
      {"TrackCorruptFrames",
       [](auto& in, auto& out) {
         return std::vector<std::string>{"track",
                                         "--left",
                                         s(in / "corrupt_frames"),
                                         "--right",
                                         s(in / "corrupt_frames"),
                                         "--rig",
                                         s(in.stereo),
                                         "--target",
                                         "10,10",
                                         "--out",
                                         s(out / "t.json")};
       },
       {1},
       {"frame_000.png", "not a readable image"}},
      // ---- robot ----
      {"SendNaNInPathFile",
       [](auto& in, auto&) {
         return std::vector<std::string>{"send", "--simulator", "--fast", "--dry-run", s(in / "p_nan.txt")};
       },
       {1},
       {"p_nan.txt:1", "'nan' is not a number"}},
      {"SendEmptyPathFile",
       [](auto& in, auto&) {
         return std::vector<std::string>{"send", "--simulator", "--fast", "--dry-run", s(in / "p_empty.txt")};
       },
       {1},
       {"p_empty.txt", "no points"}},
      {"SendOutOfReach",
       [](auto& in, auto&) {
         return std::vector<std::string>{"send", "--simulator", "--fast", "--dry-run", s(in / "p_far.txt")};
       },
       {1},
       {"p_far.txt", "out of reach", "nothing was sent"}},
      {"SendShortLine",
       [](auto& in, auto&) {
         return std::vector<std::string>{"send", "--simulator", "--fast", "--dry-run", s(in / "p_short.txt")};
       },
       {1},
       {"p_short.txt:1", "expected 6 numbers"}},
      {"SendUnreadablePathFile",
       [](auto& in, auto&) {
         return std::vector<std::string>{"send", "--simulator", "--fast", "--dry-run", s(in / "loop")};
       },
       {1},
       {"loop", "cannot open"}},
      {"SendNegativeSpeed",
       [](auto& in, auto&) {
         return std::vector<std::string>{"send", "--simulator", "--fast", "--speed", "-1", s(in / "p_far.txt")};
       },
       {2},
       {"speed", "-1"}},
      {"JogNaN",
       [](auto&, auto&) {
         return std::vector<std::string>{"jog", "--simulator", "--fast", "--dx", "nan"};
       },
       {1, 2},
       {"not finite"}},
      {"JogFarOutside",
       [](auto&, auto&) {
         return std::vector<std::string>{"jog", "--simulator", "--fast", "--dx", "100000"};
       },
       {1},
       {"nothing was sent"}},
      {"PoseZeroCycle",
       [](auto&, auto&) {
         return std::vector<std::string>{"pose", "--simulator", "--fast", "--cycle-ms", "0"};
       },
       {2},
       {"cycle period 0 ms"}},
      // ---- synth ----
      {"SynthOutIsAFile",
       [](auto& in,
          auto&) { return std::vector<std::string>{"synth", "--rig", "psvs", "--out", s(in.psvs / "complex.png")}; },
       {1},
       {"complex.png", "Not a directory"}},
      {"SynthNegativeDistance",
       [](auto&,
          auto&
              out) { return std::vector<std::string>{"synth", "--rig", "psvs", "--distance", "-5", "--out", s(out)}; },
       {2},
       {"--distance", "-5"}},
  };
  return all;
}

class BadInput : public ::testing::TestWithParam<std::size_t> {};

TEST_P(BadInput, ExitsWithAMessageAndNoOutput) {
  const Case& c = cases().at(GetParam());
  const Inputs& in = inputs();
  const fs::path out = test::tempDir() / "out";
  fs::create_directories(out);
  const auto args = c.args(in, out);
  if (c.before) c.before();
  const auto start = std::chrono::steady_clock::now();
  const test::CliRun run = test::runCli(args);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (c.after) c.after();

  EXPECT_THAT(c.codes, ::testing::Contains(run.code)) << run.err;
  for (const auto& message : c.messages) EXPECT_THAT(run.err, HasSubstr(message));
  EXPECT_THAT(run.err, ::testing::Not(HasSubstr("internal error")));
  EXPECT_LT(seconds, 60.0) << "no hang";
  // No partial output and no temporary left behind (only folders the case made itself, and
  // files it wrote completely before the failure).
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (entry.is_directory()) continue;
    const auto complete = std::find_if(c.complete.begin(), c.complete.end(),
                                       [&](const auto& file) { return entry.path() == out / file.first; });
    if (complete == c.complete.end()) {
      ADD_FAILURE() << "left behind: " << entry.path();
      continue;
    }
    const std::string text = readText(entry.path());
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), complete->second) << entry.path();
  }
  if (::geteuid() != 0 && fs::exists(out / "locked")) fs::permissions(out / "locked", fs::perms::owner_all);
}

INSTANTIATE_TEST_SUITE_P(Battery, BadInput, ::testing::Range<std::size_t>(0, cases().size()),
                         [](const auto& info) { return cases().at(info.param).name; });

TEST(BadInputBattery, HasAtLeastFortyCases) {
  EXPECT_GE(cases().size(), 40u);
}

// Conversions by design (docs/pipeline.md, prepareInput): a colour complex image gives the
// grey one's path exactly; a 16-bit one (grey x 257, scaled by 1/256 so bright pixels round
// up by one level) traces the same seam: every point within 0.5 mm of the grey path's polyline
// (the edge ends may move by a few pixels, so the points are not compared one by one).
std::vector<std::array<double, 6>> readRows(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::array<double, 6>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::array<double, 6> row{};
    for (double& v : row) fields >> v;
    rows.push_back(row);
  }
  return rows;
}

TEST(BadInputBattery, ColourAndSixteenBitImagesGiveTheGreyPath) {
  const Inputs& in = inputs();
  const fs::path out = test::tempDir();
  // The dark-line pipeline: the default one traces both rims of the line as one loop.
  const std::string pipeline = (test::sourceDir() / "config/pipelines/dark_line_centre.yml").string();
  const auto run = [&](const fs::path& complex) {
    auto args = psvsWith(in, out, "--complex", s(complex));
    args.insert(args.end(), {"--pipeline", pipeline});
    return test::runCli(args);
  };
  const test::CliRun grey = run(in.psvs / "complex.png");
  ASSERT_EQ(grey.code, 0) << grey.err;
  const std::string grey_text = readText(out / "path.txt");
  fs::rename(out / "path.txt", out / "grey.txt");

  const test::CliRun colour = run(in / "colour.png");
  ASSERT_EQ(colour.code, 0) << colour.err;
  EXPECT_EQ(readText(out / "path.txt"), grey_text);

  const test::CliRun deep = run(in / "psvs16/complex.png");
  ASSERT_EQ(deep.code, 0) << deep.err;
  const auto a = readRows(out / "grey.txt"), b = readRows(out / "path.txt");
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 2u);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const Eigen::Vector3d p(b[i][0], b[i][1], b[i][2]);
    double nearest = 1e300;
    for (std::size_t j = 0; j + 1 < a.size(); ++j) {
      const Eigen::Vector3d p0(a[j][0], a[j][1], a[j][2]), p1(a[j + 1][0], a[j + 1][1], a[j + 1][2]);
      const double t = std::clamp((p - p0).dot(p1 - p0) / std::max((p1 - p0).squaredNorm(), 1e-12), 0.0, 1.0);
      nearest = std::min(nearest, (p0 + t * (p1 - p0) - p).norm());
    }
    EXPECT_LT(nearest, 0.5) << "point " << i;
  }
}

}  // namespace
}  // namespace seampilot
