#include "analysis/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

namespace silbert::analysis {

double sphere_volume_below(double c, double r, double h) {
  const double t = std::clamp(h - (c - r), 0.0, 2.0 * r);
  return std::numbers::pi * t * t * (3.0 * r - t) / 3.0;
}

double sphere_slab_volume(double c, double r, double a, double b) {
  if (b <= a || c + r <= a || c - r >= b) return 0.0;
  // A sphere entirely inside is returned exactly rather than as a difference of two caps.
  if (c - r >= a && c + r <= b) return 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return sphere_volume_below(c, r, b) - sphere_volume_below(c, r, a);
}

double slab_packing_fraction(const std::vector<Vec3>& centres, const std::vector<double>& diameters, double area,
                             double a, double b) {
  double v = 0;
  for (std::size_t k = 0; k < centres.size(); ++k) v += sphere_slab_volume(centres[k].z, 0.5 * diameters[k], a, b);
  return v / (area * (b - a));
}

Profile phi_profile(const std::vector<Vec3>& centres, const std::vector<double>& diameters, double area, double w) {
  Profile p;
  p.bin_width = w;
  if (centres.empty()) return p;
  double lo = centres[0].z, hi = centres[0].z;
  for (std::size_t k = 0; k < centres.size(); ++k) {
    lo = std::min(lo, centres[k].z - 0.5 * diameters[k]);
    hi = std::max(hi, centres[k].z + 0.5 * diameters[k]);
  }
  p.first_bin = static_cast<long>(std::floor(lo / w));
  const long last = static_cast<long>(std::floor(hi / w));
  p.volume.assign(static_cast<std::size_t>(last - p.first_bin + 1), 0.0);
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const double r = 0.5 * diameters[k], c = centres[k].z;
    const long k0 = static_cast<long>(std::floor((c - r) / w)), k1 = static_cast<long>(std::floor((c + r) / w));
    for (long b = k0; b <= k1; ++b)
      p.volume[static_cast<std::size_t>(b - p.first_bin)] +=
          sphere_slab_volume(c, r, static_cast<double>(b) * w, static_cast<double>(b + 1) * w);
  }
  p.phi.resize(p.volume.size());
  for (std::size_t b = 0; b < p.volume.size(); ++b) p.phi[b] = p.volume[b] / (area * w);
  return p;
}

void for_each_neighbour(const std::vector<Vec3>& points, double lx, double ly, double r_max,
                        const std::vector<std::size_t>& centres_idx,
                        const std::function<void(std::size_t, std::size_t, double)>& visit) {
  if (points.empty()) return;
  // Ghost images: every point shifted by whole cells so that it lands within r_max of the primary cell.
  struct Ghost {
    Vec3 p;
    std::size_t src;
    bool shifted;
  };
  std::vector<Ghost> ghosts;
  const int nx = static_cast<int>(std::ceil(r_max / lx)), ny = static_cast<int>(std::ceil(r_max / ly));
  double zlo = points[0].z, zhi = points[0].z;
  for (std::size_t k = 0; k < points.size(); ++k) {
    // Positions are wrapped into [0, L) by the simulator; wrap again so that synthetic input need not be.
    const double x = points[k].x - lx * std::floor(points[k].x / lx);
    const double y = points[k].y - ly * std::floor(points[k].y / ly);
    zlo = std::min(zlo, points[k].z);
    zhi = std::max(zhi, points[k].z);
    for (int sx = -nx; sx <= nx; ++sx)
      for (int sy = -ny; sy <= ny; ++sy) {
        const double gx = x + sx * lx, gy = y + sy * ly;
        if (gx < -r_max || gx >= lx + r_max || gy < -r_max || gy >= ly + r_max) continue;
        ghosts.push_back({{gx, gy, points[k].z}, k, sx != 0 || sy != 0});
      }
  }
  // Cell list over the ghost cloud with cells of side ≥ r_max: a centre's partners lie in its 27 neighbour cells.
  const double cs = r_max;
  const double ox = -r_max, oy = -r_max, oz = zlo;
  const long cx = std::max(1L, static_cast<long>(std::floor((lx + 2 * r_max) / cs)));
  const long cy = std::max(1L, static_cast<long>(std::floor((ly + 2 * r_max) / cs)));
  const long cz = std::max(1L, static_cast<long>(std::floor((zhi - zlo) / cs)) + 1);
  const double wx = (lx + 2 * r_max) / static_cast<double>(cx), wy = (ly + 2 * r_max) / static_cast<double>(cy);
  auto cell_of = [&](const Vec3& p, long& ix, long& iy, long& iz) {
    ix = std::clamp(static_cast<long>(std::floor((p.x - ox) / wx)), 0L, cx - 1);
    iy = std::clamp(static_cast<long>(std::floor((p.y - oy) / wy)), 0L, cy - 1);
    iz = std::clamp(static_cast<long>(std::floor((p.z - oz) / cs)), 0L, cz - 1);
  };
  std::vector<std::vector<std::size_t>> cells(static_cast<std::size_t>(cx * cy * cz));
  for (std::size_t g = 0; g < ghosts.size(); ++g) {
    long ix, iy, iz;
    cell_of(ghosts[g].p, ix, iy, iz);
    cells[static_cast<std::size_t>((iz * cy + iy) * cx + ix)].push_back(g);
  }
  const double r2max = r_max * r_max;
  for (std::size_t i : centres_idx) {
    Vec3 pi = points[i];
    pi.x -= lx * std::floor(pi.x / lx);
    pi.y -= ly * std::floor(pi.y / ly);
    long ix, iy, iz;
    cell_of(pi, ix, iy, iz);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const long jx = ix + dx, jy = iy + dy, jz = iz + dz;
          if (jx < 0 || jy < 0 || jz < 0 || jx >= cx || jy >= cy || jz >= cz) continue;
          for (std::size_t g : cells[static_cast<std::size_t>((jz * cy + jy) * cx + jx)]) {
            const Ghost& gh = ghosts[g];
            if (gh.src == i && !gh.shifted) continue;
            const double ddx = gh.p.x - pi.x, ddy = gh.p.y - pi.y, ddz = gh.p.z - pi.z;
            const double r2 = ddx * ddx + ddy * ddy + ddz * ddz;
            if (r2 <= r2max && r2 > 0) visit(i, gh.src, std::sqrt(r2));
          }
        }
  }
}

}  // namespace silbert::analysis
