#pragma once
// `fit`: weighted nonlinear least squares (GSL gsl_multifit_nlinear, trust-region Levenberg–Marquardt) of
// Eq. 6 (g ∝ x^−α), Eq. 7 (z = z_∞ + ã k_n^−α_n) and Eq. 9 (φ_f = A + B exp(−C φ_i)).
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace silbert::analysis {

struct FitData {
  std::vector<double> x, y, sigma;
};

// Log-binned g(r) as counts (measure's `gr_log`): g = count / norm; `pairs` are the distinct pairs (the Poisson
// variable; count ≥ pairs because a pair of two bulk grains is seen from both ends).
struct RdfBins {
  std::vector<double> x, count, pairs, norm;
};

// Accepted ranges of the fit options (the library checks them; `fit --help` shows them).
namespace limits {
inline constexpr int max_iter_max = 1000000;
// The exponent profile's grid, and so also the range of a held exponent: 0.01 … 4.
inline constexpr double exponent_min = 0.01, exponent_max = 4.0;
inline constexpr double nsigma_max = 10;
inline constexpr double window_max = 1;  // gr_log ends at (r − d)/d = 1
}  // namespace limits

struct FitOptions {
  bool unit_weights = false;  // ignore σ (all 1) and scale the errors by √(χ²/dof)
  bool scale_errors = false;  // multiply the errors by √(χ²/dof) even with σ given
  int max_iter = 500;
};

struct FitResult {
  std::string model;
  std::vector<std::string> names;
  std::vector<double> values, errors;
  std::vector<bool> fixed;
  std::vector<std::vector<double>> covariance;  // over all parameters; rows/columns of fixed ones are zero
  double chi2 = 0, chi2_dof = 0;
  int dof = 0;
  int iterations = 0;
  bool errors_scaled = false;
  bool unit_weights = false;  // fitted with σ = 1 (FitOptions::unit_weights)
  std::string method;         // empty: weighted least squares with the given σ
  double deviance = NAN;      // Poisson deviance at the optimum (rdf Poisson fit only)
};

// Eq. 6 on the points with lo ≤ x ≤ hi (and g > 0, σ > 0): least squares with the data's own error bars σ = g/√n
// (Neyman χ²). Biased on sparse bins: a bin that fluctuates low gets a small σ and pulls the fit; empty bins drop out.
FitResult fit_rdf(const FitData& d, double lo, double hi, const FitOptions& opt = {});
// Eq. 6 by Poisson maximum likelihood on the distinct-pair counts of the bins with lo ≤ x ≤ hi, empty bins
// included: expected pairs μ_k = prefactor x_k^−α norm_k / κ, κ = Σ count / Σ pairs over the window. Solved as
// iteratively reweighted least squares (σ_k² from the model, not the data), whose fixed point is the maximum of
// the likelihood; errors are the inverse Fisher information there. The default for `fit rdf`.
FitResult fit_rdf_poisson(const RdfBins& b, double lo, double hi, const FitOptions& opt = {});
// Eq. 7; x = k_n (in mg/d), y = z. With fix_exponent the exponent is held at that value.
FitResult fit_stiffness(const FitData& d, std::optional<double> fix_exponent, const FitOptions& opt = {});
// Eq. 7's exponent by profile χ²: for each α_n on a log grid 0.01 … 4 (400 points) z_∞ and ã are solved exactly
// (weighted linear least squares), giving χ²(α_n). The nσ interval is where χ² ≤ χ²_min + n² (one parameter).
// Unlike the free fit this has an answer when the best α_n lies at the edge of the grid (data nearly linear in
// log k_n): the interval is then open on that side. x = k_n, y = z. Needs the error bars: with
// FitOptions::unit_weights the interval would have no meaning (χ² is not rescaled), so that is an InputError.
struct ExponentProfile {
  std::vector<double> alpha, chi2;
  double best_alpha = NAN, chi2_min = NAN, z_inf = NAN, a = NAN;
  double nsigma = 2, lo = NAN, hi = NAN;
  bool lo_at_edge = false, hi_at_edge = false;
  int dof = 0;
};
ExponentProfile profile_stiffness_exponent(const FitData& d, double nsigma = 2, const FitOptions& opt = {});
nlohmann::json profile_to_json(const ExponentProfile& p, const nlohmann::json& range, const nlohmann::json& inputs);
// Eq. 9; x = φ_i, y = φ_f.
FitResult fit_phi_initial(const FitData& d, const FitOptions& opt = {});

// The JSON document (schema silbert-fit/1) for a result; `range` and `inputs` are supplied by the caller.
nlohmann::json fit_to_json(const FitResult& r, const nlohmann::json& range, const nlohmann::json& inputs);

}  // namespace silbert::analysis
