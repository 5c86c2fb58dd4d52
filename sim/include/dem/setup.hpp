// Initial configurations (derived from the scene's seed only).
//
// Rough bed: one layer of frozen spheres of diameter d.
//  1. Random sequential addition (RSA) in the plane z = 0 with in-plane separation ≥ d (20 trials per d²).
//  2. Saturation: every circumcentre of three bed centres that lies at distance ≥ d from all centres
//     receives a new sphere, repeated until none is left. The largest empty disc of the layer is centred
//     on such a circumcentre, so afterwards every point of the plane z = 0 lies within d of a bed centre:
//     no grain centre can cross the bed without overlapping a bed sphere.
//  3. Plugs: a deep hole (largest empty disc of radius m ∈ [0.9 d, d)) would let a grain sink almost to
//     z = 0 where the bed pushes it mostly sideways, so it receives a plug sphere below the plane at
//     z = −√(d² − m²), touching (not overlapping) the three spheres around the hole.
// No two bed spheres overlap. Stream 1 of the seed.
//
// Grains: random non-overlapping positions (RSA, 3-D separation ≥ d) in the slab
// z ∈ [z0, z0 + H], z0 = 1.05 d above the bed plane, H = N (π/6) d³ / (φ_i L_x L_y): the height follows
// from N, the cell and φ_i. Stream 2. Optional initial velocities (stream 3): Gaussian components, shifted
// to zero mean and scaled so the mean kinetic energy per grain is exactly `initial_ke`.
#pragma once
#include "dem/scene.hpp"
#include "dem/state.hpp"

namespace dem {
std::vector<Vec3> make_bed(const Box& box, std::uint64_t seed);
// Throws InputError when the grains cannot be placed (φ_i too close to the RSA limit).
State make_initial_state(const Scene& scene);
}  // namespace dem
