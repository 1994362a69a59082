#pragma once
// The checks of a period as files (docs/api.md "Checks"): CSV (UTF-8 with
// BOM, CRLF, text cells neutralised against formula injection) and an .xlsx
// workbook (libxlsxwriter): sheet 命中明细 (every hit) and sheet 司机项点统计
// (fired trips and hits per driver and item), Chinese headers.
#include <string>

#include "service/store/checks_store.h"

namespace ltd::http {

std::string checks_csv(store::Connection& db, const store::Period& period);
// Throws std::runtime_error when the workbook cannot be written.
std::string checks_xlsx(store::Connection& db, const store::Period& period);

}  // namespace ltd::http
