// measure RUN.h5 [more.h5 ...] [-o OUT.json] [options]
// measure --series RUN.h5 [-o OUT.json] [options]: see README.md, section "analysis/".
#include <CLI/CLI.hpp>
#include <iostream>

#include "analysis/measure.hpp"
#include "analysis/util.hpp"
#include "cli_checks.hpp"

using namespace silbert::analysis;

int main(int argc, char** argv) {
  namespace L = limits;
  using cli::int_in;
  using cli::real_in;
  CLI::App app{"Measure z, phi, P(z), g(r), zeta of settled packings (H5MD files of one parameter point)"};
  std::vector<std::string> inputs;
  std::string output;
  std::string contacts = "pairs";
  int rattler_min = -1;
  double ftfn_max = -1;
  bool series = false;
  MeasureOptions opt;
  app.add_option("inputs", inputs, "simulator output files (several: runs of one parameter point, pooled)")->required();
  app.add_option("-o,--output", output, "output JSON (default: standard output)");
  app.add_option("--bottom-margin", opt.bottom_margin, "bulk starts this far above the top of the bed, d")
      ->check(real_in(0, L::margin_max, false, false, "d"))
      ->capture_default_str();
  app.add_option("--top-margin", opt.top_margin, "bulk ends this far below the free surface, d")
      ->check(real_in(0, L::margin_max, false, false, "d"))
      ->capture_default_str();
  app.add_option("--profile-bin", opt.profile_bin, "phi(height) bin width, d")
      ->check(real_in(L::profile_bin_min, L::profile_bin_max, false, false, "d"))
      ->capture_default_str();
  app.add_option("--blocks", opt.blocks, "horizontal sub-slabs per run for error bars")
      ->check(int_in(1, L::blocks_max))
      ->capture_default_str();
  app.add_option("--contacts", contacts, "contact list: 'pairs' (/contacts/pairs) or 'positions' (recomputed)")
      ->check(CLI::IsMember({"pairs", "positions"}))
      ->capture_default_str();
  app.add_option("--rattler-min-contacts", rattler_min,
                 "rattler threshold (default 4 for mu = 0, 2 for mu > 0; 0: no rattlers; at most 12, the kissing "
                 "number of equal spheres)")
      ->check(int_in(0, L::rattler_min_contacts_max));
  app.add_option("--gr-dr", opt.gr_dr, "linear g(r) bin width, d")
      ->check(real_in(L::gr_dr_min, L::gr_dr_max, false, false, "d"))
      ->capture_default_str();
  app.add_option("--gr-rmax", opt.gr_rmax,
                 "linear g(r) upper end, d (the range starts at 0.9; at most 50 d, beyond the height of any paper "
                 "pile: the neighbour search grows as rmax^2)")
      ->check(real_in(opt.gr_rmin, L::gr_rmax_max, true, false, "d"))
      ->capture_default_str();
  app.add_option("--gr-log-per-decade", opt.gr_log_per_decade, "log g(r) bins per decade")
      ->check(int_in(1, L::gr_log_per_decade_max))
      ->capture_default_str();
  app.add_option("--gr-log-min", opt.gr_log_min,
                 "log g(r) lower end of (r-d)/d (the upper end is 1; below 1e-12 r/d - 1 is lost to rounding)")
      ->check(real_in(L::gr_log_min_min, L::gr_log_min_max))
      ->capture_default_str();
  app.add_option("--zeta-bins", opt.zeta_bins, "bins of the zeta histogram on [0,1]")
      ->check(int_in(1, L::hist_bins_max))
      ->capture_default_str();
  app.add_option("--ftfn-bins", opt.ftfn_bins, "bins of the F_t/F_n histogram")
      ->check(int_in(1, L::hist_bins_max))
      ->capture_default_str();
  app.add_option("--ftfn-max", ftfn_max,
                 "upper end of the F_t/F_n histogram (default min(mu, 1); at most 1e6, the largest mu settle accepts)")
      ->check(real_in(0, L::ftfn_max_max, true, false));
  app.add_flag("--series", series,
               "bulk z and phi of every stored frame of ONE run (contacts recomputed from positions)");
  app.add_option("--series-min-plateau", opt.series_min_plateau,
                 "--series: frames whose phi(height) plateau is below this are a falling gas, not measured")
      ->check(real_in(0, 1, false, true))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "measure: " << cli::one_line(e.what()) << "\n";
    return exit_bad_input;
  }
  opt.contacts = contacts == "pairs" ? ContactSource::Pairs : ContactSource::Positions;
  if (app.count("--rattler-min-contacts") > 0) opt.rattler_min_contacts = rattler_min;
  if (app.count("--ftfn-max") > 0) opt.ftfn_max = ftfn_max;
  if (series && inputs.size() != 1) {
    std::cerr << "measure: --series measures one run; " << inputs.size() << " files given\n";
    return exit_bad_input;
  }
  if (series && app.count("--contacts") > 0 && contacts != "positions") {
    std::cerr << "measure: --series recomputes contacts from each frame's positions (/contacts belongs to the last "
                 "frame only); --contacts pairs does not apply\n";
    return exit_bad_input;
  }
  try {
    const auto j = series ? measure_series(inputs[0], opt) : measure_files(inputs, opt);
    write_output(output, j.dump(1) + "\n");
  } catch (const InputError& e) {
    std::cerr << "measure: " << e.what() << "\n";
    return exit_bad_input;
  } catch (const OutputError& e) {
    std::cerr << "measure: " << e.what() << "\n";
    return exit_io_error;
  } catch (const std::exception& e) {
    std::cerr << "measure: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
