#!/usr/bin/python3
"""Rewrites an LKJ export table (UTF-8 CSV) as the vendor software's other forms:

  /usr/bin/python3 tools/lkj_convert.py IN.csv [--xls OUT.xls] [--gbk-tab OUT.txt]
                                              [--time-of-day]

--xls      BIFF8 workbook, one sheet (Debian's python3-xlwt): 时间 cells HH:MM:SS as
           time cells (hh:mm:ss), YYYY-MM-DD HH:MM:SS as date-time cells, numbers as
           number cells (always in the measured columns; elsewhere only when the text
           is how a sheet prints the number back: not '0123', not '1.50'), the rest
           text. At most 65,535 data rows (BIFF8 sheets hold 65,536 rows).
--gbk-tab  GBK (GB18030 where GBK lacks a character), TAB-separated, CRLF.
--time-of-day  时间 "YYYY-MM-DD HH:MM:SS" written as "HH:MM:SS", as the vendor
           software writes it (the date then comes from the header, 开车日期 / 文件头,
           and midnight rolls over): the same stored times when the header has the
           date of the first row.

Used by tests/fixtures/lkj/make_layout_fixtures.py and bench/ingest_bench."""
import argparse
import csv
import datetime
import re
import sys

NUMBER = re.compile(r"^-?\d+(\.\d+)?$")
TIME = re.compile(r"^\d\d:\d\d:\d\d$")
# Columns a vendor sheet holds as numbers even when the text has trailing zeros.
NUMERIC_COLS = {"序号", "公里标", "距离", "速度", "限速", "管压", "缸压", "转速", "转速/电流",
                "缸1", "缸2", "均缸1", "均缸2", "手柄级位"}


def canonical_number(v):
    """The number when `v` is how a sheet would print it back, else None."""
    x = float(v)
    if "." not in v:
        return int(v) if str(int(v)) == v else None
    return x if repr(x) == v else None


def write_xls(path, cols, rows):
    import xlwt  # Debian: python3-xlwt

    if len(rows) > 65535:
        sys.exit("lkj_convert: %d rows do not fit in a BIFF8 sheet (65,535 max)" % len(rows))
    wb = xlwt.Workbook(encoding="utf-8")
    ws = wb.add_sheet("运行记录")
    time_style = xlwt.easyxf(num_format_str="hh:mm:ss")
    datetime_style = xlwt.easyxf(num_format_str="yyyy-mm-dd hh:mm:ss")
    for c, name in enumerate(cols):
        ws.write(0, c, name)
    for r, row in enumerate(rows, start=1):
        for c, v in enumerate(row):
            name = cols[c] if c < len(cols) else ""
            if v == "":
                continue
            if name == "时间" and TIME.match(v):
                h, m, s = map(int, v.split(":"))
                ws.write(r, c, datetime.time(h, m, s), time_style)
            elif name == "时间" and re.match(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d$", v):
                ws.write(r, c, datetime.datetime.strptime(v, "%Y-%m-%d %H:%M:%S"), datetime_style)
            elif NUMBER.match(v) and (name in NUMERIC_COLS or canonical_number(v) is not None):
                ws.write(r, c, float(v) if "." in v else int(v))
            else:
                ws.write(r, c, v)
    wb.save(path)


def text_field(v, sep):
    if any(c in v for c in (sep, '"', "\n")):
        return '"' + v.replace('"', '""') + '"'
    return v


def write_text(path, cols, rows, sep, encoding, eol):
    lines = [sep.join(text_field(c, sep) for c in cols)]
    lines += [sep.join(text_field(c, sep) for c in r) for r in rows]
    with open(path, "wb") as f:
        f.write((eol.join(lines) + eol).encode(encoding))


def write_gbk_tab(path, cols, rows):
    write_text(path, cols, rows, "\t", "gb18030", "\r\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input")
    ap.add_argument("--xls")
    ap.add_argument("--gbk-tab")
    ap.add_argument("--time-of-day", action="store_true")
    a = ap.parse_args()
    with open(a.input, encoding="utf-8-sig", newline="") as f:
        table = list(csv.reader(f))
    cols, rows = table[0], [r for r in table[1:] if r]
    if a.time_of_day and "时间" in cols:
        t = cols.index("时间")
        for r in rows:
            if len(r[t]) == 19:
                r[t] = r[t][11:]
    if a.xls:
        write_xls(a.xls, cols, rows)
    if a.gbk_tab:
        write_gbk_tab(a.gbk_tab, cols, rows)


if __name__ == "__main__":
    main()
