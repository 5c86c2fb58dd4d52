#include "dem/setup.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dem/rng.hpp"
#include "dem/units.hpp"

namespace dem {
namespace {

// Uniform grid of buckets in the plane for fast "any centre within r?" queries (periodic).
struct PlaneGrid {
  double lx, ly, h;
  int nx, ny;
  std::vector<std::vector<std::uint32_t>> cells;
  PlaneGrid(double lx_, double ly_, double h_) : lx(lx_), ly(ly_) {
    nx = std::max(1, static_cast<int>(lx / h_));
    ny = std::max(1, static_cast<int>(ly / h_));
    h = std::min(lx / nx, ly / ny);
    cells.resize(static_cast<std::size_t>(nx) * ny);
  }
  int cx(double x) const { return std::min(nx - 1, static_cast<int>(x / (lx / nx))); }
  int cy(double y) const { return std::min(ny - 1, static_cast<int>(y / (ly / ny))); }
  void add(const Vec3& p, std::uint32_t id) { cells[static_cast<std::size_t>(cy(p.y)) * nx + cx(p.x)].push_back(id); }
  template <class F>
  void for_near(const Vec3& p, int reach, F&& f) const {
    // Visit each cell within `reach` once (a narrow cell wraps onto itself).
    const int x0 = cx(p.x), y0 = cy(p.y);
    const bool all_x = 2 * reach + 1 >= nx, all_y = 2 * reach + 1 >= ny;
    const int xa = all_x ? 0 : x0 - reach, xb = all_x ? nx - 1 : x0 + reach;
    const int ya = all_y ? 0 : y0 - reach, yb = all_y ? ny - 1 : y0 + reach;
    for (int yy = ya; yy <= yb; ++yy)
      for (int xx = xa; xx <= xb; ++xx) {
        const int x = (xx % nx + nx) % nx, y = (yy % ny + ny) % ny;
        for (auto id : cells[static_cast<std::size_t>(y) * nx + x]) f(id);
      }
  }
};

Vec3 min_image_full(Vec3 d, double lx, double ly) {
  d.x -= lx * std::round(d.x / lx);
  d.y -= ly * std::round(d.y / ly);
  return d;
}
double wrap(double x, double l) {
  double w = std::fmod(x, l);
  if (w < 0) w += l;
  return w >= l ? 0.0 : w;
}

}  // namespace

std::vector<Vec3> make_bed(const Box& box, std::uint64_t seed) {
  const double d = units::diameter;
  Rng rng(seed, 1);
  std::vector<Vec3> bed;
  PlaneGrid grid(box.lx, box.ly, d);
  // Cells are ≥ d wide, so reach 3 sees every centre within 3d: enough for the Delaunay triangles of any
  // hole of radius ≤ 1.5 d (RSA with 20 trials per d² leaves none larger).
  const int reach = 3;
  auto in_plane_clearance = [&](const Vec3& p, double limit) {
    // Smallest in-plane distance to any bed centre (capped at `limit`).
    double best = limit;
    grid.for_near(p, reach, [&](std::uint32_t id) {
      Vec3 dd = min_image_full(p - bed[id], box.lx, box.ly);
      dd.z = 0;
      best = std::min(best, norm(dd));
    });
    return best;
  };
  // 1. RSA.
  const auto trials = static_cast<std::size_t>(20.0 * box.lx * box.ly);
  for (std::size_t t = 0; t < trials; ++t) {
    const Vec3 p{rng.uniform(0, box.lx), rng.uniform(0, box.ly), 0.0};
    if (in_plane_clearance(p, 2 * d) >= d) {
      grid.add(p, static_cast<std::uint32_t>(bed.size()));
      bed.push_back(p);
    }
  }
  // 2. Saturation through circumcentres of triples of nearby centres.
  auto circumcentres = [&]() {
    std::vector<std::pair<double, Vec3>> out;  // (clearance, point)
    for (std::uint32_t a = 0; a < bed.size(); ++a) {
      // Offsets to every sphere within 3d. When the cell is narrower than 6d one sphere (even a itself)
      // can be within reach through several periodic images: enumerate them all (few spheres there).
      std::vector<Vec3> nb;
      const bool small_cell = box.lx < 6 * d || box.ly < 6 * d;
      if (small_cell) {
        for (std::uint32_t b = a; b < bed.size(); ++b) {
          Vec3 base = min_image_full(bed[b] - bed[a], box.lx, box.ly);
          base.z = 0;
          for (int sx = -3; sx <= 3; ++sx)
            for (int sy = -3; sy <= 3; ++sy) {
              const Vec3 dd{base.x + sx * box.lx, base.y + sy * box.ly, 0.0};
              const double r2 = norm2(dd);
              if (r2 > 1e-12 && r2 < 9 * d * d) nb.push_back(dd);
            }
        }
      } else {
        grid.for_near(bed[a], reach, [&](std::uint32_t b) {
          if (b <= a) return;
          Vec3 dd = min_image_full(bed[b] - bed[a], box.lx, box.ly);
          dd.z = 0;
          if (norm2(dd) < 9 * d * d) nb.push_back(dd);
        });
      }
      for (std::size_t u = 0; u < nb.size(); ++u)
        for (std::size_t v = u + 1; v < nb.size(); ++v) {
          const Vec3 b = nb[u], c = nb[v];
          const double den = 2 * (b.x * c.y - b.y * c.x);
          if (std::fabs(den) < 1e-12) continue;
          const double b2 = norm2(b), c2 = norm2(c);
          const Vec3 cc{(c.y * b2 - b.y * c2) / den, (b.x * c2 - c.x * b2) / den, 0.0};
          if (norm2(cc) > 2.25 * d * d) continue;
          Vec3 p = bed[a] + cc;
          p.x = wrap(p.x, box.lx);
          p.y = wrap(p.y, box.ly);
          p.z = 0;
          out.emplace_back(in_plane_clearance(p, 2 * d), p);
        }
    }
    // Largest holes first; ties broken by position for determinism.
    std::sort(out.begin(), out.end(), [](const auto& l, const auto& r) {
      if (l.first != r.first) return l.first > r.first;
      if (l.second.x != r.second.x) return l.second.x < r.second.x;
      return l.second.y < r.second.y;
    });
    return out;
  };
  for (int pass = 0; pass < 100; ++pass) {
    bool added = false;
    for (const auto& [clear, p] : circumcentres()) {
      if (clear < d) break;
      if (in_plane_clearance(p, 2 * d) >= d) {
        grid.add(p, static_cast<std::uint32_t>(bed.size()));
        bed.push_back(p);
        added = true;
      }
    }
    if (!added) break;
  }
  // 3. Plugs under deep holes (3-D non-overlap with every bed sphere, plugs included).
  const std::size_t n_layer = bed.size();
  std::vector<Vec3> plugs;
  for (const auto& [clear, p] : circumcentres()) {
    if (clear < 0.9 * d) break;
    const Vec3 q{p.x, p.y, -std::sqrt(std::max(0.0, d * d - clear * clear))};
    bool ok = true;
    grid.for_near(q, reach, [&](std::uint32_t id) {
      if (norm(min_image_full(q - bed[id], box.lx, box.ly)) < d * (1 - 1e-9)) ok = false;
    });
    for (const auto& o : plugs)
      if (norm(min_image_full(q - o, box.lx, box.ly)) < d) ok = false;
    if (ok) plugs.push_back(q);
  }
  (void)n_layer;
  bed.insert(bed.end(), plugs.begin(), plugs.end());
  return bed;
}

State make_initial_state(const Scene& sc) {
  State s;
  s.n = sc.n;
  s.box = Box{sc.cell_x, sc.cell_y};
  s.bed = make_bed(s.box, static_cast<std::uint64_t>(sc.seed));
  const double d = units::diameter;
  const double v1 = std::numbers::pi / 6.0 * d * d * d;
  const double area = s.box.lx * s.box.ly;
  const double height = static_cast<double>(sc.n) * v1 / (sc.phi_initial * area);
  const double z0 = 1.05 * d;  // above the bed plane: no initial contact with bed spheres (tops at ≤ 0.5 d)
  Rng rng(static_cast<std::uint64_t>(sc.seed), 2);
  // 3-D bucket grid for the RSA of grains. Every bucket is at least d on a side (floor of the count, never
  // rounded up), so that two grains closer than d are never more than one bucket apart and the ±1 search below
  // sees every neighbour. (Until 2026-12-13 nz was one more than floor(H/d), making buckets shorter than d in z:
  // a pile of small H could start with overlaps of up to 0.2 d, e.g. N = 30 in 5 × 5 d at φ_i = 0.3.)
  const double h = d;
  const int nx = std::max(1, static_cast<int>(s.box.lx / h)), ny = std::max(1, static_cast<int>(s.box.ly / h));
  const int nz = std::max(1, static_cast<int>(height / h));
  const double hx = s.box.lx / nx, hy = s.box.ly / ny, hz = (height + 1e-9) / nz;
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx) * ny * nz);
  auto cidx = [&](const Vec3& p, int& x, int& y, int& z) {
    x = std::min(nx - 1, static_cast<int>(p.x / hx));
    y = std::min(ny - 1, static_cast<int>(p.y / hy));
    z = std::min(nz - 1, std::max(0, static_cast<int>((p.z - z0) / hz)));
  };
  s.pos.reserve(static_cast<std::size_t>(sc.n));
  const std::size_t max_trials = 2000 * static_cast<std::size_t>(sc.n) + 100000;
  std::size_t trials = 0;
  while (s.pos.size() < static_cast<std::size_t>(sc.n)) {
    if (++trials > max_trials)
      throw InputError("cannot place " + std::to_string(sc.n) +
                       " non-overlapping grains at packing.phi_initial = " + std::to_string(sc.phi_initial) +
                       " (random sequential addition stalled); accepted: a smaller phi_initial");
    const Vec3 p{rng.uniform(0, s.box.lx), rng.uniform(0, s.box.ly), z0 + rng.uniform(0, height)};
    int x, y, z;
    cidx(p, x, y, z);
    bool ok = true;
    for (int dz = -1; dz <= 1 && ok; ++dz) {
      const int zz = z + dz;
      if (zz < 0 || zz >= nz) continue;
      for (int dy = -1; dy <= 1 && ok; ++dy)
        for (int dx = -1; dx <= 1 && ok; ++dx) {
          const int xx = ((x + dx) % nx + nx) % nx, yy = ((y + dy) % ny + ny) % ny;
          for (auto id : cells[(static_cast<std::size_t>(zz) * ny + yy) * nx + xx])
            if (norm2(min_image_full(p - s.pos[id], s.box.lx, s.box.ly)) < d * d) {
              ok = false;
              break;
            }
        }
    }
    if (!ok) continue;
    cells[(static_cast<std::size_t>(z) * ny + y) * nx + x].push_back(static_cast<std::uint32_t>(s.pos.size()));
    s.pos.push_back(p);
  }
  s.vel.assign(s.pos.size(), Vec3{});
  if (sc.initial_ke > 0) {
    Rng vr(static_cast<std::uint64_t>(sc.seed), 3);
    Vec3 mean{};
    for (auto& v : s.vel) {
      v = Vec3{vr.normal(), vr.normal(), vr.normal()};
      mean += v;
    }
    mean = (1.0 / static_cast<double>(s.n)) * mean;
    double ke = 0;
    for (auto& v : s.vel) {
      if (s.n > 1) v -= mean;
      ke += 0.5 * units::mass * norm2(v);
    }
    const double scale = ke > 0 ? std::sqrt(sc.initial_ke * static_cast<double>(s.n) / ke) : 0.0;
    for (auto& v : s.vel) v = scale * v;
  }
  if (!sc.frictionless()) s.omega.assign(s.pos.size(), Vec3{});
  return s;
}

}  // namespace dem
