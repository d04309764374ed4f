// Campaign folder reader (campaign.hpp, track.hpp): the bundled campaign and broken copies.
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "catch.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

using namespace turbojav;
namespace fs = std::filesystem;

namespace {

std::string bundled() { return turbojav::test::data_dir() + "/campaign"; }

/// A fresh copy of the bundled campaign in a temporary folder, removed at scope end.
struct CampaignCopy {
  fs::path dir;
  explicit CampaignCopy(const std::string& tag) {
    dir = fs::temp_directory_path() /
          ("turbojav_test_campaign_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::copy(bundled(), dir, fs::copy_options::recursive);
  }
  ~CampaignCopy() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string path(const std::string& rel) const { return (dir / rel).string(); }
  std::string read(const std::string& rel) const {
    std::ifstream in(path(rel));
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  void write(const std::string& rel, const std::string& text) const {
    std::ofstream(path(rel), std::ios::trunc) << text;
  }
  /// Lines of a file (header first).
  std::vector<std::string> lines(const std::string& rel) const {
    std::vector<std::string> out;
    std::istringstream is(read(rel));
    for (std::string l; std::getline(is, l);) out.push_back(l);
    return out;
  }
  void write_lines(const std::string& rel, const std::vector<std::string>& ls) const {
    std::string s;
    for (auto& l : ls) s += l + "\n";
    write(rel, s);
  }
};

/// The message of the DataError fn throws ("" if none).
template <class F>
std::string error_of(F fn) {
  try {
    fn();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

bool any_warning(const Campaign& c, const std::string& part) {
  for (auto& w : c.warnings)
    if (has(w, part)) return true;
  return false;
}

}  // namespace

TEST_CASE("campaign: the bundled campaign reads completely", "[unit]") {
  const Campaign c = read_campaign(bundled());
  REQUIRE(c.throws.size() == 35);
  CHECK(c.warnings.empty());
  for (size_t i = 0; i < c.throws.size(); ++i) {
    const Throw& t = c.throws[i];
    CHECK(t.id == static_cast<int>(i) + 1);
    CHECK(t.landing_distance_m > 10.0);
    // README: release camera 1000 frames/s from 0 to 0.10 s -> 101 samples.
    CHECK(t.release_track.size() == 101);
    CHECK_THAT(t.release_track.t_s.front(), WithinAbs(0.0, 1e-12));
    CHECK_THAT(t.release_track.t_s.back(), WithinAbs(0.1, 1e-9));
    // Field camera 60 frames/s to the last frame before landing (~2 s flights).
    CHECK(t.flight_track.size() > 60);
    CHECK_THAT(median_time_step(t.flight_track), WithinRel(1.0 / 60.0, 1e-3));
    CHECK(t.flight_track.y_m.back() >= -0.1);
  }
  CHECK_THAT(c.field_air.temperature_C, WithinAbs(19.5, 1e-12));
  CHECK_THAT(c.field_air.pressure_Pa, WithinAbs(101150.0, 1e-9));
  CHECK(fs::exists(c.wind_tunnel_csv));
  // phi is converted to radians: throw 1's first release sample is 31.37 deg.
  CHECK_THAT(c.throws[0].release_track.phi_rad[0], WithinAbs(deg_to_rad(31.37), 1e-12));
}

TEST_CASE("campaign: a track with too few samples", "[unit]") {
  CampaignCopy cc("few");
  auto ls = cc.lines("tracks/release/throw_07.csv");
  ls.resize(4);  // header + 3 samples
  cc.write_lines("tracks/release/throw_07.csv", ls);
  const std::string e = error_of([&] { read_campaign(cc.dir.string()); });
  CHECK(has(e, "throw_07.csv"));
  CHECK(has(e, "only 3 samples"));
  const Campaign c = read_campaign(cc.dir.string(), true);
  CHECK(c.throws.size() == 34);
  CHECK(any_warning(c, "throw 7 skipped"));
}

TEST_CASE("campaign: non-increasing time names file and line", "[unit]") {
  CampaignCopy cc("time");
  auto ls = cc.lines("tracks/flight/throw_12.csv");
  std::swap(ls[10], ls[11]);  // samples 9 and 10 out of order
  cc.write_lines("tracks/flight/throw_12.csv", ls);
  const std::string e = error_of([&] { read_campaign(cc.dir.string()); });
  CHECK(has(e, "throw_12.csv:12"));
  CHECK(has(e, "strictly increasing"));
  const Campaign c = read_campaign(cc.dir.string(), true);
  CHECK(c.throws.size() == 34);
  CHECK(any_warning(c, "throw 12 skipped"));
}

TEST_CASE("campaign: a gap is an error, a dropped frame a warning", "[unit]") {
  CampaignCopy cc("gap");
  auto ls = cc.lines("tracks/flight/throw_03.csv");
  ls.erase(ls.begin() + 40, ls.begin() + 50);  // ten frames lost
  cc.write_lines("tracks/flight/throw_03.csv", ls);
  auto lr = cc.lines("tracks/release/throw_04.csv");
  lr.erase(lr.begin() + 30);  // one frame lost
  cc.write_lines("tracks/release/throw_04.csv", lr);
  const std::string e = error_of([&] { read_campaign(cc.dir.string()); });
  CHECK(has(e, "throw_03.csv"));
  CHECK(has(e, "gap"));
  const Campaign c = read_campaign(cc.dir.string(), true);
  CHECK(c.throws.size() == 34);
  CHECK(any_warning(c, "throw 3 skipped"));
  CHECK(any_warning(c, "throw_04.csv: about 1 frame(s) missing"));
  bool kept4 = false;
  for (auto& t : c.throws) kept4 = kept4 || (t.id == 4 && t.release_track.size() == 100);
  CHECK(kept4);
}

TEST_CASE("campaign: a throw id without tracks", "[unit]") {
  CampaignCopy cc("notrack");
  fs::remove(cc.path("tracks/flight/throw_20.csv"));
  const std::string e = error_of([&] { read_campaign(cc.dir.string()); });
  CHECK(has(e, "throws.csv:21"));
  CHECK(has(e, "throw_id 20 has no track file"));
  CHECK(has(e, "flight/throw_20.csv"));
  const Campaign c = read_campaign(cc.dir.string(), true);
  CHECK(c.throws.size() == 34);
  CHECK(any_warning(c, "throw_id 20 has no track file"));
  // The release track alone is also not enough: a row added without any track.
  CampaignCopy c2("extra_id");
  c2.write("throws.csv", c2.read("throws.csv") + "36,20.5\n");
  CHECK(has(error_of([&] { read_campaign(c2.dir.string()); }), "throw_id 36 has no track file"));
}

TEST_CASE("campaign: tracks without a throw id", "[unit]") {
  CampaignCopy cc("noid");
  auto ls = cc.lines("throws.csv");
  ls.pop_back();  // throw 35 no longer listed
  cc.write_lines("throws.csv", ls);
  const std::string e = error_of([&] { read_campaign(cc.dir.string()); });
  CHECK(has(e, "throw_35.csv"));
  CHECK(has(e, "not in"));
  const Campaign c = read_campaign(cc.dir.string(), true);
  CHECK(c.throws.size() == 34);
  CHECK(any_warning(c, "throw id 35"));
}

TEST_CASE("campaign: malformed files are errors even with skip_bad", "[unit]") {
  SECTION("missing field conditions") {
    CampaignCopy cc("nofield");
    fs::remove(cc.path("field_conditions.json"));
    CHECK(has(error_of([&] { read_campaign(cc.dir.string(), true); }), "field_conditions.json"));
  }
  SECTION("missing wind tunnel") {
    CampaignCopy cc("notunnel");
    fs::remove(cc.path("wind_tunnel.csv"));
    CHECK(has(error_of([&] { read_campaign(cc.dir.string(), true); }), "wind_tunnel.csv"));
  }
  SECTION("duplicate throw id") {
    CampaignCopy cc("dupid");
    cc.write("throws.csv", cc.read("throws.csv") + "5,17.0\n");
    CHECK(
        has(error_of([&] { read_campaign(cc.dir.string(), true); }), "throw_id 5 repeats line 6"));
  }
  SECTION("non-positive distance") {
    CampaignCopy cc("dist");
    auto ls = cc.lines("throws.csv");
    ls[3] = "3,-1";
    cc.write_lines("throws.csv", ls);
    CHECK(has(error_of([&] { read_campaign(cc.dir.string(), true); }), "throws.csv:4"));
  }
  SECTION("two files for one id") {
    CampaignCopy cc("dupfile");
    fs::copy_file(cc.path("tracks/flight/throw_09.csv"), cc.path("tracks/flight/throw_9.csv"));
    CHECK(has(error_of([&] { read_campaign(cc.dir.string(), true); }), "two track files"));
  }
  SECTION("text in a number field") {
    CampaignCopy cc("text");
    auto ls = cc.lines("tracks/release/throw_02.csv");
    ls[5] = "0.004000,abc,1.9,30";
    cc.write_lines("tracks/release/throw_02.csv", ls);
    const std::string e = error_of([&] { read_campaign(cc.dir.string()); });
    CHECK(has(e, "throw_02.csv:6"));
    CHECK(has(e, "x_m"));
    // skip_bad: that throw skipped, the others kept
    CHECK(read_campaign(cc.dir.string(), true).throws.size() == 34);
  }
  SECTION("no usable throw at all") {
    CampaignCopy cc("none");
    fs::remove_all(cc.path("tracks/flight"));
    fs::create_directories(cc.path("tracks/flight"));
    CHECK(has(error_of([&] { read_campaign(cc.dir.string(), true); }), "no usable throw"));
  }
  SECTION("not a folder") {
    CHECK(has(error_of([] { read_campaign("/nonexistent/turbojav/campaign"); }),
              "no such directory"));
  }
}

TEST_CASE("campaign: read options are validated", "[unit]") {
  CampaignReadOptions o;
  o.max_gap_factor = 1.0;
  CHECK_THROWS_AS(read_campaign(bundled(), o), InvalidInput);
  o = {};
  o.report_gap_factor = 10;  // above max_gap_factor
  CHECK_THROWS_AS(read_campaign(bundled(), o), InvalidInput);
}

TEST_CASE("track: csv round trip and gap finder", "[unit]") {
  Track t;
  t.source = "mem";
  for (int i = 0; i < 20; ++i) {
    if (i == 10 || i == 11 || i == 12) continue;  // three frames lost: step 4 x median
    t.t_s.push_back(i / 60.0);
    t.x_m.push_back(0.1 * i + 1e-17);
    t.y_m.push_back(2.0 - 0.01 * i);
    t.phi_rad.push_back(0.3 - 0.001 * i);
  }
  validate_track(t);
  const auto gaps = find_track_gaps(t, 3.5);
  REQUIRE(gaps.size() == 1);
  CHECK(gaps[0].index == 10);
  CHECK_THAT(gaps[0].ratio, WithinRel(4.0, 1e-9));
  CHECK(find_track_gaps(t, 4.5).empty());
  const fs::path p =
      fs::temp_directory_path() / ("turbojav_track_" + std::to_string(::getpid()) + ".csv");
  write_file_atomic(p.string(), track_csv(t));
  const Track r = read_track_csv(p.string());
  fs::remove(p);
  REQUIRE(r.size() == t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    CHECK(r.t_s[i] == t.t_s[i]);
    CHECK(r.x_m[i] == t.x_m[i]);
    // phi goes through degrees in the file: equal to the last bit or two.
    CHECK_THAT(r.phi_rad[i], WithinRel(t.phi_rad[i], 1e-15));
  }
}
