// Helpers shared by the robot session tests: a generated weld path and the distance of
// executed poses from it.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "seampilot/core/transform.h"
#include "seampilot/robot/puma_simulator.h"

namespace seampilot::robot::test_support {

// A 3D weld seam starting at `start`: 230 mm sideways with a 30 mm hump and the torch
// turning by 10 degrees about world z, `points` waypoints.
inline std::vector<Isometry3> weldPath(const Isometry3& start, int points = 60) {
  std::vector<Isometry3> path;
  for (int i = 0; i <= points; ++i) {
    const double u = static_cast<double>(i) / points;
    Isometry3 pose = start;
    pose.translation() += Eigen::Vector3d(-60.0 * u, 220.0 * u, 30.0 * std::sin(3.14159265358979 * u));
    pose.linear() = Eigen::AngleAxisd(degToRad(10.0 * u), Eigen::Vector3d::UnitZ()).toRotationMatrix() * start.linear();
    path.push_back(pose);
  }
  return path;
}

struct PathDeviation {
  double position = 0.0;  // mm, largest distance of an executed position from the polyline
  double rotation = 0.0;  // rad, largest rotation error against the slerped path at the nearest point
};

inline PathDeviation deviationFromPath(const std::vector<Isometry3>& path,
                                       const std::vector<ExecutedSample>& executed) {
  PathDeviation worst;
  for (const ExecutedSample& sample : executed) {
    const Eigen::Vector3d p = sample.world_from_flange.translation();
    double best = 1e300, best_rotation = 0.0;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const Eigen::Vector3d a = path[i].translation(), b = path[i + 1].translation();
      const double length2 = (b - a).squaredNorm();
      const double u = length2 > 0 ? std::clamp((p - a).dot(b - a) / length2, 0.0, 1.0) : 0.0;
      const double distance = (a + u * (b - a) - p).norm();
      if (distance < best) {
        best = distance;
        const Eigen::Quaterniond qa(path[i].linear()), qb(path[i + 1].linear());
        best_rotation = rotationDistance(qa.slerp(u, qb).toRotationMatrix(), sample.world_from_flange.linear());
      }
    }
    worst.position = std::max(worst.position, best);
    worst.rotation = std::max(worst.rotation, best_rotation);
  }
  return worst;
}

}  // namespace seampilot::robot::test_support
