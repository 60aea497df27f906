// The rows of a calibration journal checked as strictly as a file a user wrote (the journal is
// what a resumed calibration trusts and what a posterior reweights): every number finite and in
// its range, the counts positive, the point inside the problem's bounds, the flags 0 or 1. A
// row that breaks a rule is refused, naming the file, the row and the column, never dropped:
// the journal is only ever replaced whole (io::TableFile), so a bad row means the file was
// edited or damaged after it was written, or a writer bug, and either needs a person's look.
#pragma once

#include <string>

#include "calibrate/problem/parameters.h"
#include "io/table_file.h"

namespace cal {

// Throws io::TableDamaged naming the path, the row, the column, the value and the allowed range
// for the first row of `table` (a journal of JournalFile::spec) that breaks a rule.
void check_journal_rows(const io::TableFile& table, const ParameterSpace& space);

}  // namespace cal
