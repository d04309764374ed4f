// status.hpp: the one status family. Its names are what the CLI JSON and Python print and what
// scripts compare, so they are pinned here exactly, with the inverse and usable().
#include <string>
#include <vector>

#include "catch.hpp"
#include "turbojav/status.hpp"

using namespace turbojav;

namespace {
struct Named {
  Status status;
  const char* name;
  bool usable;
};
// Every value of the enum, in declaration order (a new value must be added here).
const std::vector<Named> kAll = {
    {Status::kOk, "ok", true},
    {Status::kLanded, "landed", true},
    {Status::kTimeLimit, "time_limit", false},
    {Status::kConverged, "converged", true},
    {Status::kNotConverged, "not_converged", false},
    {Status::kWarnings, "warnings", true},
    {Status::kPartial, "partial", true},
    {Status::kNotFound, "not_found", false},
    {Status::kStartsDisagree, "starts_disagree", false},
    {Status::kFailed, "failed", false},
    {Status::kNothingMissing, "nothing_missing", true},
    {Status::kExplained, "explained", true},
    {Status::kUnexplained, "unexplained", false},
    {Status::kCheckFailed, "check_failed", false},
};
}  // namespace

TEST_CASE("status: to_string gives the stable names, status_from_string inverts it", "[unit]") {
  for (const Named& n : kAll) {
    INFO("status " << static_cast<int>(n.status));
    REQUIRE(std::string(to_string(n.status)) == n.name);
    Status back = Status::kFailed;
    REQUIRE(status_from_string(n.name, back));
    REQUIRE(back == n.status);
    REQUIRE(usable(n.status) == n.usable);
  }
  // The last enumerator is the last entry: the table covers the whole enum.
  REQUIRE(static_cast<int>(kAll.back().status) == static_cast<int>(kAll.size()) - 1);
  Status untouched = Status::kOk;
  REQUIRE_FALSE(status_from_string("OK", untouched));  // case matters: scripts compare exactly
  REQUIRE_FALSE(status_from_string("", untouched));
  REQUIRE(untouched == Status::kOk);
}
