#include "dem/integrator.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dem/units.hpp"

namespace dem {
namespace {

constexpr std::size_t kKeBlock = 4096;  // fixed summation blocks: thread-count independent

template <bool Frictional, LawKind L>
class SimulationImpl final : public Simulation {
 public:
  SimulationImpl(const Scene& scene, State s, SimOptions o)
      : s_(std::move(s)), p_(scene.contact_params()), gravity_(o.gravity) {
    dt_ = scene.dt();
    skin_ = scene.skin;
    n_ = static_cast<std::size_t>(s_.n);
    force_.assign(n_, Vec3{});
    if constexpr (Frictional) {
      if (s_.omega.size() != n_) s_.omega.assign(n_, Vec3{});
      torque_.assign(n_, Vec3{});
      sort_history();
    } else {
      s_.omega.clear();
      s_.history = ContactHistory{};
    }
    rebuild();
    compute_forces(false);
    ke_ = compute_ke();
  }

  void step() override {
    const double h = 0.5 * dt_;
    const double g = gravity_;
    const double inv_m = 1.0 / units::mass, inv_i = 1.0 / units::inertia;
    // 1. half kick, 2. drift
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n_; ++i) {
      Vec3 v = s_.vel[i] + h * (inv_m * force_[i]);
      v.z -= h * g;
      s_.vel[i] = v;
      s_.pos[i] += dt_ * v;
      if constexpr (Frictional) s_.omega[i] += (h * inv_i) * torque_[i];
    }
    // 3. neighbour list
    if (nl_.needs_rebuild(s_, skin_)) rebuild();
    // 4. forces
    compute_forces(true);
    // 5. half kick
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n_; ++i) {
      Vec3 v = s_.vel[i] + h * (inv_m * force_[i]);
      v.z -= h * g;
      s_.vel[i] = v;
      if constexpr (Frictional) s_.omega[i] += (h * inv_i) * torque_[i];
    }
    ke_ = compute_ke();
    // 6.
    ++s_.step;
    s_.time = static_cast<double>(s_.step) * dt_;
  }

  State& state() override { return s_; }
  const State& state() const override { return s_; }
  double kinetic_energy() const override { return ke_; }
  std::int64_t contact_count() const override { return contacts_; }
  double max_overlap() const override { return max_overlap_; }
  std::uint32_t max_overlap_grain() const override {
    for (std::size_t k = 0; k < nl_.size(); ++k)
      if (overlap_of(k) == max_overlap_) return nl_.i_of[k];
    return 0;
  }
  double bed_force_z() const override {
    double f = 0;
    for (std::size_t k = 0; k < nl_.size(); ++k)
      if (nl_.j[k] >= n_) f += fpair_[k].z;
    return f;
  }
  std::vector<Contact> contacts() const override {
    std::vector<Contact> out;
    for (std::size_t k = 0; k < nl_.size(); ++k) {
      const auto [d, r2] = separation(k);
      if (r2 >= 1.0) continue;
      const double r = std::sqrt(r2);
      Contact c;
      c.i = nl_.i_of[k];
      c.j = nl_.j[k];
      c.overlap = units::diameter - r;
      c.normal = (1.0 / r) * d;
      c.fn = fn_[k];
      c.ft = fpair_[k] - fn_[k] * c.normal;
      if constexpr (Frictional) c.xi = s_.history.xi[k];
      out.push_back(c);
    }
    return out;
  }
  const NeighborList& neighbors() const override { return nl_; }
  double dt() const override { return dt_; }
  bool frictional() const override { return Frictional; }
  void rebuild_neighbors() override {
    const auto fp = fpair_;
    const auto fn = fn_;
    const auto old_keys = nl_.keys;
    rebuild();
    // Carry the per-pair forces over too, so that contacts() still reports the last evaluation.
    std::size_t a = 0;
    for (std::size_t b = 0; b < nl_.size(); ++b) {
      while (a < old_keys.size() && old_keys[a] < nl_.keys[b]) ++a;
      if (a < old_keys.size() && old_keys[a] == nl_.keys[b]) {
        fpair_[b] = fp[a];
        fn_[b] = fn[a];
      }
    }
  }
  void refresh_forces() override {
    rebuild();
    compute_forces(false);
    ke_ = compute_ke();
  }

 private:
  std::pair<Vec3, double> separation(std::size_t k) const {
    const std::uint32_t i = nl_.i_of[k], a = nl_.j[k];
    const Vec3 pj = a < n_ ? s_.pos[a] : s_.bed[a - n_];
    const Vec3 d = min_image(s_.pos[i] - pj, s_.box);
    return {d, norm2(d)};
  }
  double overlap_of(std::size_t k) const {
    const double r2 = separation(k).second;
    return r2 < 1.0 ? units::diameter - std::sqrt(r2) : 0.0;
  }

  // History read from a file may come in any order; rekey() needs it sorted by key.
  void sort_history() {
    auto& h = s_.history;
    std::vector<std::size_t> order(h.keys.size());
    for (std::size_t a = 0; a < order.size(); ++a) order[a] = a;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return h.keys[a] < h.keys[b]; });
    ContactHistory sorted;
    for (auto a : order) {
      sorted.keys.push_back(h.keys[a]);
      sorted.xi.push_back(h.xi[a]);
    }
    h = std::move(sorted);
  }

  void rebuild() {
    nl_.build(s_, skin_);
    const std::size_t m = nl_.size();
    fpair_.assign(m, Vec3{});
    fn_.assign(m, 0.0);
    if constexpr (Frictional) {
      s_.history.rekey(nl_.keys);
      tq_.assign(m, Vec3{});
    }
  }

  void compute_forces(bool update) {
    const std::size_t m = nl_.size();
    const double radius = units::radius;
    const double m_grain = 0.5 * units::mass, m_bed = units::mass;  // m_eff
    std::int64_t contacts = 0;
    double max_ov = 0;
    const auto* ii = nl_.i_of.data();
    const auto* jj = nl_.j.data();
    const Vec3* pos = s_.pos.data();
    const Vec3* vel = s_.vel.data();
    const Vec3* bed = s_.bed.data();
    const Box box = s_.box;
    const std::size_t n = n_;
    const ContactParams p = p_;
    const double dt = dt_;
    Vec3* fpair = fpair_.data();
    double* fnv = fn_.data();
    [[maybe_unused]] Vec3* tq = tq_.data();
    [[maybe_unused]] Vec3* xi = s_.history.xi.data();
    [[maybe_unused]] const Vec3* omega = s_.omega.data();
#pragma omp parallel for schedule(static) reduction(+ : contacts) reduction(max : max_ov)
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t i = ii[k], a = jj[k];
      const bool is_bed = a >= n;
      const Vec3 pj = is_bed ? bed[a - n] : pos[a];
      const Vec3 d = min_image(pos[i] - pj, box);
      const double r2 = norm2(d);
      if (r2 >= 1.0) {
        fpair[k] = Vec3{};
        fnv[k] = 0;
        if constexpr (Frictional) {
          xi[k] = Vec3{};  // Δs_t is dropped when the contact opens
          tq[k] = Vec3{};
        }
        continue;
      }
      const double r = std::sqrt(r2);
      const Vec3 nrm = (1.0 / r) * d;
      const double delta = units::diameter - r;
      const double m_eff = is_bed ? m_bed : m_grain;
      const Vec3 v = is_bed ? vel[i] : vel[i] - vel[a];
      const double vn = dot(v, nrm);
      const double f = law_factor<L>(delta);
      const double fn = f * (p.kn * delta - m_eff * p.gamma_n * vn);  // Eq. 2
      ++contacts;
      max_ov = std::max(max_ov, delta);
      fnv[k] = fn;
      if constexpr (Frictional) {
        const Vec3 vt = v - vn * nrm;
        const Vec3 w = is_bed ? radius * omega[i] : radius * (omega[i] + omega[a]);
        const Vec3 vtr = vt - cross(w, nrm);  // relative surface velocity at the contact
        const Vec3 ft = tangential_force(p, nrm, vtr, fn, f, m_eff, dt, update, xi[k]);  // Eq. 3
        fpair[k] = fn * nrm + ft;
        tq[k] = -radius * cross(nrm, ft);  // same for i and j (equal radii)
      } else {
        fpair[k] = fn * nrm;
      }
    }
    contacts_ = contacts;
    max_overlap_ = max_ov;
    // Deterministic gather.
    const auto* rs = nl_.row_start.data();
    const auto* rvs = nl_.rev_start.data();
    const auto* rvp = nl_.rev_pair.data();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 fsum{}, tsum{};
      for (std::uint32_t k = rs[i]; k < rs[i + 1]; ++k) {
        fsum += fpair[k];
        if constexpr (Frictional) tsum += tq[k];
      }
      for (std::uint32_t q = rvs[i]; q < rvs[i + 1]; ++q) {
        const std::uint32_t k = rvp[q];
        fsum -= fpair[k];
        if constexpr (Frictional) tsum += tq[k];
      }
      force_[i] = fsum;
      if constexpr (Frictional) torque_[i] = tsum;
    }
  }

  double compute_ke() const {
    const std::size_t nblocks = (n_ + kKeBlock - 1) / kKeBlock;
    std::vector<double> partial(nblocks, 0.0);
#pragma omp parallel for schedule(static)
    for (std::size_t b = 0; b < nblocks; ++b) {
      double sum = 0;
      const std::size_t end = std::min(n_, (b + 1) * kKeBlock);
      for (std::size_t i = b * kKeBlock; i < end; ++i) {
        sum += 0.5 * units::mass * norm2(s_.vel[i]);
        if constexpr (Frictional) sum += 0.5 * units::inertia * norm2(s_.omega[i]);
      }
      partial[b] = sum;
    }
    double total = 0;
    for (double x : partial) total += x;
    return n_ > 0 ? total / static_cast<double>(n_) : 0.0;
  }

  State s_;
  ContactParams p_;
  double gravity_ = units::gravity;
  double dt_ = 0, skin_ = 0.1;
  std::size_t n_ = 0;
  NeighborList nl_;
  std::vector<Vec3> force_, torque_;
  std::vector<Vec3> fpair_, tq_;
  std::vector<double> fn_;
  double ke_ = 0;
  std::int64_t contacts_ = 0;
  double max_overlap_ = 0;
};

template <bool F>
std::unique_ptr<Simulation> make_with_friction(const Scene& sc, State s, SimOptions o) {
  if (sc.law == LawKind::hertz) return std::make_unique<SimulationImpl<F, LawKind::hertz>>(sc, std::move(s), o);
  return std::make_unique<SimulationImpl<F, LawKind::hooke>>(sc, std::move(s), o);
}

}  // namespace

// The one place where the law and the friction variant are chosen.
std::unique_ptr<Simulation> make_simulation(const Scene& scene, State initial, SimOptions options) {
  if (scene.frictionless() && !options.force_general) return make_with_friction<false>(scene, std::move(initial), options);
  return make_with_friction<true>(scene, std::move(initial), options);
}

RunResult run_to_rest(Simulation& sim, const Scene& scene, std::int64_t max_steps,
                      const std::function<void(const Simulation&)>& on_frame,
                      const std::function<void(const std::string&)>& progress) {
  using clock = std::chrono::steady_clock;
  RunResult res;
  const auto t0 = clock::now();
  auto last_report = t0;
  double last_ke = sim.kinetic_energy();
  double last_report_time = sim.state().time;
  State& st = sim.state();
  auto observe = [&]() {
    res.observations.push_back(
        {st.step, st.time, sim.kinetic_energy(), sim.contact_count(), sim.max_overlap()});
  };
  auto check_guards = [&]() {
    const double ke = sim.kinetic_energy();
    if (!std::isfinite(ke)) {
      std::size_t bad = 0;
      for (std::size_t i = 0; i < st.pos.size(); ++i)
        if (!std::isfinite(norm2(st.pos[i])) || !std::isfinite(norm2(st.vel[i]))) {
          bad = i;
          break;
        }
      std::ostringstream o;
      o << "numerical guard: non-finite state at step " << st.step << " (grain " << bad
        << "); the time step is probably too long: try run.dt_factor <= " << 0.5 * scene.dt_factor;
      throw GuardError(o.str());
    }
    if (sim.max_overlap() > scene.max_overlap) {
      std::ostringstream o;
      o << "numerical guard: overlap " << sim.max_overlap() << " d above run.max_overlap = " << scene.max_overlap
        << " at step " << st.step << " (grain " << sim.max_overlap_grain()
        << "); suggested: a larger contact.kn or run.dt_factor <= " << 0.5 * scene.dt_factor;
      throw GuardError(o.str());
    }
  };
  const std::int64_t start_step = st.step;
  if (res.observations.empty()) observe();
  if (on_frame && scene.frame_every > 0) on_frame(sim);
  res.stop_reason = "max_steps";
  for (std::int64_t k = 0; k < max_steps; ++k) {
    sim.step();
    check_guards();
    const double ke = sim.kinetic_energy();
    if (!st.ke_armed && ke > 10.0 * scene.ke_stop) st.ke_armed = true;
    const bool done = st.ke_armed && ke < scene.ke_stop;
    if ((st.step - start_step) % scene.observe_every == 0 || done) observe();
    if (on_frame && scene.frame_every > 0 && st.step % scene.frame_every == 0) on_frame(sim);
    if (done) {
      res.stop_reason = "ke_stop";
      break;
    }
    if (progress && (k & 1023) == 0) {
      const auto now = clock::now();
      if (now - last_report > std::chrono::seconds(10)) {
        const double wall = std::chrono::duration<double>(now - t0).count();
        const double sps = static_cast<double>(st.step - start_step) / wall;
        // Time left from the exponential decay rate of KE since the last report.
        std::string eta = "?";
        const double dtime = st.time - last_report_time;
        if (ke < last_ke && dtime > 0 && ke > 0 && last_ke > 0) {
          const double rate = std::log(last_ke / ke) / dtime;
          const double t_left = std::log(ke / scene.ke_stop) / rate;
          if (t_left > 0) {
            char b[64];
            std::snprintf(b, sizeof b, "%.0f s", t_left / sim.dt() / sps);
            eta = b;
          }
        }
        char line[256];
        std::snprintf(line, sizeof line,
                      "step %lld  t %.3f  KE/grain %.3e  contacts %lld  %.0f steps/s  eta(ke_stop) %s",
                      static_cast<long long>(st.step), st.time, ke, static_cast<long long>(sim.contact_count()),
                      sps, eta.c_str());
        progress(line);
        last_report = now;
        last_ke = ke;
        last_report_time = st.time;
      }
    }
  }
  res.steps = st.step - start_step;
  res.wall_seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return res;
}

}  // namespace dem
