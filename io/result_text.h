// The summary `icedem run` prints on stdout, written from the output schema (io/result_fields.h):
// the fields whose row names a summary line, line by line in SummaryLine order, each line's
// fields in table order, "label value unit"; a field without a value (another scene, NaN, empty
// text) is left out. A field added to the table with a line appears here without more code.
#pragma once

#include <string>
#include <string_view>

#include "dem/result.h"
#include "io/result_fields.h"

namespace io {

// The whole summary: "compression: ok", then the lines.
std::string result_text(const dem::Result& r);

// A field's words in r's scene, and its value as the summary writes it ("" when it has none
// there or is not in the summary).
std::string_view summary_label(const ResultField& f, const dem::Result& r);
std::string summary_value(const ResultField& f, const dem::Result& r);

}  // namespace io
