// Reduced units used everywhere in this project (Silbert et al. 2002, Sec. II):
//   length  d      (sphere diameter)           = 1
//   mass    m      (sphere mass)               = 1
//   accel.  g      (gravity, along -z)         = 1
// hence time in sqrt(d/g), force in mg, energy in mgd, stiffness k_n in mg/d,
// damping rates gamma_n, gamma_t in sqrt(g/d). Every output file repeats this as
// attributes of /parameters.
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
}  // namespace dem::units
