#pragma once
/// @file status.hpp
/// @brief The one status family of every result struct (SimResult, ReleaseEstimate,
/// AeroReduction, TrackResult, OptimizeResult, DispersionResult, RobustResult, fit and analysis
/// results), with one to_string.
///
/// Every result carries `Status status`, `std::string message` and `brief_report()` (the Ceres
/// Summary pattern). A status says how the computation ended, never why an input was refused:
/// refused inputs throw (errors.hpp). The names returned by to_string() are the strings the CLI
/// JSON and the Python bindings print (snake_case, stable: scripts compare them).
///
/// Per-area aliases keep the older spellings valid: `using SimStatus = Status;` (simulate.hpp)
/// makes `SimStatus::kLanded` the same value as `Status::kLanded`; likewise `AnalysisStatus`
/// (analyze.hpp) and `TrackStatus` (tracker.hpp).
#include <string>

namespace turbojav {

/// How a computation ended. Success values: kOk, kLanded, kConverged, kWarnings (a result that
/// is usable but whose data-quality checks failed; the messages say which), kPartial (usable
/// but incomplete, e.g. some frames lost).
enum class Status {
  kOk,              ///< "ok": finished, nothing to report
  kLanded,          ///< "landed": a flight reached the ground
  kTimeLimit,       ///< "time_limit": a flight was still airborne at SimOptions::t_max_s
  kConverged,       ///< "converged": an iterative fit met its tolerance
  kNotConverged,    ///< "not_converged": an iterative fit stopped at its iteration limit
  kWarnings,        ///< "warnings": a result with failed (non-fatal) data-quality checks
  kPartial,         ///< "partial": usable but incomplete (e.g. one end of the target unseen)
  kNotFound,        ///< "not_found": nothing to measure (e.g. no target in any frame)
  kStartsDisagree,  ///< "starts_disagree": independent starts of a search found other optima
  kFailed,          ///< "failed": no usable result (the message says why)
  kNothingMissing,  ///< "nothing_missing": analyze selected nothing; the nominal model is at the noise
  kExplained,       ///< "explained": analyze's selected terms bring the residual to the noise
  kUnexplained,     ///< "unexplained": a residual above the noise remains, or a data check fails
  kCheckFailed,     ///< "check_failed": an independent check contradicts the result (robust aim)
};

/// @brief The status as its stable snake_case name ("ok", "landed", "time_limit", ...).
inline const char* to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kLanded:
      return "landed";
    case Status::kTimeLimit:
      return "time_limit";
    case Status::kConverged:
      return "converged";
    case Status::kNotConverged:
      return "not_converged";
    case Status::kWarnings:
      return "warnings";
    case Status::kPartial:
      return "partial";
    case Status::kNotFound:
      return "not_found";
    case Status::kStartsDisagree:
      return "starts_disagree";
    case Status::kFailed:
      return "failed";
    case Status::kNothingMissing:
      return "nothing_missing";
    case Status::kExplained:
      return "explained";
    case Status::kUnexplained:
      return "unexplained";
    case Status::kCheckFailed:
      return "check_failed";
  }
  return "unknown";
}

/// @brief True for the statuses whose result can be used as it is (ok, landed, converged,
/// warnings, partial, nothing_missing, explained); false for time_limit, not_converged,
/// not_found, starts_disagree, failed, unexplained, check_failed.
inline bool usable(Status s) {
  return s == Status::kOk || s == Status::kLanded || s == Status::kConverged ||
         s == Status::kWarnings || s == Status::kPartial || s == Status::kNothingMissing ||
         s == Status::kExplained;
}

/// @brief The name back to the status (the inverse of to_string).
/// @return false if the name is none of to_string()'s
inline bool status_from_string(const std::string& name, Status& out) {
  for (Status s : {Status::kOk, Status::kLanded, Status::kTimeLimit, Status::kConverged,
                   Status::kNotConverged, Status::kWarnings, Status::kPartial, Status::kNotFound,
                   Status::kStartsDisagree, Status::kFailed, Status::kNothingMissing,
                   Status::kExplained, Status::kUnexplained, Status::kCheckFailed})
    if (name == to_string(s)) {
      out = s;
      return true;
    }
  return false;
}

}  // namespace turbojav
