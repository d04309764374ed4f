// jav_sim discrepancy: the nonparametric dC(alpha) correction on top of a library model.
#include <nlohmann/json.hpp>

#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "turbojav/discrepancy.hpp"
#include "turbojav/io.hpp"
#include "turbojav/synth.hpp"

namespace turbojav::cli {
namespace {

using json = nlohmann::json;

void add_discrepancy_options(ArgParser& p) {
  p.positional("CAMPAIGN_DIR",
               "campaign folder (wind_tunnel.csv, throws.csv, tracks/, field_conditions.json)")
      .option("model", "FILE",
              "library terms from an analysis JSON ('selected', e.g. analyze --report DIR)")
      .option("effects", "A=P+B=P",
              "library terms, '+'-separated (e.g. pitch_damping_quadratic=0.9+wind=-1)")
      .option("coefficient", "LIST", "coefficients in order, comma-separated: Cm, Cl, Cd", "Cm")
      .option("out", "FILE", "write the corrected aero table (the corrections that win) as CSV")
      .option("cv-folds", "K", "leave-throws-out folds", "5")
      .option("javelin", "FILE",
              "javelin JSON (default: the campaign's, else its README's Table 1)")
      .option("threads", "N", "worker threads (0 = all cores)", "0")
      .flag("quiet", "no progress on stderr")
      .flag("json", "print {library, discrepancy: [...]} as one JSON object on stdout");
  p.epilog(
      "Each coefficient is fitted after the previous ones; a correction that wins in "
      "cross-validation is\n"
      "kept (folded into the table) for the next. Example:\n"
      "  jav_sim analyze CAMPAIGN --report out && jav_sim discrepancy CAMPAIGN --model "
      "out/analysis.json \\\n"
      "      --out corrected.csv && jav_sim simulate --aero corrected.csv ...");
}

// The library model: the study's nominal model with the terms of --model, then --effects.
FlightModel library_model(const ArgParser& p, const Study& s) {
  FlightModel model = s.nominal;
  if (p.given("model")) model.effects = read_model_effects_json(p.get("model"));
  if (p.given("effects")) {
    std::stringstream ss(p.get("effects"));
    std::string item;
    while (std::getline(ss, item, '+')) {
      try {
        const EffectSpec e = parse_effect_spec(item);
        model.effects.push_back(make_effect(e.name, e.initial));
      } catch (const InvalidInput& err) {
        throw UsageError(std::string("--effects: ") + err.what());
      }
    }
  }
  return model;
}

// --coefficient: the names in order, each checked. @throws UsageError naming the flag
std::vector<std::string> coefficient_list(const std::string& arg) {
  std::vector<std::string> coefs;
  std::stringstream ss(arg);
  std::string c;
  while (std::getline(ss, c, ',')) {
    try {
      (void)coefficient_index(c);
    } catch (const InvalidInput& err) {
      throw UsageError(std::string("--coefficient: ") + err.what());
    }
    coefs.push_back(c);
  }
  return coefs;
}

// --out: the table with every kept correction (the CSV's extra columns are omitted), or a note
// that none won.
void write_corrected_table(const std::string& path, const FlightModel& model, int won) {
  if (won == 0) {
    std::cerr << "no correction wins in cross-validation: " << path << " not written\n";
    return;
  }
  DiscrepancyResult last;  // no correction columns
  write_file_atomic(path, corrected_aero_csv(model.aero, last));
  std::cerr << "corrected table written to " << path
            << " (use with --aero; library terms refitted:";
  for (const auto& e : model.effects) {
    std::cerr << " " << e->name();
    for (double v : e->params()) std::cerr << " " << format_double(v);
  }
  std::cerr << ")\n";
}

int run_discrepancy(int argc, char** argv) {
  ArgParser p(
      "jav_sim discrepancy",
      "Fit a smooth correction dC(alpha) of the aerodynamic coefficients to a campaign's tracks, "
      "on top of a\n"
      "library model (the nominal model plus the terms analyze selected), by the same trajectory "
      "matching,\n"
      "with its roughness chosen by leave-throws-out cross-validation and a +-1 sigma band. Says "
      "where in\n"
      "alpha the in-flight coefficient differs from the tunnel's and whether the correction "
      "predicts\n"
      "held-out throws better than the library model. Writes the corrected table for --aero.");
  add_discrepancy_options(p);
  if (!p.parse(argc, argv)) return 0;
  const bool verbose = !p.flag_set("quiet");
  const Study s =
      load_study(p.arg(0), p.get("javelin"), verbose, static_cast<int>(p.integer("threads")));
  FlightModel model = library_model(p, s);
  const std::vector<std::string> coefs = coefficient_list(p.get("coefficient"));
  DiscrepancyOptions o;
  o.cv_folds = static_cast<int>(p.integer("cv-folds"));
  o.threads = static_cast<int>(p.integer("threads"));
  o.verbose = verbose;
  json out;
  json lib = json::array();
  for (const auto& e : model.effects)
    lib.push_back({{"effect", e->name()}, {"params", e->params()}});
  out["library"] = lib;
  out["discrepancy"] = json::array();
  int won = 0;
  for (const auto& c : coefs) {
    o.coefficient = c;
    const DiscrepancyResult r = fit_discrepancy(s, model, o);
    out["discrepancy"].push_back(json::parse(discrepancy_json(r)));
    (p.flag_set("json") ? std::cerr : std::cout)
        << (r.wins ? "" : "(not kept) ") << discrepancy_words(r) << "\n";
    if (r.wins) {
      model = r.corrected_model;
      ++won;
    }
  }
  if (p.given("out")) write_corrected_table(p.get("out"), model, won);
  if (p.flag_set("json")) std::cout << out.dump(2) << "\n";
  return 0;
}

const Register reg_discrepancy(
    "discrepancy", "fit a smooth dC(alpha) correction where the library model falls short",
    run_discrepancy);

}  // namespace
}  // namespace turbojav::cli
