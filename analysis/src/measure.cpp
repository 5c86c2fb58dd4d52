#include "analysis/measure.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <sstream>

#include "analysis/geometry.hpp"
#include "analysis/util.hpp"
#include "build_info.hpp"

namespace silbert::analysis {
namespace {

using nlohmann::json;
constexpr double pi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Mean and standard error of the mean of independent block estimates (NaN entries are empty blocks and skipped).
std::pair<double, double> mean_sem(const std::vector<double>& v) {
  std::vector<double> x;
  for (double e : v)
    if (std::isfinite(e)) x.push_back(e);
  if (x.empty()) return {kNaN, kNaN};
  const double m = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  if (x.size() < 2) return {m, kNaN};
  double s = 0;
  for (double e : x) s += (e - m) * (e - m);
  return {m, std::sqrt(s / static_cast<double>(x.size() - 1) / static_cast<double>(x.size()))};
}

// Edges of logarithmic bins from lo to hi with `per_decade` bins per decade.
std::vector<double> log_edges(double lo, double hi, int per_decade) {
  const int n = std::max(1, static_cast<int>(std::lround(std::log10(hi / lo) * per_decade)));
  std::vector<double> e(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) e[static_cast<std::size_t>(k)] = lo * std::pow(hi / lo, static_cast<double>(k) / n);
  return e;
}

// 4π/3 (r2³ − r1³) written so that thin shells (r2 − r1 ~ 1e-7) do not lose their digits to cancellation.
double shell_volume(double r1, double r2) { return 4.0 / 3.0 * pi * (r2 - r1) * (r2 * r2 + r1 * r2 + r1 * r1); }

struct Histogram {
  std::vector<double> count, unique, norm;
  void resize(std::size_t n) {
    count.assign(n, 0);
    unique.assign(n, 0);
    norm.assign(n, 0);
  }
  void add(const Histogram& o) {
    for (std::size_t k = 0; k < count.size(); ++k) {
      count[k] += o.count[k];
      unique[k] += o.unique[k];
      norm[k] += o.norm[k];
    }
  }
};

// Everything one run contributes; pooled runs add these up.
struct RunResult {
  std::string path, sha256, scene_sha256;
  SceneParams params;
  BulkRegion bulk;
  double contact_sum = 0;
  double sphere_volume = 0, slab_volume = 0;
  std::vector<double> block_z, block_phi;
  std::vector<std::vector<double>> block_pz;  // [block][z_i] fraction
  std::vector<double> pz_count;
  std::size_t n_rattlers_bulk = 0, n_nonrattler_bulk = 0;
  double nonrattler_contact_sum = 0;
  Profile profile;
  Histogram lin, lg, lg_overlap;
  double n_below_contact = 0, n_in_gap_below_range = 0;
  std::vector<double> zeta_count, ftfn_count;
  double n_zeta = 0, n_zeta_ge099 = 0, n_zeta_above1 = 0, n_fn_zero = 0, n_ftfn_above = 0;
  int rattler_min = 0;
  double density = 0;
};

int default_rattler_min(double mu) { return mu > 0 ? 2 : 4; }

constexpr const char* kBulkDefinition =
    "grain centres more than bottom_margin above the highest bed-sphere top and more than top_margin below the free "
    "surface (phi(height) falls below half its plateau, scanning down from the top)";

json params_json(const SceneParams& P, const std::vector<std::int64_t>& seeds) {
  json params;
  params["kn"] = P.kn;
  params["mu"] = P.mu;
  params["restitution"] = P.restitution ? json(*P.restitution) : json(nullptr);
  params["gamma_n"] = P.gamma_n;
  params["phi_initial"] = P.phi_initial;
  params["n"] = P.n;
  params["cell"] = P.cell;
  params["law"] = P.law;
  params["seed"] = seeds;
  return params;
}

// Contacts per grain (with grains and bed spheres) of the given list.
std::vector<int> contact_counts(std::size_t n, const std::vector<Contact>& contacts) {
  std::vector<int> count(n, 0);
  for (const auto& c : contacts) {
    if (c.i < static_cast<std::int64_t>(n)) ++count[static_cast<std::size_t>(c.i)];
    if (c.j < static_cast<std::int64_t>(n)) ++count[static_cast<std::size_t>(c.j)];
  }
  return count;
}

// Exact volume of all grains inside the slab [zmin, zmax] (spherical caps), in file order.
double grain_volume_in_slab(const Packing& pk, double zmin, double zmax) {
  double v = 0;
  for (std::size_t k = 0; k < pk.n_grains(); ++k)
    v += sphere_slab_volume(pk.grains[k].z, 0.5 * pk.grain_diameter[k], zmin, zmax);
  return v;
}

std::string rattler_definition(const MeasureOptions& opt, double mu) {
  std::ostringstream s;
  if (opt.rattler_min_contacts) {
    s << "iterative removal of grains with fewer than " << *opt.rattler_min_contacts
      << " contacts (--rattler-min-contacts)";
  } else {
    s << "iterative removal of grains with fewer than " << default_rattler_min(mu) << " contacts ("
      << (mu > 0 ? "mu > 0: fewer than 2 contacts cannot carry force with friction"
                 : "mu = 0: fewer than d+1 = 4 central forces cannot balance")
      << "); removing a rattler removes its contacts from its neighbours; bed contacts always count";
  }
  return s.str();
}

RunResult measure_one(const Packing& pk, const MeasureOptions& opt) {
  RunResult R;
  R.path = pk.path;
  R.sha256 = pk.sha256;
  R.scene_sha256 = pk.scene_sha256;
  R.params = pk.params;
  R.bulk = find_bulk_region(pk, opt);
  const std::size_t n = pk.n_grains();
  const double area = pk.lx * pk.ly;
  const auto& B = R.bulk;
  std::vector<char> in_bulk(n, 0);
  for (auto g : B.grains) in_bulk[g] = 1;

  // Contacts: overlap > 0 with grains or bed; bed–bed pairs (frozen) are not contacts of any grain.
  std::vector<Contact> contacts;
  if (opt.contacts == ContactSource::Pairs) {
    for (const auto& c : pk.contacts)
      if (c.overlap > 0 && (c.i < static_cast<std::int64_t>(n) || c.j < static_cast<std::int64_t>(n)))
        contacts.push_back(c);
  } else {
    contacts = contacts_from_positions(pk);
  }
  const std::vector<int> count = contact_counts(n, contacts);

  // z and P(z_i), all bulk grains counted.
  int zmax_seen = 12;
  for (auto g : B.grains) zmax_seen = std::max(zmax_seen, count[g]);
  R.pz_count.assign(static_cast<std::size_t>(zmax_seen) + 1, 0);
  for (auto g : B.grains) {
    R.contact_sum += count[g];
    R.pz_count[static_cast<std::size_t>(count[g])] += 1;
  }

  // φ in the bulk slab from exact cap volumes of every grain that reaches into it.
  R.sphere_volume = grain_volume_in_slab(pk, B.zmin, B.zmax);
  R.slab_volume = area * (B.zmax - B.zmin);
  R.density = static_cast<double>(B.grains.size()) / R.slab_volume;

  // Blocks: equal-thickness horizontal sub-slabs of the bulk region.
  const int K = opt.blocks;
  const double hb = (B.zmax - B.zmin) / K;
  R.block_z.assign(static_cast<std::size_t>(K), kNaN);
  R.block_phi.assign(static_cast<std::size_t>(K), kNaN);
  R.block_pz.assign(static_cast<std::size_t>(K), std::vector<double>(R.pz_count.size(), 0.0));
  {
    std::vector<double> bsum(static_cast<std::size_t>(K), 0), bn(static_cast<std::size_t>(K), 0);
    for (auto g : B.grains) {
      const auto b = static_cast<std::size_t>(std::clamp(static_cast<int>((pk.grains[g].z - B.zmin) / hb), 0, K - 1));
      bsum[b] += count[g];
      bn[b] += 1;
      R.block_pz[b][static_cast<std::size_t>(count[g])] += 1;
    }
    for (std::size_t b = 0; b < static_cast<std::size_t>(K); ++b) {
      if (bn[b] > 0) {
        R.block_z[b] = bsum[b] / bn[b];
        for (auto& p : R.block_pz[b]) p /= bn[b];
      } else {
        for (auto& p : R.block_pz[b]) p = kNaN;
      }
      const double a = B.zmin + static_cast<double>(b) * hb;
      R.block_phi[b] = slab_packing_fraction(pk.grains, pk.grain_diameter, area, a, a + hb);
    }
  }

  // Rattlers, decided on the whole packing so that the cascade sees grains outside the bulk too.
  R.rattler_min = opt.rattler_min_contacts.value_or(default_rattler_min(pk.params.mu));
  std::vector<int> remaining;
  const auto ratt = find_rattlers(n, contacts, R.rattler_min, &remaining);
  for (auto g : B.grains) {
    if (ratt[g]) {
      ++R.n_rattlers_bulk;
    } else {
      ++R.n_nonrattler_bulk;
      R.nonrattler_contact_sum += remaining[g];
    }
  }

  R.profile = phi_profile(pk.grains, pk.grain_diameter, area, opt.profile_bin);

  // g(r): bulk grains as centres, every sphere (grains and bed, all periodic images) as partner.
  double dsum = 0;
  for (double d : pk.grain_diameter) dsum += d;
  const double dmean = dsum / static_cast<double>(n);
  const int nlin = std::max(1, static_cast<int>(std::lround((opt.gr_rmax - opt.gr_rmin) / opt.gr_dr)));
  const double dr = (opt.gr_rmax - opt.gr_rmin) / nlin;
  const auto ledges = log_edges(opt.gr_log_min, opt.gr_log_max, opt.gr_log_per_decade);
  const std::size_t nlog = ledges.size() - 1;
  R.lin.resize(static_cast<std::size_t>(nlin));
  R.lg.resize(nlog);
  R.lg_overlap.resize(nlog);
  std::vector<Vec3> all = pk.grains;
  std::vector<double> alld = pk.grain_diameter;
  all.insert(all.end(), pk.bed.begin(), pk.bed.end());
  alld.insert(alld.end(), pk.bed_diameter.begin(), pk.bed_diameter.end());
  double dmax = *std::max_element(alld.begin(), alld.end());
  const double r_max = std::max(opt.gr_rmax * dmean, dmax * (1.0 + opt.gr_log_max));
  const double log_lo = std::log(opt.gr_log_min), log_span = std::log(opt.gr_log_max) - log_lo;
  auto log_bin = [&](double x) -> long {
    if (x < opt.gr_log_min || x >= opt.gr_log_max) return -1;
    return std::min(static_cast<long>(nlog) - 1, static_cast<long>((std::log(x) - log_lo) / log_span * nlog));
  };
  for_each_neighbour(all, pk.lx, pk.ly, r_max, B.grains, [&](std::size_t i, std::size_t j, double r) {
    // An unordered pair of two bulk grains is seen from both ends; its Poisson weight is shared.
    const double w_unique = (j < n && in_bulk[j]) ? 0.5 : 1.0;
    const double rd = r / dmean;
    if (rd >= opt.gr_rmin && rd < opt.gr_rmax) {
      const auto b = std::min(static_cast<std::size_t>(nlin) - 1, static_cast<std::size_t>((rd - opt.gr_rmin) / dr));
      R.lin.count[b] += 1;
      R.lin.unique[b] += w_unique;
    }
    const double sigma = 0.5 * (alld[i] + alld[j]);
    const double x = r / sigma - 1.0;
    if (x > 0) {
      const long b = log_bin(x);
      if (b >= 0) {
        R.lg.count[static_cast<std::size_t>(b)] += 1;
        R.lg.unique[static_cast<std::size_t>(b)] += w_unique;
      } else if (x < opt.gr_log_min) {
        R.n_in_gap_below_range += 1;
      }
    } else {
      // Overlapping pairs (r < d) are kept apart from the gap side, binned in (d − r)/d.
      R.n_below_contact += 1;
      const long b = log_bin(-x);
      if (b >= 0) {
        R.lg_overlap.count[static_cast<std::size_t>(b)] += 1;
        R.lg_overlap.unique[static_cast<std::size_t>(b)] += w_unique;
      }
    }
  });
  const double nc = static_cast<double>(B.grains.size());
  for (int b = 0; b < nlin; ++b)
    R.lin.norm[static_cast<std::size_t>(b)] =
        nc * R.density * shell_volume(dmean * (opt.gr_rmin + b * dr), dmean * (opt.gr_rmin + (b + 1) * dr));
  for (std::size_t b = 0; b < nlog; ++b) {
    R.lg.norm[b] = nc * R.density * shell_volume(dmean * (1 + ledges[b]), dmean * (1 + ledges[b + 1]));
    R.lg_overlap.norm[b] = nc * R.density * shell_volume(dmean * (1 - ledges[b + 1]), dmean * (1 - ledges[b]));
  }

  // ζ and F_t/F_n: contacts with at least one bulk grain; forces always come from /contacts.
  R.zeta_count.assign(static_cast<std::size_t>(opt.zeta_bins), 0);
  R.ftfn_count.assign(static_cast<std::size_t>(opt.ftfn_bins), 0);
  const double mu = pk.params.mu;
  if (mu > 0) {
    const double fmax = opt.ftfn_max.value_or(std::min(mu, 1.0));
    for (const auto& c : pk.contacts) {
      if (!(c.overlap > 0)) continue;
      const bool bi = c.i < static_cast<std::int64_t>(n) && in_bulk[static_cast<std::size_t>(c.i)];
      const bool bj = c.j < static_cast<std::int64_t>(n) && in_bulk[static_cast<std::size_t>(c.j)];
      if (!bi && !bj) continue;
      const double fn = std::abs(c.normal_force);
      const auto& t = c.tangential_force;
      const double ft = std::sqrt(t.x * t.x + t.y * t.y + t.z * t.z);
      if (!(fn > 0)) {
        R.n_fn_zero += 1;
        continue;
      }
      const double zeta = ft / (mu * fn);
      R.n_zeta += 1;
      if (zeta >= 0.99) R.n_zeta_ge099 += 1;
      // The Coulomb cap makes ζ = 1 up to rounding; only a clear excess is reported as above 1.
      if (zeta > 1.0 + 1e-6) R.n_zeta_above1 += 1;
      const auto zb = std::min(static_cast<std::size_t>(opt.zeta_bins) - 1,
                               static_cast<std::size_t>(std::max(0.0, zeta) * opt.zeta_bins));
      R.zeta_count[zb] += 1;
      const double q = ft / fn;
      if (q >= fmax) {
        if (q > fmax * (1 + 1e-6)) R.n_ftfn_above += 1;
        else R.ftfn_count.back() += 1;
      } else {
        R.ftfn_count[static_cast<std::size_t>(q / fmax * opt.ftfn_bins)] += 1;
      }
    }
  }
  return R;
}

json histogram_g(const Histogram& h, const std::vector<double>& xs, const char* xname) {
  json g = json::array(), e = json::array();
  for (std::size_t k = 0; k < h.count.size(); ++k) {
    const double gv = h.norm[k] > 0 ? h.count[k] / h.norm[k] : kNaN;
    // Poisson error on the number of distinct pairs; an empty bin gets the value of one pair as its scale.
    const double ev = h.unique[k] > 0 ? gv / std::sqrt(h.unique[k]) : (h.norm[k] > 0 ? 1.0 / h.norm[k] : kNaN);
    g.push_back(gv);
    e.push_back(ev);
  }
  json out;
  out[xname] = xs;
  out["g"] = g;
  out["g_err"] = e;
  out["count"] = h.count;
  // Distinct pairs (the Poisson variable) and the ideal-gas normalisation, so that a fit can use the counts:
  // g = count / norm, and count ≥ pairs because a pair of two bulk grains is counted from both ends.
  out["pairs"] = h.unique;
  out["norm"] = h.norm;
  return out;
}

bool same(double a, double b) { return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)}); }

void check_same_point(const RunResult& a, const RunResult& b) {
  auto bad = [&](const std::string& what, const std::string& va, const std::string& vb) {
    throw InputError("files are not of one parameter point: " + what + " is " + va + " in " + a.path + " but " + vb +
                     " in " + b.path);
  };
  const auto& p = a.params;
  const auto& q = b.params;
  auto num = [](double v) {
    std::ostringstream s;
    s.precision(12);
    s << v;
    return s.str();
  };
  if (!same(p.kn, q.kn)) bad("contact.kn", num(p.kn), num(q.kn));
  if (!same(p.mu, q.mu)) bad("contact.mu", num(p.mu), num(q.mu));
  if (!same(p.gamma_n, q.gamma_n)) bad("gamma_n", num(p.gamma_n), num(q.gamma_n));
  if (p.restitution.has_value() != q.restitution.has_value() ||
      (p.restitution && !same(*p.restitution, *q.restitution)))
    bad("contact.restitution", p.restitution ? num(*p.restitution) : "absent",
        q.restitution ? num(*q.restitution) : "absent");
  if (!same(p.phi_initial, q.phi_initial)) bad("packing.phi_initial", num(p.phi_initial), num(q.phi_initial));
  if (p.n != q.n) bad("packing.n", std::to_string(p.n), std::to_string(q.n));
  if (!same(p.cell[0], q.cell[0]) || !same(p.cell[1], q.cell[1])) bad("packing.cell", "different", "different");
  if (p.law != q.law) bad("contact.law", p.law, q.law);
  if (a.sha256 == b.sha256) throw InputError("the same packing is given twice (" + a.path + ", " + b.path + ")");
}

}  // namespace

void validate_options(const MeasureOptions& opt) {
  auto num = [](double v) {
    std::ostringstream s;
    if (std::abs(v) >= 1 && std::abs(v) < 1e15 && v == std::floor(v)) s << static_cast<long long>(v);
    else s << v;
    return s.str();
  };
  auto real = [&](const char* name, double v, double lo, double hi, bool lo_open, bool hi_open, const char* unit) {
    if (std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi)) return;
    throw InputError(std::string(name) + " = " + num(v) + " is out of range; accepted: finite number in " +
                     (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]") + unit);
  };
  auto integer = [&](const char* name, long long v, long long lo, long long hi) {
    if (v >= lo && v <= hi) return;
    throw InputError(std::string(name) + " = " + std::to_string(v) + " is out of range; accepted: integer in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  namespace L = limits;
  real("--bottom-margin", opt.bottom_margin, 0, L::margin_max, false, false, " d");
  real("--top-margin", opt.top_margin, 0, L::margin_max, false, false, " d");
  real("--profile-bin", opt.profile_bin, L::profile_bin_min, L::profile_bin_max, false, false, " d");
  integer("--blocks", opt.blocks, 1, L::blocks_max);
  if (opt.rattler_min_contacts)
    integer("--rattler-min-contacts", *opt.rattler_min_contacts, 0, L::rattler_min_contacts_max);
  real("--gr-dr", opt.gr_dr, L::gr_dr_min, L::gr_dr_max, false, false, " d");
  // gr_rmin and gr_log_max are not options; they are fixed at 0.9 and 1 by the definitions (README).
  if (!(opt.gr_rmin >= 0) || !std::isfinite(opt.gr_rmin)) throw InputError("g(r): gr_rmin must be finite and >= 0");
  real("--gr-rmax", opt.gr_rmax, opt.gr_rmin, L::gr_rmax_max, true, false, " d");
  integer("--gr-log-per-decade", opt.gr_log_per_decade, 1, L::gr_log_per_decade_max);
  if (!(opt.gr_log_max > 0 && opt.gr_log_max <= 1)) throw InputError("g(r): gr_log_max must be in (0, 1]");
  real("--gr-log-min", opt.gr_log_min, L::gr_log_min_min, std::min(L::gr_log_min_max, opt.gr_log_max / 10), false,
       false, "");
  integer("--zeta-bins", opt.zeta_bins, 1, L::hist_bins_max);
  integer("--ftfn-bins", opt.ftfn_bins, 1, L::hist_bins_max);
  if (opt.ftfn_max) real("--ftfn-max", *opt.ftfn_max, 0, L::ftfn_max_max, true, false, "");
  real("--series-min-plateau", opt.series_min_plateau, 0, 1, false, true, "");
}

BulkRegion find_bulk_region(const Packing& pk, const MeasureOptions& opt) {
  BulkRegion B;
  const std::size_t n = pk.n_grains();
  if (!pk.bed.empty()) {
    B.bed_top = -INFINITY;
    for (std::size_t k = 0; k < pk.bed.size(); ++k)
      B.bed_top = std::max(B.bed_top, pk.bed[k].z + 0.5 * pk.bed_diameter[k]);
  } else {
    B.bed_top = INFINITY;
    for (std::size_t k = 0; k < n; ++k) B.bed_top = std::min(B.bed_top, pk.grains[k].z - 0.5 * pk.grain_diameter[k]);
  }
  double top = -INFINITY;
  for (std::size_t k = 0; k < n; ++k) top = std::max(top, pk.grains[k].z + 0.5 * pk.grain_diameter[k]);
  const auto prof = phi_profile(pk.grains, pk.grain_diameter, pk.lx * pk.ly, opt.profile_bin);
  const double zlo = B.bed_top + opt.bottom_margin;

  auto plateau_between = [&](double a, double b) {
    std::vector<double> v;
    for (std::size_t k = 0; k < prof.phi.size(); ++k)
      if (prof.centre(k) > a && prof.centre(k) < b) v.push_back(prof.phi[k]);
    return v.empty() ? kNaN : median(v);
  };
  // Scanning down from the top keeps density oscillations inside a crystal (bins narrower than a layer) from being
  // mistaken for the surface.
  auto surface_for = [&](double plateau) {
    const double half = 0.5 * plateau;
    for (std::size_t k = prof.phi.size(); k-- > 0;) {
      if (prof.phi[k] >= half) {
        // Above the highest bin the profile is 0 (the next bin centre is empty space).
        const double next = k + 1 < prof.phi.size() ? prof.phi[k + 1] : 0.0;
        const double f = (prof.phi[k] - half) / (prof.phi[k] - next);
        return prof.centre(k) + f * prof.bin_width;
      }
    }
    return kNaN;
  };
  auto empty = [&](const std::string& why) {
    std::ostringstream s;
    s << pk.path << ": empty bulk region (" << why << "; bed top " << B.bed_top << " d, highest grain top " << top
      << " d, --bottom-margin " << opt.bottom_margin << " d, --top-margin " << opt.top_margin << " d, --profile-bin "
      << opt.profile_bin << " d; --bottom-margin + --top-margin must be well below the pile height above the bed top, "
      << top - B.bed_top << " d)";
    throw InputError(s.str());
  };
  // First guess of the plateau from everything above the bottom margin, then refined once inside the bulk proper.
  B.plateau = plateau_between(zlo, top - opt.top_margin);
  if (!std::isfinite(B.plateau) || !(B.plateau > 0)) empty("no profile bins between the margins");
  B.surface = surface_for(B.plateau);
  const double refined = plateau_between(zlo, B.surface - opt.top_margin);
  if (std::isfinite(refined) && refined > 0) {
    B.plateau = refined;
    B.surface = surface_for(B.plateau);
  }
  B.zmin = zlo;
  B.zmax = B.surface - opt.top_margin;
  if (!(B.zmax > B.zmin)) empty("the margins leave no slab");
  for (std::size_t k = 0; k < n; ++k)
    if (pk.grains[k].z > B.zmin && pk.grains[k].z < B.zmax) B.grains.push_back(k);
  if (B.grains.empty()) empty("no grain centre lies between the margins");
  return B;
}

std::vector<Contact> contacts_from_positions(const Packing& pk) {
  std::vector<Vec3> all = pk.grains;
  std::vector<double> alld = pk.grain_diameter;
  all.insert(all.end(), pk.bed.begin(), pk.bed.end());
  alld.insert(alld.end(), pk.bed_diameter.begin(), pk.bed_diameter.end());
  const double dmax = *std::max_element(alld.begin(), alld.end());
  std::vector<std::size_t> centres(pk.n_grains());
  std::iota(centres.begin(), centres.end(), 0);
  std::vector<Contact> out;
  for_each_neighbour(all, pk.lx, pk.ly, dmax, centres, [&](std::size_t i, std::size_t j, double r) {
    // Grain–grain pairs are seen from both ends: keep i < j. Grain–bed pairs are seen only from the grain.
    if (j < pk.n_grains() && j <= i) return;
    const double ov = 0.5 * (alld[i] + alld[j]) - r;
    if (ov > 0) out.push_back({static_cast<std::int64_t>(i), static_cast<std::int64_t>(j), ov, 0.0, {}});
  });
  return out;
}

std::vector<bool> find_rattlers(std::size_t n, const std::vector<Contact>& contacts, int min_contacts,
                                std::vector<int>* remaining) {
  std::vector<std::vector<std::size_t>> nbr(n);
  std::vector<int> deg(n, 0);
  for (const auto& c : contacts) {
    const bool gi = c.i < static_cast<std::int64_t>(n), gj = c.j < static_cast<std::int64_t>(n);
    if (gi) ++deg[static_cast<std::size_t>(c.i)];
    if (gj) ++deg[static_cast<std::size_t>(c.j)];
    if (gi && gj) {
      nbr[static_cast<std::size_t>(c.i)].push_back(static_cast<std::size_t>(c.j));
      nbr[static_cast<std::size_t>(c.j)].push_back(static_cast<std::size_t>(c.i));
    }
  }
  std::vector<bool> ratt(n, false);
  std::deque<std::size_t> queue;
  for (std::size_t k = 0; k < n; ++k)
    if (deg[k] < min_contacts) {
      ratt[k] = true;
      queue.push_back(k);
    }
  while (!queue.empty()) {
    const auto k = queue.front();
    queue.pop_front();
    for (auto m : nbr[k]) {
      if (ratt[m]) continue;
      if (--deg[m] < min_contacts) {
        ratt[m] = true;
        queue.push_back(m);
      }
    }
  }
  if (remaining) {
    // deg of non-rattlers now counts only contacts with non-rattlers and the bed.
    *remaining = deg;
    for (std::size_t k = 0; k < n; ++k)
      if (ratt[k]) (*remaining)[k] = 0;
  }
  return ratt;
}

nlohmann::json measure_files(const std::vector<std::string>& paths, const MeasureOptions& opt) {
  if (paths.empty()) throw InputError("no input files");
  validate_options(opt);

  std::vector<RunResult> runs;
  for (const auto& p : paths) {
    const Packing pk = read_packing(p);
    runs.push_back(measure_one(pk, opt));
    for (std::size_t k = 0; k + 1 < runs.size(); ++k) check_same_point(runs[k], runs.back());
  }
  const auto& P = runs[0].params;
  json out;
  out["schema"] = "silbert-measure/1";
  out["git_commit"] = build_info::git_commit;
  out["build"] = build_json();
  out["n_runs"] = runs.size();
  out["inputs"] = json::array();
  // The file's bytes include wall-clock attributes; the scene's SHA-256 and the seed identify the run itself.
  for (const auto& r : runs)
    out["inputs"].push_back(
        {{"file", r.path}, {"sha256", r.sha256}, {"scene_sha256", r.scene_sha256}, {"seed", r.params.seed}});
  std::vector<std::int64_t> seeds;
  for (const auto& r : runs) seeds.push_back(r.params.seed);
  out["params"] = params_json(P, seeds);
  out["contacts_source"] = opt.contacts == ContactSource::Pairs ? "/contacts/pairs" : "positions";

  // Pooled sums and blocks.
  double nb = 0, csum = 0, vs = 0, vslab = 0, nrat = 0, nnr = 0, nrsum = 0;
  std::vector<double> bz, bphi;
  std::size_t pzlen = 0;
  for (const auto& r : runs) pzlen = std::max(pzlen, r.pz_count.size());
  std::vector<double> pz(pzlen, 0);
  std::vector<std::vector<double>> bpz;
  json regions = json::array();
  double zmin_mean = 0, zmax_mean = 0;
  for (const auto& r : runs) {
    nb += static_cast<double>(r.bulk.grains.size());
    csum += r.contact_sum;
    vs += r.sphere_volume;
    vslab += r.slab_volume;
    nrat += static_cast<double>(r.n_rattlers_bulk);
    nnr += static_cast<double>(r.n_nonrattler_bulk);
    nrsum += r.nonrattler_contact_sum;
    bz.insert(bz.end(), r.block_z.begin(), r.block_z.end());
    bphi.insert(bphi.end(), r.block_phi.begin(), r.block_phi.end());
    for (std::size_t k = 0; k < r.pz_count.size(); ++k) pz[k] += r.pz_count[k];
    for (auto b : r.block_pz) {
      b.resize(pzlen, std::isfinite(b[0]) ? 0.0 : kNaN);
      bpz.push_back(b);
    }
    zmin_mean += r.bulk.zmin / static_cast<double>(runs.size());
    zmax_mean += r.bulk.zmax / static_cast<double>(runs.size());
    regions.push_back({{"file", r.path},
                       {"bed_top", r.bulk.bed_top},
                       {"surface", r.bulk.surface},
                       {"plateau_phi", r.bulk.plateau},
                       {"zmin", r.bulk.zmin},
                       {"zmax", r.bulk.zmax},
                       {"n_bulk", r.bulk.grains.size()}});
  }
  out["n_bulk"] = static_cast<std::int64_t>(nb);
  out["bulk_zmin"] = zmin_mean;
  out["bulk_zmax"] = zmax_mean;
  out["bulk_regions"] = regions;
  out["bulk_definition"] = kBulkDefinition;
  out["bottom_margin"] = opt.bottom_margin;
  out["top_margin"] = opt.top_margin;
  out["z"] = csum / nb;
  out["z_err"] = mean_sem(bz).second;
  out["phi"] = vs / vslab;
  out["phi_err"] = mean_sem(bphi).second;
  out["n_blocks"] = bz.size();
  {
    std::ostringstream s;
    s << "block averaging: " << opt.blocks << " equal-thickness horizontal sub-slabs of the bulk region per run, "
      << runs.size() << " run(s) pooled (" << bz.size()
      << " blocks); error = sample standard deviation of the block means / sqrt(number of blocks)";
    out["error_method"] = s.str();
  }
  out["z_no_rattlers"] = nnr > 0 ? nrsum / nnr : kNaN;
  out["rattler_fraction"] = nrat / nb;
  out["rattler_min_contacts"] = runs[0].rattler_min;
  out["rattler_definition"] = rattler_definition(opt, P.mu);

  {
    json z = json::array(), p = json::array(), pe = json::array();
    for (std::size_t k = 0; k < pzlen; ++k) {
      std::vector<double> col;
      for (const auto& b : bpz) col.push_back(b[k]);
      z.push_back(k);
      p.push_back(pz[k] / nb);
      pe.push_back(mean_sem(col).second);
    }
    out["pz"] = {{"z", z}, {"p", p}, {"p_err", pe}};
  }

  {
    // φ(height): per-bin mean over runs on the shared z = 0-anchored grid; a run without spheres in a bin adds 0.
    long kmin = runs[0].profile.first_bin, kmax = kmin;
    for (const auto& r : runs) {
      kmin = std::min(kmin, r.profile.first_bin);
      kmax = std::max(kmax, r.profile.first_bin + static_cast<long>(r.profile.phi.size()) - 1);
    }
    json h = json::array(), ph = json::array();
    for (long k = kmin; k <= kmax; ++k) {
      double s = 0;
      for (const auto& r : runs) {
        const long i = k - r.profile.first_bin;
        if (i >= 0 && i < static_cast<long>(r.profile.phi.size())) s += r.profile.phi[static_cast<std::size_t>(i)];
      }
      h.push_back((static_cast<double>(k) + 0.5) * opt.profile_bin);
      ph.push_back(s / static_cast<double>(runs.size()));
    }
    out["phi_profile"] = {{"height", h}, {"phi", ph}, {"bin_width", opt.profile_bin}};
  }

  {
    Histogram lin = runs[0].lin, lg = runs[0].lg, lo = runs[0].lg_overlap;
    double below = runs[0].n_below_contact, gap_below = runs[0].n_in_gap_below_range;
    for (std::size_t k = 1; k < runs.size(); ++k) {
      lin.add(runs[k].lin);
      lg.add(runs[k].lg);
      lo.add(runs[k].lg_overlap);
      below += runs[k].n_below_contact;
      gap_below += runs[k].n_in_gap_below_range;
    }
    const int nlin = static_cast<int>(lin.count.size());
    const double dr = (opt.gr_rmax - opt.gr_rmin) / nlin;
    std::vector<double> rc(static_cast<std::size_t>(nlin));
    for (int b = 0; b < nlin; ++b) rc[static_cast<std::size_t>(b)] = opt.gr_rmin + (b + 0.5) * dr;
    out["gr_linear"] = histogram_g(lin, rc, "r");
    out["gr_linear"]["bin_width"] = dr;
    const auto e = log_edges(opt.gr_log_min, opt.gr_log_max, opt.gr_log_per_decade);
    std::vector<double> xc(e.size() - 1);
    for (std::size_t b = 0; b + 1 < e.size(); ++b) xc[b] = std::sqrt(e[b] * e[b + 1]);
    out["gr_log"] = histogram_g(lg, xc, "x");
    out["gr_log"]["edges"] = e;
    out["gr_log_overlap"] = histogram_g(lo, xc, "x");
    out["gr_log_overlap"]["note"] = "pairs with r < d, binned in x = (d - r)/d";
    out["gr_pairs_below_contact_per_centre"] = below / nb;
    out["gr_pairs_gap_below_log_range_per_centre"] = gap_below / nb;
  }

  if (P.mu > 0) {
    std::vector<double> zc(runs[0].zeta_count.size(), 0), fc(runs[0].ftfn_count.size(), 0);
    double nz = 0, n99 = 0, nab = 0, nfz = 0, nfa = 0;
    for (const auto& r : runs) {
      for (std::size_t k = 0; k < zc.size(); ++k) zc[k] += r.zeta_count[k];
      for (std::size_t k = 0; k < fc.size(); ++k) fc[k] += r.ftfn_count[k];
      nz += r.n_zeta;
      n99 += r.n_zeta_ge099;
      nab += r.n_zeta_above1;
      nfz += r.n_fn_zero;
      nfa += r.n_ftfn_above;
    }
    const double wz = 1.0 / static_cast<double>(zc.size());
    const double fmax = opt.ftfn_max.value_or(std::min(P.mu, 1.0));
    const double wf = fmax / static_cast<double>(fc.size());
    json zx = json::array(), zp = json::array(), zpm = json::array(), fx = json::array(), fp = json::array();
    double pmax = 0;
    for (double c : zc) pmax = std::max(pmax, c);
    for (std::size_t k = 0; k < zc.size(); ++k) {
      zx.push_back((static_cast<double>(k) + 0.5) * wz);
      zp.push_back(nz > 0 ? zc[k] / (nz * wz) : kNaN);
      zpm.push_back(pmax > 0 ? zc[k] / pmax : kNaN);
    }
    for (std::size_t k = 0; k < fc.size(); ++k) {
      fx.push_back((static_cast<double>(k) + 0.5) * wf);
      fp.push_back(nz > 0 ? fc[k] / (nz * wf) : kNaN);
    }
    out["zeta"] = {{"x", zx},          {"p", zp},          {"p_over_max", zpm},
                   {"n_contacts", nz}, {"n_above_1", nab}, {"n_fn_zero_skipped", nfz}};
    out["zeta_fraction_ge_099"] = nz > 0 ? n99 / nz : kNaN;
    out["ft_over_fn"] = {{"x", fx}, {"p", fp}, {"max", fmax}, {"n_above_max", nfa}};
  } else {
    out["zeta"] = nullptr;
    out["zeta_fraction_ge_099"] = nullptr;
    out["ft_over_fn"] = nullptr;
  }
  return out;
}

nlohmann::json measure_series(const std::string& path, const MeasureOptions& opt) {
  validate_options(opt);
  std::vector<Frame> frames;
  Packing pk = read_packing(path, &frames);
  const std::size_t n = pk.n_grains();
  const double area = pk.lx * pk.ly;
  json out;
  out["schema"] = "silbert-measure-series/1";
  out["git_commit"] = build_info::git_commit;
  out["build"] = build_json();
  out["input"] = {
      {"file", pk.path}, {"sha256", pk.sha256}, {"scene_sha256", pk.scene_sha256}, {"seed", pk.params.seed}};
  out["params"] = params_json(pk.params, {pk.params.seed});
  out["contacts_source"] = "positions";
  out["bulk_definition"] = kBulkDefinition;
  out["bottom_margin"] = opt.bottom_margin;
  out["top_margin"] = opt.top_margin;
  out["profile_bin"] = opt.profile_bin;
  out["min_plateau_phi"] = opt.series_min_plateau;
  out["n_frames"] = frames.size();
  json rows = json::array();
  std::size_t n_measurable = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    pk.grains = frames[f].grains;
    json row;
    row["frame"] = f;
    row["step"] = frames[f].step;
    row["time"] = frames[f].time;
    row["measurable"] = false;
    row["reason"] = nullptr;
    for (const char* k : {"z", "phi", "n_bulk", "bulk_zmin", "bulk_zmax", "surface", "plateau_phi"}) row[k] = nullptr;
    BulkRegion B;
    try {
      B = find_bulk_region(pk, opt);
    } catch (const InputError& e) {
      // find_bulk_region's message starts with the file name, which the document already names.
      std::string why = e.what();
      if (why.rfind(pk.path + ": ", 0) == 0) why.erase(0, pk.path.size() + 2);
      row["reason"] = why;
      rows.push_back(row);
      continue;
    }
    row["surface"] = B.surface;
    row["plateau_phi"] = B.plateau;
    if (B.plateau < opt.series_min_plateau) {
      std::ostringstream s;
      s << "dilute: profile plateau phi " << B.plateau << " below --series-min-plateau " << opt.series_min_plateau
        << " (grains falling or thrown up: no settled packing between the margins)";
      row["reason"] = s.str();
      rows.push_back(row);
      continue;
    }
    // The same sums, in the same order, as measure_files with --contacts positions on a single run.
    const std::vector<int> count = contact_counts(n, contacts_from_positions(pk));
    double contact_sum = 0;
    for (auto g : B.grains) contact_sum += count[g];
    const double sphere_volume = grain_volume_in_slab(pk, B.zmin, B.zmax);
    const double nb = static_cast<double>(B.grains.size());
    row["measurable"] = true;
    row["z"] = contact_sum / nb;
    row["phi"] = sphere_volume / (area * (B.zmax - B.zmin));
    row["n_bulk"] = B.grains.size();
    row["bulk_zmin"] = B.zmin;
    row["bulk_zmax"] = B.zmax;
    ++n_measurable;
    rows.push_back(row);
  }
  out["n_measurable"] = n_measurable;
  out["frames"] = rows;
  return out;
}

}  // namespace silbert::analysis
