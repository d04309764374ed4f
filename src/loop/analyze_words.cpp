// Analyze, the finding in words: a few sentences from the AnalysisResult alone (the JSON's
// "explanation", the report's "Finding", what `jav_sim analyze` prints).
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

#include "analyze_detail.hpp"
#include "analyze_passes.hpp"
#include "residual_concentration.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/discrepancy.hpp"

namespace turbojav {

namespace {

// Words for a term's physical signature, used in the explanation.
std::string signature_words(const std::string& e) {
  if (e == "pitch_damping_quadratic") return "proportional to -phidot|phidot|";
  if (e == "pitch_damping_linear") return "proportional to -phidot V";
  if (e == "wind")
    return "that of a steady horizontal wind (forces follow the air-relative velocity)";
  if (e == "wind_vertical") return "that of a steady vertical air motion";
  if (e == "drag_scale") return "proportional to the drag itself";
  if (e == "lift_scale") return "proportional to the lift itself";
  if (e == "moment_scale") return "proportional to the aerodynamic moment itself";
  if (e == "drag_offset") return "a constant drag coefficient increment";
  if (e == "lift_offset") return "a constant lift coefficient increment";
  if (e == "moment_offset") return "a constant moment coefficient increment (a trim offset)";
  if (e == "aero_scale")
    return "proportional to all aerodynamic loads alike (air density or airspeed off by a factor)";
  if (e == "drag_incidence") return "a drag increment growing as sin^2(alpha)";
  return "matching the term";
}

// A selected term's parameters by name (sorted, as the JSON orders them): value and sigma.
std::map<std::string, std::pair<double, double>> term_params(const SelectedTerm& t) {
  std::map<std::string, std::pair<double, double>> m;
  for (size_t i = 0; i < t.param_names.size(); ++i)
    m[t.param_names[i]] = {t.params[i], i < t.params_std.size() ? t.params_std[i] : 0.0};
  return m;
}

}  // namespace

namespace {

// Where a remaining residual lives, when a few throws carry most of it
// (residual_concentration.hpp); empty when the residual is spread over the campaign.
std::string residual_concentration_words(const std::vector<ThrowErrors>& t,
                                         const TrackNoise& noise) {
  constexpr double kOutlierFactor = detail::ResidualConcentration::kOutlierFactor;
  const detail::ResidualConcentration c = detail::concentrated_throws(t, noise);
  const std::vector<size_t>& ids = c.throws;
  if (ids.empty()) return "";
  std::vector<double> phi;
  for (auto& e : t) phi.push_back(rad_to_deg(e.rmse_phi_rad));
  std::ostringstream os;
  os << " The residual is concentrated: throw" << (ids.size() > 1 ? "s " : " ");
  for (size_t k = 0; k < ids.size(); ++k)
    os << (k ? (k + 1 == ids.size() ? " and " : ", ") : "") << t[ids[k]].id;
  os << " carry " << detail::fmt_g(100.0 * c.share, 2) << " % of it (more than " << kOutlierFactor
     << " x the median throw's; attitude RMSE ";
  for (size_t k = 0; k < ids.size(); ++k)
    os << (k ? ", " : "") << detail::fmt_g(rad_to_deg(t[ids[k]].rmse_phi_rad), 2);
  os << " deg against a median of " << detail::fmt_g(detail::median(phi), 2)
     << " deg): look at those throws first (a tumble past the tunnel's range, a tracking "
        "failure, a different implement).";
  return os.str();
}

using TermParams = std::map<std::string, std::pair<double, double>>;
using detail::join_names;

// The nominal model against the throws: distance bias, position error, the pitch decay, the
// normalised residual of the nominal fit.
void baseline_words(std::ostream& ex, const AnalysisResult& r) {
  const Metrics& b = r.baseline;  // against the corrected field tracks
  const PitchSignature& ps = r.signatures;
  const double bias = b.median_distance_bias_pct;
  ex << "With the release conditions measured by the release camera, the nominal model (simulation "
        "A) "
     << (bias < 0 ? "under" : "over") << "-predicts the flight distance by " << std::fabs(bias)
     << " % (median signed error; median |error| " << b.median_abs_distance_error_pct << " %, "
     << 100 * b.within_5pct_fraction << " % of throws within 5 %), with an RMS position error of "
     << b.trajectory_rmse_m << " m";
  if (ps.decay_sim_1_s > 0 && ps.decay_meas_1_s > 0) {
    const double ratio = ps.decay_meas_1_s / ps.decay_sim_1_s;
    if (ratio > 1.5)
      ex << "; its pitch oscillation decays " << ratio << " times slower than measured";
    else if (ratio < 1.0 / 1.5)
      ex << "; its pitch oscillation decays " << 1.0 / ratio << " times faster than measured";
  } else if (ps.decay_meas_1_s > 0 && ps.decay_sim_1_s <= 0) {
    ex << "; the measured pitch oscillation decays (" << ps.decay_meas_1_s
       << " 1/s) while the simulated one does not";
  }
  ex << ". Refining each throw's release within its camera uncertainty leaves a normalised RMS "
        "residual of "
     << r.nominal_fit.rms_normalised << " (1 = camera noise). ";
}

// Data checks that failed before any modelling, in words; returns them.
std::vector<const DataCheck*> failed_checks_words(std::ostream& ex, const AnalysisResult& r) {
  std::vector<const DataCheck*> failed;
  for (auto& c : r.data_checks)
    if (c.verdict == "fail") failed.push_back(&c);
  if (!failed.empty()) {
    ex << "Before any modelling, the data check" << (failed.size() > 1 ? "s " : " ");
    for (size_t q = 0; q < failed.size(); ++q)
      ex << (q ? ", " : "") << failed[q]->name << " (" << detail::fmt_g(failed[q]->value, 5)
         << ", expected " << detail::fmt_g(failed[q]->expected, 5) << " within "
         << detail::fmt_g(failed[q]->tolerance, 2) << ")";
    ex << (failed.size() > 1 ? " fail" : " fails") << ": an instrument fault is suspected first. ";
  }
  return failed;
}

// The release camera named as the likely culprit (AnalysisResult::release_camera_suspect).
void release_camera_words(std::ostream& ex, const AnalysisResult& r) {
  double pos = 1.0, vel = 1.0;  // field over release camera
  for (auto& c : r.data_checks) {
    if (c.name == "cameras_position_ratio") pos = c.value;
    if (c.name == "cameras_velocity_ratio") vel = c.value;
  }
  const double rate_hz = r.context.release_rate_hz;
  ex << "The two cameras disagree (field over release camera: positions x " << detail::fmt_g(pos, 4)
     << ", velocities x " << detail::fmt_g(vel, 4)
     << ") while the field track's free fall and the tape agree with the field camera: the "
        "release camera is the likely culprit";
  if (std::fabs(vel - 1.0) > 2.0 * std::fabs(pos - 1.0) && rate_hz > 0)
    ex << " (a frame-rate error: it would have run at " << detail::fmt_g(rate_hz * vel, 4)
       << " frames/s, not the " << detail::fmt_g(rate_hz, 4) << " its files assume)";
  else
    ex << " (re-measure its calibration markers: its scale is about "
       << detail::fmt_g(100.0 * (1.0 / pos - 1.0), 2) << " % off)";
  ex << ". Its release speeds, pitch rates and heights are used with "
     << detail::fmt_g(detail::kReleasedPriorFactor)
     << " x their stated uncertainty in every fit below, so that the field track decides them. ";
}

const char* const kTestsWords =
    "(strong BIC support, a practically significant improvement, a plausible size, better "
    "prediction of held-out "
    "throws)";

// Nothing selected: at the noise level, or something the library does not hold.
void nothing_selected_words(std::ostream& ex, const AnalysisResult& r, bool checks_failed) {
  const bool at_noise = r.nominal_fit.rms_normalised <= detail::kUnexplainedRms && !checks_failed;
  const std::string tests_words = kTestsWords;
  if (at_noise)
    ex << "That is within what the measurement noise and the tunnel table's own uncertainty "
          "explain: no candidate "
          "term passed the tests "
       << tests_words;
  else
    ex << "No candidate term passed the tests " << tests_words;
  if (!r.candidates.empty()) {
    const auto bestc = std::min_element(r.candidates.begin(), r.candidates.end(),
                                        [](auto& a, auto& b) { return a.fit.bic < b.fit.bic; });
    ex << "; the best, " << join_names(bestc->effects, " + ") << ", was rejected as "
       << bestc->reason;
  }
  if (at_noise)
    ex << ". Nothing is missing from the model.";
  else
    ex << ". Something is missing that the library does not hold: the residual is above the noise"
       << (!checks_failed ? "" : " and a data check fails") << ".";
}

// A parameter's value and sigma (0, 0 if the term has no such parameter).
std::pair<double, double> param_of(const TermParams& pj, const std::string& pn) {
  const auto it = pj.find(pn);
  return it != pj.end() ? it->second : std::pair<double, double>{0.0, 0.0};
}

// A selected instrument term: what the field camera got wrong, and what to check.
void instrument_term_words(std::ostream& ex, const AnalysisContext& ctx, const SelectedTerm& term,
                           size_t q) {
  const std::string& e = term.name;
  const double field_rate_hz = ctx.field_rate_hz;
  const auto [v, sd] = param_of(term_params(term), instrument_param_name(e));
  const std::string vs = detail::fmt_pm(v, sd);
  ex << (q == 0 ? "The field " : "In addition, the field ");
  if (e == "field_time_scale") {
    ex << "track's times run " << detail::fmt_g(100 * std::fabs(v - 1), 3) << " % "
       << (v > 1 ? "long" : "short")
       << " against the release camera and the tape (field_time_scale scale = " << vs
       << "): the field camera ran at " << detail::fmt_g(field_rate_hz * v, 4)
       << " frames/s, not the " << detail::fmt_g(field_rate_hz, 4)
       << " its file assumes; apparent g on its track is "
       << detail::fmt_g(ctx.env.g_mps2 / (v * v), 4)
       << " m/s^2. Check the field camera's capture rate against its file rate. ";
  } else if (e == "field_pos_scale") {
    ex << "camera's scale is " << detail::fmt_g(100 * std::fabs(v - 1), 3) << " % "
       << (v > 1 ? "large" : "small")
       << " against the release camera's and the tape's (field_pos_scale scale = " << vs
       << "; apparent g on its track " << detail::fmt_g(ctx.env.g_mps2 * v, 4)
       << " m/s^2): re-measure the field camera's markers. ";
  } else {
    ex << "camera's time stamps are " << detail::fmt_g(std::fabs(v), 3) << " s ("
       << detail::fmt_g(std::fabs(v) * field_rate_hz, 3) << " frames) "
       << (v > 0 ? "late" : "early")
       << " against the release instant (field_time_offset offset_s = " << vs
       << "): re-synchronise the field camera. ";
  }
  ex << "This is an instrument term: it corrects the comparison with the field track, not "
        "the flight; the "
        "errors below are against the corrected track. ";
}

// A selected physical term: the residual evidence for it, its parameters and what they mean.
void physics_term_words(std::ostream& ex, const AnalysisResult& r, const SelectedTerm& term,
                        size_t q) {
  const AnalysisContext& ctx = r.context;
  const std::string& e = term.name;
  const CandidateResult& cr = r.candidates[term.candidate];
  const TermParams pj = term_params(term);
  const EvidenceScore* evi = nullptr;
  for (auto& x : r.evidence)
    if (x.effect == e) evi = &x;
  ex << (q == 0 ? "The residual " : "In addition, the residual ");
  constexpr double kEvidenceR = 0.1;  // below this the pooled correlation is too weak to quote
  const bool moment = evi && std::fabs(evi->r_moment) >= std::fabs(evi->r_force);
  const double r_best = evi ? (moment ? evi->r_moment : evi->r_force) : 0.0;
  const bool decisive = cr.rms_reduction > r.options.min_rms_reduction;  // the trajectories show it
  if (evi && std::fabs(r_best) >= kEvidenceR)
    ex << (moment ? "moment" : "force") << " is " << signature_words(e) << " (r = " << r_best
       << ")";
  else if (decisive)
    ex << "trajectories carry the signature of " << e << " (" << signature_words(e)
       << "; too weak in the differentiated residual force to quote, r = " << r_best
       << ", but decisive in trajectory matching: RMS residual -"
       << detail::fmt_g(100 * cr.rms_reduction, 3) << " %)";
  else
    ex << "trajectories support " << e << " (" << signature_words(e) << "; r = " << r_best
       << " in the differentiated residual force; delta BIC " << detail::fmt_g(cr.delta_bic, 4)
       << ", RMS residual -" << detail::fmt_g(100 * cr.rms_reduction, 3)
       << " %, landing distances move " << detail::fmt_g(100 * cr.distance_shift_m, 3) << " cm)";
  ex << "; adding " << e << " with ";
  bool first = true;
  for (auto it = pj.begin(); it != pj.end(); ++it) {
    ex << (first ? "" : ", ") << it->first << " = "
       << detail::fmt_pm(it->second.first, it->second.second);
    first = false;
  }
  if (e == MomentScale::kName && pj.count("scale")) {
    // Cm ~ -m Cn: a scale s on Cm is, for the moment, a centre of mass (1 - s) m l further aft.
    const double m = ctx.static_margin_over_length;
    if (m > 0.05) {
      const double dx_m = (1.0 - pj.at("scale").first) * m * ctx.javelin_length_m;
      ex << " (the table's Cm is " << -m << " Cn, a static margin of " << m * ctx.javelin_length_m
         << " m: for the moment, as if the centre of mass sat " << std::fabs(dx_m) * 100.0 << " cm "
         << (dx_m < 0 ? "further forward" : "further aft") << " than declared)";
    }
  }
  if (e == AeroScale::kName && pj.count("scale"))  // the same loads as a different air
    ex << " (the loads of air at " << pj.at("scale").first * ctx.env.air.rho_kgm3
       << " kg/m^3 instead of the field conditions' " << ctx.env.air.rho_kgm3
       << " kg/m^3, or of airspeeds off by a factor " << std::sqrt(pj.at("scale").first) << ")";
  ex << ". ";
}

// What the selected terms change: errors before -> after, residual, BIC, CV.
void selected_summary_words(std::ostream& ex, const AnalysisResult& r) {
  const Metrics& b = r.baseline;               // against the corrected field tracks
  const Metrics& bu = r.baseline_uncorrected;  // against the tracks as recorded
  const Metrics& fm = r.final_metrics;
  if (std::none_of(r.selected_terms.begin(), r.selected_terms.end(),
                   [](const SelectedTerm& t) { return t.kind == "physics"; }))
    ex << "With the track corrected, the nominal model's predictions from the release camera "
          "miss it by "
       << fm.trajectory_rmse_m << " m RMS (" << bu.trajectory_rmse_m
       << " m against the uncorrected track); the median distance error against the tape stays "
       << fm.median_abs_distance_error_pct
       << " % (the tape and the release camera are separate instruments)";
  else
    ex << "The " << (r.selected_terms.size() > 1 ? "terms cut" : "term cuts")
       << " the median distance error from " << b.median_abs_distance_error_pct << " % to "
       << fm.median_abs_distance_error_pct << " % and the RMS position error from "
       << b.trajectory_rmse_m << " m to " << fm.trajectory_rmse_m << " m"
       << (r.instrument_correction.neutral() ? "" : " against the corrected track");
  ex << " (normalised residual " << r.nominal_fit.rms_normalised << " -> "
     << r.final_fit.rms_normalised << ", delta BIC " << r.final_fit.bic - r.nominal_fit.bic
     << ", cross-validated RMS " << r.nominal_fit.cv_rmse_m << " m -> " << r.final_fit.cv_rmse_m
     << " m).";
}

// The caveats: an implausible better fit, a tape conflict, data checks that still fail, a
// residual that remains (with the discrepancy's verdict and where the residual lives).
void caveat_words(std::ostream& ex, const AnalysisResult& r) {
  const auto& join = join_names;
  constexpr double kUnexplained = detail::kUnexplainedRms;
  // Fits that were better than what was selected but implausible as the physics they name.
  {
    const CandidateResult* imp = nullptr;
    for (auto& c : r.candidates)
      if (!c.plausible && c.delta_bic < -r.options.bic_threshold && c.fit.bic < r.final_fit.bic &&
          (!imp || c.fit.bic < imp->fit.bic))
        imp = &c;
    if (imp) ex << " The best fit, " << join(imp->effects, " + ") << ", is " << imp->reason << ".";
  }
  if (r.tape_conflict_candidate >= 0) {
    const CandidateResult& c = r.candidates[r.tape_conflict_candidate];
    ex << " The tracks and the tape disagree: "
       << join(c.effects, " + ") + " matches the field tracks better (CV RMSE " +
              detail::fmt_g(c.cv_rmse_m, 4) + " m vs " + detail::fmt_g(r.nominal_fit.cv_rmse_m, 4) +
              " m) but predicts the tape " + "worse (held-out landing-distance RMS error " +
              detail::fmt_g(c.cv_tape_rmse_m, 4) + " m vs " +
              detail::fmt_g(r.nominal_fit.cv_tape_rmse_m, 4) + " m for the nominal model)"
       << "; the tape is a separate instrument, so that model is not accepted.";
  }
  const std::vector<std::string> blocking =
      detail::blocking_checks(r.data_checks_corrected, r.release_camera_suspect);
  if (!blocking.empty())
    ex << " The data check" << (blocking.size() > 1 ? "s " : " ") << join(blocking, ", ")
       << (blocking.size() > 1 ? " still fail" : " still fails")
       << " and no instrument term of the library explains "
       << (blocking.size() > 1 ? "them" : "it")
       << ": check the field camera (frame rate, calibration, synchronisation) before reading any "
          "physics into the "
          "residual.";
  if (r.final_fit.rms_normalised > kUnexplained) {
    ex << " A residual remains (normalised RMS " << r.final_fit.rms_normalised << " > "
       << kUnexplained << "): an effect outside the candidate library may be present.";
    if (r.discrepancy_wins)
      ex << " A smooth correction of the moment coefficient over alpha, fitted by the same "
            "trajectory matching, "
            "predicts held-out throws better (cross-validated RMS "
         << detail::fmt_g(r.discrepancy.library_cv_rmse_m, 4) << " m -> "
         << detail::fmt_g(r.discrepancy.cv_rmse_m, 4) << " m): " << discrepancy_words(r.discrepancy)
         << (r.options.report_dir.empty() ? "." : "; the corrected table is corrected_aero.csv.");
    else
      ex << (r.options.discrepancy
                 ? " The nonparametric dCm(alpha) correction does not predict held-out "
                   "throws better."
                 : "")
         << " See the residual figures and the evidence table (correlation of the residual force "
            "and moment with "
            "each term's signature).";
    ex << residual_concentration_words(r.final_throws, r.context.noise);
  }
}

}  // namespace

std::string analysis_words(const AnalysisResult& r) {
  std::ostringstream ex;
  ex.precision(3);
  baseline_words(ex, r);
  const std::vector<const DataCheck*> failed = failed_checks_words(ex, r);
  if (r.release_camera_suspect) release_camera_words(ex, r);
  if (r.selected_terms.empty()) {
    nothing_selected_words(ex, r, !failed.empty());
  } else {
    for (size_t q = 0; q < r.selected_terms.size(); ++q) {
      const SelectedTerm& term = r.selected_terms[q];
      if (is_instrument_name(term.name))
        instrument_term_words(ex, r.context, term, q);
      else
        physics_term_words(ex, r, term, q);
    }
    selected_summary_words(ex, r);
  }
  caveat_words(ex, r);
  return ex.str();
}

}  // namespace turbojav
