// Unit tests of the fits: planted parameters are recovered within 2σ, and the reported σ matches the scatter of the
// estimates over repeated noisy draws within 30%.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "analysis/fit.hpp"
#include "analysis/util.hpp"

using namespace silbert::analysis;

namespace {

struct Planted {
  std::vector<double> x, truth_y, sigma;
};

// Draws `draws` noisy data sets, fits each, and checks coverage and error calibration for every parameter.
void check_calibration(const Planted& p, const std::vector<double>& truth,
                       const std::function<FitResult(const FitData&)>& fit, int draws, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const std::size_t np = truth.size();
  std::vector<std::vector<double>> est(np);
  std::vector<double> mean_err(np, 0.0);
  std::vector<int> inside(np, 0);
  for (int t = 0; t < draws; ++t) {
    FitData d{p.x, p.truth_y, p.sigma};
    for (std::size_t i = 0; i < d.y.size(); ++i) d.y[i] += p.sigma[i] * gauss(rng);
    const FitResult r = fit(d);
    for (std::size_t k = 0; k < np; ++k) {
      if (r.fixed[k]) continue;
      est[k].push_back(r.values[k]);
      mean_err[k] += r.errors[k] / draws;
      if (std::abs(r.values[k] - truth[k]) <= 2 * r.errors[k]) ++inside[k];
    }
    if (t == 0) {
      EXPECT_GT(r.dof, 0);
    }
  }
  // Noise-free data: the planted values exactly (to a millionth of their σ).
  {
    const FitResult r = fit(FitData{p.x, p.truth_y, p.sigma});
    for (std::size_t k = 0; k < np; ++k) EXPECT_NEAR(r.values[k], truth[k], 1e-6 * r.errors[k] + 1e-12) << r.names[k];
  }
  for (std::size_t k = 0; k < np; ++k) {
    if (est[k].empty()) continue;
    double m = 0, s = 0;
    for (double v : est[k]) m += v / static_cast<double>(est[k].size());
    for (double v : est[k]) s += (v - m) * (v - m);
    const double scatter = std::sqrt(s / static_cast<double>(est[k].size() - 1));
    EXPECT_NEAR(mean_err[k] / scatter, 1.0, 0.30)
        << "parameter " << k << ": reported " << mean_err[k] << " vs scatter " << scatter;
    // 95% expected within 2σ; 88% leaves room for the binomial noise of `draws` trials.
    EXPECT_GE(inside[k], static_cast<int>(0.88 * draws)) << "parameter " << k;
    std::printf(
        "  param %zu: truth %.6g, mean estimate %.6g, mean reported sigma %.4g, scatter %.4g (ratio %.3f), "
        "within 2 sigma in %d/%d draws\n",
        k, truth[k], m, mean_err[k], scatter, mean_err[k] / scatter, inside[k], draws);
    EXPECT_NEAR(m, truth[k], 4 * scatter / std::sqrt(static_cast<double>(est[k].size())) + 0.1 * scatter);
  }
}

}  // namespace

TEST(FitRdf, RecoversPlantedPowerLawAndCalibratedErrors) {
  const double alpha = 0.52, pref = 0.31;
  Planted p;
  for (int k = 0; k < 30; ++k) {
    const double x = 1e-5 * std::pow(10.0, k / 10.0);  // 1e-5 … 8e-3
    p.x.push_back(x);
    p.truth_y.push_back(pref * std::pow(x, -alpha));
    p.sigma.push_back(0.05 * pref * std::pow(x, -alpha));
  }
  check_calibration(
      p, {alpha, pref}, [](const FitData& d) { return fit_rdf(d, 1e-4, 1e-2); }, 300, 101);
  // The window is honoured: points outside it do not enter.
  FitData d{p.x, p.truth_y, p.sigma};
  const auto r = fit_rdf(d, 1e-4, 1e-2);
  EXPECT_EQ(r.dof, 20 - 2);
  EXPECT_NEAR(r.values[0], alpha, 1e-8);
  EXPECT_NEAR(r.chi2, 0.0, 1e-12);
}

TEST(FitStiffness, RecoversZinfAmplitudeExponent) {
  const double zinf = 6.01, a = 60.0, al = 0.498;
  Planted p;
  for (int k = 0; k <= 8; ++k) {
    const double kn = 2e5 * std::pow(10.0, k / 2.0);
    p.x.push_back(kn);
    p.truth_y.push_back(zinf + a * std::pow(kn, -al));
    p.sigma.push_back(0.002);
  }
  check_calibration(
      p, {zinf, a, al}, [](const FitData& d) { return fit_stiffness(d, std::nullopt); }, 300, 202);
}

TEST(FitStiffness, FixedExponentQuarter) {
  const double zinf = 4.4, a = 9.0, al = 0.25;
  Planted p;
  for (int k = 0; k <= 4; ++k) {
    const double kn = 2e5 * std::pow(10.0, k);
    p.x.push_back(kn);
    p.truth_y.push_back(zinf + a * std::pow(kn, -al));
    p.sigma.push_back(0.01);
  }
  check_calibration(
      p, {zinf, a, al}, [](const FitData& d) { return fit_stiffness(d, 0.25); }, 300, 303);
  FitData d{p.x, p.truth_y, p.sigma};
  const auto r = fit_stiffness(d, 0.25);
  EXPECT_TRUE(r.fixed[2]);
  EXPECT_EQ(r.errors[2], 0.0);
  EXPECT_EQ(r.dof, 3);
}

TEST(FitPhiInitial, RecoversEquation9) {
  const double A = 0.5778, B = 0.0567, C = 4.3;
  Planted p;
  for (int k = 0; k < 8; ++k) {
    const double phi = 0.02 + 0.04 * k;
    p.x.push_back(phi);
    p.truth_y.push_back(A + B * std::exp(-C * phi));
    p.sigma.push_back(0.0005);
  }
  check_calibration(
      p, {A, B, C}, [](const FitData& d) { return fit_phi_initial(d); }, 300, 404);
}

TEST(FitErrors, TooFewPointsIsInputError) {
  FitData d{{2e5, 2e6, 2e7}, {6.1, 6.05, 6.02}, {0.01, 0.01, 0.01}};
  EXPECT_THROW(fit_stiffness(d, std::nullopt), InputError);
  EXPECT_NO_THROW(fit_stiffness(d, 0.5));
  FitData e{{0.1, 0.2, 0.3}, {0.6, 0.59, 0.58}, {0.001, 0.001, 0.001}};
  EXPECT_THROW(fit_phi_initial(e), InputError);
}

TEST(FitErrors, FlatDataMakeTheExponentUndetermined) {
  // z independent of k_n: the amplitude goes to 0 and the exponent then has no effect → singular Jacobian.
  FitData d{{2e5, 2e6, 2e7, 2e8, 2e9}, {6.0, 6.0, 6.0, 6.0, 6.0}, {0.01, 0.01, 0.01, 0.01, 0.01}};
  EXPECT_THROW(fit_stiffness(d, std::nullopt), FitError);
}

TEST(FitErrors, MissingErrorBarsNeedUnitWeights) {
  FitData d{{2e5, 2e6, 2e7, 2e8}, {6.14, 6.05, 6.02, 6.01}, {0.0, 0.01, 0.01, 0.01}};
  EXPECT_THROW(fit_stiffness(d, 0.5), InputError);
  FitOptions o;
  o.unit_weights = true;
  const auto r = fit_stiffness(d, 0.5, o);
  EXPECT_TRUE(r.errors_scaled);
  EXPECT_GT(r.errors[0], 0.0);
}

namespace {

// Log bins 1e-4 … 1e-2, ten per decade, with a planted g = pref x^−α and shell normalisation ∝ x: the expected
// number of distinct pairs runs from ~`lambda_lo` in the first bin up, as in a single N = 2000 pile.
struct PoissonPlant {
  std::vector<double> x, norm, lambda;
  double kappa = 1.7;  // counts per distinct pair
};
PoissonPlant poisson_plant(double alpha, double pref, double lambda_lo) {
  PoissonPlant p;
  const double x0 = 1e-4 * std::pow(10.0, 0.05);
  const double norm0 = lambda_lo * p.kappa / (pref * std::pow(x0, -alpha));
  for (int k = 0; k < 20; ++k) {
    const double x = 1e-4 * std::pow(10.0, (k + 0.5) / 10.0);
    p.x.push_back(x);
    p.norm.push_back(norm0 * x / x0);
    p.lambda.push_back(pref * std::pow(x, -alpha) * p.norm.back() / p.kappa);
  }
  return p;
}
RdfBins draw(const PoissonPlant& p, std::mt19937_64& rng) {
  RdfBins b{p.x, {}, {}, p.norm};
  for (double l : p.lambda) {
    std::poisson_distribution<int> pois(l);
    const double n = pois(rng);
    b.pairs.push_back(n);
    b.count.push_back(p.kappa * n);
  }
  return b;
}
double log_likelihood(const RdfBins& b, double kappa, double alpha, double pref) {
  double ll = 0;
  for (std::size_t k = 0; k < b.x.size(); ++k) {
    const double mu = pref * std::pow(b.x[k], -alpha) * b.norm[k] / kappa;
    ll += b.pairs[k] * std::log(mu) - mu;
  }
  return ll;
}

}  // namespace

TEST(FitRdfPoisson, UnbiasedAndCalibratedOnSparseBinsWhereTheGaussFitIsNot) {
  const double alpha = 0.5, pref = 0.3;
  const auto p = poisson_plant(alpha, pref, 4.0);  // 4 … 40 expected pairs per bin, ~320 in all
  std::mt19937_64 rng(7);
  const int draws = 400;
  std::vector<double> est, est_gauss;
  double mean_err = 0;
  int inside = 0;
  for (int t = 0; t < draws; ++t) {
    const RdfBins b = draw(p, rng);
    const FitResult r = fit_rdf_poisson(b, 1e-4, 1e-2);
    EXPECT_EQ(r.dof, 18);
    est.push_back(r.values[0]);
    mean_err += r.errors[0] / draws;
    if (std::abs(r.values[0] - alpha) <= 2 * r.errors[0]) ++inside;
    // The same data as measure's g ± g/√n for the least-squares fit (empty bins have no error bar there).
    FitData d;
    for (std::size_t k = 0; k < b.x.size(); ++k)
      if (b.pairs[k] > 0) {
        d.x.push_back(b.x[k]);
        d.y.push_back(b.count[k] / b.norm[k]);
        d.sigma.push_back(d.y.back() / std::sqrt(b.pairs[k]));
      }
    est_gauss.push_back(fit_rdf(d, 1e-4, 1e-2).values[0]);
  }
  auto mean_sd = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double e : v) m += e / static_cast<double>(v.size());
    for (double e : v) s += (e - m) * (e - m);
    return std::pair{m, std::sqrt(s / static_cast<double>(v.size() - 1))};
  };
  const auto [m, sd] = mean_sd(est);
  const auto [mg, sdg] = mean_sd(est_gauss);
  std::printf(
      "  Poisson: mean alpha %.4f, scatter %.4f, mean reported %.4f, within 2 sigma %d/%d\n"
      "  Gauss (sigma = g/sqrt(n)): mean alpha %.4f, scatter %.4f\n",
      m, sd, mean_err, inside, draws, mg, sdg);
  const double se = sd / std::sqrt(static_cast<double>(draws));
  EXPECT_NEAR(m, alpha, 4 * se);
  EXPECT_NEAR(mean_err / sd, 1.0, 0.2);
  EXPECT_GE(inside, static_cast<int>(0.9 * draws));
  // Why the Poisson fit is the default: on these bins the least-squares fit is off by several standard errors.
  EXPECT_GT(std::abs(mg - alpha), 4 * sdg / std::sqrt(static_cast<double>(draws)));
}

TEST(FitRdfPoisson, IsTheMaximumOfTheLikelihoodAndKeepsEmptyBins) {
  const auto p = poisson_plant(0.52, 0.3, 0.5);  // very sparse: the first bins are mostly empty
  std::mt19937_64 rng(11);
  const RdfBins b = draw(p, rng);
  int empty = 0;
  for (double n : b.pairs) empty += n == 0;
  ASSERT_GT(empty, 0);
  const FitResult r = fit_rdf_poisson(b, 1e-4, 1e-2);
  EXPECT_EQ(r.dof, 18);  // every bin in the window, empty ones too
  const double a = r.values[0], A = r.values[1];
  const double ll = log_likelihood(b, p.kappa, a, A);
  // Stationary: the log-likelihood falls for steps of a tenth of σ in either parameter, either way.
  for (const auto& [da, dA] :
       std::vector<std::pair<double, double>>{{0.1, 0}, {-0.1, 0}, {0, 0.1}, {0, -0.1}, {0.07, 0.07}, {-0.07, 0.07}}) {
    EXPECT_LT(log_likelihood(b, p.kappa, a + da * r.errors[0], A + dA * r.errors[1]), ll) << da << " " << dA;
  }
  // Noise-free expected counts give the planted values back.
  RdfBins exact{p.x, {}, p.lambda, p.norm};
  for (double l : p.lambda) exact.count.push_back(p.kappa * l);
  const FitResult e = fit_rdf_poisson(exact, 1e-4, 1e-2);
  EXPECT_NEAR(e.values[0], 0.52, 1e-8);
  EXPECT_NEAR(e.values[1], 0.3, 1e-8);
  EXPECT_NEAR(e.deviance, 0.0, 1e-10);
}

// Pooled seeds fill the bins: the reweighting's last rounds start the least-squares driver at its optimum, where
// its first step finds no decrease above rounding. That is convergence, not a failure (a 12-seed point of the
// peaks12 profile, ~10^4 pairs in the window, failed here before the stationarity test became scale-free).
TEST(FitRdfPoisson, ConvergesOnWellFilledBins) {
  for (const double lambda_lo : {40.0, 400.0, 4000.0}) {
    const double alpha = 0.55, pref = 0.3;
    const auto p = poisson_plant(alpha, pref, lambda_lo);
    std::mt19937_64 rng(static_cast<std::uint64_t>(lambda_lo));
    for (int t = 0; t < 50; ++t) {
      const RdfBins b = draw(p, rng);
      FitResult r;
      ASSERT_NO_THROW(r = fit_rdf_poisson(b, 1e-4, 1e-2)) << "lambda_lo " << lambda_lo << " draw " << t;
      EXPECT_NEAR(r.values[0], alpha, 5 * r.errors[0]) << "lambda_lo " << lambda_lo << " draw " << t;
    }
  }
}

TEST(FitRdfPoisson, BadInputIsNamed) {
  const auto p = poisson_plant(0.5, 0.3, 4.0);
  std::mt19937_64 rng(3);
  RdfBins b = draw(p, rng);
  EXPECT_THROW(fit_rdf_poisson(b, 1e-2, 1e-4), InputError);
  EXPECT_THROW(fit_rdf_poisson(b, 1e-4, 1.3e-4), InputError);  // fewer than 3 bins
  FitOptions unit;
  unit.unit_weights = true;
  EXPECT_THROW(fit_rdf_poisson(b, 1e-4, 1e-2, unit), InputError);
  RdfBins zero = b;
  for (auto& n : zero.pairs) n = 0;
  for (auto& c : zero.count) c = 0;
  EXPECT_THROW(fit_rdf_poisson(zero, 1e-4, 1e-2), InputError);
  b.norm[3] = 0;
  EXPECT_THROW(fit_rdf_poisson(b, 1e-4, 1e-2), InputError);
}

TEST(ProfileStiffnessExponent, MatchesTheFreeFitAndItsTwoSigmaWhereThatIsLinear) {
  // Many precise points: χ²(α_n) is a parabola, so the 2σ interval is the free fit's ±2σ.
  const double zinf = 4.8, a = 20.0, al = 0.25;
  FitData d;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss(0, 1);
  for (int k = 0; k <= 12; ++k) {
    const double kn = 2e4 * std::pow(10.0, k / 3.0);
    d.x.push_back(kn);
    d.y.push_back(zinf + a * std::pow(kn, -al) + 0.002 * gauss(rng));
    d.sigma.push_back(0.002);
  }
  const FitResult f = fit_stiffness(d, std::nullopt);
  const ExponentProfile p = profile_stiffness_exponent(d, 2);
  EXPECT_NEAR(p.best_alpha, f.values[2], 1e-4 * f.errors[2]);
  EXPECT_NEAR(p.chi2_min, f.chi2, 1e-8 * f.chi2);
  EXPECT_FALSE(p.lo_at_edge);
  EXPECT_FALSE(p.hi_at_edge);
  EXPECT_NEAR(p.lo, f.values[2] - 2 * f.errors[2], 0.1 * f.errors[2]);
  EXPECT_NEAR(p.hi, f.values[2] + 2 * f.errors[2], 0.1 * f.errors[2]);
  EXPECT_EQ(p.dof, 10);
}

TEST(ProfileStiffnessExponent, DataLinearInLogKnGiveAnIntervalOpenBelow) {
  // z falling linearly in log k_n (the free fit runs to α_n → 0): every small exponent fits as well, so the
  // interval reaches the grid's lower edge, while a large exponent (a fast approach) is excluded.
  FitData d;
  for (int k = 0; k <= 4; ++k) {
    const double kn = 2e4 * std::pow(10.0, k / 2.0);
    d.x.push_back(kn);
    d.y.push_back(5.03 - 0.05 * std::log10(kn / 2e4) * 2);
    d.sigma.push_back(0.03);
  }
  const ExponentProfile p = profile_stiffness_exponent(d, 2);
  EXPECT_TRUE(p.lo_at_edge);
  EXPECT_FALSE(p.hi_at_edge);
  EXPECT_LT(p.best_alpha, 0.05);
  EXPECT_GT(p.hi, 0.25);
  EXPECT_LT(p.hi, 4.0);
  // Every grid point inside [lo, hi] is within Δχ² = 4 of the minimum, and the first one past hi is not.
  for (std::size_t g = 0; g < p.alpha.size(); ++g) {
    if (p.alpha[g] <= p.hi) EXPECT_LE(p.chi2[g], p.chi2_min + 4 + 1e-9) << p.alpha[g];
    else {
      EXPECT_GT(p.chi2[g], p.chi2_min + 4) << p.alpha[g];
      break;
    }
  }
  EXPECT_THROW(profile_stiffness_exponent(d, 0), InputError);
}
