#include "io/errors.h"

#include "dem/params.h"
#include "io/output_lock.h"
#include "io/schema.h"
#include "io/table_file.h"

namespace io {

bool is_bad_input(const std::exception& e) {
  return dynamic_cast<const ConfigError*>(&e) || dynamic_cast<const dem::ParameterError*>(&e) ||
         dynamic_cast<const TableMismatch*>(&e) || dynamic_cast<const OutputBusy*>(&e);
}

}  // namespace io
