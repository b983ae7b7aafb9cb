#include "study.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mrfluid/dynamics/relaxation_fit.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "run_analysis.hpp"

namespace mrf::app {

namespace {

using nlohmann::json;

// SPEC §6: the seed's fits (its Fig. 4, 5, 7), for comparison only. Times in s.
struct SeedRow {
  double phi, A, t1, C;
};
constexpr SeedRow kSeedRows[] = {{0.05, 0.096, 0.055, 1.12},
                                 {0.10, 0.25, 0.025, 1.26},
                                 {0.15, 0.37, 0.0099, 1.41},
                                 {0.20, 0.53, 0.0057, 1.59},
                                 {0.30, 0.77, 0.0025, 2.01}};
struct SeedLaw {
  const char* observable;
  double A, n, C;
};
constexpr SeedLaw kSeedLaws[] = {{"mu_eff", 0.0037, 0.95, -0.01},
                                 {"kinetic_energy", 0.0017, 1.1, -0.0046}};
constexpr const char* kObservables[] = {"mu_eff", "kinetic_energy"};
// The seed's samples are named by their nominal fraction; ours are 0.0507, 0.1017, ...
constexpr double kFractionMatch = 0.01;

json finite(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

// The seed's row for an area fraction, or null.
json seed_row(double phi) {
  for (const SeedRow& r : kSeedRows)
    if (std::abs(r.phi - phi) < kFractionMatch)
      return {{"area_fraction", r.phi}, {"A", r.A}, {"t1", r.t1}, {"C", r.C}, {"time_unit", "s"}};
  return nullptr;
}

// Mean and spread over the seeds: the sample standard deviation (n - 1) and the standard
// error of the mean; null where one value cannot give them.
json spread(const std::vector<double>& v, const std::string& unit) {
  const double n = double(v.size());
  double mean = 0, squares = 0;
  for (double x : v) mean += x / n;
  for (double x : v) squares += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(squares / (n - 1)) : NAN;
  return {{"mean", v.empty() ? json(nullptr) : finite(mean)},
          {"std_dev", finite(sd)},
          {"std_error", finite(sd / std::sqrt(n))},
          {"values", v},
          {"unit", unit}};
}

// One observable's fits over a case's runs: those that converged.
json case_fit(const std::vector<const json*>& runs, const char* observable) {
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, std::string> units;
  std::vector<std::string> used;
  for (const json* run : runs) {
    const json& fit = (*run)["fits"][observable];
    if (!fit.value("converged", false)) continue;
    used.push_back((*run)["name"]);
    for (const char* p : {"A", "t1", "C"}) {
      values[p].push_back(fit[p]["value"].get<double>());
      units[p] = fit[p]["unit"];
    }
  }
  json j = {{"runs", used}, {"converged", used.size()}, {"of", runs.size()}};
  for (const char* p : {"A", "t1", "C"}) j[p] = spread(values[p], units[p]);
  return j;
}

// t1(phi) of the case means (seed eq. 4.2), weighted by their standard errors where every
// case has one (two seeds or more), as `mrfluid analyze` weights runs by their fits' errors.
json power_law(const json& cases, const char* observable, const std::string& time_unit) {
  std::vector<double> phi, t1, sigma;
  std::vector<std::string> used;
  for (const json& c : cases) {
    const json& t = c[observable]["t1"];
    if (t["mean"].is_null() || c["area_fraction"].is_null()) continue;
    phi.push_back(c["area_fraction"]);
    t1.push_back(t["mean"]);
    sigma.push_back(t["std_error"].is_null() ? 0.0 : t["std_error"].get<double>());
    used.push_back(c["name"]);
  }
  json j = {{"model", "A phi^-n + C"}, {"cases", used}};
  for (const SeedLaw& s : kSeedLaws)
    if (std::string(s.observable) == observable)
      j["seed"] = {{"A", s.A}, {"n", s.n}, {"C", s.C}, {"time_unit", "s"}};
  if (time_unit == "mixed") {  // no law across runs in tau and in s
    const char* why = "the runs' times are in different units (tau and s)";
    j["error"] = why;
    j["without_offset"] = {{"model", "A phi^-n"}, {"error", why}};
    return j;
  }
  const bool weighted = std::all_of(sigma.begin(), sigma.end(), [](double s) { return s > 0; });
  try {
    const auto f = dynamics::fit_power_law(phi, t1, weighted ? sigma : std::vector<double>{});
    auto parameter = [](const dynamics::FitParameter& p, const std::string& unit) {
      return json{{"value", finite(p.value)}, {"std_error", finite(p.std_error)}, {"unit", unit}};
    };
    j["A"] = parameter(f.A, time_unit);
    j["n"] = parameter(f.n, "1");
    j["C"] = parameter(f.C, time_unit);
    j["points"] = f.stats.points;
    j["rss"] = finite(f.stats.rss);
    j["converged"] = f.stats.converged;
    j["status"] = f.stats.status;
    j["weighted"] = weighted;
    j["area_fractions"] = phi;
    j["t1"] = t1;
    j["t1_std_error"] = sigma;
  } catch (const std::invalid_argument& e) {
    j["error"] = e.what();
  }
  j["without_offset"] = power_law_without_offset(phi, t1, sigma, time_unit);
  // The seed's line through its own t1 (SPEC §6 lists them for mu_eff only).
  if (std::string(observable) == "mu_eff") {
    std::vector<double> seed_phi, seed_t1;
    for (const SeedRow& r : kSeedRows) seed_phi.push_back(r.phi), seed_t1.push_back(r.t1);
    const json seed_line = power_law_without_offset(seed_phi, seed_t1, {}, "s");
    j["without_offset"]["seed"] = {{"A", seed_line["A"]["value"]},
                                   {"n", seed_line["n"]["value"]},
                                   {"n_std_error", seed_line["n"]["std_error"]},
                                   {"time_unit", "s"}};
  }
  return j;
}

std::string format(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

std::string number_or_dash(const json& v) {
  return v.is_number() ? format(v.get<double>()) : "–";
}

// "0.0962 ± 0.0012": a case's mean and the spread over its seeds.
std::string mean_pm(const json& s) {
  if (s["mean"].is_null()) return "–";
  std::string text = format(s["mean"].get<double>());
  if (!s["std_dev"].is_null()) text += " ± " + format(s["std_dev"].get<double>());
  return text;
}

// "0.95 ± 0.02": a fitted parameter and its standard error.
std::string value_pm(const json& p) {
  std::string text = number_or_dash(p["value"]);
  if (p["std_error"].is_number()) text += " ± " + format(p["std_error"].get<double>());
  return text;
}

// Issue 6 asks where the study's time went: per run its work and the engine's stage timers
// (summary.json's "work", docs/output.md) as shares of its own wall time, and their sums.
// The solver's timers add up to its total (GMRES, set-up, observables); the contacts are
// timed apart; the rest is the step's own work, output and waiting for the cores.
std::string where_the_time_went(const json& runs) {
  struct Split {
    double wall = 0, products = 0, gmres = 0, setup = 0, observables = 0, contacts = 0;
    long accepted = 0, rejected = 0, solves = 0, iterations = 0;
  };
  auto split_of = [](const json& run) {
    Split s;
    const json& w = run["work"];
    const json& sec = w["seconds"];
    s.wall = run["wall_seconds"].get<double>();
    s.products = sec["matvec"].get<double>(), s.gmres = sec["gmres"].get<double>();
    s.setup = sec["setup"].get<double>(), s.observables = sec["observables"].get<double>();
    s.contacts = sec["repulsion_and_projection"].get<double>();
    s.accepted = run["accepted"].get<long>(), s.rejected = run["rejected"].get<long>();
    s.solves = w["solves"].get<long>(), s.iterations = w["gmres_iterations"].get<long>();
    return s;
  };
  auto row = [](const std::string& name, const Split& s) {
    auto share = [&](double x) {
      if (!(s.wall > 0)) return std::string("–");
      char text[32];
      std::snprintf(text, sizeof text, "%.1f %%", 100 * x / s.wall);
      return std::string(text);
    };
    const double rest = s.wall - s.gmres - s.setup - s.observables - s.contacts;
    std::ostringstream o;
    o << "| " << name << " | " << format(s.wall) << " | " << s.accepted << " (" << s.rejected
      << ") | " << s.solves << " | " << s.iterations << " | " << share(s.products) << " | "
      << share(s.gmres - s.products) << " | " << share(s.setup) << " | " << share(s.observables)
      << " | " << share(s.contacts) << " | " << share(rest) << " |\n";
    return o.str();
  };
  std::ostringstream md;
  md << "\n## Where the time went\n\n"
     << "Each run's wall time (s, all its invocations) and the engine's timers as shares of it "
        "(docs/output.md, summary.json's `work`). Runs that share the cores each count their own "
        "wall time.\n\n"
     << "| run | wall (s) | steps (rejected) | solves | GMRES iterations | GMRES products | GMRES "
        "other | solver set-up | forces and observables | contacts | rest |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  Split all;
  for (const json& run : runs) {
    if (!run.contains("work") || !run["work"].is_object()) continue;
    const Split s = split_of(run);
    md << row(run["name"].get<std::string>(), s);
    all.wall += s.wall, all.products += s.products, all.gmres += s.gmres, all.setup += s.setup;
    all.observables += s.observables, all.contacts += s.contacts;
    all.accepted += s.accepted, all.rejected += s.rejected, all.solves += s.solves;
    all.iterations += s.iterations;
  }
  md << row("all runs", all);
  return md.str();
}

}  // namespace

json study_results(const json& analysis, const std::vector<StudyGroup>& groups, const json& about) {
  std::map<std::string, const json*> by_name;
  std::set<std::string> time_units;
  for (const json& run : analysis["runs"]) {
    by_name[run["name"]] = &run;
    time_units.insert(run["units"]["time"].get<std::string>());
  }
  const std::string time_unit = time_units.size() == 1 ? *time_units.begin() : "mixed";
  json cases = json::array();
  for (const StudyGroup& g : groups) {
    std::vector<const json*> runs;
    for (const std::string& name : g.runs) runs.push_back(by_name.at(name));
    const json& first = *runs.front();
    json c = {
        {"name", g.name},
        {"case", g.case_name.empty() ? g.name : g.case_name},
        {"variant", g.variant.empty() ? json(nullptr) : json(g.variant)},
        {"runs", g.runs},
        {"particles", first["particles"]},
        {"area_fraction", first["area_fraction"]},
        {"seed", first["area_fraction"].is_number() ? seed_row(first["area_fraction"].get<double>())
                                                    : json(nullptr)}};
    for (const char* o : kObservables) c[o] = case_fit(runs, o);
    std::vector<double> final_mu;
    for (const json* run : runs)
      if ((*run)["mu_eff_final"].is_number()) final_mu.push_back((*run)["mu_eff_final"]);
    c["mu_eff_final"] = spread(final_mu, "1");
    cases.push_back(std::move(c));
  }
  auto laws_of = [&](const json& some) {
    json laws;
    for (const char* o : kObservables) laws[o] = power_law(some, o, time_unit);
    return laws;
  };
  json results = about;
  results["time_unit"] = time_unit;
  results["cases"] = cases;
  const json& vary = about.contains("vary") ? about["vary"] : json(nullptr);
  if (vary.is_null()) {
    results["power_law"] = laws_of(cases);
  } else {
    // Across area fractions at each value of the varied key; and per case, mu_eff at the
    // end against the values (issue 6's "against gap_min").
    json by_value = json::array(), against = json::array();
    for (const json& value : vary["values"]) {
      json some = json::array();
      for (const json& c : cases)
        if (c["variant"] == value) some.push_back(c);
      if (some.empty()) continue;  // every run of this value held back (--only)
      json laws = laws_of(some);
      laws["value"] = value;
      by_value.push_back(std::move(laws));
    }
    for (const json& c : cases) {
      auto row = std::find_if(against.begin(), against.end(),
                              [&](const json& r) { return r["case"] == c["case"]; });
      if (row == against.end()) {
        against.push_back({{"case", c["case"]},
                           {"area_fraction", c["area_fraction"]},
                           {"mu_eff_final", json::object()}});
        row = against.end() - 1;
      }
      (*row)["mu_eff_final"][c["variant"].get<std::string>()] = c["mu_eff_final"];
    }
    results["power_law"] = by_value.empty() ? laws_of(json::array()) : by_value.front();
    results["power_law_by_value"] = by_value;
    results["mu_eff_against"] = {{"key", vary["key"]},
                                 {"values", vary["values"]},
                                 {"tags", vary["tags"]},
                                 {"cases", against}};
  }
  results["runs"] = analysis["runs"];
  results["power_law_of_runs"] = analysis["power_law"];
  return results;
}

std::string study_markdown(const json& r) {
  const std::string t = r["time_unit"];
  std::ostringstream md;
  md << "# mrfluid study " << r["study"].get<std::string>()
     << (r["quick"].get<bool>() ? " --quick" : "") << "\n\n";
  if (r["quick"].get<bool>())
    md << "**The quick variant**: fewer particles and a short time, a smoke test; not the "
          "seed's experiment.\n\n";
  double longest = 0, sum = 0;
  for (const json& run : r["runs"]) {
    longest = std::max(longest, run["wall_seconds"].get<double>());
    sum += run["wall_seconds"].get<double>();
  }
  md << "mrfluid " << r["mrfluid_version"].get<std::string>() << ", " << r["runs"].size()
     << " runs on " << r["threads"].get<int>() << " threads: wall time of the runs "
     << format(longest) << " s for the longest, " << format(sum)
     << " s summed (their own clocks, all invocations); of this invocation "
     << format(r["wall_seconds"].get<double>()) << " s, " << r["runs_started"].get<long>()
     << " runs started. Times in " << t
     << " (the cases' unit); the seed's values (SPEC §6) are in s. "
        "± after a case's value: the standard deviation over its seeds; after a power-law "
        "parameter: the fit's standard error.\n\n";

  md << "## μ_eff(t) = A (1 − exp(−t/t1)) + C per area fraction (SPEC §5; seed Fig. 4)\n\n"
     << "| case | φ | N | fits | A | t1 (" << t
     << ") | C | μ_eff at t_end | seed A | seed t1 (s) | seed C |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& c : r["cases"]) {
    const json& f = c["mu_eff"];
    const json& seed = c["seed"];
    md << "| " << c["name"].get<std::string>() << " | " << number_or_dash(c["area_fraction"])
       << " | " << c["particles"].get<long>() << " | " << f["converged"].get<long>() << "/"
       << f["of"].get<long>() << " | " << mean_pm(f["A"]) << " | " << mean_pm(f["t1"]) << " | "
       << mean_pm(f["C"]) << " | " << mean_pm(c["mu_eff_final"]) << " | "
       << (seed.is_null()
               ? "– | – | –"
               : format(seed["A"]) + " | " + format(seed["t1"]) + " | " + format(seed["C"]))
       << " |\n";
  }
  md << "\n## E(t) = A exp(−t/t1) + C per area fraction (SPEC §5; seed Fig. 6)\n\n"
     << "| case | φ | N | fits | A | t1 (" << t << ") | C |\n|---|---|---|---|---|---|---|\n";
  for (const json& c : r["cases"]) {
    const json& f = c["kinetic_energy"];
    md << "| " << c["name"].get<std::string>() << " | " << number_or_dash(c["area_fraction"])
       << " | " << c["particles"].get<long>() << " | " << f["converged"].get<long>() << "/"
       << f["of"].get<long>() << " | " << mean_pm(f["A"]) << " | " << mean_pm(f["t1"]) << " | "
       << mean_pm(f["C"]) << " |\n";
  }
  md << "\nA and C of E(t) in " << r["runs"][0]["units"]["kinetic_energy"].get<std::string>()
     << ".\n\n## t1 = A φ^(−n) + C across area fractions (seed eq. 4.2; Fig. 5, 7)\n\n"
     << "| t1 from | A (" << t << ") | n | C (" << t
     << ") | cases | weighted | seed A (s) | seed n | seed C (s) |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  // One row per observable, and per value of the varied key where the study varies one.
  std::vector<std::pair<std::string, const json*>> laws;
  if (r.contains("power_law_by_value"))
    for (const json& l : r["power_law_by_value"])
      laws.emplace_back(
          " (" + r["vary"]["key"].get<std::string>() + " = " + l["value"].get<std::string>() + ")",
          &l);
  else
    laws.emplace_back("", &r["power_law"]);
  for (const auto& [at, all] : laws)
    for (const auto& [label, key] : {std::pair{"μ_eff", "mu_eff"}, {"E", "kinetic_energy"}}) {
      const json& law = (*all)[key];
      const json& seed = law["seed"];
      md << "| " << label << at << " | ";
      if (law.contains("error"))
        md << "no fit: " << law["error"].get<std::string>() << " | | | " << law["cases"].size()
           << " | ";
      else
        md << value_pm(law["A"]) << " | " << value_pm(law["n"]) << " | " << value_pm(law["C"])
           << " | " << law["points"].get<long>() << " | "
           << (law["weighted"].get<bool>() ? "yes" : "no");
      md << " | " << format(seed["A"]) << " | " << format(seed["n"]) << " | " << format(seed["C"])
         << " |\n";
    }
  md << "\n## t1 = A φ^(−n) without the offset: a line in log–log\n\n"
     << "With C free, n and C trade off over a few fractions; the line's slope is the steadier "
        "measure. The seed's line is fitted here to its five t1 of μ_eff (SPEC §6).\n\n"
     << "| t1 from | A (" << t << ") | n | cases | weighted | seed A (s) | seed n |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const auto& [at, all] : laws)
    for (const auto& [label, key] : {std::pair{"μ_eff", "mu_eff"}, {"E", "kinetic_energy"}}) {
      const json& line = (*all)[key]["without_offset"];
      md << "| " << label << at << " | ";
      if (line.contains("error"))
        md << "no fit: " << line["error"].get<std::string>() << " | | | ";
      else
        md << value_pm(line["A"]) << " | " << value_pm(line["n"]) << " | "
           << line["points"].get<long>() << " | " << (line["weighted"].get<bool>() ? "yes" : "no");
      if (line.contains("seed"))
        md << " | " << format(line["seed"]["A"]) << " | " << format(line["seed"]["n"]) << " ± "
           << format(line["seed"]["n_std_error"]) << " |\n";
      else
        md << " | – | – |\n";
    }
  if (r.contains("mu_eff_against")) {
    const json& a = r["mu_eff_against"];
    md << "\n## μ_eff at t_end against " << a["key"].get<std::string>() << "\n\n| case | φ |";
    for (std::size_t k = 0; k < a["values"].size(); ++k)
      md << " " << a["tags"][k].get<std::string>() << " (" << a["values"][k].get<std::string>()
         << ") |";
    md << "\n|---|---|";
    for (std::size_t k = 0; k < a["values"].size(); ++k) md << "---|";
    md << "\n";
    for (const json& row : a["cases"]) {
      md << "| " << row["case"].get<std::string>() << " | " << number_or_dash(row["area_fraction"])
         << " |";
      for (const json& v : a["values"]) {
        const json& m = row["mu_eff_final"];
        md << " " << (m.contains(v.get<std::string>()) ? mean_pm(m[v.get<std::string>()]) : "–")
           << " |";
      }
      md << "\n";
    }
  }
  md << "\n## Runs\n\n| run | φ | N | rows | t1 of μ_eff (" << t << ") | t1 of E (" << t
     << ") |\n|---|---|---|---|---|---|\n";
  for (const json& run : r["runs"]) {
    md << "| " << run["name"].get<std::string>() << " | " << number_or_dash(run["area_fraction"])
       << " | " << run["particles"].get<long>() << " | " << run["rows"].get<long>();
    for (const char* o : kObservables) {
      const json& fit = run["fits"][o];
      md << " | " << (fit.contains("t1") ? value_pm(fit["t1"]) : "–")
         << (fit.value("converged", false) ? "" : " (not converged)");
    }
    md << " |\n";
  }
  md << where_the_time_went(r["runs"]);
  md << "\nFigures: figures/ (`mrfluid plot` of the runs; docs/analysis.md).\n";
  return md.str();
}

}  // namespace mrf::app
