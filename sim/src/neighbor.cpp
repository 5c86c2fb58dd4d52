#include "dem/neighbor.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace dem {
namespace {
double wrap(double x, double l) {
  if (x >= 0 && x < l) return x;  // fmod's result, without its cost (most grains, most of the time)
  double w = std::fmod(x, l);
  if (w < 0) w += l;
  if (w >= l) w -= l;  // fmod of a tiny negative number can round to l
  return w;
}
}  // namespace

void NeighborList::build(State& s, double skin, bool wrap_positions) {
  const auto n = static_cast<std::size_t>(s.n);
  const std::size_t nb = s.bed.size();
  cutoff = 1.0 + skin;
  if (wrap_positions)
    for (auto& p : s.pos) {
      p.x = wrap(p.x, s.box.lx);
      p.y = wrap(p.y, s.box.ly);
    }
  // Cells of side ≥ cutoff; z from the lowest sphere to the highest grain.
  double zmin_grains = INFINITY, zmin_bed = INFINITY, zmax = -INFINITY;
  for (const auto& p : s.pos) {
    zmin_grains = std::min(zmin_grains, p.z);
    zmax = std::max(zmax, p.z);
  }
  for (const auto& p : s.bed) {
    zmin_bed = std::min(zmin_bed, p.z);
    zmax = std::max(zmax, p.z);
  }
  const int nx = std::max(1, static_cast<int>(s.box.lx / cutoff));
  const int ny = std::max(1, static_cast<int>(s.box.ly / cutoff));
  // Cap the cell count: a grain flung far above the pile must not allocate a huge grid.
  const double zlow = std::min(zmin_grains, zmin_bed);
  const double max_cells_z = std::max(4.0, 4.0e6 / (nx * ny));
  const double hz = std::max(cutoff, (zmax - zlow) / max_cells_z);
  // Layers start a whole number of layers below the lowest grain, on the boundaries of cell_order_keys() (by
  // which the simulation orders its grains): then the cells before a grain's own hold only lower grain numbers and
  // the search skips them (below). The list itself does not depend on the grid.
  const double zmin = std::isfinite(zmin_grains) && zmin_bed < zmin_grains
                          ? zmin_grains - std::ceil((zmin_grains - zmin_bed) / hz) * hz
                          : zlow;
  const int nz = std::max(1, static_cast<int>((zmax - zmin) / hz) + 1);
  const double hx = s.box.lx / nx, hy = s.box.ly / ny;
  const std::size_t ncell = static_cast<std::size_t>(nx) * ny * nz;
  auto cell_of = [&](const Vec3& p) {
    int cx = std::min(nx - 1, static_cast<int>(p.x / hx));
    int cy = std::min(ny - 1, static_cast<int>(p.y / hy));
    int cz = std::min(nz - 1, static_cast<int>((p.z - zmin) / hz));
    return (static_cast<std::size_t>(cz) * ny + cy) * nx + cx;
  };
  // Counting sort of all spheres (grains 0..N-1, bed N..N+Nb-1) into cells: deterministic order.
  std::vector<std::uint32_t> cell_start(ncell + 1, 0), members(n + nb);
  std::vector<std::uint32_t> cell_idx(n + nb), slot(n + nb);  // slot: position in `members`
  const bool par = n >= 1024;
#pragma omp parallel for schedule(static) if (par)
  for (std::size_t a = 0; a < n + nb; ++a) {
    Vec3 p = a < n ? s.pos[a] : s.bed[a - n];
    p.x = wrap(p.x, s.box.lx);
    p.y = wrap(p.y, s.box.ly);
    cell_idx[a] = static_cast<std::uint32_t>(cell_of(p));
  }
  for (std::size_t a = 0; a < n + nb; ++a) ++cell_start[cell_idx[a] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t a = 0; a < n + nb; ++a) {
      slot[a] = fill[cell_idx[a]]++;
      members[slot[a]] = static_cast<std::uint32_t>(a);
    }
  }
  // The largest sphere number in each cell (members are filled in increasing number). Cells at the start of a run
  // whose members are all ≤ i hold no partner of i in the half list and are skipped, and so are the members of
  // i's own cell up to i. With grains in cell order (sorted at each rebuild for N ≥ SimOptions::sort_min) that
  // is every run below the grain's own row and its layer's row below (4 of the 9), and the part of its own run up
  // to it: about half of the candidates, without changing the list.
  std::vector<std::uint32_t> cell_max(ncell);
  for (std::size_t c = 0; c < ncell; ++c)
    cell_max[c] = cell_start[c + 1] > cell_start[c] ? members[cell_start[c + 1] - 1] : 0;
  // The spheres' positions in member order, so that the search reads its candidates contiguously.
  std::vector<Vec3> mpos(n + nb);
#pragma omp parallel for schedule(static) if (par)
  for (std::size_t m = 0; m < n + nb; ++m) {
    const std::uint32_t a = members[m];
    mpos[m] = a < n ? s.pos[a] : s.bed[a - n];
  }
  // Neighbour cells in x as runs of consecutive cells of one (y, z) row, whose members are contiguous in
  // `members`: [cx − 1, cx + 1] inside the row, split in two at a periodic edge, the whole row when nx < 3 (a
  // dimension with < 3 cells must not visit a cell twice). Two runs at most per cx.
  struct Runs {
    int count;
    std::array<int, 2> lo, hi;  // run r covers cells lo[r] … hi[r]
  };
  std::vector<Runs> xruns(nx);
  for (int cx = 0; cx < nx; ++cx) {
    if (nx < 3) xruns[cx] = {1, {0, 0}, {nx - 1, 0}};
    else if (cx == 0) xruns[cx] = {2, {0, nx - 1}, {1, nx - 1}};
    else if (cx == nx - 1) xruns[cx] = {2, {0, nx - 2}, {0, nx - 1}};
    else xruns[cx] = {1, {cx - 1, 0}, {cx + 1, 0}};
  }
  // Unique neighbour offsets in y (periodic) and z (not).
  auto offsets = [](int ncells, bool periodic) {
    std::vector<int> o;
    if (!periodic || ncells >= 3) return std::vector<int>{-1, 0, 1};
    for (int d = -1; d <= 1; ++d) {
      int w = ((d % ncells) + ncells) % ncells;
      if (std::find(o.begin(), o.end(), w) == o.end()) o.push_back(w);
    }
    return o;
  };
  const auto oy = offsets(ny, true), oz = offsets(nz, false);
  const double rc2 = cutoff * cutoff;

  // Rows, each sorted by j, built by contiguous ranges of grains into one reused buffer per range (no allocation
  // once the buffers have grown; a buffer's size is its capacity, `used` its filled part), then copied into place
  // after a prefix sum of the row lengths: the list does not depend on the number of ranges or threads.
  const std::size_t nranges = par ? static_cast<std::size_t>(std::max(1, omp_get_max_threads())) : 1;
  if (scratch.size() < nranges) scratch.resize(nranges);
  std::vector<std::size_t> used(nranges, 0), tested(nranges, 0);
  row_start.assign(n + 1, 0);
#pragma omp parallel for schedule(static, 1) if (par)
  for (std::size_t r = 0; r < nranges; ++r) {
    auto& buf = scratch[r];
    std::size_t len = 0, ntested = 0;
    for (std::size_t i = n * r / nranges; i < n * (r + 1) / nranges; ++i) {
      const std::size_t before = len;
      const Vec3 pi = s.pos[i];
      const std::size_t c = cell_idx[i];
      const int cx = static_cast<int>(c % nx), cy = static_cast<int>((c / nx) % ny),
                cz = static_cast<int>(c / (static_cast<std::size_t>(nx) * ny));
      const auto& runs = xruns[cx];
      const auto ui = static_cast<std::uint32_t>(i);
      for (int dz : oz) {
        const int z = cz + dz;
        if (z < 0 || z >= nz) continue;
        for (int dy : oy) {
          // Periodic wrap by one conditional step (offsets are −1…1, or shifts in [0, n) for n < 3): an integer
          // division per stencil cell cost about a third of the search.
          int y = cy + dy;
          if (y < 0) y += ny;
          if (y >= ny) y -= ny;
          const std::size_t row = (static_cast<std::size_t>(z) * ny + y) * nx;
          for (int k = 0; k < runs.count; ++k) {
            int first = runs.lo[k];
            while (first <= runs.hi[k] && cell_max[row + first] <= ui) ++first;  // empty cells too (max 0)
            if (first > runs.hi[k]) continue;
            const std::size_t cfirst = row + static_cast<std::size_t>(first);
            const std::uint32_t m0 = cfirst == c ? slot[i] + 1 : cell_start[cfirst];
            const std::uint32_t m1 = cell_start[row + runs.hi[k] + 1];
            ntested += m1 - m0;
            if (buf.size() < len + (m1 - m0)) buf.resize(std::max<std::size_t>(2 * buf.size(), len + (m1 - m0) + 64));
            std::uint32_t* const out = buf.data();
            // Half list: partners a > i only (bed indices are ≥ N > i). Every candidate is written and kept
            // (len advanced) only when it qualifies: no branch on either test.
            for (std::uint32_t m = m0; m < m1; ++m) {
              const std::uint32_t a = members[m];
              const Vec3 d = min_image(pi - mpos[m], s.box);
              out[len] = a;
              len += static_cast<std::size_t>((a > ui) & (norm2(d) < rc2));
            }
          }
        }
      }
      std::sort(buf.begin() + static_cast<std::ptrdiff_t>(before), buf.begin() + static_cast<std::ptrdiff_t>(len));
      row_start[i + 1] = static_cast<std::uint32_t>(len - before);
    }
    used[r] = len;
    tested[r] = ntested;
  }
  candidates = 0;
  for (auto t : tested) candidates += t;
  for (std::size_t i = 0; i < n; ++i) row_start[i + 1] += row_start[i];
  const std::size_t m = row_start[n];
  j.resize(m);
  i_of.resize(m);
  keys.resize(m);
#pragma omp parallel for schedule(static, 1) if (par)
  for (std::size_t r = 0; r < nranges; ++r) {
    const std::size_t i0 = n * r / nranges, i1 = n * (r + 1) / nranges;
    std::copy(scratch[r].begin(), scratch[r].begin() + static_cast<std::ptrdiff_t>(used[r]), j.begin() + row_start[i0]);
    for (std::size_t i = i0; i < i1; ++i)
      for (std::uint32_t k = row_start[i]; k < row_start[i + 1]; ++k) {
        i_of[k] = static_cast<std::uint32_t>(i);
        keys[k] = ContactHistory::key(static_cast<std::uint32_t>(i), j[k]);
      }
  }
  // Transpose (grain partners only), in increasing pair index: a fixed summation order.
  rev_start.assign(n + 1, 0);
  for (std::size_t k = 0; k < m; ++k)
    if (j[k] < n) ++rev_start[j[k] + 1];
  for (std::size_t g = 0; g < n; ++g) rev_start[g + 1] += rev_start[g];
  rev_pair.resize(rev_start[n]);
  {
    std::vector<std::uint32_t> fill(rev_start.begin(), rev_start.end() - 1);
    for (std::size_t k = 0; k < m; ++k)
      if (j[k] < n) rev_pair[fill[j[k]]++] = static_cast<std::uint32_t>(k);
  }
  pos_at_build = s.pos;
  ++builds;
}

bool NeighborList::needs_rebuild(const State& s, double skin) const {
  if (pos_at_build.size() != s.pos.size()) return true;
  const double lim2 = 0.25 * skin * skin;
  const auto n = s.pos.size();
  int flag = 0;
#pragma omp parallel for schedule(static) reduction(| : flag) if (n >= 1024)
  for (std::size_t i = 0; i < n; ++i)
    if (norm2(s.pos[i] - pos_at_build[i]) > lim2) flag = 1;
  return flag != 0;
}

std::vector<std::uint64_t> cell_order_keys(const State& s, double skin) {
  const Box b = s.box;
  const double h = 1.0 + skin;
  const int nx = std::max(1, static_cast<int>(b.lx / h)), ny = std::max(1, static_cast<int>(b.ly / h));
  double zmin = INFINITY;
  for (const auto& p : s.pos) zmin = std::min(zmin, p.z);
  std::vector<std::uint64_t> key(s.pos.size());
  for (std::size_t i = 0; i < key.size(); ++i) {
    const Vec3& p = s.pos[i];
    double x = p.x - b.lx * std::floor(p.x / b.lx), y = p.y - b.ly * std::floor(p.y / b.ly);
    const auto cx = static_cast<std::uint64_t>(std::min(nx - 1, std::max(0, static_cast<int>(x / (b.lx / nx)))));
    const auto cy = static_cast<std::uint64_t>(std::min(ny - 1, std::max(0, static_cast<int>(y / (b.ly / ny)))));
    const auto cz = static_cast<std::uint64_t>(std::min(1e9, std::max(0.0, (p.z - zmin) / h)));
    key[i] = (cz * static_cast<std::uint64_t>(ny) + cy) * static_cast<std::uint64_t>(nx) + cx;
  }
  return key;
}

std::vector<std::uint64_t> brute_force_pairs(const State& s, double cutoff) {
  std::vector<std::uint64_t> out;
  const auto n = static_cast<std::size_t>(s.n);
  auto mi = [&](Vec3 d) {
    d.x -= s.box.lx * std::round(d.x / s.box.lx);
    d.y -= s.box.ly * std::round(d.y / s.box.ly);
    return d;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t a = i + 1; a < n + s.bed.size(); ++a) {
      const Vec3 pj = a < n ? s.pos[a] : s.bed[a - n];
      if (norm2(mi(s.pos[i] - pj)) < cutoff * cutoff)
        out.push_back(ContactHistory::key(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(a)));
    }
  }
  return out;
}

}  // namespace dem
