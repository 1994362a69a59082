#pragma once
// LKJ event names and vendor event codes. Event names are kept verbatim; a code
// written as "0xEB", "EB H"/"EBH" or decimal "235" is recognised as a number.
#include <optional>
#include <string_view>

namespace ltd::ingest {

// Chinese name of a known vendor event code (0xEB -> "管压变化"), "" when unknown.
std::string_view known_event_name(int code);

// Vendor code of a known event name ("管压变化" -> 0xEB), nullopt when unknown.
std::optional<int> known_event_code(std::string_view name);

// The code an event cell spells ("0xEB", "0XEB", "EB H", "EBh", "235"; 0..0xFFFF),
// nullopt when the text is not a code (e.g. an event name).
std::optional<int> parse_event_code(std::string_view text);

// Vocabulary of the text columns (lkj-records.md and real exports). A word outside it
// is kept as written and the parse warns; it never rejects a file.
// An event name seen or reported (LKJ开始, 管压变化, 记录揭示, ...).
bool known_event(std::string_view name);
// A cab signal aspect: 绿灯, 绿黄, 黄, 黄2, 双黄, 红黄, 红, 白灯, ..., each also with 闪.
bool known_cab_signal(std::string_view aspect);
// A signal type: 进站, 出站, 通过, 预告, 进出站, ...
bool known_signal_type(std::string_view type);

}  // namespace ltd::ingest
