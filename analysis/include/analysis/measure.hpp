#pragma once
// `measure`: bulk coordination number, packing fraction, P(z_i), g(r), ζ and F_t/F_n of settled packings.
// Definitions (bulk region, rattlers, error bars, binning) are documented in analysis/README.md.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/packing.hpp"

namespace silbert::analysis {

enum class ContactSource { Pairs, Positions };

struct MeasureOptions {
  double bottom_margin = 4.0;  // d above the top of the bed
  double top_margin = 3.0;     // d below the free surface
  double profile_bin = 0.5;    // d, width of the φ(height) bins (also used to find the free surface)
  int blocks = 5;              // horizontal sub-slabs per run for the error bars
  ContactSource contacts = ContactSource::Pairs;
  std::optional<int> rattler_min_contacts;  // default: 4 (= d+1) for μ = 0, 2 for μ > 0
  double gr_dr = 0.02;                      // linear g(r) bin width, d
  double gr_rmin = 0.9, gr_rmax = 5.0;      // linear g(r) range, r/d
  int gr_log_per_decade = 10;               // logarithmic bins of (r − d)/d per decade
  double gr_log_min = 1e-7, gr_log_max = 1.0;
  int zeta_bins = 50;
  int ftfn_bins = 50;
  std::optional<double> ftfn_max;  // default: min(μ, 1)
  // measure_series: a frame whose profile plateau is below this is a falling gas, not a packing (not measured).
  double series_min_plateau = 0.4;
};

// Accepted ranges of the options (d = mean grain diameter). validate_options checks them on every measure_* call
// and `measure` checks them while parsing (so that --help shows them). Generous but finite: each upper bound keeps
// memory and run time bounded.
namespace limits {
inline constexpr double margin_max = 1000;                             // d; 0 ≤ margin
inline constexpr double profile_bin_min = 1e-3, profile_bin_max = 10;  // d
inline constexpr int blocks_max = 1000;
inline constexpr int rattler_min_contacts_max = 12;       // kissing number of equal spheres; 0 = no rattlers
inline constexpr double gr_dr_min = 1e-4, gr_dr_max = 1;  // d: at most (50 - 0.9) / 1e-4 ≈ 5e5 linear bins
// d: far beyond the pile height of any paper run; memory and time of the neighbour search grow as gr_rmax².
inline constexpr double gr_rmax_max = 50;
inline constexpr int gr_log_per_decade_max = 1000;
inline constexpr double gr_log_min_min = 1e-12;  // below this r/σ − 1 is lost to double rounding
inline constexpr double gr_log_min_max = 0.1;    // at least one decade below gr_log_max = 1
inline constexpr int hist_bins_max = 100000;     // --zeta-bins, --ftfn-bins
inline constexpr double ftfn_max_max = 1e6;      // settle's largest μ (F_t/F_n ≤ μ)
}  // namespace limits

// Throws InputError naming the first option outside its range (as the command-line option, e.g. "--gr-dr"), its
// value and the accepted range.
void validate_options(const MeasureOptions& opt);

struct BulkRegion {
  double bed_top = 0;  // highest bed-sphere top (lowest grain bottom when there is no bed)
  double surface = 0;  // free surface: where φ(height) falls below half its plateau, scanning down from the top
  double plateau = 0;  // median φ of the profile bins inside the bulk
  double zmin = 0, zmax = 0;
  std::vector<std::size_t> grains;  // grains with zmin < z < zmax
};

// Finds the bulk region of one packing. Throws InputError when it is empty.
BulkRegion find_bulk_region(const Packing& pk, const MeasureOptions& opt);

// Contacts (overlap > 0) recomputed from positions through the periodic images; forces are left zero.
std::vector<Contact> contacts_from_positions(const Packing& pk);

// Rattlers by iterative removal: a grain with fewer than `min_contacts` contacts (with grains not yet removed, or with
// bed spheres, which are never removed) is removed, which may make its neighbours rattlers in turn; repeat until
// nothing changes. Returns the flag per grain and, in `remaining`, each grain's contacts among non-rattlers.
std::vector<bool> find_rattlers(std::size_t n_grains, const std::vector<Contact>& contacts, int min_contacts,
                                std::vector<int>* remaining = nullptr);

// The whole measurement, pooled over `paths` (files of one parameter point). Throws InputError on bad input.
nlohmann::json measure_files(const std::vector<std::string>& paths, const MeasureOptions& opt);

// Bulk z and φ of every stored frame of one run (schema silbert-measure-series/1): contacts recomputed from each
// frame's positions, the bulk region located per frame. A frame without a bulk region or with a plateau below
// opt.series_min_plateau is a row with "measurable": false, a reason and null z, φ. Throws InputError on bad input.
nlohmann::json measure_series(const std::string& path, const MeasureOptions& opt);

}  // namespace silbert::analysis
