// The compiled part of effects.hpp: a model with effects at flat parameters, and the effect
// model of `jav_sim analyze`'s JSON (the `--model` file of simulate, optimize, map).
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "common/json_file.hpp"
#include "turbojav/dynamics.hpp"
#include "turbojav/effects.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {

FlightModel model_with_effects(const FlightModel& base, const std::vector<EffectSpec>& effects,
                               const std::vector<double>& flat) {
  FlightModel m = base;
  size_t k = 0;
  for (auto& e : effects) {
    const EffectPtr proto = make_effect(e);  // by name, or the spec's own term (prototype)
    const size_t np = proto->param_names().size();
    detail::require(k + np <= flat.size(), "model_with_effects parameter count",
                    static_cast<double>(flat.size()), ">= " + std::to_string(k + np));
    m.effects.push_back(
        proto->with_params(std::vector<double>(flat.begin() + k, flat.begin() + k + np)));
    k += np;
  }
  return m;
}

EffectList read_model_effects_json(const std::string& path) {
  const nlohmann::json j = detail::read_json_file(path, false);  // DataError naming path
  if (!j.is_object() || !j.contains("selected") || !j["selected"].is_array())
    throw DataError(path, 0,
                    "expected an object with a 'selected' list (the JSON of jav_sim analyze)");
  EffectList out;
  for (size_t i = 0; i < j["selected"].size(); ++i) {
    const auto& e = j["selected"][i];
    const std::string where = "selected[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("effect") || !e["effect"].is_string())
      throw DataError(path, 0, where + ": need an object with a string 'effect'");
    const std::string name = e["effect"].get<std::string>();
    EffectPtr proto;
    try {
      proto = make_effect(name);
    } catch (const InvalidInput& x) {
      throw DataError(path, 0, where + ": " + x.what());
    }
    const auto names = proto->param_names();
    std::vector<double> params;
    if (!e.contains("params") || e["params"].is_null()) {
      throw DataError(path, 0, where + " (" + name + "): missing 'params'");
    } else if (e["params"].is_object()) {
      for (const auto& pn : names) {
        if (!e["params"].contains(pn) || !e["params"][pn].is_number())
          throw DataError(path, 0, where + " (" + name + "): params needs the number '" + pn + "'");
        params.push_back(e["params"][pn].get<double>());
      }
    } else if (e["params"].is_array()) {
      for (const auto& v : e["params"]) {
        if (!v.is_number())
          throw DataError(path, 0, where + " (" + name + "): params must be numbers");
        params.push_back(v.get<double>());
      }
    } else {
      throw DataError(path, 0, where + " (" + name + "): params must be an object or a list");
    }
    try {
      out.push_back(make_effect(name, params));
    } catch (const InvalidInput& x) {
      throw DataError(path, 0, where + ": " + x.what());
    }
  }
  return out;
}

EffectList release_model_effects(const std::string& model_json_path, double k, bool k_given) {
  EffectList effects;
  if (!model_json_path.empty()) {
    effects = read_model_effects_json(model_json_path);
    if (k_given) {
      EffectList kept;
      for (auto& e : effects)
        if (e->name() != PitchDampingQuadratic::kName) kept.push_back(e);
      effects = kept;
      if (k != 0.0) effects.push_back(make_effect(PitchDampingQuadratic::kName, {k}));
    }
  } else if (k != 0.0) {
    effects.push_back(make_effect(PitchDampingQuadratic::kName, {k}));
  }
  return effects;
}

std::string effects_description(const EffectList& effects) {
  std::string desc;
  if (effects.empty()) desc += " none (simulation A)";
  for (auto& e : effects) {
    desc += " " + e->name() + "(";
    auto names = e->param_names();
    auto vals = e->params();
    for (size_t i = 0; i < names.size(); ++i)
      desc += (i ? ", " : "") + names[i] + " = " + format_double(vals[i]);
    desc += ")";
  }
  return desc;
}

}  // namespace turbojav
