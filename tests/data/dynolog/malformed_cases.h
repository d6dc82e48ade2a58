#pragma once
// The malformed-log corpus (tests/dynolog/data/malformed/): each file, where its error is
// (line and character column, 0 where there is none) and what the message must say.

namespace mvemcal::testing {

struct MalformedCase {
  const char* file;
  int line;
  int column;
  const char* message;
};

inline constexpr MalformedCase kMalformedCases[] = {
    {"bad_header_syntax.csv", 2, 27, "expected name[unit]"},
    {"celsius_under_kelvin.csv", 3, 25,
     "manifold_temperature = 27 K is implausible for an engine (expected 180 to 1600 K): did you "
     "mean degC?"},
    {"decimal_comma.csv", 4, 20, "row has 6 fields, the header has 5: the values would shift"},
    {"decimal_comma.csv", 4, 20, "a decimal comma"},
    {"comments_only.csv", 0, 0, "no header row"},
    {"duplicate_column.csv", 2, 89, "duplicate column 'time[s]'"},
    {"duplicate_quantity.csv", 2, 89, "duplicate column for engine_speed"},
    {"empty.csv", 0, 0, "empty file"},
    {"empty_cell.csv", 4, 10, "empty cell in column 'manifold_pressure[kPa]'"},
    {"header_only.csv", 2, 0, "a header but no data rows"},
    {"inf_cell.csv", 4, 20, "not a finite number"},
    {"kpa_under_pa.csv", 3, 10,
     "manifold_pressure = 45.0 Pa is implausible for an engine (expected 1 kPa to 1 MPa): did "
     "you mean kPa?"},
    {"long_row.csv", 3, 25, "row has 6 fields, the header has 5"},
    {"missing_unit.csv", 2, 9, "column 'engine_speed' has no unit"},
    {"nan_cell.csv", 4, 20, "not a finite number"},
    {"negative_flow.csv", 3, 20, "air_mass_flow = -20.5 g/s is physically impossible"},
    {"negative_pressure.csv", 6, 10, "manifold_pressure = -45.0 kPa is physically impossible"},
    {"negative_speed.csv", 3, 5, "engine_speed = -2000 rpm is physically impossible"},
    {"no_known_column.csv", 1, 1, "no column of a known quantity in the header"},
    {"non_numeric.csv", 5, 10, "'abc' in column 'manifold_pressure[kPa]' is not a number"},
    {"not_text.csv", 1, 3, "byte 0x03 in the header: this is not a text CSV file"},
    {"png_as_log.csv", 1, 1, "no column of a known quantity in the header"},
    {"short_row.csv", 4, 14, "row has 3 fields, the header has 5"},
    {"throttle_out_of_range.csv", 5, 15, "throttle_angle = 120.0 deg is physically impossible"},
    {"throttle_position_out_of_range.csv", 5, 15,
     "throttle_position = 130 % is physically impossible"},
    {"time_not_increasing.csv", 5, 1, "time 0.1 is not after the previous row's (line 4)"},
    {"typo_column.csv", 2, 9, "unknown column 'engine_sped[rpm]': did you mean engine_speed"},
    {"unknown_unit.csv", 2, 27, "unknown unit 'kPaa'"},
    {"wrong_dimension.csv", 2, 27, "is a rotational speed unit"},
};

}  // namespace mvemcal::testing
