#pragma once
// .xls (BIFF8, the vendor ground software's sheet export) -> the same text table the
// parser reads: the first worksheet, one line per sheet row, cells separated by TAB.
// Read with Debian's libfreexl. See docs/lkj-format.md "xls".
#include <string>
#include <string_view>

namespace ltd::ingest {

// True when `bytes` start with the OLE2 compound-file magic D0 CF 11 E0 A1 B1 1A E1.
bool is_xls(std::string_view bytes);

// The first worksheet as UTF-8 TAB-separated text: sheet row r (0-based) is line r + 1
// (a cell holding a line break or a tab is quoted, as in CSV). Cells: text as is;
// integers, and doubles with no fraction, without ".0"; other doubles in the shortest
// form that reads back the same (12.345); time-of-day cells "HH:MM:SS", date cells
// "YYYY-MM-DD", date-time cells "YYYY-MM-DD HH:MM:SS"; empty cells empty. Throws
// ParseError (file `file`, line 0) when the workbook cannot be read.
std::string xls_to_table(std::string_view bytes, const std::string& file);

}  // namespace ltd::ingest
