// Campaign folder reader: throws.csv, field_conditions.json, the two camera folders.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "turbojav/campaign.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {
namespace fs = std::filesystem;

void CampaignReadOptions::validate() const {
  detail::require(min_release_samples >= 2, "CampaignReadOptions::min_release_samples",
                  static_cast<double>(min_release_samples), ">= 2");
  detail::require(min_flight_samples >= 2, "CampaignReadOptions::min_flight_samples",
                  static_cast<double>(min_flight_samples), ">= 2");
  detail::require(std::isfinite(max_gap_factor) && max_gap_factor > 1.0,
                  "CampaignReadOptions::max_gap_factor", max_gap_factor, "> 1");
  detail::require(std::isfinite(report_gap_factor) && report_gap_factor > 1.0 &&
                      report_gap_factor <= max_gap_factor,
                  "CampaignReadOptions::report_gap_factor", report_gap_factor,
                  "1 < report_gap_factor <= max_gap_factor");
}

std::string campaign_track_path(const std::string& dir, const std::string& camera, int id) {
  char name[32];
  std::snprintf(name, sizeof name, "throw_%02d.csv", id);
  return (fs::path(dir) / "tracks" / camera / name).string();
}

namespace {

/// throw_<digits>.csv -> id, else -1.
int track_file_id(const std::string& name) {
  const std::string pre = "throw_", suf = ".csv";
  if (name.size() <= pre.size() + suf.size() || name.compare(0, pre.size(), pre) != 0 ||
      name.compare(name.size() - suf.size(), suf.size(), suf) != 0)
    return -1;
  const std::string digits = name.substr(pre.size(), name.size() - pre.size() - suf.size());
  if (digits.empty() || digits.size() > 6) return -1;
  for (char c : digits)
    if (c < '0' || c > '9') return -1;
  return std::stoi(digits);
}

/// id -> file of one camera folder. @throws DataError on a duplicated id
std::map<int, std::string> list_tracks(const fs::path& folder) {
  std::map<int, std::string> out;
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw DataError(folder.string(), 0, "missing folder (expected track files throw_NN.csv)");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    const int id = track_file_id(p.filename().string());
    if (id < 0) continue;  // README, plots, ... : not a track
    auto [it, fresh] = out.emplace(id, p.string());
    if (!fresh)
      throw DataError(
          p.string(), 0,
          "throw id " + std::to_string(id) + " has two track files here (also " + it->second + ")");
  }
  return out;
}

std::string fmt(double v) { return format_double(v); }

/// Read one track and apply the campaign's checks; returns the warning text of small holes.
Track read_checked_track(const std::string& path, size_t min_samples, const CampaignReadOptions& o,
                         std::vector<std::string>& notes) {
  Track t = read_track_csv(path, min_samples);
  const auto big = find_track_gaps(t, o.max_gap_factor);
  if (!big.empty()) {
    const TrackGap& g = big.front();
    std::ostringstream os;
    os << "gap in the time stamps: step from t_s = " << fmt(g.t_before_s) << " to "
       << fmt(g.t_after_s) << " is " << fmt(std::round(g.ratio * 10) / 10) << " x the median step "
       << fmt(median_time_step(t)) << " s (limit " << fmt(o.max_gap_factor) << " x; " << big.size()
       << " such gap(s))";
    throw DataError(path, 0, os.str());
  }
  for (const auto& g : find_track_gaps(t, o.report_gap_factor)) {
    std::ostringstream os;
    os << path << ": about " << std::lround(g.ratio - 1.0)
       << " frame(s) missing between t_s = " << fmt(g.t_before_s) << " and " << fmt(g.t_after_s)
       << " (kept)";
    notes.push_back(os.str());
  }
  return t;
}

}  // namespace

Campaign read_campaign(const std::string& dir, bool skip_bad) {
  CampaignReadOptions o;
  o.skip_bad = skip_bad;
  return read_campaign(dir, o);
}

Campaign read_campaign(const std::string& dir, const CampaignReadOptions& o) {
  o.validate();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw DataError(dir, 0, "not a campaign folder (no such directory)");
  Campaign c;
  c.dir = dir;
  const fs::path root(dir);

  c.wind_tunnel_csv = (root / "wind_tunnel.csv").string();
  if (!fs::is_regular_file(c.wind_tunnel_csv, ec))
    throw DataError(c.wind_tunnel_csv, 0, "missing file (the campaign's wind-tunnel data)");
  c.field_air = read_air_json((root / "field_conditions.json").string());

  // throws.csv
  const std::string throws_path = (root / "throws.csv").string();
  const CsvTable t = read_csv(throws_path, {"throw_id", "landing_distance_m"});
  const int cid = t.column("throw_id"), cdist = t.column("landing_distance_m");
  std::map<int, std::pair<double, long>> tape;  // id -> (distance, line)
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const double idv = t.rows[i][cid], d = t.rows[i][cdist];
    if (idv != std::floor(idv) || idv < 1 || idv > 999999)
      throw DataError(throws_path, t.lines[i],
                      "throw_id = " + fmt(idv) + ", need a positive whole number");
    const int id = static_cast<int>(idv);
    if (!(d > 0.0))
      throw DataError(throws_path, t.lines[i],
                      "landing_distance_m = " + fmt(d) + ", need a positive distance");
    if (tape.count(id))
      throw DataError(
          throws_path, t.lines[i],
          "throw_id " + std::to_string(id) + " repeats line " + std::to_string(tape[id].second));
    tape[id] = {d, t.lines[i]};
  }

  const auto rel = list_tracks(root / "tracks" / "release");
  const auto fli = list_tracks(root / "tracks" / "flight");

  auto bad = [&](const std::string& file, long line, const std::string& what) {
    if (!o.skip_bad) throw DataError(file, line, what);
    c.warnings.push_back(DataError(file, line, what).what() + std::string(" -- skipped"));
  };

  // Tracks whose id is not a throw.
  for (const auto* m : {&rel, &fli})
    for (const auto& [id, path] : *m)
      if (!tape.count(id))
        bad(path, 0,
            "track of throw id " + std::to_string(id) + ", which is not in " + throws_path);

  for (const auto& [id, dl] : tape) {
    const auto ri = rel.find(id), fi = fli.find(id);
    if (ri == rel.end() || fi == fli.end()) {
      std::string missing = ri == rel.end() ? campaign_track_path(dir, "release", id) : "";
      if (fi == fli.end())
        missing += (missing.empty() ? "" : " and ") + campaign_track_path(dir, "flight", id);
      bad(throws_path, dl.second,
          "throw_id " + std::to_string(id) + " has no track file (missing " + missing + ")");
      continue;
    }
    Throw th;
    th.id = id;
    th.landing_distance_m = dl.first;
    std::vector<std::string> notes;
    try {
      th.release_track = read_checked_track(ri->second, o.min_release_samples, o, notes);
      th.flight_track = read_checked_track(fi->second, o.min_flight_samples, o, notes);
    } catch (const DataError& e) {
      if (!o.skip_bad) throw;
      c.warnings.push_back(std::string(e.what()) + " -- throw " + std::to_string(id) + " skipped");
      continue;
    }
    c.warnings.insert(c.warnings.end(), notes.begin(), notes.end());
    c.throws.push_back(std::move(th));
  }
  if (c.throws.empty())
    throw DataError(throws_path, 0,
                    "no usable throw in the campaign" +
                        std::string(c.warnings.empty() ? "" : " (" + c.warnings.front() + ")"));
  return c;
}

}  // namespace turbojav
