#pragma once
/// @file io.hpp
/// @brief File formats at the edge of the engine: CSV tables, aero tables, javelin and air JSON,
/// atomic output (temporary file + rename) and full-precision number formatting.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "turbojav/aero_table.hpp"
#include "turbojav/atmosphere.hpp"
#include "turbojav/javelin.hpp"

namespace turbojav {

/// A numeric CSV file: header names and rows, with the 1-based file line of each row.
struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<long> lines;
  /// Index of a column. @throws DataError naming the file and the missing column
  int column(const std::string& name) const;
  bool has_column(const std::string& name) const;
  /// One column as a vector.
  std::vector<double> col(const std::string& name) const;
};

/// @brief Read a numeric CSV with a header line; every cell must parse as a finite number.
/// @param required columns that must be present
/// @throws DataError (file, line, what was expected)
CsvTable read_csv(const std::string& path, const std::vector<std::string>& required = {});

/// Aero table CSV: alpha_deg,Cd,Cl,Cm [,dCd_dlnRe,dCl_dlnRe,dCm_dlnRe,Re_ref] (other columns
/// such as Cd_std are ignored). @throws DataError
AeroTable read_aero_csv(const std::string& path);

/// javelin.json: {"length_m", "mass_kg", "diameter_m", "area_m2", "com_from_tip_m",
/// "inertia_kgm2"}; missing keys keep Table 1 values. @throws DataError
JavelinModel read_javelin_json(const std::string& path);

/// Table 1 of a campaign README, read with its units (read_javelin_readme()).
struct JavelinReadme {
  JavelinModel javelin;  ///< in SI (converted from the table's units)
  std::string path;      ///< the README
  long first_line = 0;   ///< 1-based lines of the first and last row read
  long last_line = 0;
  /// "javelin from <path>:<first>-<last> (Table 1 of the README): a campaign's javelin.json
  /// is preferred ..." (callers print it: the table is read as a fallback).
  std::string warning() const;
};

/// @brief The javelin of a campaign README's Markdown table: the rows `| quantity | value unit |`
/// whose quantity names one of length, mass, diameter, reference cross-section (area),
/// centre of mass from the tip, (pitch moment of) inertia. Units are read and converted:
/// length mm/cm/m, mass g/kg, area mm^2/cm^2/m^2, inertia kg m^2, g cm^2, kg cm^2, g mm^2,
/// kg mm^2 (also written m2, m², kg·m²); a unit of the wrong dimension, an unknown or missing
/// unit is an error, never read as SI.
/// @return std::nullopt if the file does not exist or no row names one of the quantities
/// @throws DataError naming the file and line: unreadable value or unit, a quantity given
/// twice, a table missing some of the six, or a javelin that fails JavelinModel::validate()
std::optional<JavelinReadme> read_javelin_readme(const std::string& path);

/// field_conditions.json: {"temperature_C", "pressure_Pa"}. @throws DataError
Air read_air_json(const std::string& path);

/// The bundled data folder: data_dir() (data_dir.hpp: set_data_dir(), $TURBOJAV_DATA_DIR, an
/// installed tree's share/turbojav/data, the source tree's data/). Kept for existing callers.
std::string default_data_dir();
/// The project's default aero table (data/aero_coefficients.csv).
AeroTable default_aero_table();
/// Table 1 unless data/javelin.json says otherwise.
JavelinModel default_javelin();

/// Write content to path through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file. @throws DataError if it cannot be written
void write_file_atomic(const std::string& path, const std::string& content);

/// Shortest text that reads back to the same double (17 significant digits at most).
std::string format_double(double v);

}  // namespace turbojav
