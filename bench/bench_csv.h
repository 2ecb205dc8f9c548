// The CSV of envmap-bench: one row per measured cell, every row with every column (empty where a
// column does not apply to the row's kind). The columns and their meaning are listed in kColumns and
// documented in bench/README.md; tests/bench checks the header against this list.
#pragma once

#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"

namespace envmap::bench {

// Column names, in file order.
std::span<const std::string_view> csv_columns();

class CsvRow {
 public:
  // Values of unknown columns are a programming error (asserted). Non-finite doubles are written
  // empty, except +inf, which is written "inf" (a PSNR of identical images).
  CsvRow& set(std::string_view column, std::string value);
  CsvRow& set(std::string_view column, double value);
  CsvRow& set_int(std::string_view column, long long value);
  std::string get(std::string_view column) const;    // "" when unset
  double get_double(std::string_view column) const;  // NaN when unset or not a number

 private:
  std::map<std::string, std::string, std::less<>> values_;
};

// Writes the header and the rows; fields holding a comma or a quote are quoted.
Status write_csv(const std::string& path, const std::vector<CsvRow>& rows);

}  // namespace envmap::bench
