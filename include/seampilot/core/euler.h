// Euler angles.
//
// Seed 000 eqs. 13-15: R = Rz(roll) * Ry(pitch) * Rx(yaw), i.e. roll phi about z, pitch
// theta about y, yaw psi about x, angles in radians. The path files write these as
// "x y z yaw pitch roll" in degrees.
//
// V+ (Adept, VAL II's successor; ../shared/notes/puma-link.md): R = Rz(yaw) * Ry(pitch) *
// Rz(roll) (Z-Y'-Z''), used for the robot program export.
#pragma once

#include <Eigen/Core>

namespace seampilot {

struct SeedEuler {
  double yaw = 0.0;    // psi, about x
  double pitch = 0.0;  // theta, about y
  double roll = 0.0;   // phi, about z
};

// R = Rz(roll) * Ry(pitch) * Rx(yaw).
Eigen::Matrix3d rotationFromSeedEuler(const SeedEuler& angles);

// Eqs. 13-15 with atan2: roll in (-pi, pi], pitch in [-pi/2, pi/2], yaw in (-pi, pi].
// Branch at gimbal lock (|cos pitch| below 1e-9, i.e. r11 and r21 -> 0, as the seed
// says): roll = 0, pitch = atan2(-r31, r11) (= +-pi/2), yaw = atan2(-r23, r22).
SeedEuler seedEulerFromRotation(const Eigen::Matrix3d& rotation);

struct VplusEuler {
  double yaw = 0.0;    // first rotation, about z
  double pitch = 0.0;  // about the new y
  double roll = 0.0;   // about the new z
};

// R = Rz(yaw) * Ry(pitch) * Rz(roll).
Eigen::Matrix3d rotationFromVplusEuler(const VplusEuler& angles);

// pitch in [0, pi]; yaw, roll in (-pi, pi]. Branch at pitch = 0 or pi (|sin pitch| below
// 1e-9): yaw = 0 and the whole rotation about z goes into roll.
VplusEuler vplusEulerFromRotation(const Eigen::Matrix3d& rotation);

}  // namespace seampilot
