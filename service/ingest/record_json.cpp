#include "service/ingest/record_json.h"

#include <cstdio>

namespace ltd::ingest {

void append_json_string(std::string& out, std::string_view s) {
  out.push_back('"');
  for (char ch : s) {
    auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out.push_back(ch);
        }
    }
  }
  out.push_back('"');
}

std::string pairs_json(const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::string out = "[";
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (i) out.push_back(',');
    out.push_back('[');
    append_json_string(out, pairs[i].first);
    out.push_back(',');
    append_json_string(out, pairs[i].second);
    out.push_back(']');
  }
  out.push_back(']');
  return out;
}

void extra_json(std::string& out,
                std::span<const std::pair<std::string_view, std::string_view>> extra) {
  out.clear();
  out.push_back('{');
  for (std::size_t i = 0; i < extra.size(); ++i) {
    int before = 0;
    for (std::size_t j = 0; j < i; ++j) before += extra[j].first == extra[i].first;
    if (out.size() > 1) out.push_back(',');
    if (before == 0) {
      append_json_string(out, extra[i].first);
    } else {
      append_json_string(out, std::string(extra[i].first) + "#" + std::to_string(before + 1));
    }
    out.push_back(':');
    append_json_string(out, extra[i].second);
  }
  out.push_back('}');
}

std::string columns_json(const std::vector<std::string>& cols) {
  std::string out = "[";
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) out.push_back(',');
    append_json_string(out, cols[i]);
  }
  out.push_back(']');
  return out;
}

}  // namespace ltd::ingest
