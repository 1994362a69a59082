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
                                  const KeyPointValues& rec, const KeyPointValues& my) {
  const auto fmt = [](double v) { return advice_number(v); };
  bool differs = false;
  auto instead = [&](const char* name, double scale, double threshold, const char* unit) {
    const double d = value(my, name);
    if (!std::isfinite(d)) return std::string();
    if (std::abs(rec.at(name) - d) < threshold) return std::string();
    differs = true;
    return " instead of " + fmt(scale * d) + unit;
  };
  std::vector<std::string> speed, eb;
  if (rec.count("v_B"))
    speed.push_back("brake at " + fmt(rec.at("v_B")) + " km/h" +
                    instead("v_B", 1, kRecommendSpeedDiffKmh, " km/h"));
  if (rec.count("v_C"))
    speed.push_back("release at " + fmt(rec.at("v_C")) + " km/h" +
                    instead("v_C", 1, kRecommendSpeedDiffKmh, " km/h"));
  if (rec.count("reduction"))
    speed.push_back("reduce the pipe by " + fmt(rec.at("reduction")) + " kPa" +
                    instead("reduction", 1, kRecommendReductionDiffKpa, " kPa"));
  if (rec.count("N_BC1"))
    eb.push_back("near " + fmt(100 * rec.at("N_BC1")) + " % during the application" +
                 instead("N_BC1", 100, kRecommendEbDiff, " %"));
  if (rec.count("N_C1C2"))
    eb.push_back("near " + fmt(100 * rec.at("N_C1C2")) + " % around the release" +
                 instead("N_C1C2", 100, kRecommendEbDiff, " %"));
  std::string s;
  for (std::size_t i = 0; i < speed.size(); ++i) s += (i ? ", " : "") + speed[i];
  if (!eb.empty()) {
    s += (s.empty() ? "" : "; ") + std::string("hold electric braking ") + eb[0];
    if (eb.size() > 1) s += " and " + eb[1];
  }
  return "On " + scene_id + (differs ? ", the optimised manipulation for "
                                     : ", you drive close to the optimised manipulation for ") +
         train_class + " trains: " + s + ".";
}

std::vector<std::string> scene_advice(const SceneStats& s) {
  const auto fmt = [](double v) { return advice_number(v); };
  std::vector<std::string> advice;
  if (!s.recommended.empty())
    advice.push_back(recommendation_advice(s.scene_id, s.train_class, s.recommended, s.driver));

  // Advice from the numbers (docs/api.md "Feedback advice").
  const std::size_t advice_before = advice.size();
  const std::string& scene_id = s.scene_id;
  const double my_vc = value(s.driver, "v_C"), my_eb = value(s.driver, "N_C1C2");
  const double my_red = value(s.driver, "reduction"), my_rtn = value(s.driver, "release_to_next");
  auto has = [&](const char* n) { return std::isfinite(value(s.driver, n)) && s.cohort_best.count(n); };
  auto best = [&](const char* n) { return s.cohort_best.at(n); };
  if (has("v_C") && best("v_C") - my_vc >= kReleaseSpeedGapKmh)
    advice.push_back("On " + scene_id + ", release at about " + fmt(best("v_C")) +
                     " km/h instead of " + fmt(my_vc) +
                     " km/h: a higher release speed leaves time to recharge and keeps "
                     "the train stretched.");
  if (std::isfinite(my_vc) && my_vc < kHeavyHaulMinReleaseKmh)
    advice.push_back("On " + scene_id + ", your median release speed " + fmt(my_vc) +
                     " km/h is below the 30 km/h heavy-haul minimum.");
  if (has("N_C1C2") && my_eb - best("N_C1C2") >= kReleaseEbExcess)
    advice.push_back("On " + scene_id + ", hold electric braking near " +
                     fmt(100 * best("N_C1C2")) + " % around the release instead of " +
                     fmt(100 * my_eb) + " %.");
  if (std::isfinite(my_red) && my_red > kMaxInitialReductionKpa)
    advice.push_back("On " + scene_id + ", your median initial reduction is " + fmt(my_red) +
                     " kPa; 50 kPa is the preferred reduction.");
  if (has("release_to_next") && best("release_to_next") - my_rtn >= kReleaseToNextGapS)
    advice.push_back("On " + scene_id + ", wait longer between release and the next "
                     "application (best trips: " + fmt(best("release_to_next")) +
                     " s, yours: " + fmt(my_rtn) +
                     " s) so the auxiliary reservoirs are recharged.");
  // Nothing to correct: say so, with the numbers it rests on.
  if (advice.size() == advice_before && std::isfinite(my_vc)) {
    std::string a = "On " + scene_id +
                    ", your key points are on a par with the best trips of the cohort: "
                    "median release speed " + fmt(my_vc) + " km/h";
    if (s.cohort_best.count("v_C")) a += " (best trip " + fmt(best("v_C")) + " km/h)";
    if (std::isfinite(my_eb)) {
      a += ", electric braking around the release " + fmt(100 * my_eb) + " %";
      if (s.cohort_best.count("N_C1C2")) a += " (best trip " + fmt(100 * best("N_C1C2")) + " %)";
    }
    advice.push_back(a + ". Keep it.");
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
