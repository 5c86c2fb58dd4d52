#pragma once
// Exact geometry used by `measure`: sphere volumes inside horizontal slabs (spherical caps, closed form) and a
// periodic-in-x,y neighbour search for pair distances.
#include <functional>
#include <vector>

#include "analysis/packing.hpp"

namespace silbert::analysis {

// Volume of a sphere (centre height c, radius r) below the plane z = h: a spherical cap of height t,
// V = π t² (3r − t) / 3 with t = clamp(h − (c − r), 0, 2r).
double sphere_volume_below(double c, double r, double h);

// Volume of the sphere inside the slab a ≤ z ≤ b.
double sphere_slab_volume(double c, double r, double a, double b);

// Packing fraction of the spheres (centre heights `z`, diameters `d`) inside the slab [a, b] of a cell of
// horizontal area `area`: Σ V_i(slab) / (area (b − a)). Periodicity in x, y does not change the volumes.
double slab_packing_fraction(const std::vector<Vec3>& centres, const std::vector<double>& diameters, double area,
                             double a, double b);

// φ(height) in bins [k w, (k+1) w) anchored at z = 0 so that profiles of several runs share bin edges.
struct Profile {
  double bin_width = 0;
  long first_bin = 0;          // index k of phi[0]
  std::vector<double> volume;  // sphere volume in each bin
  std::vector<double> phi;     // volume / (area · w)
  [[nodiscard]] double centre(std::size_t i) const {
    return (static_cast<double>(first_bin + static_cast<long>(i)) + 0.5) * bin_width;
  }
};
Profile phi_profile(const std::vector<Vec3>& centres, const std::vector<double>& diameters, double area, double w);

// Calls visit(i, j, dx, dy, dz, r) for every centre i in `centres_idx` and every sphere j of `points` (any periodic
// image, self-images included, the zero-shift self excluded) with 0 < r ≤ r_max. Works for any cell size,
// including L < 2 r_max, because the partners are replicated as explicit ghost images.
void for_each_neighbour(const std::vector<Vec3>& points, double lx, double ly, double r_max,
                        const std::vector<std::size_t>& centres_idx,
                        const std::function<void(std::size_t i, std::size_t j, double r)>& visit);

}  // namespace silbert::analysis
