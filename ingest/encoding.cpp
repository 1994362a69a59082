#include "ingest/encoding.h"

#include <iconv.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>

#include "ingest/csv.h"
#include "ingest/lkj_parser.h"

namespace ltd::ingest {
namespace {

constexpr std::string_view kBom = "\xEF\xBB\xBF";

std::int64_t line_of(std::string_view bytes, std::size_t offset) {
  return 1 + std::count(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(offset), '\n');
}

std::string hex_byte(unsigned char c) {
  static const char* digits = "0123456789ABCDEF";
  return std::string("0x") + digits[c >> 4] + digits[c & 15];
}

// The table cell holding byte `offset` of the raw export: 1-based column and its
// header name (when the header is valid UTF-8), or column 0 when the byte is in the
// preamble or the header line. Works on the raw bytes: ',', tab, '"', '=', '#' and
// '\n' are single bytes in UTF-8 and never GB18030 trail bytes.
std::pair<std::int64_t, std::string> cell_of_byte(std::string_view bytes, std::size_t offset) {
  std::size_t pos = bytes.substr(0, 3) == kBom ? 3 : 0;
  while (pos < bytes.size()) {  // preamble lines, as read_preamble (lkj_parser.cpp)
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) eol = bytes.size();
    const std::string_view l = trim_ws(bytes.substr(pos, eol - pos));
    const std::size_t eq = l.find('=');
    const bool kv = eq != std::string_view::npos && eq > 0 &&
                    l.substr(0, eq).find_first_of(",\t\"") == std::string_view::npos;
    if (!l.empty() && !kv && l.front() != '#') break;
    pos = eol + 1;
  }
  std::size_t header_end = bytes.find('\n', pos);
  if (header_end == std::string_view::npos) header_end = bytes.size();
  if (offset <= header_end) return {0, ""};
  const std::string_view header = bytes.substr(pos, header_end - pos);
  const char sep = detect_separator(header);
  if (sep == 0) return {0, ""};
  std::int64_t field = 0;
  bool quoted = false;
  for (std::size_t i = header_end + 1; i < offset; ++i) {
    const char c = bytes[i];
    if (c == '"') {
      quoted = !quoted;
    } else if (!quoted && c == sep) {
      ++field;
    } else if (!quoted && c == '\n') {
      field = 0;
    }
  }
  std::string name;
  std::int64_t k = 0;
  std::size_t b = 0;
  for (std::size_t i = 0; i <= header.size(); ++i) {
    if (i == header.size() || header[i] == sep) {
      if (k++ == field) {
        std::string_view n = trim_ws(header.substr(b, i - b));
        if (n.size() >= 2 && n.front() == '"' && n.back() == '"') n = n.substr(1, n.size() - 2);
        if (find_invalid_utf8(n) == std::string_view::npos) name = std::string(n);
        break;
      }
      b = i + 1;
    }
  }
  return {field + 1, name};
}

[[noreturn]] void fail_at(const std::string& file, std::string_view bytes, std::size_t offset,
                          const std::string& what) {
  const auto c = static_cast<unsigned char>(bytes[offset]);
  auto [column, name] = cell_of_byte(bytes, offset);
  throw ParseError(file, line_of(bytes, offset), column, std::move(name),
                   what + " (byte " + hex_byte(c) + " at offset " + std::to_string(offset) + ")");
}

}  // namespace

std::size_t find_invalid_utf8(std::string_view s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    // ASCII fast path, 8 bytes at a time.
    if (i + 8 <= n) {
      std::uint64_t w;
      std::memcpy(&w, p + i, 8);
      if ((w & 0x8080808080808080ULL) == 0) {
        i += 8;
        continue;
      }
    }
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // overlong
      if (c == 0xED) hi = 0x9F;  // surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;  // overlong
      if (c == 0xF4) hi = 0x8F;  // > U+10FFFF
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (p[i + 1] < lo || p[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k) {
      if (p[i + k] < 0x80 || p[i + k] > 0xBF) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

bool gb18030_to_utf8(std::string_view in, std::string* out, std::size_t* bad_offset) {
  iconv_t cd = iconv_open("UTF-8", "GB18030");
  if (cd == reinterpret_cast<iconv_t>(-1)) {
    *bad_offset = 0;
    return false;
  }
  // GB18030 -> UTF-8 grows at most 3/2 (2-byte -> 3-byte); one pass normally suffices.
  out->resize(in.size() + in.size() / 2 + 16);
  char* src = const_cast<char*>(in.data());
  std::size_t src_left = in.size();
  std::size_t used = 0;
  bool ok = true;
  while (src_left > 0) {
    char* dst = out->data() + used;
    std::size_t dst_left = out->size() - used;
    const std::size_t r = iconv(cd, &src, &src_left, &dst, &dst_left);
    used = out->size() - dst_left;
    if (r != static_cast<std::size_t>(-1)) break;
    if (errno == E2BIG) {
      out->resize(out->size() * 2);
      continue;
    }
    ok = false;  // EILSEQ (invalid) or EINVAL (truncated at the end)
    *bad_offset = static_cast<std::size_t>(src - in.data());
    break;
  }
  iconv_close(cd);
  out->resize(used);
  return ok;
}

DecodedText decode_export(std::string_view bytes, std::string_view option,
                          const std::string& file) {
  if (option != "auto" && option != "utf-8" && option != "gbk" && option != "gb18030") {
    throw ParseError(file, 0, 0, "encoding",
                     "unknown encoding option '" + std::string(option) +
                         "' (expected auto, utf-8, gbk or gb18030)");
  }
  if (const void* nul = std::memchr(bytes.data(), 0, bytes.size())) {
    const auto off = static_cast<std::size_t>(static_cast<const char*>(nul) - bytes.data());
    fail_at(file, bytes, off, "binary data: NUL byte, not a text export");
  }
  DecodedText d;
  std::size_t bad_utf8 = std::string_view::npos;
  if (option != "gbk" && option != "gb18030") {
    const bool bom = bytes.substr(0, 3) == kBom;
    const std::size_t bad = bad_utf8 = find_invalid_utf8(bytes);
    if (bad == std::string_view::npos) {
      d.encoding = bom ? "utf-8-bom" : "utf-8";
      d.skip = bom ? 3 : 0;
      return d;
    }
    if (option == "utf-8") fail_at(file, bytes, bad, "invalid UTF-8");
  }
  std::size_t bad = 0;
  if (!gb18030_to_utf8(bytes, &d.storage, &bad)) {
    if (bad >= bytes.size()) bad = bytes.size() - 1;
    // Neither: blame the encoding that read further (a UTF-8 export with one bad
    // byte fails GB18030 wherever its multi-byte text stops pairing up).
    if (bad_utf8 != std::string_view::npos && bad_utf8 > bad) bad = bad_utf8;
    fail_at(file, bytes, bad,
            option == "auto" ? "neither valid UTF-8 nor GB18030 text" : "invalid GB18030/GBK");
  }
  d.encoding = "gb18030";
  d.converted = true;
  return d;
}

}  // namespace ltd::ingest
