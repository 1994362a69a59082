#include "service/http/checks_export.h"

#include <xlsxwriter.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "engine/analysis/checks.h"
#include "service/http/api_util.h"

namespace ltd::http {
namespace {

std::string item_name(const std::string& id) {
  const analysis::CheckItem* i = analysis::find_check(id);
  return i ? i->item : id;
}
std::string group_name(const std::string& id) {
  const analysis::CheckItem* i = analysis::find_check(id);
  if (!i) return "";
  for (const auto& g : analysis::check_groups())
    if (std::string(g.id) == i->group) return g.zh;
  return i->group;
}
std::string judged_text(const std::string& id) {
  const analysis::CheckItem* i = analysis::find_check(id);
  return !i || i->judged ? "判定" : "记录";
}

// One hit row as cells: kind 'n' number (or empty when NULL), 't' text.
struct Cell {
  bool number = false, empty = false;
  double n = 0;
  std::string t;
};

std::vector<Cell> hit_cells(const store::Statement& st) {
  auto num = [&](int c) {
    Cell x;
    x.number = true;
    if (st.is_null(c)) x.empty = true;
    else x.n = st.real(c);
    return x;
  };
  auto txt = [&](std::string s) {
    Cell x;
    x.t = std::move(s);
    return x;
  };
  const std::string id = st.text(5);
  return {num(0),
          txt(st.is_null(1) ? "" : st.text(1)),
          txt(st.is_null(2) ? "" : st.text(2)),
          txt(local_time(st.int64(3))),
          txt(st.is_null(4) ? "" : st.text(4)),
          txt(id),
          txt(item_name(id)),
          txt(group_name(id)),
          txt(judged_text(id)),
          num(6),
          num(7),
          num(8),
          num(9),
          num(10),
          txt(st.is_null(11) ? "" : st.text(11)),
          txt(st.text(12)),
          txt(st.text(13))};
}

const char* const kHitHeaders[] = {"趟次号", "司机号", "司机姓名", "开车时间", "车次", "项点编号",
                                   "项点", "分组", "类别", "序号", "时间(s)", "公里标(m)",
                                   "数值", "限值", "单位", "说明", "说明(英文)"};
const char* const kCountHeaders[] = {"司机号", "司机姓名", "项点编号", "项点", "分组", "类别",
                                     "触发趟数", "命中次数"};

std::string number_text(double v) {
  std::ostringstream ss;
  ss.precision(10);
  ss << v;
  return ss.str();
}

}  // namespace

std::string checks_csv(store::Connection& db, const store::Period& period) {
  std::string body = "\xEF\xBB\xBF";  // BOM: Excel opens UTF-8 correctly
  body +=
      "trip_id,driver_id,driver_name,start,train_number,check_id,item,group,kind,seq,t_s,"
      "km_post_m,value,limit,unit,message_zh,message_en\r\n";
  store::Statement st = db.prepare(store::kPeriodHitsSql);
  store::bind_period(st, period);
  while (st.step()) {
    const std::vector<Cell> cells = hit_cells(st);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (c) body += ',';
      const Cell& x = cells[c];
      if (x.number) {
        if (!x.empty) body += c == 0 || c == 9 ? std::to_string(static_cast<long long>(x.n))
                                               : number_text(x.n);
      } else {
        body += csv_text_field(x.t);
      }
    }
    body += "\r\n";
  }
  return body;
}

std::string checks_xlsx(store::Connection& db, const store::Period& period) {
  char path[] = "/tmp/ltd_checks_XXXXXX.xlsx";
  const int fd = ::mkstemps(path, 5);
  if (fd < 0) throw std::runtime_error("checks.xlsx: cannot create a temporary file");
  ::close(fd);
  struct Remove {
    const char* p;
    ~Remove() { std::remove(p); }
  } remove{path};

  lxw_workbook* wb = workbook_new(path);
  if (!wb) throw std::runtime_error("checks.xlsx: cannot open the workbook");
  lxw_format* bold = workbook_add_format(wb);
  format_set_bold(bold);
  lxw_worksheet* hits = workbook_add_worksheet(wb, "命中明细");
  lxw_worksheet* counts = workbook_add_worksheet(wb, "司机项点统计");
  for (lxw_col_t c = 0; c < sizeof kHitHeaders / sizeof *kHitHeaders; ++c)
    worksheet_write_string(hits, 0, c, kHitHeaders[c], bold);
  for (lxw_col_t c = 0; c < sizeof kCountHeaders / sizeof *kCountHeaders; ++c)
    worksheet_write_string(counts, 0, c, kCountHeaders[c], bold);
  {
    store::Statement st = db.prepare(store::kPeriodHitsSql);
    store::bind_period(st, period);
    lxw_row_t row = 1;
    while (st.step()) {
      const std::vector<Cell> cells = hit_cells(st);
      for (lxw_col_t c = 0; c < cells.size(); ++c) {
        const Cell& x = cells[c];
        if (x.number) {
          if (!x.empty) worksheet_write_number(hits, row, c, x.n, nullptr);
        } else if (!x.t.empty()) {
          // Strings are stored as text cells: a spreadsheet never evaluates them.
          worksheet_write_string(hits, row, c, x.t.c_str(), nullptr);
        }
      }
      ++row;
    }
  }
  {
    store::Statement st = db.prepare(store::kPeriodCountsSql);
    store::bind_period(st, period);
    lxw_row_t row = 1;
    while (st.step()) {
      const std::string id = st.text(2);
      worksheet_write_string(counts, row, 0, st.is_null(0) ? "" : st.text(0).c_str(), nullptr);
      if (!st.is_null(1)) worksheet_write_string(counts, row, 1, st.text(1).c_str(), nullptr);
      worksheet_write_string(counts, row, 2, id.c_str(), nullptr);
      worksheet_write_string(counts, row, 3, item_name(id).c_str(), nullptr);
      worksheet_write_string(counts, row, 4, group_name(id).c_str(), nullptr);
      worksheet_write_string(counts, row, 5, judged_text(id).c_str(), nullptr);
      worksheet_write_number(counts, row, 6, static_cast<double>(st.int64(3)), nullptr);
      worksheet_write_number(counts, row, 7, static_cast<double>(st.int64(4)), nullptr);
      ++row;
    }
  }
  const lxw_error err = workbook_close(wb);
  if (err != LXW_NO_ERROR)
    throw std::runtime_error(std::string("checks.xlsx: ") + lxw_strerror(err));
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace ltd::http
