#include "engine/analysis/feedback_advice.h"

#include <cmath>
#include <sstream>

namespace ltd::analysis {
namespace {

// The value of a key point, NaN when absent.
double value(const KeyPointValues& m, const char* name) {
  auto it = m.find(name);
  return it == m.end() ? NAN : it->second;
}

// Up to five trip ids, then "…" / "等".
std::string trip_list(const std::vector<std::int64_t>& trips, const std::string& lang) {
  std::string s;
  std::size_t n = 0;
  for (std::int64_t t : trips) {
    if (n == 5) {
      s += lang == "zh" ? "等" : ", …";
      break;
    }
    if (n++) s += lang == "zh" ? "、" : ", ";
    s += std::to_string(t);
  }
  return s;
}

}  // namespace

std::string advice_number(double v, int decimals) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(decimals);
  // Rounded as the JSON numbers are, so a sentence quotes what the key points show.
  ss << std::round(v * 100.0) / 100.0;
  return ss.str();
}

std::string recommendation_advice(const std::string& scene_id, const std::string& train_class,
                                  const KeyPointValues& rec, const KeyPointValues& my,
                                  const std::string& lang) {
  const bool zh = lang == "zh";
  const auto fmt = [](double v) { return advice_number(v); };
  bool differs = false;
  auto instead = [&](const char* name, double scale, double threshold, const char* unit) {
    const double d = value(my, name);
    if (!std::isfinite(d)) return std::string();
    if (std::abs(rec.at(name) - d) < threshold) return std::string();
    differs = true;
    return zh ? "（您为 " + fmt(scale * d) + unit + "）" : " instead of " + fmt(scale * d) + unit;
  };
  std::vector<std::string> speed, eb;
  if (rec.count("v_B")) {
    const std::string i = instead("v_B", 1, kRecommendSpeedDiffKmh, " km/h");
    speed.push_back(zh ? fmt(rec.at("v_B")) + " km/h 时制动" + i
                       : "brake at " + fmt(rec.at("v_B")) + " km/h" + i);
  }
  if (rec.count("v_C")) {
    const std::string i = instead("v_C", 1, kRecommendSpeedDiffKmh, " km/h");
    speed.push_back(zh ? fmt(rec.at("v_C")) + " km/h 时缓解" + i
                       : "release at " + fmt(rec.at("v_C")) + " km/h" + i);
  }
  if (rec.count("reduction")) {
    const std::string i = instead("reduction", 1, kRecommendReductionDiffKpa, " kPa");
    speed.push_back(zh ? "减压 " + fmt(rec.at("reduction")) + " kPa" + i
                       : "reduce the pipe by " + fmt(rec.at("reduction")) + " kPa" + i);
  }
  if (rec.count("N_BC1")) {
    const std::string i = instead("N_BC1", 100, kRecommendEbDiff, " %");
    eb.push_back(zh ? "制动期间约 " + fmt(100 * rec.at("N_BC1")) + " %" + i
                    : "near " + fmt(100 * rec.at("N_BC1")) + " % during the application" + i);
  }
  if (rec.count("N_C1C2")) {
    const std::string i = instead("N_C1C2", 100, kRecommendEbDiff, " %");
    eb.push_back(zh ? "缓解前后约 " + fmt(100 * rec.at("N_C1C2")) + " %" + i
                    : "near " + fmt(100 * rec.at("N_C1C2")) + " % around the release" + i);
  }
  std::string s;
  for (std::size_t i = 0; i < speed.size(); ++i) s += (i ? (zh ? "，" : ", ") : "") + speed[i];
  if (!eb.empty()) {
    if (zh) {
      s += (s.empty() ? "" : "；") + std::string("电制动保持") + eb[0];
      if (eb.size() > 1) s += "、" + eb[1];
    } else {
      s += (s.empty() ? "" : "; ") + std::string("hold electric braking ") + eb[0];
      if (eb.size() > 1) s += " and " + eb[1];
    }
  }
  if (zh)
    return "在" + scene_id + (differs ? "，" + train_class + "列车的优化操纵："
                                      : "，您的操纵已接近" + train_class + "列车的优化操纵：") +
           s + "。";
  return "On " + scene_id + (differs ? ", the optimised manipulation for "
                                     : ", you drive close to the optimised manipulation for ") +
         train_class + " trains: " + s + ".";
}

std::vector<std::string> scene_advice(const SceneStats& s, const std::string& lang) {
  const bool zh = lang == "zh";
  const auto fmt = [](double v) { return advice_number(v); };
  std::vector<std::string> advice;
  if (!s.recommended.empty())
    advice.push_back(
        recommendation_advice(s.scene_id, s.train_class, s.recommended, s.driver, lang));

  // Advice from the numbers (docs/api.md "Feedback advice").
  const std::size_t advice_before = advice.size();
  const std::string& scene_id = s.scene_id;
  const std::string on = zh ? "在" + scene_id + "，" : "On " + scene_id + ", ";
  const double my_vc = value(s.driver, "v_C"), my_eb = value(s.driver, "N_C1C2");
  const double my_red = value(s.driver, "reduction"), my_rtn = value(s.driver, "release_to_next");
  auto has = [&](const char* n) { return std::isfinite(value(s.driver, n)) && s.cohort_best.count(n); };
  auto best = [&](const char* n) { return s.cohort_best.at(n); };
  if (has("v_C") && best("v_C") - my_vc >= kReleaseSpeedGapKmh)
    advice.push_back(zh ? on + "请在约 " + fmt(best("v_C")) + " km/h 时缓解（您为 " + fmt(my_vc) +
                              " km/h）：缓解速度高一些，才有时间再充风，列车也保持拉伸。"
                        : on + "release at about " + fmt(best("v_C")) + " km/h instead of " +
                              fmt(my_vc) +
                              " km/h: a higher release speed leaves time to recharge and keeps "
                              "the train stretched.");
  if (std::isfinite(my_vc) && my_vc < kHeavyHaulMinReleaseKmh)
    advice.push_back(zh ? on + "您的缓解速度中位数 " + fmt(my_vc) + " km/h，低于重载货车 " +
                              fmt(kHeavyHaulMinReleaseKmh) + " km/h 的最低缓解速度。"
                        : on + "your median release speed " + fmt(my_vc) +
                              " km/h is below the 30 km/h heavy-haul minimum.");
  if (has("N_C1C2") && my_eb - best("N_C1C2") >= kReleaseEbExcess)
    advice.push_back(zh ? on + "缓解前后电制动请保持约 " + fmt(100 * best("N_C1C2")) + " %（您为 " +
                              fmt(100 * my_eb) + " %）。"
                        : on + "hold electric braking near " + fmt(100 * best("N_C1C2")) +
                              " % around the release instead of " + fmt(100 * my_eb) + " %.");
  if (std::isfinite(my_red) && my_red > kMaxInitialReductionKpa)
    advice.push_back(zh ? on + "您的初次减压量中位数为 " + fmt(my_red) + " kPa，初次减压以 50 kPa 为宜。"
                        : on + "your median initial reduction is " + fmt(my_red) +
                              " kPa; 50 kPa is the preferred reduction.");
  if (has("release_to_next") && best("release_to_next") - my_rtn >= kReleaseToNextGapS)
    advice.push_back(zh ? on + "缓解后请等待更久再进行下一次制动（最佳趟次 " +
                              fmt(best("release_to_next")) + " s，您 " + fmt(my_rtn) +
                              " s），使副风缸充满风。"
                        : on + "wait longer between release and the next "
                              "application (best trips: " + fmt(best("release_to_next")) +
                              " s, yours: " + fmt(my_rtn) +
                              " s) so the auxiliary reservoirs are recharged.");
  // Nothing to correct: say so, with the numbers it rests on.
  if (advice.size() == advice_before && std::isfinite(my_vc)) {
    std::string a = zh ? on + "您的关键操纵点与同组最佳趟次相当：缓解速度中位数 " + fmt(my_vc) + " km/h"
                       : on + "your key points are on a par with the best trips of the cohort: "
                              "median release speed " + fmt(my_vc) + " km/h";
    if (s.cohort_best.count("v_C"))
      a += zh ? "（最佳趟次 " + fmt(best("v_C")) + " km/h）" : " (best trip " + fmt(best("v_C")) + " km/h)";
    if (std::isfinite(my_eb)) {
      a += zh ? "，缓解前后电制动 " + fmt(100 * my_eb) + " %"
              : ", electric braking around the release " + fmt(100 * my_eb) + " %";
      if (s.cohort_best.count("N_C1C2"))
        a += zh ? "（最佳趟次 " + fmt(100 * best("N_C1C2")) + " %）"
                : " (best trip " + fmt(100 * best("N_C1C2")) + " %)";
    }
    advice.push_back(a + (zh ? "。请保持。" : ". Keep it."));
  }
  return advice;
}

std::string top_violation_advice(const ItemStats& i, const std::string& lang) {
  const std::string n = std::to_string(i.count);
  if (lang == "zh")
    return "扣分最多的项点：" + i.item + "（" + n + "次，趟次 " + trip_list(i.trips, lang) + "）。" +
           i.rule + "。";
  return "Most costly rule break: " + i.item + " (" + n + " times, trips " +
         trip_list(i.trips, lang) + ")" + (i.example ? ", e.g. " + *i.example : std::string()) +
         ". " + i.rule + ".";
}

std::string fired_item_advice(const ItemStats& i, const std::string& lang) {
  if (lang == "zh")
    return "常见项点：" + i.item + "（" + std::to_string(i.count) + "次，趟次 " +
           trip_list(i.trips, lang) + "）。" + i.rule + "。";
  return "Frequent item: " + i.item + " (" + std::to_string(i.count) +
         (i.count == 1 ? " time" : " times") + ", trips " + trip_list(i.trips, lang) + "). " +
         i.rule + ".";
}

}  // namespace ltd::analysis
