#pragma once
// `fit`: weighted nonlinear least squares (GSL gsl_multifit_nlinear, trust-region Levenberg–Marquardt) of
// Eq. 6 (g ∝ x^−α), Eq. 7 (z = z_∞ + ã k_n^−α_n) and Eq. 9 (φ_f = A + B exp(−C φ_i)).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace silbert::analysis {

struct FitData {
  std::vector<double> x, y, sigma;
};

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
};

// Eq. 6 on the points with lo ≤ x ≤ hi (and g > 0, σ > 0).
FitResult fit_rdf(const FitData& d, double lo, double hi, const FitOptions& opt = {});
// Eq. 7; x = k_n (in mg/d), y = z. With fix_exponent the exponent is held at that value.
FitResult fit_stiffness(const FitData& d, std::optional<double> fix_exponent, const FitOptions& opt = {});
// Eq. 9; x = φ_i, y = φ_f.
FitResult fit_phi_initial(const FitData& d, const FitOptions& opt = {});

// The JSON document (schema silbert-fit/1) for a result; `range` and `inputs` are supplied by the caller.
nlohmann::json fit_to_json(const FitResult& r, const nlohmann::json& range, const nlohmann::json& inputs);

}  // namespace silbert::analysis
