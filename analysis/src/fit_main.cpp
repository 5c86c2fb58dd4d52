// fit rdf|stiffness|phi-initial MEASURE.json... -o OUT.json: see analysis/README.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "analysis/fit.hpp"
#include "analysis/util.hpp"
#include "cli_checks.hpp"

using namespace silbert::analysis;
using nlohmann::json;

namespace {

json load_measure(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open");
  json j;
  try {
    in >> j;
  } catch (const std::exception&) {
    throw InputError(path + ": not valid JSON");
  }
  if (!j.is_object() || j.value("schema", "") != "silbert-measure/1")
    throw InputError(path + ": not a measure output (schema is not silbert-measure/1)");
  return j;
}

double number_at(const json& j, const std::vector<std::string>& keys, const std::string& path) {
  const json* p = &j;
  std::string name;
  for (const auto& k : keys) {
    name += (name.empty() ? "" : ".") + k;
    if (!p->is_object() || !p->contains(k)) throw InputError(path + ": missing key " + name);
    p = &(*p)[k];
  }
  if (!p->is_number()) throw InputError(path + ": key " + name + " is not a number (null?)");
  return p->get<double>();
}

// gr_log.<key> as an array of the same length as gr_log.x, else an InputError naming the file and both arrays.
const json& same_length_array(const json& g, const std::string& key, const std::string& path, const std::string& hint) {
  const std::size_t n = g["x"].size();
  if (!g.contains(key)) throw InputError(path + ": gr_log." + key + " is missing" + hint);
  if (!g[key].is_array()) throw InputError(path + ": gr_log." + key + " is not an array" + hint);
  if (g[key].size() != n)
    throw InputError(path + ": gr_log." + key + " has " + std::to_string(g[key].size()) + " entries but gr_log.x has " +
                     std::to_string(n) + " (the arrays of gr_log must have the same length)" + hint);
  return g[key];
}

constexpr const char* kSubcommands = "rdf, stiffness, phi-initial";

}  // namespace

int main(int argc, char** argv) {
  using cli::int_in;
  using cli::real_in;
  CLI::App app{"Fits of the paper's Eqs. 6, 7 and 9 to measure outputs (GSL trust-region Levenberg-Marquardt)"};
  app.require_subcommand(1);
  std::string output;
  FitOptions opt;
  auto common = [&](CLI::App* s) {
    s->add_option("-o,--output", output, "output JSON (default: standard output)");
    s->add_flag("--unit-weights", opt.unit_weights, "ignore error bars; errors scaled by sqrt(chi2/dof)");
    s->add_flag("--scale-errors", opt.scale_errors, "scale parameter errors by sqrt(chi2/dof)");
    s->add_option("--max-iter", opt.max_iter, "iteration limit of the Levenberg-Marquardt driver")
        ->check(int_in(1, limits::max_iter_max))
        ->capture_default_str();
  };
  std::string rdf_in;
  std::vector<double> window{1e-4, 1e-2};
  auto* rdf = app.add_subcommand("rdf", "Eq. 6: g = prefactor ((r-d)/d)^-alpha on gr_log of one measure output");
  rdf->add_option("input", rdf_in, "measure JSON")->required();
  rdf->add_option("--window", window, "fit range of (r-d)/d: LO HI with 0 < LO < HI <= 1 (gr_log ends at 1)")
      ->expected(2)
      ->check(real_in(0, limits::window_max, true, false))
      ->capture_default_str();
  std::string method = "poisson";
  rdf->add_option("--method", method,
                  "poisson: maximum likelihood on the pair counts (empty bins included); gauss: least squares with "
                  "sigma = g_err (biased on sparse bins)")
      ->check(CLI::IsMember({"poisson", "gauss"}))
      ->capture_default_str();
  common(rdf);
  std::vector<std::string> st_in;
  double fix_exp = -1;
  auto* st = app.add_subcommand("stiffness", "Eq. 7: z = z_inf + a kn^-alpha_n over several measure outputs");
  st->add_option("inputs", st_in, "measure JSONs (x = params.kn, y = z +- z_err)")->required();
  auto* fix_opt = st->add_option("--fix-exponent", fix_exp,
                                 "hold alpha_n at this value (e.g. 0.5 or 0.25; 0.01..4, the range of the "
                                 "--profile-exponent grid)")
                      ->check(real_in(limits::exponent_min, limits::exponent_max));
  bool profile = false;
  double nsigma = 2;
  auto* prof_opt = st->add_flag("--profile-exponent", profile,
                                "chi2 profile over alpha_n (0.01..4) and the nsigma interval instead of the free fit")
                       ->excludes(fix_opt);
  st->add_option("--nsigma", nsigma,
                 "interval of --profile-exponent: chi2 <= chi2_min + nsigma^2 (needs --profile-exponent; at most 10)")
      ->check(real_in(0, limits::nsigma_max, true, false))
      ->needs(prof_opt)
      ->capture_default_str();
  common(st);
  std::vector<std::string> pi_in;
  auto* ph = app.add_subcommand("phi-initial", "Eq. 9: phi_f = A + B exp(-C phi_i) over several measure outputs");
  ph->add_option("inputs", pi_in, "measure JSONs (x = params.phi_initial, y = phi +- phi_err)")->required();
  common(ph);
  // The top level has no positionals: a first word that is not an option must be a subcommand; name a wrong one.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string a = argv[1];
    if (a != "rdf" && a != "stiffness" && a != "phi-initial") {
      std::cerr << "fit: unknown subcommand '" << a << "'; accepted: " << kSubcommands << "\n";
      return exit_bad_input;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (!*rdf && !*st && !*ph && e.get_name() == "RequiredError")
      std::cerr << "fit: a subcommand is required" << (argc > 1 ? std::string(" before '") + argv[1] + "'" : "")
                << "; accepted: " << kSubcommands << "\n";
    else std::cerr << "fit: " << cli::one_line(e.what()) << "\n";
    return exit_bad_input;
  }
  if (*rdf && !(window[0] < window[1])) {
    std::cerr << "fit: --window " << cli::num(window[0]) << " " << cli::num(window[1])
              << ": LO must be below HI; accepted: 0 < LO < HI <= 1\n";
    return exit_bad_input;
  }
  try {
    json inputs = json::array();
    json range;
    FitResult r;
    if (*rdf) {
      const json m = load_measure(rdf_in);
      inputs.push_back({{"file", rdf_in}, {"sha256", sha256_file(rdf_in)}});
      if (!m.contains("gr_log") || !m["gr_log"].is_object()) throw InputError(rdf_in + ": missing gr_log");
      const auto& g = m["gr_log"];
      if (!g.contains("x") || !g["x"].is_array()) throw InputError(rdf_in + ": missing gr_log.x");
      const auto& xs = g["x"];
      // Every per-bin array that is present must match x (a cut or corrupt file), whichever the method reads.
      for (const char* key : {"g", "g_err", "count", "pairs", "norm"})
        if (g.contains(key)) same_length_array(g, key, rdf_in, "");
      if (method == "gauss") {
        const auto& gv = same_length_array(g, "g", rdf_in, "");
        const auto& ge = same_length_array(g, "g_err", rdf_in, "");
        FitData d;
        for (std::size_t k = 0; k < xs.size(); ++k) {
          if (!xs[k].is_number() || !gv[k].is_number() || !ge[k].is_number()) continue;
          d.x.push_back(xs[k].get<double>());
          d.y.push_back(gv[k].get<double>());
          d.sigma.push_back(ge[k].get<double>());
        }
        r = fit_rdf(d, window[0], window[1], opt);
      } else {
        const char* hint =
            " (measure outputs before the Poisson fit lack gr_log.pairs and gr_log.norm: re-run measure, or use "
            "--method gauss)";
        for (const char* key : {"count", "pairs", "norm"}) same_length_array(g, key, rdf_in, hint);
        RdfBins b;
        for (std::size_t k = 0; k < g["x"].size(); ++k) {
          if (!g["x"][k].is_number() || !g["norm"][k].is_number()) continue;
          if (!g["count"][k].is_number() || !g["pairs"][k].is_number())
            throw InputError(rdf_in + ": gr_log.count or gr_log.pairs at index " + std::to_string(k) +
                             " is not a number");
          b.x.push_back(g["x"][k].get<double>());
          b.count.push_back(g["count"][k].get<double>());
          b.pairs.push_back(g["pairs"][k].get<double>());
          b.norm.push_back(g["norm"][k].get<double>());
        }
        r = fit_rdf_poisson(b, window[0], window[1], opt);
      }
      range = {{"variable", "(r-d)/d"}, {"min", window[0]}, {"max", window[1]}, {"n_points", r.dof + 2}};
    } else {
      const bool stiff = static_cast<bool>(*st);
      const auto& files = stiff ? st_in : pi_in;
      FitData d;
      for (const auto& f : files) {
        const json m = load_measure(f);
        inputs.push_back({{"file", f}, {"sha256", sha256_file(f)}});
        d.x.push_back(number_at(m, {"params", stiff ? "kn" : "phi_initial"}, f));
        d.y.push_back(number_at(m, {stiff ? "z" : "phi"}, f));
        const auto& e = m.value(stiff ? "z_err" : "phi_err", json());
        d.sigma.push_back(e.is_number() ? e.get<double>() : 0.0);
      }
      if (stiff && profile) {
        const auto [lo, hi] = std::minmax_element(d.x.begin(), d.x.end());
        const json rg = {{"variable", "kn"}, {"min", *lo}, {"max", *hi}, {"n_points", d.x.size()}};
        write_output(output, profile_to_json(profile_stiffness_exponent(d, nsigma, opt), rg, inputs).dump(1) + "\n");
        return 0;
      }
      if (stiff) {
        r = fit_stiffness(d, fix_opt->count() > 0 ? std::optional<double>(fix_exp) : std::nullopt, opt);
      } else {
        r = fit_phi_initial(d, opt);
      }
      const auto [lo, hi] = std::minmax_element(d.x.begin(), d.x.end());
      range = {{"variable", stiff ? "kn" : "phi_initial"}, {"min", *lo}, {"max", *hi}, {"n_points", d.x.size()}};
    }
    write_output(output, fit_to_json(r, range, inputs).dump(1) + "\n");
  } catch (const InputError& e) {
    std::cerr << "fit: " << e.what() << "\n";
    return exit_bad_input;
  } catch (const FitError& e) {
    std::cerr << "fit: " << e.what() << "\n";
    return exit_fit_failed;
  } catch (const OutputError& e) {
    std::cerr << "fit: " << e.what() << "\n";
    return exit_io_error;
  } catch (const std::exception& e) {
    std::cerr << "fit: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
