// read_javelin_readme (io.hpp): Table 1 of a campaign README read with its units, or a DataError
// naming file and line; never a number read in the wrong unit.
#include <fstream>
#include <string>

#include "catch.hpp"
#include "temp_dir.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

using namespace turbojav;

namespace {

// Unit conversions are exact decimal shifts: a few ulps of rounding at most.
constexpr double kConversionRel = 1e-12;

std::string write_readme(const test::TempDir& dir, const std::string& rows) {
  const std::string p = dir / "README.md";
  std::ofstream(p) << "# campaign\n\n## Javelin\n\n| quantity | value |\n| --- | --- |\n"
                   << rows
                   << "\n## Files\n\n| file | content |\n| --- | --- |\n| `throws.csv` | tape |\n";
  return p;
}

const std::string kSiRows =
    "| length l | 0.696 m |\n| mass m | 0.307 kg |\n| diameter d | 0.0372 m |\n"
    "| reference cross-section S | 0.00109 m^2 |\n| centre of mass from the tip | 0.376 m |\n"
    "| pitch moment of inertia about the centre of mass | 0.0134 kg m^2 |\n";

// The DataError's message of f(), "" if it does not throw one.
template <class F>
std::string data_error(F f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

void require_table1(const JavelinModel& j) {
  REQUIRE_THAT(j.length_m, WithinRel(0.696, kConversionRel));
  REQUIRE_THAT(j.mass_kg, WithinRel(0.307, kConversionRel));
  REQUIRE_THAT(j.diameter_m, WithinRel(0.0372, kConversionRel));
  REQUIRE_THAT(j.area_m2, WithinRel(0.00109, kConversionRel));
  REQUIRE_THAT(j.com_from_tip_m, WithinRel(0.376, kConversionRel));
  REQUIRE_THAT(j.inertia_kgm2, WithinRel(0.0134, kConversionRel));
}

}  // namespace

TEST_CASE("javelin_readme: the bundled campaign README gives Table 1", "[unit]") {
  const auto t = read_javelin_readme(test::data_dir() + "/campaign/README.md");
  REQUIRE(t.has_value());
  // The inertia row names "the centre of mass" too: it must not be read as com_from_tip_m.
  require_table1(t->javelin);
  REQUIRE(t->first_line > 0);
  REQUIRE(t->last_line == t->first_line + 5);
  REQUIRE(t->warning().find("javelin.json") != std::string::npos);
}

TEST_CASE("javelin_readme: units are converted to SI", "[unit]") {
  test::TempDir d;
  SECTION("g, mm, cm^2, cm, g cm^2") {
    const auto p =
        write_readme(d,
                     "| length l | 696 mm |\n| mass m | 307 g |\n| diameter d | 3.72 cm |\n"
                     "| reference cross-section S | 10.9 cm^2 |\n"
                     "| centre of mass from the tip | 37.6 cm |\n"
                     "| pitch moment of inertia | 134000 g cm^2 |\n");
    require_table1(read_javelin_readme(p)->javelin);
  }
  SECTION("superscripts, middle dots, mm^2, kg mm^2, no space") {
    const auto p = write_readme(d,
                                "| length | 0.696m |\n| mass | 0.307 kg |\n| diameter | 37.2 mm |\n"
                                "| reference cross-section | 1090 mm\xC2\xB2 |\n"
                                "| centre of mass from the tip | 376 mm |\n"
                                "| moment of inertia | 13400 kg\xC2\xB7mm\xC2\xB2 |\n");
    require_table1(read_javelin_readme(p)->javelin);
  }
  SECTION("SI as written in data/campaign") {
    require_table1(read_javelin_readme(write_readme(d, kSiRows))->javelin);
  }
}

TEST_CASE("javelin_readme: bad tables fail naming file and line", "[unit]") {
  test::TempDir d;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string rows = kSiRows;
    rows.replace(rows.find(from), from.size(), to);
    return write_readme(d, rows);
  };
  // Table rows start at line 7 of write_readme's file (mass is line 8, inertia line 12).
  SECTION("a mass in metres") {
    const auto p = with("0.307 kg", "0.307 m");
    const auto msg = data_error([&] { read_javelin_readme(p); });
    REQUIRE(msg.find(p + ":8:") == 0);
    REQUIRE(msg.find("is not a mass") != std::string::npos);
  }
  SECTION("no unit") {
    const auto p = with("0.307 kg", "307");
    REQUIRE(data_error([&] { read_javelin_readme(p); }).find(p + ":8: mass = '307': no unit") == 0);
  }
  SECTION("an unknown unit") {
    const auto p = with("0.0134 kg m^2", "0.0318 lb ft^2");
    const auto msg = data_error([&] { read_javelin_readme(p); });
    REQUIRE(msg.find(p + ":12:") == 0);
    REQUIRE(msg.find("unknown unit 'lb ft^2'") != std::string::npos);
  }
  SECTION("text for a value") {
    const auto p = with("0.696 m", "about 0.7 m");
    REQUIRE(data_error([&] { read_javelin_readme(p); }).find(p + ":7:") == 0);
  }
  SECTION("a quantity missing") {
    const auto p = with("| diameter d | 0.0372 m |\n", "");
    const auto msg = data_error([&] { read_javelin_readme(p); });
    REQUIRE(msg.find(p + ":7:") == 0);
    REQUIRE(msg.find("lacks diameter") != std::string::npos);
  }
  SECTION("a quantity twice") {
    const auto p = with("| diameter d | 0.0372 m |\n", "| mass | 0.307 kg |\n");
    REQUIRE(data_error([&] { read_javelin_readme(p); }).find("mass given twice (also line 8)") !=
            std::string::npos);
  }
  SECTION("a javelin that is not physical") {
    const auto p = with("0.376 m", "0.9 m");  // centre of mass beyond the tail
    REQUIRE(data_error([&] { read_javelin_readme(p); }).find("com_from_tip_m") !=
            std::string::npos);
  }
}

TEST_CASE("javelin_readme: no file or no javelin table is no table", "[unit]") {
  test::TempDir d;
  REQUIRE_FALSE(read_javelin_readme(d / "missing.md").has_value());
  const std::string p = d / "README.md";
  std::ofstream(p)
      << "# Synthetic campaign\n\n| file | content |\n| --- | --- |\n| `a.csv` | x |\n";
  REQUIRE_FALSE(read_javelin_readme(p).has_value());
}
