#include "ingest/loco_types.h"

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>
#include <vector>

#include "embedded.h"

namespace ltd::ingest {
namespace {

struct Table {
  std::vector<std::pair<std::string, std::string>> aliases, prefixes;  // normalised keys
};

// Full-width ASCII (U+FF01..U+FF5E) -> ASCII, ASCII upper-cased, spaces, '-' and
// U+3000 dropped, a trailing 型 dropped.
std::string normalise(std::string_view s) {
  std::string r;
  r.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == 0xEF && i + 2 < s.size()) {
      const auto b1 = static_cast<unsigned char>(s[i + 1]), b2 = static_cast<unsigned char>(s[i + 2]);
      // U+FF01..U+FF3F = EF BC 81..BF, U+FF40..U+FF5E = EF BD 80..9E
      if ((b1 == 0xBC && b2 >= 0x81) || (b1 == 0xBD && b2 <= 0x9E)) {
        const unsigned cp = 0xFF00u + ((b1 - 0xBCu) << 6) + (b2 - 0x80u);
        char a = static_cast<char>(cp - 0xFEE0u);
        if (a >= 'a' && a <= 'z') a = static_cast<char>(a - 'a' + 'A');
        if (a != '-') r.push_back(a);
        i += 3;
        continue;
      }
    }
    if (s.substr(i, 3) == "\xE3\x80\x80") {  // U+3000
      i += 3;
      continue;
    }
    char a = s[i++];
    if (a == ' ' || a == '\t' || a == '-') continue;
    if (a >= 'a' && a <= 'z') a = static_cast<char>(a - 'a' + 'A');
    r.push_back(a);
  }
  const std::string_view xing = "型";
  if (r.size() > xing.size() && std::string_view(r).ends_with(xing)) r.resize(r.size() - xing.size());
  return r;
}

const Table& table() {
  static const Table t = [] {
    const auto text = ltd::embedded::find("data/lkj/loco_aliases.json");
    if (!text) throw std::logic_error("data/lkj/loco_aliases.json is not embedded");
    const auto j = nlohmann::json::parse(*text);
    Table r;
    for (const auto& [k, v] : j.at("aliases").items())
      r.aliases.emplace_back(normalise(k), v.get<std::string>());
    for (const auto& p : j.at("prefixes"))
      r.prefixes.emplace_back(normalise(p.at(0).get<std::string>()), p.at(1).get<std::string>());
    return r;
  }();
  return t;
}

bool ascii_alnum(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) return false;
  return true;
}

}  // namespace

std::optional<std::string> canonical_loco_type(std::string_view name) {
  const Table& t = table();
  std::string n = normalise(name);
  for (const auto& [k, v] : t.aliases)
    if (k == n) return v;
  std::size_t best = 0;
  const std::string* code = nullptr;
  for (const auto& [k, v] : t.prefixes) {
    if (k.size() > best && std::string_view(n).starts_with(k)) {
      best = k.size();
      code = &v;
    }
  }
  if (code) n = *code + n.substr(best);
  const std::string_view gai = "改";  // 韶山4改 = SS4G (improved)
  if (std::string_view(n).ends_with(gai)) n.replace(n.size() - gai.size(), gai.size(), "G");
  if (!ascii_alnum(n)) return std::nullopt;
  return n;
}

}  // namespace ltd::ingest
