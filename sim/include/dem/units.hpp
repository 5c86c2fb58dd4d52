// Reduced units used everywhere in this project (Silbert et al. 2002, Sec. II):
//   length  d      (sphere diameter)           = 1
//   mass    m      (sphere mass)               = 1
//   accel.  g      (gravity, along -z)         = 1
// hence time in sqrt(d/g), force in mg, energy in mgd, stiffness k_n in mg/d,
// damping rates gamma_n, gamma_t in sqrt(g/d). Every output file repeats this: the unit_* attributes of
// /parameters, and a `unit` attribute (H5MD 1.1) on every dataset with a dimension.
#pragma once

namespace dem::units {
inline constexpr double diameter = 1.0;
inline constexpr double radius = 0.5 * diameter;
inline constexpr double mass = 1.0;
inline constexpr double gravity = 1.0;
// Solid sphere: I = m d^2 / 10 (= 2/5 m R^2).
inline constexpr double inertia = mass * diameter * diameter / 10.0;
inline constexpr const char* length_name = "d";
inline constexpr const char* mass_name = "m";
inline constexpr const char* time_name = "sqrt(d/g)";
inline constexpr const char* velocity_name = "sqrt(g d)";
inline constexpr const char* angular_velocity_name = "sqrt(g/d)";
inline constexpr const char* force_name = "m g";
inline constexpr const char* energy_name = "m g d";
inline constexpr const char* stiffness_name = "m g/d";
inline constexpr const char* damping_name = "sqrt(g/d)";
}  // namespace dem::units
