#include "service/gen/recorder.h"

#include <iconv.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ltd::gen {
namespace {
double quantise(double x, double q) { return std::round(x / q) * q; }
}  // namespace

std::string LkjRecorder::handle_text(HandleMode m) {
  switch (m) {
    case HandleMode::Idle: return "零前";
    case HandleMode::Traction: return "非前牵";
    case HandleMode::Brake: return "非前制";
  }
  return "零前";
}

LkjRecorder::LkjRecorder(const Route& route, RecorderParams params, const DeviceSample& initial)
    : route_(route), p_(std::move(params)), last_(initial) {
  fix_pos_m_ = initial.pos_m;
  fix_km_ = route_.km(initial.pos_m);
  next_signal_ = route_.next_signal(initial.pos_m);
  while (next_station_ < route_.stations().size() &&
         route_.stations()[next_station_].pos_m <= initial.pos_m)
    ++next_station_;
  rec_speed_ = std::round(initial.speed_kmh);
  rec_pipe_ = quantise(initial.pipe_kpa, p_.quantum_kpa);
  rec_eq_ = quantise(initial.eq_kpa, p_.quantum_kpa);
  rec_cyl_ = quantise(initial.cylinder_kpa, p_.quantum_kpa);
  rec_limit_ = static_cast<int>(std::lround(route_.limit_kmh(initial.pos_m)));
  rec_handle_ = handle_text(initial.mode);
  rec_level_ = static_cast<int>(std::lround(initial.level * 100.0));
  rec_cab_ = initial.cab_signal;
}

double LkjRecorder::device_km(double pos_m) const {
  const double sign = route_.travel().direction == store::KmDirection::kIncreasing ? 1.0 : -1.0;
  return fix_km_ + sign * (pos_m - fix_pos_m_) * (1.0 + p_.wheel_error) / 1000.0;
}

LkjRow LkjRecorder::make_row(const std::string& name, const DeviceSample& s,
                             const std::string& other) const {
  LkjRow r;
  r.t_s = static_cast<std::int64_t>(std::floor(s.t_s));
  r.event = name;
  r.km = std::round(device_km(s.pos_m) * 1000.0) / 1000.0;
  if (next_signal_ < route_.signals().size()) {
    const RouteSignal& sig = route_.signals()[next_signal_];
    r.signal_id = sig.id;
    r.signal_type = sig.type;
    r.distance_m = std::max<std::int64_t>(0, std::llround(std::fabs(sig.km - r.km) * 1000.0));
  }
  r.cab_signal = s.cab_signal;
  r.speed = static_cast<int>(std::lround(std::max(0.0, s.speed_kmh)));
  r.limit = static_cast<int>(std::lround(route_.limit_kmh(s.pos_m)));
  r.handle_state = handle_text(s.mode);
  r.level = s.mode == HandleMode::Idle ? 0 : static_cast<int>(std::lround(s.level * 100.0));
  r.pipe = static_cast<int>(quantise(std::max(0.0, s.pipe_kpa), p_.quantum_kpa));
  r.eq = static_cast<int>(quantise(std::max(0.0, s.eq_kpa), p_.quantum_kpa));
  r.cylinder = static_cast<int>(quantise(std::max(0.0, s.cylinder_kpa), p_.quantum_kpa));
  // Traction motor current (A), roughly proportional to the master's effort.
  r.current = static_cast<int>(std::lround(std::fabs(s.head_force_n) / 1000.0 * 1.4));
  r.other = other;
  return r;
}

void LkjRecorder::event(const std::string& name, const DeviceSample& s, const std::string& other) {
  rows_.push_back(make_row(name, s, other));
}

void LkjRecorder::sample(const DeviceSample& s) {
  // Position events first: signals (with the odometer correction), stations.
  while (next_signal_ < route_.signals().size() &&
         route_.signals()[next_signal_].pos_m <= s.pos_m) {
    const RouteSignal& sig = route_.signals()[next_signal_];
    LkjRow passed = make_row("过信号机", s, "");
    passed.distance_m = 0;
    rows_.push_back(passed);
    if (sig.type == "进站") rows_.push_back(make_row("进站", s, sig.station));
    if (sig.type == "出站") rows_.push_back(make_row("出站", s, sig.station));
    const double before = device_km(s.pos_m);
    fix_km_ = sig.km;
    fix_pos_m_ = sig.pos_m;
    ++next_signal_;
    const double jump_m = (device_km(s.pos_m) - before) * 1000.0;
    if (std::fabs(jump_m) >= 0.5) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%+.0fm", jump_m);
      rows_.push_back(make_row("过机校正", s, buf));
      corrections_.emplace_back(sig.pos_m, jump_m);
    }
  }
  while (next_station_ < route_.stations().size() &&
         route_.stations()[next_station_].pos_m <= s.pos_m) {
    rows_.push_back(make_row("过站中心", s, route_.stations()[next_station_].name));
    ++next_station_;
  }
  const int limit = static_cast<int>(std::lround(route_.limit_kmh(s.pos_m)));
  if (limit != rec_limit_) {
    rec_limit_ = limit;
    rows_.push_back(make_row("限速变化", s, ""));
  }
  const std::string handle = handle_text(s.mode);
  const int level = s.mode == HandleMode::Idle ? 0 : static_cast<int>(std::lround(s.level * 100));
  if (handle != rec_handle_) {
    rec_handle_ = handle;
    rec_level_ = level;
    rows_.push_back(make_row("机车工况变化", s, ""));
  } else if (level != rec_level_) {
    rec_level_ = level;
    rows_.push_back(make_row("手柄级位变化", s, ""));
  }
  if (s.cab_signal != rec_cab_) {
    rec_cab_ = s.cab_signal;
    rows_.push_back(make_row("机车信号变化", s, ""));
  }
  const double v = std::round(std::max(0.0, s.speed_kmh));
  if (std::fabs(v - rec_speed_) >= p_.speed_step_kmh) {
    rec_speed_ = v;
    rows_.push_back(make_row("速度变化", s, ""));
  }
  auto pressure = [&](double raw, double* rec, double step, const char* name) {
    if (std::fabs(std::max(0.0, raw) - *rec) >= step - 1e-9) {
      *rec = quantise(std::max(0.0, raw), p_.quantum_kpa);
      rows_.push_back(make_row(name, s, ""));
    }
  };
  pressure(s.pipe_kpa, &rec_pipe_, p_.pipe_step_kpa, "管压变化");
  pressure(s.eq_kpa, &rec_eq_, p_.eq_step_kpa, "均缸压力变化");
  pressure(s.cylinder_kpa, &rec_cyl_, p_.cylinder_step_kpa, "闸缸压力变化");
  last_ = s;
}

std::string utf8_to_gbk(const std::string& utf8) {
  iconv_t cd = iconv_open("GBK", "UTF-8");
  if (cd == reinterpret_cast<iconv_t>(-1)) throw std::runtime_error("iconv: GBK not available");
  std::string out(utf8.size() + 16, '\0');
  char* in = const_cast<char*>(utf8.data());
  std::size_t in_left = utf8.size();
  char* dst = out.data();
  std::size_t out_left = out.size();
  while (in_left > 0) {
    if (iconv(cd, &in, &in_left, &dst, &out_left) == static_cast<std::size_t>(-1)) {
      if (errno == E2BIG) {
        const std::size_t used = static_cast<std::size_t>(dst - out.data());
        out.resize(out.size() * 2);
        dst = out.data() + used;
        out_left = out.size() - used;
        continue;
      }
      iconv_close(cd);
      throw std::runtime_error("cannot encode in GBK at byte " +
                               std::to_string(utf8.size() - in_left));
    }
  }
  iconv_close(cd);
  out.resize(static_cast<std::size_t>(dst - out.data()));
  return out;
}

std::string write_export(const std::vector<std::pair<std::string, std::string>>& facts,
                         const std::vector<LkjRow>& rows, std::int64_t clock_start_s,
                         const ExportFormat& format) {
  static const char* const kColumns[] = {"序号", "时间", "事件", "交路id", "公里标", "距离",
                                         "信号机", "信号类型", "信号", "速度", "限速", "工况",
                                         "手柄级位", "管压", "闸缸", "均缸1", "转速/电流", "其他"};
  constexpr int kCount = sizeof kColumns / sizeof kColumns[0];
  const char sep = format.separator;
  std::string out;
  out.reserve(rows.size() * 120 + 2048);
  auto cell = [&](const std::string& v, bool last) {
    // CSV quoting where a value holds the separator or a quote (tab files never do).
    if (v.find(sep) != std::string::npos || v.find('"') != std::string::npos) {
      out.push_back('"');
      for (char c : v) {
        if (c == '"') out.push_back('"');
        out.push_back(c);
      }
      out.push_back('"');
    } else {
      out += v;
    }
    out.push_back(last ? '\n' : sep);
  };
  for (int i = 0; i < kCount; ++i) cell(kColumns[i], i == kCount - 1);
  for (const auto& [key, value] : facts) {
    for (int i = 0; i < kCount; ++i) {
      const std::string v = i == 2 ? key : (i == kCount - 1 ? value : std::string());
      cell(v, i == kCount - 1);
    }
  }
  char buf[64];
  auto num = [&](long long v) {
    std::snprintf(buf, sizeof buf, "%lld", v);
    return std::string(buf);
  };
  std::int64_t seq = 0;
  for (const LkjRow& r : rows) {
    const std::int64_t tod = ((clock_start_s + r.t_s) % 86400 + 86400) % 86400;
    std::snprintf(buf, sizeof buf, "%02lld:%02lld:%02lld", static_cast<long long>(tod / 3600),
                  static_cast<long long>(tod / 60 % 60), static_cast<long long>(tod % 60));
    const std::string time = buf;
    std::snprintf(buf, sizeof buf, "%.3f", r.km);
    const std::string km = buf;
    const std::string cells[kCount] = {num(++seq),        time,
                                       r.event,           format.route_id,
                                       km,                num(r.distance_m),
                                       r.signal_id,       r.signal_type,
                                       r.cab_signal,      num(r.speed),
                                       num(r.limit),      r.handle_state,
                                       num(r.level),      num(r.pipe),
                                       num(r.cylinder),   num(r.eq),
                                       num(r.current),    r.other};
    for (int i = 0; i < kCount; ++i) cell(cells[i], i == kCount - 1);
  }
  if (format.encoding == "gbk") return utf8_to_gbk(out);
  if (format.encoding != "utf8") throw std::runtime_error("unknown encoding " + format.encoding);
  return out;
}

}  // namespace ltd::gen
