// Calibration files (docs/file-formats.md), all cv::FileStorage YAML:
//   psvs.yml                      PsvsParameters (px, mm)
//   intrinsics.yml, extrinsics.yml a two-camera rig exactly as OpenCV's samples/cpp/stereo_calib.cpp
//                                 writes it (M1 D1 M2 D2 / R T R1 R2 P1 P2 Q), T in mm
//   handeye.yml                   F_T_C = flange_from_camera, 4x4, mm
//   flange.yml                    W_T_F = world_from_flange, 4x4, mm
// Readers return an error naming the file and the key for anything missing, malformed or
// impossible; writers go through writeFileAtomically, so a failed write keeps the old file.
#pragma once

#include <filesystem>

#include "seampilot/core/error.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"

namespace seampilot {

// Refuses (without touching the file) parameters that PsvsParameters::validate() rejects.
Status writePsvsRig(const std::filesystem::path& file, const PsvsParameters& rig);
Result<PsvsParameters> readPsvsRig(const std::filesystem::path& file);

// `dir` holds intrinsics.yml (M1 D1 M2 D2, plus image_width / image_height, which OpenCV's
// own readers ignore) and extrinsics.yml (R T, plus R1 R2 P1 P2 Q when rig.rectification is
// set). stereo_calib's files carry no image size: then both cameras come back with
// width = height = 0 and the caller fills them from the images before StereoRig::validate().
// A rig whose cameras both have width = height = 0 is written without the size keys.
// extrinsics.yml is replaced just before intrinsics.yml; a failure of either keeps both old
// files.
Status writeStereoRig(const std::filesystem::path& dir, const StereoRig& rig);
Result<StereoRig> readStereoRig(const std::filesystem::path& dir);

// handeye.yml: F_T_C (authoritative), plus quaternion_wxyz and translation_mm for other tools;
// when present they must agree with F_T_C (1e-6 rad, 1e-6 mm).
Status writeHandEye(const std::filesystem::path& file, const Isometry3& flange_from_camera);
Result<Isometry3> readHandEye(const std::filesystem::path& file);

// flange.yml: W_T_F.
Status writeFlangePose(const std::filesystem::path& file, const Isometry3& world_from_flange);
Result<Isometry3> readFlangePose(const std::filesystem::path& file);

}  // namespace seampilot
