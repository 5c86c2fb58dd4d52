#include "analysis/fit.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>

#include "analysis/util.hpp"
#include "build_info.hpp"

namespace silbert::analysis {
namespace {

// f(x; p) and, when grad is given, ∂f/∂p for all parameters (fixed ones included; they are dropped later).
using ModelFn = std::function<double(double x, const std::vector<double>& p, std::vector<double>* grad)>;

struct Problem {
  const FitData* data;
  ModelFn model;
  std::vector<double> all;        // full parameter vector; free entries overwritten from GSL's x
  std::vector<std::size_t> free;  // indices of the free parameters
  void load(const gsl_vector* x) {
    for (std::size_t k = 0; k < free.size(); ++k) all[free[k]] = gsl_vector_get(x, k);
  }
};

int f_cb(const gsl_vector* x, void* params, gsl_vector* f) {
  auto* P = static_cast<Problem*>(params);
  P->load(x);
  for (std::size_t i = 0; i < P->data->x.size(); ++i) {
    const double v = P->model(P->data->x[i], P->all, nullptr) - P->data->y[i];
    if (!std::isfinite(v)) return GSL_EDOM;
    gsl_vector_set(f, i, v);
  }
  return GSL_SUCCESS;
}

int df_cb(const gsl_vector* x, void* params, gsl_matrix* J) {
  auto* P = static_cast<Problem*>(params);
  P->load(x);
  std::vector<double> g(P->all.size());
  for (std::size_t i = 0; i < P->data->x.size(); ++i) {
    P->model(P->data->x[i], P->all, &g);
    for (std::size_t k = 0; k < P->free.size(); ++k) {
      if (!std::isfinite(g[P->free[k]])) return GSL_EDOM;
      gsl_matrix_set(J, i, k, g[P->free[k]]);
    }
  }
  return GSL_SUCCESS;
}

struct GslFree {
  void operator()(gsl_matrix* m) const { gsl_matrix_free(m); }
  void operator()(gsl_vector* v) const { gsl_vector_free(v); }
  void operator()(gsl_multifit_nlinear_workspace* w) const { gsl_multifit_nlinear_free(w); }
};

void check_data(const FitData& d, std::size_t n_free, const FitOptions& opt, const std::string& model) {
  if (d.x.size() != d.y.size() || d.x.size() != d.sigma.size())
    throw InputError(model + ": x, y, sigma differ in length");
  if (d.x.size() <= n_free)
    throw InputError(model + ": too few points: " + std::to_string(d.x.size()) + " for " + std::to_string(n_free) +
                     " free parameters (need at least " + std::to_string(n_free + 1) + ")");
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    if (!std::isfinite(d.x[i]) || !std::isfinite(d.y[i])) throw InputError(model + ": non-finite data point");
    if (!opt.unit_weights && !(d.sigma[i] > 0 && std::isfinite(d.sigma[i])))
      throw InputError(model + ": point " + std::to_string(i) +
                       " has no positive error bar (use --unit-weights to fit without weights)");
  }
}

void check_max_iter(const FitOptions& opt) {
  if (opt.max_iter < 1 || opt.max_iter > limits::max_iter_max)
    throw InputError("--max-iter = " + std::to_string(opt.max_iter) + " is out of range; accepted: integer in [1, " +
                     std::to_string(limits::max_iter_max) + "]");
}

FitResult run_fit(const std::string& model_name, const std::vector<std::string>& names, const ModelFn& model,
                  const FitData& d, std::vector<double> p0, const std::vector<bool>& fixed, const FitOptions& opt) {
  gsl_set_error_handler_off();  // GSL's default handler aborts the process; we report instead.
  check_max_iter(opt);
  Problem P{&d, model, p0, {}};
  for (std::size_t k = 0; k < names.size(); ++k)
    if (!fixed[k]) P.free.push_back(k);
  const std::size_t n = d.x.size(), p = P.free.size();
  check_data(d, p, opt, model_name);

  std::unique_ptr<gsl_vector, GslFree> w(gsl_vector_alloc(n)), x0(gsl_vector_alloc(p));
  for (std::size_t i = 0; i < n; ++i)
    gsl_vector_set(w.get(), i, opt.unit_weights ? 1.0 : 1.0 / (d.sigma[i] * d.sigma[i]));
  for (std::size_t k = 0; k < p; ++k) gsl_vector_set(x0.get(), k, p0[P.free[k]]);

  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = f_cb;
  fdf.df = df_cb;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = p;
  fdf.params = &P;
  auto fp = gsl_multifit_nlinear_default_parameters();
  fp.trs = gsl_multifit_nlinear_trs_lm;
  fp.scale = gsl_multifit_nlinear_scale_more;  // invariant to the parameters' units
  fp.solver = gsl_multifit_nlinear_solver_qr;
  std::unique_ptr<gsl_multifit_nlinear_workspace, GslFree> ws(
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, n, p));
  if (gsl_multifit_nlinear_winit(x0.get(), w.get(), &fdf, ws.get()) != GSL_SUCCESS)
    throw FitError(model_name + ": model cannot be evaluated at the starting point");
  int info = 0;
  const int status = gsl_multifit_nlinear_driver(static_cast<std::size_t>(opt.max_iter), 1e-12, 1e-12, 0.0, nullptr,
                                                 nullptr, &info, ws.get());
  gsl_matrix* J = gsl_multifit_nlinear_jac(ws.get());       // weighted: √w_i ∂f_i/∂p
  gsl_vector* f = gsl_multifit_nlinear_residual(ws.get());  // weighted residuals
  gsl_vector* x = gsl_multifit_nlinear_position(ws.get());
  double chi2 = 0;
  gsl_blas_ddot(f, f, &chi2);
  if (status != GSL_SUCCESS) {
    // "No progress" also happens at an exact optimum with tight tolerances; accept it only if the point is
    // stationary. The driver reports GSL_EMAXITER with info = GSL_ENOPROG when the very first step cannot improve (a
    // start at the optimum, as with the grid-plus-linear initial guesses of linear sub-problems, or the Poisson
    // fit's last reweighting rounds).
    bool stationary = false;
    if (status == GSL_ENOPROG || (status == GSL_EMAXITER && info == GSL_ENOPROG)) {
      stationary = true;
      for (std::size_t k = 0; k < p; ++k) {
        double g = 0;
        for (std::size_t i = 0; i < n; ++i) g += gsl_matrix_get(J, i, k) * gsl_vector_get(f, i);
        if (std::abs(g) * std::max(1.0, std::abs(gsl_vector_get(x, k))) > 1e-6 * std::max(1.0, chi2))
          stationary = false;
      }
      // The gradient test above depends on the data's scale: with well-filled bins (large weights) a start within
      // 1e-10 of the optimum has a gradient above it although no step can lower χ² by more than rounding. The
      // scale-free test: the Gauss-Newton step's decrease of χ², i.e. the squared norm of the weighted residuals'
      // projection onto the span of the Jacobian's columns (JᵀJ)⁻¹ of Jᵀf, is below 1e-10 χ² (a step of order
      // 1e-5 σ per parameter or less).
      if (!stationary) {
        std::unique_ptr<gsl_matrix, GslFree> U(gsl_matrix_alloc(n, p)), Vt(gsl_matrix_alloc(p, p));
        std::unique_ptr<gsl_vector, GslFree> sv(gsl_vector_alloc(p)), tmp(gsl_vector_alloc(p));
        gsl_matrix_memcpy(U.get(), J);
        if (gsl_linalg_SV_decomp(U.get(), Vt.get(), sv.get(), tmp.get()) == GSL_SUCCESS) {
          double decrease = 0;
          for (std::size_t k = 0; k < p; ++k) {
            if (!(gsl_vector_get(sv.get(), k) > 0)) continue;
            double c = 0;
            for (std::size_t i = 0; i < n; ++i) c += gsl_matrix_get(U.get(), i, k) * gsl_vector_get(f, i);
            decrease += c * c;
          }
          stationary = std::isfinite(decrease) && decrease <= 1e-10 * chi2;
        }
      }
    }
    if (!stationary)
      throw FitError(model_name + ": did not converge (" + gsl_strerror(status) + " after " +
                     std::to_string(gsl_multifit_nlinear_niter(ws.get())) + " iterations)");
  }
  P.load(x);
  for (double v : P.all)
    if (!std::isfinite(v)) throw FitError(model_name + ": parameters became non-finite");

  // Covariance (J^T W J)^-1 by SVD of the Jacobian with column k multiplied by max(|p_k|, 1): a parameter's units
  // then do not make the problem look singular, while a parameter that no longer affects the model (e.g. the
  // exponent once the amplitude has gone to zero) still gives a vanishing column and is caught.
  std::unique_ptr<gsl_matrix, GslFree> A(gsl_matrix_alloc(n, p)), V(gsl_matrix_alloc(p, p));
  std::unique_ptr<gsl_vector, GslFree> S(gsl_vector_alloc(p)), work(gsl_vector_alloc(p));
  std::vector<double> colnorm(p, 0);
  for (std::size_t k = 0; k < p; ++k) {
    const double sc = std::max(1.0, std::abs(gsl_vector_get(x, k)));
    double norm = 0;
    for (std::size_t i = 0; i < n; ++i) norm += gsl_matrix_get(J, i, k) * gsl_matrix_get(J, i, k);
    if (!(norm > 0))
      throw FitError(model_name + ": singular Jacobian: parameter " + names[P.free[k]] +
                     " does not affect the model at the solution");
    colnorm[k] = 1.0 / sc;  // covariance below is divided by colnorm_a colnorm_b, i.e. multiplied by the scales
    for (std::size_t i = 0; i < n; ++i) gsl_matrix_set(A.get(), i, k, gsl_matrix_get(J, i, k) * sc);
  }
  if (gsl_linalg_SV_decomp(A.get(), V.get(), S.get(), work.get()) != GSL_SUCCESS)
    throw FitError(model_name + ": SVD of the Jacobian failed");
  const double smax = gsl_vector_get(S.get(), 0), smin = gsl_vector_get(S.get(), p - 1);
  if (!(smin > 1e-10 * smax)) {
    std::ostringstream s;
    s << model_name << ": singular Jacobian (condition number " << (smin > 0 ? smax / smin : INFINITY)
      << "): the data do not determine all parameters";
    throw FitError(s.str());
  }

  FitResult R;
  R.model = model_name;
  R.names = names;
  R.values = P.all;
  R.fixed = fixed;
  R.dof = static_cast<int>(n - p);
  R.chi2 = chi2;
  R.chi2_dof = chi2 / R.dof;
  R.iterations = static_cast<int>(gsl_multifit_nlinear_niter(ws.get()));
  R.errors_scaled = opt.unit_weights || opt.scale_errors;
  R.unit_weights = opt.unit_weights;
  const double scale = R.errors_scaled ? R.chi2_dof : 1.0;
  const std::size_t np = names.size();
  R.covariance.assign(np, std::vector<double>(np, 0.0));
  for (std::size_t a = 0; a < p; ++a)
    for (std::size_t b = 0; b < p; ++b) {
      double c = 0;
      for (std::size_t k = 0; k < p; ++k) {
        const double s = gsl_vector_get(S.get(), k);
        c += gsl_matrix_get(V.get(), a, k) * gsl_matrix_get(V.get(), b, k) / (s * s);
      }
      R.covariance[P.free[a]][P.free[b]] = scale * c / (colnorm[a] * colnorm[b]);
    }
  R.errors.resize(np);
  for (std::size_t k = 0; k < np; ++k) R.errors[k] = std::sqrt(R.covariance[k][k]);
  return R;
}

// Weighted linear least squares of y ≈ c0 + c1 u; returns χ² (infinite when degenerate).
double linear2(const std::vector<double>& u, const std::vector<double>& y, const std::vector<double>& w, double& c0,
               double& c1) {
  double S = 0, Su = 0, Sy = 0, Suu = 0, Suy = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    S += w[i];
    Su += w[i] * u[i];
    Sy += w[i] * y[i];
    Suu += w[i] * u[i] * u[i];
    Suy += w[i] * u[i] * y[i];
  }
  const double det = S * Suu - Su * Su;
  if (!(std::abs(det) > 1e-300) || !std::isfinite(det)) return INFINITY;
  c0 = (Suu * Sy - Su * Suy) / det;
  c1 = (S * Suy - Su * Sy) / det;
  double chi2 = 0;
  for (std::size_t i = 0; i < u.size(); ++i) chi2 += w[i] * std::pow(y[i] - c0 - c1 * u[i], 2);
  return chi2;
}

std::vector<double> weights_of(const FitData& d, const FitOptions& opt) {
  std::vector<double> w(d.x.size(), 1.0);
  if (!opt.unit_weights)
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = d.sigma[i] > 0 ? 1.0 / (d.sigma[i] * d.sigma[i]) : 0.0;
  return w;
}

// Eq. 6: g = prefactor · x^−α, parameters (α, prefactor).
const ModelFn power_law = [](double x, const std::vector<double>& p, std::vector<double>* g) {
  const double v = p[1] * std::pow(x, -p[0]);
  if (g) {
    (*g)[0] = -v * std::log(x);
    (*g)[1] = std::pow(x, -p[0]);
  }
  return v;
};

// Eq. 7 at a given exponent: z_∞ = c0 and b = c1 by weighted linear least squares on u = x^−α (x = k_n / k_ref);
// returns χ² (infinite when degenerate).
double stiffness_at_exponent(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& w,
                             double alpha, double& c0, double& c1) {
  std::vector<double> u;
  for (double v : x) u.push_back(std::pow(v, -alpha));
  return linear2(u, y, w, c0, c1);
}

// The rdf window, echoed when it is refused.
void check_window(double lo, double hi) {
  if (std::isfinite(lo) && std::isfinite(hi) && lo > 0 && hi > lo && hi <= limits::window_max) return;
  std::ostringstream s;
  s << "rdf: window LO = " << lo << ", HI = " << hi
    << " (--window LO HI): must be finite with 0 < LO < HI <= " << limits::window_max;
  throw InputError(s.str());
}

}  // namespace

FitResult fit_rdf(const FitData& all, double lo, double hi, const FitOptions& opt) {
  check_window(lo, hi);
  FitData d;
  for (std::size_t i = 0; i < all.x.size(); ++i)
    if (all.x[i] >= lo && all.x[i] <= hi && all.y[i] > 0 && (opt.unit_weights || all.sigma[i] > 0)) {
      d.x.push_back(all.x[i]);
      d.y.push_back(all.y[i]);
      d.sigma.push_back(all.sigma[i]);
    }
  check_data(d, 2, opt, "rdf");
  // Start from the straight line through log g against log x (weights (g/σ)²).
  std::vector<double> u, ly, w;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    u.push_back(std::log(d.x[i]));
    ly.push_back(std::log(d.y[i]));
    w.push_back(opt.unit_weights ? 1.0 : std::pow(d.y[i] / d.sigma[i], 2));
  }
  double c0 = 0, c1 = -0.5;
  if (!std::isfinite(linear2(u, ly, w, c0, c1))) {
    c0 = std::log(d.y[0]);
    c1 = -0.5;
  }
  return run_fit("rdf", {"alpha", "prefactor"}, power_law, d, {-c1, std::exp(c0)}, {false, false}, opt);
}

FitResult fit_rdf_poisson(const RdfBins& all, double lo, double hi, const FitOptions& opt) {
  check_window(lo, hi);
  if (opt.unit_weights) throw InputError("rdf: --unit-weights does not apply to the Poisson fit (use --method gauss)");
  const std::size_t nb = all.x.size();
  if (all.count.size() != nb || all.pairs.size() != nb || all.norm.size() != nb)
    throw InputError("rdf: x, count, pairs, norm differ in length");
  std::vector<double> x, n, norm;
  double sum_count = 0, sum_pairs = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    if (!(all.x[k] >= lo && all.x[k] <= hi)) continue;
    if (!(all.norm[k] > 0) || !std::isfinite(all.norm[k]) || !(all.pairs[k] >= 0) || !(all.count[k] >= all.pairs[k]))
      throw InputError("rdf: bin at x = " + std::to_string(all.x[k]) + " has no valid count, pairs and norm");
    x.push_back(all.x[k]);
    n.push_back(all.pairs[k]);
    norm.push_back(all.norm[k]);
    sum_count += all.count[k];
    sum_pairs += all.pairs[k];
  }
  if (x.size() < 3) throw InputError("rdf: too few bins in the window: " + std::to_string(x.size()) + " (need 3)");
  if (!(sum_pairs > 0)) throw InputError("rdf: no pairs in the window");
  const double kappa = sum_count / sum_pairs;  // counts per distinct pair, 1 … 2
  // In units of g: y_k = κ n_k / norm_k, whose Poisson variance is g_model(x_k) · s_k with s_k = κ / norm_k.
  FitData d;
  std::vector<double> s(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    s[k] = kappa / norm[k];
    d.x.push_back(x[k]);
    d.y.push_back(n[k] * s[k]);
  }
  // Start: the straight line through log g of the non-empty bins, weighted by their counts; the prefactor from
  // Σ μ_k = Σ n_k (the likelihood's stationarity in the prefactor).
  std::vector<double> u, ly, w;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (n[k] > 0) {
      u.push_back(std::log(x[k]));
      ly.push_back(std::log(d.y[k]));
      w.push_back(n[k]);
    }
  double c0 = 0, c1 = -0.5;
  if (u.size() < 2 || !std::isfinite(linear2(u, ly, w, c0, c1))) c1 = -0.5;
  double alpha = -c1, pref = 0, expected = 0;
  for (std::size_t k = 0; k < x.size(); ++k) expected += std::pow(x[k], -alpha) / s[k];
  pref = sum_pairs / expected;
  FitResult r;
  bool converged = false;
  int iterations = 0;
  for (int round = 0; round < 100 && !converged; ++round) {
    d.sigma.assign(x.size(), 0);
    for (std::size_t k = 0; k < x.size(); ++k) d.sigma[k] = std::sqrt(pref * std::pow(x[k], -alpha) * s[k]);
    r = run_fit("rdf", {"alpha", "prefactor"}, power_law, d, {alpha, pref}, {false, false}, opt);
    iterations += r.iterations;
    converged = std::abs(r.values[0] - alpha) <= 1e-10 * (1 + std::abs(alpha)) &&
                std::abs(r.values[1] - pref) <= 1e-10 * std::abs(pref);
    alpha = r.values[0];
    pref = r.values[1];
    if (!(pref > 0)) throw FitError("rdf: the prefactor became non-positive");
  }
  if (!converged) throw FitError("rdf: the Poisson reweighting did not converge in 100 rounds");
  r.iterations = iterations;
  r.method =
      "Poisson maximum likelihood on distinct-pair counts (iteratively reweighted GSL gsl_multifit_nlinear, "
      "weights from the model)";
  double dev = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double mu = pref * std::pow(x[k], -alpha) / s[k];
    dev += 2 * (mu - n[k] + (n[k] > 0 ? n[k] * std::log(n[k] / mu) : 0.0));
  }
  r.deviance = dev;
  return r;
}

FitResult fit_stiffness(const FitData& d, std::optional<double> fix_exponent, const FitOptions& opt) {
  if (fix_exponent && !(std::isfinite(*fix_exponent) && *fix_exponent >= limits::exponent_min &&
                        *fix_exponent <= limits::exponent_max)) {
    std::ostringstream e;
    e << "stiffness: --fix-exponent = " << *fix_exponent << " is out of range; accepted: finite number in ["
      << limits::exponent_min << ", " << limits::exponent_max << "] (the --profile-exponent grid)";
    throw InputError(e.str());
  }
  const std::size_t nfree = fix_exponent ? 2 : 3;
  check_data(d, nfree, opt, "stiffness");
  for (double k : d.x)
    if (!(k > 0)) throw InputError("stiffness: every k_n must be positive");
  // Internally x is k_n / k_ref (geometric mean) so that the amplitude is O(z − z_∞); ã is restored afterwards.
  double lsum = 0;
  for (double k : d.x) lsum += std::log(k);
  const double kref = std::exp(lsum / static_cast<double>(d.x.size()));
  FitData s = d;
  for (auto& k : s.x) k /= kref;
  const auto w = weights_of(d, opt);
  double best = INFINITY, z0 = d.y[0], b0 = 0, a0 = fix_exponent.value_or(0.5);
  auto try_alpha = [&](double al) {
    double c0 = 0, c1 = 0;
    const double chi = stiffness_at_exponent(s.x, d.y, w, al, c0, c1);
    if (chi < best) {
      best = chi;
      z0 = c0;
      b0 = c1;
      a0 = al;
    }
  };
  if (fix_exponent) {
    try_alpha(*fix_exponent);
  } else {
    for (int k = 0; k <= 80; ++k) try_alpha(0.02 * std::pow(150.0, k / 80.0));  // α from 0.02 to 3
  }
  const ModelFn model = [](double x, const std::vector<double>& p, std::vector<double>* g) {
    const double t = std::pow(x, -p[2]);
    if (g) {
      (*g)[0] = 1.0;
      (*g)[1] = t;
      (*g)[2] = -p[1] * t * std::log(x);
    }
    return p[0] + p[1] * t;
  };
  FitResult r = run_fit("stiffness", {"z_inf", "a", "alpha_n"}, model, s, {z0, b0, a0},
                        {false, false, fix_exponent.has_value()}, opt);
  // ã = b k_ref^α: propagate the covariance through T = ∂(z_∞, ã, α)/∂(z_∞, b, α).
  const double al = r.values[2], b = r.values[1], f = std::pow(kref, al);
  const double T[3][3] = {{1, 0, 0}, {0, f, b * f * std::log(kref)}, {0, 0, 1}};
  std::vector<std::vector<double>> C(3, std::vector<double>(3, 0.0));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) C[i][j] += T[i][k] * r.covariance[k][l] * T[j][l];
  r.covariance = C;
  r.values[1] = b * f;
  for (int k = 0; k < 3; ++k) r.errors[k] = std::sqrt(C[k][k]);
  return r;
}

ExponentProfile profile_stiffness_exponent(const FitData& d, double nsigma, const FitOptions& opt) {
  if (opt.unit_weights)
    throw InputError("--unit-weights does not apply to --profile-exponent (its nsigma interval needs the error bars)");
  check_data(d, 3, opt, "stiffness");
  for (double k : d.x)
    if (!(k > 0)) throw InputError("stiffness: every k_n must be positive");
  if (!(std::isfinite(nsigma) && nsigma > 0 && nsigma <= limits::nsigma_max)) {
    std::ostringstream e;
    e << "stiffness: --nsigma = " << nsigma << " is out of range; accepted: finite number in (0, " << limits::nsigma_max
      << "]";
    throw InputError(e.str());
  }
  double lsum = 0;
  for (double k : d.x) lsum += std::log(k);
  const double kref = std::exp(lsum / static_cast<double>(d.x.size()));  // as in fit_stiffness: b = O(z − z_∞)
  const auto w = weights_of(d, opt);
  std::vector<double> xs;
  for (double k : d.x) xs.push_back(k / kref);
  // χ²(α_n) with z_∞ and b solved exactly; z_∞ and ã = b k_ref^α returned through the pointers.
  auto chi2_at = [&](double al, double* zinf, double* a) {
    double c0 = 0, c1 = 0;
    const double chi = stiffness_at_exponent(xs, d.y, w, al, c0, c1);
    if (!std::isfinite(chi)) throw FitError("stiffness: the k_n values do not determine z_inf and a");
    if (zinf) *zinf = c0;
    if (a) *a = c1 * std::pow(kref, al);
    return chi;
  };
  ExponentProfile P;
  P.nsigma = nsigma;
  P.dof = static_cast<int>(d.x.size()) - 3;
  constexpr int kGrid = 400;
  std::size_t ibest = 0;
  for (int g = 0; g < kGrid; ++g) {
    const double al = limits::exponent_min * std::pow(limits::exponent_max / limits::exponent_min,
                                                      g / static_cast<double>(kGrid - 1));  // 0.01 … 4
    P.alpha.push_back(al);
    P.chi2.push_back(chi2_at(al, nullptr, nullptr));
    if (P.chi2.back() < P.chi2[ibest]) ibest = static_cast<std::size_t>(g);
  }
  const std::size_t last_g = P.alpha.size() - 1;
  // Refine the minimum by golden section in log α between the best grid point's neighbours (not past the grid).
  double lo_b = std::log(P.alpha[ibest == 0 ? 0 : ibest - 1]), hi_b = std::log(P.alpha[std::min(ibest + 1, last_g)]);
  const double phi = 0.5 * (std::sqrt(5.0) - 1);
  for (int it = 0; it < 100 && hi_b - lo_b > 1e-12; ++it) {
    const double m1 = hi_b - phi * (hi_b - lo_b), m2 = lo_b + phi * (hi_b - lo_b);
    if (chi2_at(std::exp(m1), nullptr, nullptr) <= chi2_at(std::exp(m2), nullptr, nullptr)) hi_b = m2;
    else lo_b = m1;
  }
  P.best_alpha = std::exp(0.5 * (lo_b + hi_b));
  P.chi2_min = chi2_at(P.best_alpha, &P.z_inf, &P.a);
  if (P.chi2[ibest] < P.chi2_min) {  // the minimum is the grid point itself (at an edge)
    P.best_alpha = P.alpha[ibest];
    P.chi2_min = chi2_at(P.best_alpha, &P.z_inf, &P.a);
  }
  const double level = P.chi2_min + nsigma * nsigma;
  // Outermost grid points inside the level (the hull, if the accepted set is not one stretch); each crossing
  // found by bisection in log α between that point and its outer neighbour.
  std::size_t first = ibest, last = ibest;
  for (std::size_t g = 0; g < P.alpha.size(); ++g)
    if (P.chi2[g] <= level) {
      first = std::min(first, g);
      last = std::max(last, g);
    }
  auto crossing = [&](std::size_t in, std::size_t out) {
    double a = std::log(P.alpha[in]), b = std::log(P.alpha[out]);
    for (int it = 0; it < 100 && std::abs(b - a) > 1e-13; ++it) {
      const double m = 0.5 * (a + b);
      (chi2_at(std::exp(m), nullptr, nullptr) <= level ? a : b) = m;
    }
    return std::exp(0.5 * (a + b));
  };
  P.lo_at_edge = first == 0;
  P.hi_at_edge = last == last_g;
  P.lo = P.lo_at_edge ? P.alpha.front() : crossing(first, first - 1);
  P.hi = P.hi_at_edge ? P.alpha.back() : crossing(last, last + 1);
  return P;
}

nlohmann::json profile_to_json(const ExponentProfile& p, const nlohmann::json& range, const nlohmann::json& inputs) {
  nlohmann::json out;
  out["schema"] = "silbert-fit/1";
  out["model"] = "stiffness-profile";
  out["equation"] = "z = z_inf + a * (kn d/mg)^(-alpha_n)  (Eq. 7), chi2 profiled over alpha_n";
  out["parameters"] = {{"z_inf", p.z_inf}, {"a", p.a}, {"alpha_n", p.best_alpha}};
  out["chi2"] = p.chi2_min;
  out["dof"] = p.dof;
  out["chi2_dof"] = p.dof > 0 ? p.chi2_min / p.dof : NAN;
  out["interval"] = {{"nsigma", p.nsigma}, {"delta_chi2", p.nsigma * p.nsigma}, {"alpha_n_lo", p.lo},
                     {"alpha_n_hi", p.hi}, {"lo_at_grid_edge", p.lo_at_edge},   {"hi_at_grid_edge", p.hi_at_edge}};
  out["profile"] = {{"alpha_n", p.alpha}, {"chi2", p.chi2}};
  out["method"] =
      "chi2 profile: z_inf and a by weighted linear least squares (weights 1/sigma^2) at each alpha_n of a log grid "
      "0.01..4 (400 points)";
  out["unit_weights"] = false;  // refused by profile_stiffness_exponent
  out["range"] = range;
  out["inputs"] = inputs;
  out["git_commit"] = build_info::git_commit;
  out["build"] = build_json();
  return out;
}

FitResult fit_phi_initial(const FitData& d, const FitOptions& opt) {
  check_data(d, 3, opt, "phi-initial");
  const auto w = weights_of(d, opt);
  double best = INFINITY, A0 = d.y[0], B0 = 0, C0 = 4.0;
  for (int k = 0; k <= 100; ++k) {  // C from 0.05 to 100: A and B are then a linear fit
    const double c = 0.05 * std::pow(2000.0, k / 100.0);
    std::vector<double> u;
    for (double x : d.x) u.push_back(std::exp(-c * x));
    double a = 0, b = 0;
    const double chi = linear2(u, d.y, w, a, b);
    if (chi < best) {
      best = chi;
      A0 = a;
      B0 = b;
      C0 = c;
    }
  }
  const ModelFn model = [](double x, const std::vector<double>& p, std::vector<double>* g) {
    const double e = std::exp(-p[2] * x);
    if (g) {
      (*g)[0] = 1.0;
      (*g)[1] = e;
      (*g)[2] = -p[1] * x * e;
    }
    return p[0] + p[1] * e;
  };
  return run_fit("phi-initial", {"A", "B", "C"}, model, d, {A0, B0, C0}, {false, false, false}, opt);
}

nlohmann::json fit_to_json(const FitResult& r, const nlohmann::json& range, const nlohmann::json& inputs) {
  nlohmann::json out;
  out["schema"] = "silbert-fit/1";
  out["model"] = r.model;
  if (r.model == "rdf") out["equation"] = "g = prefactor * ((r-d)/d)^(-alpha)  (Eq. 6)";
  if (r.model == "stiffness") out["equation"] = "z = z_inf + a * (kn d/mg)^(-alpha_n)  (Eq. 7)";
  if (r.model == "phi-initial") out["equation"] = "phi_f = A + B * exp(-C * phi_i)  (Eq. 9)";
  out["parameters"] = nlohmann::json::object();
  out["errors"] = nlohmann::json::object();
  out["fixed"] = nlohmann::json::array();
  for (std::size_t k = 0; k < r.names.size(); ++k) {
    out["parameters"][r.names[k]] = r.values[k];
    out["errors"][r.names[k]] = r.errors[k];
    if (r.fixed[k]) out["fixed"].push_back(r.names[k]);
  }
  out["parameter_order"] = r.names;
  out["covariance"] = r.covariance;
  out["chi2"] = r.chi2;
  out["chi2_dof"] = r.chi2_dof;
  out["dof"] = r.dof;
  out["iterations"] = r.iterations;
  out["errors_scaled_by_chi2_dof"] = r.errors_scaled;
  out["unit_weights"] = r.unit_weights;
  out["method"] = !r.method.empty() ? r.method
                  : r.unit_weights
                      ? "GSL gsl_multifit_nlinear, trust region Levenberg-Marquardt, unit weights (error bars ignored; "
                        "errors scaled by sqrt(chi2/dof))"
                      : "GSL gsl_multifit_nlinear, trust region Levenberg-Marquardt, weights 1/sigma^2";
  if (std::isfinite(r.deviance)) out["poisson_deviance"] = r.deviance;
  out["range"] = range;
  out["inputs"] = inputs;
  out["git_commit"] = build_info::git_commit;
  out["build"] = build_json();
  return out;
}

}  // namespace silbert::analysis
