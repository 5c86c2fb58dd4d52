// Contact law of Silbert et al., PRE 65, 031304 (2002), Sec. II — a small, stateless, closed-form piece.
// The pair loop (integrator.cpp) computes the geometry once and composes it with these functions.
//
//   Eq. 1  F_ij = F_n + F_t
//   Eq. 2  F_n  = k_n δ n_ij − m_eff γ_n v_n          (signed: NOT clipped when the dashpot is attractive)
//   Eq. 3  F_t  = −k_t Δs_t − m_eff γ_t v_t           (Coulomb cap |F_t| ≤ μ|F_n|, |F_n| incl. damping)
//   Eq. 4  ε    = exp(−γ_n t_col / 2)
//   Eq. 5  t_col = π (2 k_n/m − γ_n²/4)^(−1/2)
// m_eff = m/2 for grain–grain contacts and m for grain–bed contacts (bed spheres are frozen).
// Eqs. 4–5 are written by the paper for m_eff = m/2; gamma_n_from_restitution() inverts them in closed
// form for that effective mass, so ε against the frozen bed differs (≈ 0.84 for γ_n = 50, k_n = 2e5).
//
// Hertz option (paper notes [10], [19]): both F_n and F_t (spring and dashpot parts) are multiplied by
// √(δ/d). This is this project's convention; LAMMPS `gran/hertz/history` multiplies by √(δ R_i R_j/(R_i+R_j))
// = √(δ d/4) for equal spheres, i.e. half of ours: k_n(LAMMPS) = 2 k_n(here) gives the same force.
#pragma once
#include <cmath>
#include <numbers>

#include "dem/vec3.hpp"

namespace dem {

enum class LawKind { hooke, hertz };

struct ContactParams {
  double kn = 2e5;  // mg/d
  double kt = 2e5 * 2 / 7;
  double gamma_n = 0;  // sqrt(g/d)
  double gamma_t = 0;
  double mu = 0.5;
};

// Eqs. 4–5 solved for γ_n with m_eff = m/2:  γ_n = −2 ln ε √(2k_n/m) / √(π² + ln² ε).
inline double gamma_n_from_restitution(double kn, double restitution, double mass = 1.0) {
  const double ln_e = std::log(restitution);
  const double omega0 = std::sqrt(2.0 * kn / mass);
  return -2.0 * ln_e * omega0 / std::sqrt(std::numbers::pi * std::numbers::pi + ln_e * ln_e);
}

// Eq. 5 generalised to an effective mass m_eff: t_col = π / √(k_n/m_eff − γ_n²/4). (m_eff = m/2 gives Eq. 5.)
// Returns +inf for an overdamped contact.
inline double collision_time(double kn, double gamma_n, double m_eff) {
  const double w2 = kn / m_eff - 0.25 * gamma_n * gamma_n;
  return w2 > 0 ? std::numbers::pi / std::sqrt(w2) : INFINITY;
}
// Eq. 4 with that collision time.
inline double restitution_of(double kn, double gamma_n, double m_eff) {
  return std::exp(-0.5 * gamma_n * collision_time(kn, gamma_n, m_eff));
}

// Scale factor applied to both force components: 1 for Hooke, √(δ/d) for Hertz (d = 1).
template <LawKind L>
inline double law_factor(double delta) {
  if constexpr (L == LawKind::hertz) {
    return std::sqrt(delta);
  } else {
    (void)delta;
    return 1.0;
  }
}

// Eq. 2, signed magnitude along n_ij (on particle i). vn = (v_i − v_j)·n_ij.
template <LawKind L>
inline double normal_force(const ContactParams& p, double delta, double vn, double m_eff) {
  return law_factor<L>(delta) * (p.kn * delta - m_eff * p.gamma_n * vn);
}

// Eq. 3 with the Coulomb cap, in the classic (LAMMPS gran/hooke/history) form:
//   xi ← xi + v_tr dt (when `update`), xi ← xi − (xi·n) n   (projection onto the current tangent plane),
//   F_t = −f (k_t xi + m_eff γ_t v_tr),
//   if |F_t| > μ|F_n|: F_t ← F_t μ|F_n|/|F_t| and xi ← −(F_t/f + m_eff γ_t v_tr)/k_t  (dashpot inside the cap);
//   if xi was zero the capped force is zero.
// `fn` is the signed normal force from normal_force(); `f` is law_factor(δ). Returns F_t on particle i.
inline Vec3 tangential_force(const ContactParams& p, Vec3 n, Vec3 vtr, double fn, double f, double m_eff, double dt,
                             bool update, Vec3& xi) {
  if (update) xi += dt * vtr;
  const double xin = dot(xi, n);
  if (update) xi -= xin * n;
  const Vec3 damp = (m_eff * p.gamma_t) * vtr;
  Vec3 ft = -f * (p.kt * xi + damp);
  const double ft2 = norm2(ft);
  const double cap = p.mu * std::fabs(fn);
  if (ft2 > cap * cap) {
    if (norm2(xi) != 0.0) {
      const double s = cap / std::sqrt(ft2);
      ft = s * ft;
      if (p.kt > 0) xi = (-1.0 / p.kt) * ((1.0 / f) * ft + damp);
    } else {
      ft = Vec3{};
    }
  }
  return ft;
}

}  // namespace dem
