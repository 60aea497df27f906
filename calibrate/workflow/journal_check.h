// The rows of a calibration journal checked as strictly as a file a user wrote (the journal is
// what a resumed calibration trusts and what a posterior reweights): every number finite and in
// its range, the counts positive, the point inside the problem's bounds, the flags 0 or 1. A
// row that breaks a rule is refused, naming the file, the row and the column, never dropped:
// the journal is only ever replaced whole (io::TableFile), so a bad row means the file was
// edited or damaged after it was written, or a writer bug, and either needs a person's look.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "calibrate/problem/parameters.h"
#include "io/table_file.h"

namespace cal {

// What a numeric cell of a journal may hold.
enum class CellRange {
  Positive,     // finite, > 0 (a strength parameter, alpha)
  NonNegative,  // finite, >= 0 (mu_b, times, counts of broken bonds)
  Unit,         // finite, in [0, 1] (unit-box coordinates)
  Flag,         // 0 or 1
  Count,        // integer >= 1 that fits an int (realizations)
  Index,        // integer >= 0
  FiniteOrNaN,  // finite, or NaN for "not measured" (strengths, standard errors, cv)
  Finite,       // finite (residuals and cost of an accepted row)
};

struct CellRule {
  std::string column;
  CellRange range;
  bool only_if_ok = false;  // residuals and cost mean something only for an accepted row
};

// Throws io::TableDamaged: "<what> <path>: row <row>, column '<column>': <why>", and the remedy.
[[noreturn]] void refuse_cell(const io::TableFile& t, const std::string& what, std::size_t row,
                              const std::string& column, const std::string& why);

// Every rule on every row of t (an only_if_ok rule where the row's ok_column is 1; ok_column ""
// = no such rules), then more(row) for the checks that span cells. what names the file's kind
// in the message ("calibration journal").
void check_cells(const io::TableFile& t, const std::string& what,
                 const std::vector<CellRule>& rules, const std::string& ok_column = "",
                 const std::function<void(std::size_t row)>& more = {});

// Throws io::TableDamaged naming the path, the row, the column, the value and the allowed range
// for the first row of `table` (a journal of JournalFile::spec) that breaks a rule.
void check_journal_rows(const io::TableFile& table, const ParameterSpace& space);

}  // namespace cal
