#include "seampilot/core/path_io.h"

#include <Eigen/Geometry>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "seampilot/core/atomic_file.h"

namespace seampilot {

Result<PathFormat> pathFormatFromString(const std::string& name) {
  if (name == "txt") return PathFormat::kText;
  if (name == "csv") return PathFormat::kCsv;
  if (name == "json") return PathFormat::kJson;
  return Status::error("unknown path format '" + name + "' (use txt, csv or json)");
}

namespace {
double deg(double radians) {
  return radToDeg(radians);
}

}  // namespace

// Written as std::to_chars(fixed) (printf's "%.*f") writes it: the exact binary value
// rounded to `decimals` digits. Usually by integer arithmetic (std::to_chars took ~600
// instructions a number, the text writer's hot spot): |value| * 10^decimals is within half
// an ulp of the exact product, so when it is more than an ulp from a rounding boundary its
// nearest integer is the exact product's. Near a boundary (and for ties, large or non-finite
// values) std::to_chars decides.
void appendFixed(std::string& out, double value, int decimals) {
  static constexpr std::array<double, 7> kScales = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6};
  static constexpr std::array<std::uint64_t, 7> kIntegerScales = {1, 10, 100, 1000, 10000, 100000, 1000000};
  if (decimals >= 0 && decimals <= 6 && std::isfinite(value) && std::abs(value) < 1e9) {
    const auto index = static_cast<size_t>(decimals);
    const double scaled = std::abs(value) * kScales[index];
    const double whole = std::floor(scaled);
    const double fraction = scaled - whole;  // exact
    const double ulp = std::nextafter(scaled, std::numeric_limits<double>::infinity()) - scaled;
    if (std::abs(fraction - 0.5) > ulp) {
      const std::uint64_t units = static_cast<std::uint64_t>(whole) + (fraction > 0.5 ? 1 : 0);
      char buffer[32];
      char* end = buffer;
      if (std::signbit(value)) *end++ = '-';
      end = std::to_chars(end, buffer + sizeof buffer, units / kIntegerScales[index]).ptr;
      if (decimals > 0) {
        *end++ = '.';
        std::uint64_t digits = units % kIntegerScales[index];
        for (int k = decimals - 1; k >= 0; --k) {
          end[k] = static_cast<char>('0' + digits % 10);
          digits /= 10;
        }
        end += decimals;
      }
      out.append(buffer, end);
      return;
    }
  }
  char buffer[350];  // DBL_MAX in fixed notation with 6 decimals fits
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  if (error != std::errc()) {
    out += std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
    return;
  }
  out.append(buffer, end);
}

namespace {
std::string fixed(double value, int decimals) {
  std::string text;
  appendFixed(text, value, decimals);
  return text;
}
}  // namespace

std::string formatPathText(const std::vector<SeamPath>& paths) {
  std::string out;
  for (const auto& path : paths) {
    for (const auto& p : path.points) {
      const double values[6] = {p.position.x(),    p.position.y(),      p.position.z(),
                                deg(p.angles.yaw), deg(p.angles.pitch), deg(p.angles.roll)};
      for (int k = 0; k < 6; ++k) {
        if (k > 0) out += ' ';
        appendFixed(out, values[k], 4);
      }
      out += '\n';
    }
  }
  return out;
}

std::string formatPathCsv(const std::vector<SeamPath>& paths) {
  std::string out =
      "seam,index,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,residual_px,sigma_mm,u_ref,v_ref,u_other,v_other,"
      "interpolated\n";
  for (const auto& path : paths) {
    for (size_t i = 0; i < path.points.size(); ++i) {
      const auto& p = path.points[i];
      out += std::to_string(path.seam_id) + "," + std::to_string(i) + "," + fixed(p.position.x(), 4) + "," +
             fixed(p.position.y(), 4) + "," + fixed(p.position.z(), 4) + "," + fixed(deg(p.angles.yaw), 4) + "," +
             fixed(deg(p.angles.pitch), 4) + "," + fixed(deg(p.angles.roll), 4) + "," + fixed(p.residual_px, 4) + "," +
             fixed(p.sigma_mm, 4) + "," + fixed(p.reference_pixel.x, 3) + "," + fixed(p.reference_pixel.y, 3) + "," +
             fixed(p.other_pixel.x, 3) + "," + fixed(p.other_pixel.y, 3) + "," + (p.interpolated ? "1" : "0") + "\n";
    }
  }
  return out;
}

std::string formatPathJson(const std::vector<SeamPath>& paths) {
  nlohmann::ordered_json root;
  root["frame"] = paths.empty() ? "camera" : paths.front().frame;
  root["units"] = {{"position", "mm"}, {"angles", "deg, seed 000 eqs. 13-15: R = Rz(roll) Ry(pitch) Rx(yaw)"}};
  nlohmann::ordered_json seams = nlohmann::ordered_json::array();
  for (const auto& path : paths) {
    nlohmann::ordered_json seam;
    seam["id"] = path.seam_id;
    seam["color"] = path.colour;
    seam["length_mm"] = path.length_mm;
    nlohmann::ordered_json points = nlohmann::ordered_json::array();
    for (const auto& p : path.points) {
      points.push_back({{"x", p.position.x()},
                        {"y", p.position.y()},
                        {"z", p.position.z()},
                        {"yaw", deg(p.angles.yaw)},
                        {"pitch", deg(p.angles.pitch)},
                        {"roll", deg(p.angles.roll)},
                        {"residual_px", p.residual_px},
                        {"sigma_mm", p.sigma_mm},
                        {"interpolated", p.interpolated}});
    }
    seam["points"] = std::move(points);
    seams.push_back(std::move(seam));
  }
  root["seams"] = std::move(seams);
  return root.dump(1) + "\n";
}

Status writePathFile(const std::filesystem::path& file, const std::vector<SeamPath>& paths, PathFormat format) {
  switch (format) {
    case PathFormat::kText:
      return writeTextFileAtomically(file, formatPathText(paths));
    case PathFormat::kCsv:
      return writeTextFileAtomically(file, formatPathCsv(paths));
    case PathFormat::kJson:
      return writeTextFileAtomically(file, formatPathJson(paths));
  }
  return Status::error("unknown format");
}

std::string formatCorrespondence(const std::vector<SeamMatches>& seams) {
  std::string out = "# seam colour role u_ref v_ref u_other v_other disparity_px confidence interpolated\n";
  for (const auto& seam : seams) {
    if (!seam.correspondence) continue;
    const char* role = viewRoleName(seam.correspondence->reference_role);
    for (const auto& polyline : seam.correspondence->polylines) {
      for (const auto& p : polyline) {
        out += std::to_string(seam.seam_id) + " " + seam.colour + " " + role + " " + fixed(p.reference.x, 3) + " " +
               fixed(p.reference.y, 3) + " " + fixed(p.other.x, 3) + " " + fixed(p.other.y, 3) + " " +
               fixed(p.offset, 3) + " " + fixed(p.confidence, 3) + " " + (p.interpolated ? "1" : "0") + "\n";
      }
    }
  }
  return out;
}

std::string colourHex(const cv::Scalar& bgr) {
  char buffer[8];
  auto channel = [](double v) { return static_cast<int>(std::clamp(v, 0.0, 255.0) + 0.5); };
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", channel(bgr[2]), channel(bgr[1]), channel(bgr[0]));
  return buffer;
}

Result<cv::Scalar> colourFromHex(const std::string& hex) {
  unsigned r = 0, g = 0, b = 0;
  if (hex.size() != 7 || hex[0] != '#' || std::sscanf(hex.c_str() + 1, "%2x%2x%2x", &r, &g, &b) != 3) {
    return Status::error("colour '" + hex + "' is not #rrggbb");
  }
  return cv::Scalar(b, g, r);
}

cv::Mat renderPathOverlay(const cv::Mat& edges, const std::vector<SeamMatches>& seams,
                          const std::vector<SeamPath>& paths) {
  cv::Mat grey;
  if (edges.channels() == 1) {
    cv::Mat scaled = edges / 3;  // edges dim, so the seams stand out
    cv::cvtColor(scaled, grey, cv::COLOR_GRAY2BGR);
  } else {
    grey = edges.clone();
  }
  for (const auto& seam : seams) {
    if (!seam.correspondence) continue;
    const cv::Scalar colour = colourFromHex(seam.colour).isOk() ? *colourFromHex(seam.colour) : cv::Scalar(0, 0, 255);
    for (const auto& p : seam.correspondence->other_pixels) {
      if (p.inside(cv::Rect(0, 0, grey.cols, grey.rows)))
        grey.at<cv::Vec3b>(p) = cv::Vec3b(colour[0] * 0.6, colour[1] * 0.6, colour[2] * 0.6);
    }
    for (const auto& polyline : seam.correspondence->polylines) {
      for (const auto& m : polyline) {
        const cv::Point p(cvRound(m.reference.x), cvRound(m.reference.y));
        if (p.inside(cv::Rect(0, 0, grey.cols, grey.rows)))
          grey.at<cv::Vec3b>(p) = cv::Vec3b(colour[0], colour[1], colour[2]);
      }
    }
  }
  for (const auto& path : paths) {
    const cv::Scalar colour = colourFromHex(path.colour).isOk() ? *colourFromHex(path.colour) : cv::Scalar(0, 0, 255);
    for (const auto& p : path.points) {
      cv::circle(grey, cv::Point2d(p.reference_pixel), 3, colour, 1, cv::LINE_AA);
      cv::circle(grey, cv::Point2d(p.other_pixel), 2, colour, 1, cv::LINE_AA);
    }
  }
  return grey;
}

cv::Mat renderPath3d(const std::vector<SeamPath>& paths, cv::Size size) {
  cv::Mat image(size, CV_8UC3, cv::Scalar(250, 250, 250));
  std::vector<Eigen::Vector3d> all;
  for (const auto& path : paths)
    for (const auto& p : path.points) all.push_back(p.position);
  if (all.empty()) return image;
  Eigen::Vector3d low = all.front(), high = all.front();
  for (const auto& p : all) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  const Eigen::Vector3d centre = (low + high) / 2;
  // View: turned 35 deg about z, tilted 30 deg down; orthographic.
  const Eigen::Matrix3d view = (Eigen::AngleAxisd(-M_PI / 6, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(M_PI * 35 / 180, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  double extent = 1e-6;
  for (const auto& p : all) extent = std::max(extent, (view * (p - centre)).head<2>().cwiseAbs().maxCoeff());
  const double scale = 0.4 * std::min(size.width, size.height) / extent;
  auto to_pixel = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = view * (p - centre);
    return cv::Point2d(size.width / 2.0 + scale * q.x(), size.height / 2.0 - scale * q.y());
  };
  // Axes at the centre, 20 % of the extent: x red, y green, z blue.
  const double axis = 0.4 * extent;
  const cv::Scalar axis_colours[3] = {{0, 0, 220}, {0, 170, 0}, {220, 0, 0}};
  for (int a = 0; a < 3; ++a) {
    cv::arrowedLine(image, to_pixel(centre), to_pixel(centre + axis * Eigen::Vector3d::Unit(a)), axis_colours[a], 1,
                    cv::LINE_AA, 0, 0.05);
  }
  for (const auto& path : paths) {
    const cv::Scalar colour = colourFromHex(path.colour).isOk() ? *colourFromHex(path.colour) : cv::Scalar(0, 0, 255);
    for (size_t i = 1; i < path.points.size(); ++i) {
      cv::line(image, to_pixel(path.points[i - 1].position), to_pixel(path.points[i].position), colour, 1, cv::LINE_AA);
    }
    for (const auto& p : path.points) cv::circle(image, to_pixel(p.position), 2, colour, cv::FILLED, cv::LINE_AA);
  }
  const std::string label = "frame: " + paths.front().frame + "   extent " + fixed(2 * extent, 1) + " mm";
  cv::putText(image, label, {10, size.height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {60, 60, 60}, 1, cv::LINE_AA);
  return image;
}

Status writePng(const std::filesystem::path& file, const cv::Mat& image) {
  return writeFileAtomically(file, [&](const std::filesystem::path& temporary) {
    try {
      if (!cv::imwrite(temporary.string(), image)) return Status::error(file.string() + ": cannot write the PNG");
    } catch (const cv::Exception& error) {
      return Status::error(file.string() + ": " + error.what());
    }
    return Status::ok();
  });
}

}  // namespace seampilot
