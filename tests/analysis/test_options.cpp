// Unit tests of the libraries' own option checks (the programs check the same ranges while parsing): a bad value is an
// InputError naming the option, the value and the accepted range, before any file is read.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "analysis/fit.hpp"
#include "analysis/measure.hpp"
#include "analysis/util.hpp"

using namespace silbert::analysis;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class F>
void expect_input_error(F&& f, const std::vector<std::string>& words) {
  try {
    f();
    ADD_FAILURE() << "accepted; expected an error with '" << words.front() << "'";
  } catch (const InputError& e) {
    for (const auto& w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << w << " in " << e.what();
  }
}

void expect_measure_option_error(const MeasureOptions& o, const std::vector<std::string>& words) {
  expect_input_error([&] { validate_options(o); }, words);
  // measure_files checks before it opens anything: a missing file is not what is reported.
  expect_input_error([&] { measure_files({"/nonexistent/never.h5"}, o); }, words);
}

}  // namespace

TEST(MeasureOptionRanges, DefaultsAreAccepted) { EXPECT_NO_THROW(validate_options(MeasureOptions{})); }

TEST(MeasureOptionRanges, EachOutOfRangeValueIsNamedWithItsRange) {
  MeasureOptions o;
  o.gr_dr = 0;
  expect_measure_option_error(o, {"--gr-dr", "= 0 ", "[0.0001, 1] d"});
  o = {};
  o.gr_rmax = 0.5;
  expect_measure_option_error(o, {"--gr-rmax", "0.5", "(0.9, 50] d"});
  o = {};
  o.gr_log_min = kNaN;
  expect_measure_option_error(o, {"--gr-log-min", "nan", "[1e-12, 0.1]"});
  o = {};
  o.gr_log_per_decade = 0;
  expect_measure_option_error(o, {"--gr-log-per-decade", "[1, 1000]"});
  o = {};
  o.zeta_bins = 2000000000;
  expect_measure_option_error(o, {"--zeta-bins", "2000000000", "[1, 100000]"});
  o = {};
  o.ftfn_max = 0.0;
  expect_measure_option_error(o, {"--ftfn-max", "(0, 1000000]"});
  o = {};
  o.rattler_min_contacts = 1000;
  expect_measure_option_error(o, {"--rattler-min-contacts", "1000", "[0, 12]"});
  o = {};
  o.bottom_margin = -1;
  expect_measure_option_error(o, {"--bottom-margin", "-1", "[0, 1000] d"});
  o = {};
  o.top_margin = INFINITY;
  expect_measure_option_error(o, {"--top-margin", "inf", "[0, 1000] d"});
  o = {};
  o.profile_bin = 1e-300;
  expect_measure_option_error(o, {"--profile-bin", "1e-300", "[0.001, 10] d"});
  o = {};
  o.series_min_plateau = 2;
  expect_measure_option_error(o, {"--series-min-plateau", "[0, 1)"});
  expect_input_error([&] { measure_series("/nonexistent/never.h5", o); }, {"--series-min-plateau", "[0, 1)"});
}

TEST(FitOptionRanges, MaxIterAndWindowAndExponentAreInputErrors) {
  FitData d;
  for (int k = 0; k < 6; ++k) {
    const double kn = 2e5 * std::pow(10.0, k / 2.0);
    d.x.push_back(kn);
    d.y.push_back(6 + 60 / std::sqrt(kn) + 1e-3 * (k % 2));
    d.sigma.push_back(0.002);
  }
  FitOptions zero;
  zero.max_iter = 0;  // was reported as a fit failure (exit 3)
  expect_input_error([&] { fit_stiffness(d, std::nullopt, zero); }, {"--max-iter", "[1, 1000000]"});
  expect_input_error([&] { fit_stiffness(d, kNaN); }, {"--fix-exponent", "nan"});
  expect_input_error([&] { fit_stiffness(d, -1.0); }, {"--fix-exponent", "-1"});
  expect_input_error([&] { profile_stiffness_exponent(d, INFINITY); }, {"--nsigma", "inf"});
  FitData g;
  for (int k = 0; k < 20; ++k) {
    g.x.push_back(1e-4 * std::pow(10.0, k / 10.0));
    g.y.push_back(0.3 * std::pow(g.x.back(), -0.5));
    g.sigma.push_back(0.01 * g.y.back());
  }
  expect_input_error([&] { fit_rdf(g, 1e-2, 1e-4); }, {"LO = 0.01", "HI = 0.0001", "0 < LO < HI"});
  expect_input_error([&] { fit_rdf(g, 1e-4, INFINITY); }, {"HI = inf", "0 < LO < HI"});
  RdfBins b;
  expect_input_error([&] { fit_rdf_poisson(b, 1e-4, INFINITY); }, {"HI = inf", "0 < LO < HI"});
}

TEST(FitOptionRanges, UnitWeightsAreRecorded) {
  FitData g;
  for (int k = 0; k < 20; ++k) {
    g.x.push_back(1e-4 * std::pow(10.0, k / 10.0));
    g.y.push_back(0.3 * std::pow(g.x.back(), -0.5) * (1 + 0.01 * (k % 3 - 1)));
    g.sigma.push_back(0.0);  // no error bars: only a unit-weight fit is possible
  }
  FitOptions unit;
  unit.unit_weights = true;
  const auto r = fit_rdf(g, 1e-4, 1e-2, unit);
  EXPECT_TRUE(r.unit_weights);
  const auto j = fit_to_json(r, {}, {});
  EXPECT_EQ(j["unit_weights"], true);
  EXPECT_NE(j["method"].get<std::string>().find("unit weights"), std::string::npos) << j["method"];
}
