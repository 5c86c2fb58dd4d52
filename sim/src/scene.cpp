#include "dem/scene.hpp"

#include <openssl/evp.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <toml.hpp>

namespace dem {
namespace {

std::string fmt_double(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s(buf);
  // Keep it a TOML float.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

[[noreturn]] void bad(const std::string& key, const std::string& value, const std::string& range) {
  throw InputError("scene key '" + key + "' = " + value + " is out of range; accepted: " + range);
}

using Table = toml::value;

double get_double(const toml::value& v, const std::string& key) {
  if (v.is_floating()) return v.as_floating();
  if (v.is_integer()) return static_cast<double>(v.as_integer());
  throw InputError("scene key '" + key + "' must be a number, got " + toml::format(v));
}
std::int64_t get_int(const toml::value& v, const std::string& key) {
  // toml11 saturates an integer literal beyond 64 bits to the type's limits instead of failing; those two values
  // are outside every key's accepted range, so they are refused here rather than taken as given.
  if (v.is_integer() && (v.as_integer() == INT64_MAX || v.as_integer() == INT64_MIN))
    throw InputError("scene key '" + key + "' is outside the 64-bit integer range; accepted: integers -" +
                     "9223372036854775807 ... 9223372036854775806");
  if (v.is_integer()) return v.as_integer();
  if (v.is_floating()) {
    const double d = v.as_floating();
    if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9e18) return static_cast<std::int64_t>(d);
  }
  throw InputError("scene key '" + key + "' must be an integer, got " + toml::format(v));
}

// The keys of each section, as the unknown-key message lists them.
std::string accepted_keys(const std::string& section) {
  if (section == "packing") return "n, cell, phi_initial, seed, initial_ke";
  if (section == "contact") return "law, kn, kt_over_kn, restitution, gamma_n, gamma_t_over_gamma_n, mu";
  return "dt_factor, ke_stop, max_steps, skin, frame_every, observe_every, max_overlap, energy_audit";
}

void apply_table(Scene& s, const toml::value& root) {
  if (!root.is_table()) throw InputError("scene must be a TOML table");
  for (const auto& [section, body] : root.as_table()) {
    if (section != "packing" && section != "contact" && section != "run")
      throw InputError("unknown scene section '[" + section + "]'; accepted: [packing], [contact], [run]");
    if (!body.is_table()) throw InputError("scene key '" + section + "' must be a table");
    if (section == "contact" && body.contains("restitution") && body.contains("gamma_n"))
      throw InputError(
          "scene keys 'contact.restitution' and 'contact.gamma_n' are both given; accepted: exactly one of them");
    for (const auto& [key, v] : body.as_table()) {
      const std::string k = section + "." + key;
      if (k == "packing.n") s.n = get_int(v, k);
      else if (k == "packing.cell") {
        if (!v.is_array() || v.as_array().size() != 2)
          throw InputError("scene key 'packing.cell' must be an array [Lx, Ly], got " + toml::format(v));
        s.cell_x = get_double(v.as_array()[0], k);
        s.cell_y = get_double(v.as_array()[1], k);
      } else if (k == "packing.phi_initial") s.phi_initial = get_double(v, k);
      else if (k == "packing.seed") s.seed = get_int(v, k);
      else if (k == "packing.initial_ke") s.initial_ke = get_double(v, k);
      else if (k == "contact.law") {
        if (!v.is_string()) throw InputError("scene key 'contact.law' must be a string \"hooke\" or \"hertz\"");
        const std::string law = v.as_string();
        if (law == "hooke") s.law = LawKind::hooke;
        else if (law == "hertz") s.law = LawKind::hertz;
        else throw InputError("scene key 'contact.law' = \"" + law + "\"; accepted: \"hooke\", \"hertz\"");
      } else if (k == "contact.kn") s.kn = get_double(v, k);
      else if (k == "contact.kt_over_kn") s.kt_over_kn = get_double(v, k);
      else if (k == "contact.restitution") {
        s.restitution = get_double(v, k);
        s.gamma_n.reset();
      } else if (k == "contact.gamma_n") {
        s.gamma_n = get_double(v, k);
        s.restitution.reset();
      } else if (k == "contact.gamma_t_over_gamma_n") s.gamma_t_over_gamma_n = get_double(v, k);
      else if (k == "contact.mu") s.mu = get_double(v, k);
      else if (k == "run.dt_factor") s.dt_factor = get_double(v, k);
      else if (k == "run.ke_stop") s.ke_stop = get_double(v, k);
      else if (k == "run.max_steps") s.max_steps = get_int(v, k);
      else if (k == "run.skin") s.skin = get_double(v, k);
      else if (k == "run.frame_every") s.frame_every = get_int(v, k);
      else if (k == "run.observe_every") s.observe_every = get_int(v, k);
      else if (k == "run.max_overlap") s.max_overlap = get_double(v, k);
      else if (k == "run.energy_audit") {
        if (!v.is_boolean())
          throw InputError("scene key 'run.energy_audit' must be a boolean, got " + toml::format(v) +
                           "; accepted: true, false");
        s.energy_audit = v.as_boolean();
      } else
        throw InputError("unknown scene key '" + k + "'; accepted in [" + section + "]: " + accepted_keys(section));
    }
  }
}

toml::value parse_text(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  try {
    return toml::parse(in, name);
  } catch (const toml::syntax_error& e) {
    throw InputError(std::string("TOML syntax error in ") + e.what());
  } catch (const std::exception& e) {
    throw InputError(std::string("cannot parse ") + name + ": " + e.what());
  }
}

void check_range(const std::string& key, double v, double lo, double hi, bool lo_open, bool hi_open,
                 const std::string& unit = "") {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok) {
    std::string range = std::string(lo_open ? "(" : "[") + fmt_double(lo) + ", " + fmt_double(hi) +
                        (hi_open ? ")" : "]") + (unit.empty() ? "" : " " + unit);
    bad(key, fmt_double(v), range);
  }
}
void check_int(const std::string& key, std::int64_t v, std::int64_t lo, std::int64_t hi) {
  if (v < lo || v > hi) bad(key, std::to_string(v), "integers " + std::to_string(lo) + " ... " + std::to_string(hi));
}

}  // namespace

double Scene::gamma_n_value() const {
  if (gamma_n) return *gamma_n;
  return gamma_n_from_restitution(kn, *restitution);
}

ContactParams Scene::contact_params() const {
  ContactParams p;
  p.kn = kn;
  p.kt = kt_over_kn * kn;
  p.gamma_n = gamma_n_value();
  p.gamma_t = gamma_t_over_gamma_n * p.gamma_n;
  p.mu = mu;
  return p;
}

double Scene::dt() const { return dt_factor * std::sqrt(units::mass / kn); }

void validate(const Scene& s) {
  check_int("packing.n", s.n, 1, 10'000'000);
  check_range("packing.cell[0]", s.cell_x, 2.0, 1e4, false, false, "d");
  check_range("packing.cell[1]", s.cell_y, 2.0, 1e4, false, false, "d");
  check_range("packing.phi_initial", s.phi_initial, 0.0, 0.35, true, false);
  check_int("packing.seed", s.seed, 0, INT64_MAX - 1);
  check_range("packing.initial_ke", s.initial_ke, 0.0, 1e4, false, false, "mgd");
  check_range("contact.kn", s.kn, 0.0, 1e12, true, false, "mg/d");
  check_range("contact.kt_over_kn", s.kt_over_kn, 0.0, 10.0, false, false);
  if (s.restitution) check_range("contact.restitution", *s.restitution, 0.0, 1.0, true, false);
  if (s.gamma_n) check_range("contact.gamma_n", *s.gamma_n, 0.0, 1e8, false, false, "sqrt(g/d)");
  if (s.law == LawKind::hertz && !s.gamma_n)
    throw InputError(
        "contact.law = \"hertz\" needs scene key 'contact.gamma_n' (accepted: [0, 1e8] sqrt(g/d)); "
        "'contact.restitution' (given or by default) applies to \"hooke\" only: the restitution of Hertz "
        "contacts depends on the impact speed");
  check_range("contact.gamma_t_over_gamma_n", s.gamma_t_over_gamma_n, 0.0, 10.0, false, false);
  check_range("contact.mu", s.mu, 0.0, 1e6, false, false);
  check_range("run.dt_factor", s.dt_factor, 0.0, 1.0, true, false, "sqrt(m/k_n)");
  check_range("run.ke_stop", s.ke_stop, 0.0, 1.0, true, false, "mgd");
  check_int("run.max_steps", s.max_steps, 1, 1'000'000'000'000);
  check_range("run.skin", s.skin, 0.0, 1.0, true, false, "d");
  check_int("run.frame_every", s.frame_every, 0, INT64_MAX - 1);
  check_int("run.observe_every", s.observe_every, 1, INT64_MAX - 1);
  check_range("run.max_overlap", s.max_overlap, 0.0, 0.5, true, false, "d");
  // A step longer than a tenth of the (grain–grain) collision time resolves the contact too coarsely.
  const double gn = s.gamma_n_value();
  const double tcol = collision_time(s.kn, gn, 0.5 * units::mass);
  if (!std::isfinite(tcol))
    throw InputError("scene keys 'contact.kn' = " + fmt_double(s.kn) + " and gamma_n = " + fmt_double(gn) +
                     " give an overdamped contact; accepted: gamma_n < 2 sqrt(2 kn/m)");
  if (s.dt() > 0.1 * tcol)
    bad("run.dt_factor", fmt_double(s.dt_factor),
        "(0, " + fmt_double(0.1 * tcol / std::sqrt(units::mass / s.kn)) +
            "] (a step at most a tenth of the collision time " + fmt_double(tcol) + ")");
}

Scene scene_from_text(const std::string& text, const std::string& name) {
  Scene s;
  apply_table(s, parse_text(text, name));
  validate(s);
  return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError("scene file '" + path + "' is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read scene file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  Scene s;
  apply_table(s, parse_text(ss.str(), path));
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const auto dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq)
      throw InputError("--set '" + o + "': expected section.key=value");
    // One key per --set: a line break would let the value smuggle in further keys.
    if (o.find_first_of("\n\r") != std::string::npos)
      throw InputError("--set '" + o + "': the value must be on one line (one section.key=value per --set)");
    const std::string section = o.substr(0, dot);
    const std::string key = o.substr(dot + 1, eq - dot - 1);
    const std::string value = o.substr(eq + 1);
    apply_table(s, parse_text("[" + section + "]\n" + key + " = " + value + "\n", "--set " + o));
  }
  validate(s);
  return s;
}

std::string Scene::to_toml() const {
  std::ostringstream o;
  o << "[packing]\n";
  o << "n = " << n << "\n";
  o << "cell = [" << fmt_double(cell_x) << ", " << fmt_double(cell_y) << "]\n";
  o << "phi_initial = " << fmt_double(phi_initial) << "\n";
  o << "seed = " << seed << "\n";
  o << "initial_ke = " << fmt_double(initial_ke) << "\n";
  o << "\n[contact]\n";
  o << "law = \"" << (law == LawKind::hooke ? "hooke" : "hertz") << "\"\n";
  o << "kn = " << fmt_double(kn) << "\n";
  o << "kt_over_kn = " << fmt_double(kt_over_kn) << "\n";
  if (restitution) o << "restitution = " << fmt_double(*restitution) << "\n";
  if (gamma_n) o << "gamma_n = " << fmt_double(*gamma_n) << "\n";
  o << "gamma_t_over_gamma_n = " << fmt_double(gamma_t_over_gamma_n) << "\n";
  o << "mu = " << fmt_double(mu) << "\n";
  o << "\n[run]\n";
  o << "dt_factor = " << fmt_double(dt_factor) << "\n";
  o << "ke_stop = " << fmt_double(ke_stop) << "\n";
  o << "max_steps = " << max_steps << "\n";
  o << "skin = " << fmt_double(skin) << "\n";
  o << "frame_every = " << frame_every << "\n";
  o << "observe_every = " << observe_every << "\n";
  o << "max_overlap = " << fmt_double(max_overlap) << "\n";
  // Written only when off: a scene with the default keeps the text, and so the SHA-256 (run identity, the run
  // cache runs/<sha256>/), it had before the key existed.
  if (!energy_audit) o << "energy_audit = false\n";
  return o.str();
}

std::string sha256_hex(const std::string& data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(data.data(), data.size(), md, &len, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

std::string Scene::sha256() const { return sha256_hex(to_toml()); }

}  // namespace dem
