// `seampilot-cli synth`: renders a preset scene (docs/synthesizer.md) and writes its
// images, rig files, hand-eye, flange pose and ground truth into a folder.
#include <cstdint>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>

#include "commands.h"
#include "seampilot/core/scene_synth.h"

namespace seampilot::cli {
namespace {

struct SynthArguments {
  std::string rig;
  std::string shape = "weld";
  std::string style = "line";
  double distance_mm = 400.0;
  double tilt_deg = 25.0;
  double tilt_axis_deg = 20.0;
  double spin_deg = 8.0;
  double l_mm = 0.0;
  double m_mm = 0.0;
  double toe_in_deg = 1.5;
  double line_width_mm = 1.5;
  double texture_rms = 15.0;
  int supersample = 5;
  int edge_refinement = 4;
  double noise = 0.0;
  std::uint64_t seed = 1;
  int bit_depth = 8;
  std::string out;

  CLI::Option* l_option = nullptr;
  CLI::Option* m_option = nullptr;
  CLI::Option* toe_in_option = nullptr;
};

std::string number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

// The options as given or defaulted, so that ground_truth.yml says how to make the scene
// again (the output folder is left out: the file is in it).
std::string canonicalCommand(const SynthArguments& a) {
  std::ostringstream command;
  command << "seampilot-cli synth --rig " << a.rig << " --shape " << a.shape << " --style " << a.style << " --distance "
          << number(a.distance_mm) << " --tilt " << number(a.tilt_deg) << " --tilt-axis " << number(a.tilt_axis_deg)
          << " --spin " << number(a.spin_deg);
  if (a.rig == "psvs") {
    command << " --l " << number(a.l_mm) << " --m " << number(a.m_mm);
  } else {
    command << " --toe-in " << number(a.toe_in_deg);
  }
  command << " --line-width " << number(a.line_width_mm) << " --texture " << number(a.texture_rms) << " --supersample "
          << a.supersample << " --edge-refinement " << a.edge_refinement << " --noise " << number(a.noise) << " --seed "
          << a.seed << " --bit-depth " << a.bit_depth;
  return command.str();
}

Status runSynth(const SynthArguments& a, std::ostream& out) {
  if (a.rig == "stereo" && (a.l_option->count() > 0 || a.m_option->count() > 0)) {
    throw UsageError("--l and --m apply only to --rig psvs (the beam splitter's refraction terms)");
  }
  if (a.rig == "psvs" && a.toe_in_option->count() > 0) throw UsageError("--toe-in applies only to --rig stereo");
  SynthesisOptions options;
  options.rig = a.rig == "psvs" ? SynthRig::kPsvs : SynthRig::kStereo;
  options.scene.shape = seamShapeFromString(a.shape).value();
  options.scene.style = seamStyleFromString(a.style).value();
  if (options.scene.style == SeamStyle::kStepEdge && options.scene.shape == SeamShape::kTJunction) {
    throw UsageError(
        "--style step is not available for --shape tjunction: a step edge is one polyline that crosses "
        "the plate or is closed");
  }
  options.scene.distance_mm = a.distance_mm;
  options.scene.tilt_deg = a.tilt_deg;
  options.scene.tilt_axis_deg = a.tilt_axis_deg;
  options.scene.spin_deg = a.spin_deg;
  options.scene.line_width_mm = a.line_width_mm;
  options.scene.texture.rms = a.texture_rms;
  options.scene.texture.seed = a.seed;
  options.l_mm = a.l_mm;
  options.m_mm = a.m_mm;
  options.toe_in_deg = a.toe_in_deg;
  options.render.supersample = a.supersample;
  options.render.edge_refinement = a.edge_refinement;
  options.render.noise_sigma = a.noise;
  options.render.noise_seed = a.seed * 0x9E3779B97F4A7C15ULL + 1;
  options.bit_depth = a.bit_depth;
  options.command_line = canonicalCommand(a);
  if (Status status = options.validate(); !status) throw UsageError(status.message());

  const SynthesizedScene scene = synthesize(options);
  if (Status status = writeSynthesizedScene(a.out, scene); !status) return status;
  size_t points = 0;
  for (const auto& seam : scene.ground_truth.seams) points += seam.points.size();
  out << "synth: wrote " << a.out << " ("
      << (scene.psvs ? "complex.png psvs.yml" : "left.png right.png intrinsics.yml extrinsics.yml")
      << " handeye.yml flange.yml ground_truth.yml)\n";
  out << "synth: " << a.shape << " / " << a.style << ", " << scene.ground_truth.seams.size() << " seam(s), " << points
      << " ground-truth points, rendered in " << static_cast<int>(scene.render_seconds * 1e3 + 0.5)
      << " ms at S = " << a.supersample << "\n";
  if (scene.points_outside_images > 0) {
    out << "synth: warning: " << scene.points_outside_images
        << " ground-truth points fall outside an image; try a larger --distance or a smaller --tilt\n";
  }
  return Status::ok();
}

}  // namespace

void addSynthCommand(CLI::App& app, Action& action) {
  auto arguments = std::make_shared<SynthArguments>();
  SynthArguments& a = *arguments;
  auto* command = app.add_subcommand(
      "synth",
      "Render a synthetic scene with known 3D seams: anti-aliased grey images through a PSVS (one complex "
      "image) or a two-camera rig with distortion and vergence, plus the rig files, a hand-eye, a flange pose "
      "and ground_truth.yml (the seams' 3D centrelines). See docs/synthesizer.md.");
  command
      ->add_option("--rig", a.rig,
                   "psvs: 512x512 complex image (a_u = a_v = 1000 px, b = 80 mm); stereo: "
                   "640x512 left/right pair (f = 1000 px, b = 80 mm, k1 = -0.08, toed in)")
      ->required()
      ->check(CLI::IsMember({"psvs", "stereo"}));
  command
      ->add_option("--shape", a.shape,
                   "straight (70 mm) | arc (120 deg, r 35 mm) | polyline (3 corners) | square (closed 30x30 mm) | "
                   "tjunction (two seams) | weld (3 seams: butt, zig-zag, arc)")
      ->check(CLI::IsMember({"straight", "arc", "polyline", "square", "tjunction", "weld"}))
      ->capture_default_str();
  command
      ->add_option("--style", a.style,
                   "line: dark line (1.5 mm, grey 40) on the plate; step: the seam divides brighter and darker "
                   "plates (contrast 60; not for tjunction)")
      ->check(CLI::IsMember({"line", "step"}))
      ->capture_default_str();
  command
      ->add_option("--distance", a.distance_mm,
                   "plate origin's distance along the optical axis, mm (PSVS: real "
                   "camera; stereo: the rig's centre)")
      ->check(CLI::Range(250.0, 1000.0))
      ->capture_default_str();
  command->add_option("--tilt", a.tilt_deg, "plate tilt, degrees")
      ->check(CLI::Range(-60.0, 60.0))
      ->capture_default_str();
  command->add_option("--tilt-axis", a.tilt_axis_deg, "direction of the tilt axis in the image plane, degrees from x")
      ->check(CLI::Range(-180.0, 180.0))
      ->capture_default_str();
  command->add_option("--spin", a.spin_deg, "rotation of the shape about the plate normal, degrees")
      ->check(CLI::Range(-180.0, 180.0))
      ->capture_default_str();
  a.l_option = command->add_option("--l", a.l_mm, "PSVS only: beam-splitter refraction term l, mm (seed eq. 9)")
                   ->check(CLI::Range(-20.0, 20.0))
                   ->capture_default_str();
  a.m_option = command->add_option("--m", a.m_mm, "PSVS only: beam-splitter refraction term m, mm (seed eq. 9)")
                   ->check(CLI::Range(-20.0, 20.0))
                   ->capture_default_str();
  a.toe_in_option = command->add_option("--toe-in", a.toe_in_deg, "stereo only: each camera's toe-in, degrees")
                        ->check(CLI::Range(0.0, 10.0))
                        ->capture_default_str();
  command->add_option("--line-width", a.line_width_mm, "dark line width, mm")
      ->check(CLI::Range(0.2, 10.0))
      ->capture_default_str();
  command->add_option("--texture", a.texture_rms, "plate texture RMS, grey levels (0: flat plate)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  command->add_option("--supersample", a.supersample, "S: S x S samples per pixel (box-filter anti-aliasing)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  command
      ->add_option("--edge-refinement", a.edge_refinement,
                   "k: pixels a seam or the plate outline crosses get (k S) x (k S) geometry samples (1: plain "
                   "S x S)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  command->add_option("--noise", a.noise, "Gaussian sensor noise sigma, grey levels")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  command->add_option("--seed", a.seed, "seed of the texture and the noise (same seed, same images)")
      ->capture_default_str();
  command->add_option("--bit-depth", a.bit_depth, "PNG bit depth: 8, or 16 (grey level x 257)")
      ->check(CLI::IsMember({8, 16}))
      ->capture_default_str();
  command->add_option("--out", a.out, "output folder (created if missing; files are replaced atomically)")->required();
  command->footer(
      "Writes into --out:\n"
      "  psvs:   complex.png psvs.yml handeye.yml flange.yml ground_truth.yml\n"
      "  stereo: left.png right.png intrinsics.yml extrinsics.yml handeye.yml flange.yml ground_truth.yml\n"
      "Points are in the real camera's frame (PSVS) or the left camera's (stereo), mm.\n"
      "Exit codes: 0 written, 1 a file or the folder could not be written, 2 bad options.");
  command->callback(
      [&action, arguments] { action = [arguments](std::ostream& out) { return runSynth(*arguments, out); }; });
}

}  // namespace seampilot::cli
