#pragma once
// RowView (the streamed row) -> analysis::RecordRow (the materialised one), shared by
// parse_lkj and decode_lkj_binary.
#include "ingest/lkj_parser.h"

namespace ltd::ingest {

// Fills `out` (a fresh analysis::RecordRow) from a streamed row: texts copied, km post as written.
void fill_record_row(const RowView& v, analysis::RecordRow& out);

}  // namespace ltd::ingest
