#pragma once
// The advice of a driver's feedback (docs/api.md "Feedback: key points,
// recommendation, advice"): the domain thresholds and the sentences, from the
// statistics the HTTP handler has read. Pure: numbers and names in, sentences out.
//
// Key points are named as in the feedback's key_points[] (v_B, v_C, reduction,
// N_BC1, N_C1C2, N_C2D, release_to_next; speeds km/h, pressures kPa, EB levels
// as fractions 0..1, times s). A value the driver has none of is NaN or absent.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ltd::analysis {

// Scene advice against the cohort's best trip (the driver's medians vs the best's).
// Release speed at least this much below the best trip's.
inline constexpr double kReleaseSpeedGapKmh = 3.0;
// Release speed below the heavy-haul minimum.
inline constexpr double kHeavyHaulMinReleaseKmh = 30.0;
// Electric braking around the release at least this much (fraction of full EB)
// above the best trip's.
inline constexpr double kReleaseEbExcess = 0.1;
// Initial reduction above this (50 kPa is the preferred one).
inline constexpr double kMaxInitialReductionKpa = 70.0;
// Release-to-next application at least this much shorter than the best trip's.
inline constexpr double kReleaseToNextGapS = 20.0;

// A recommended value is quoted "instead of" the driver's when they differ by
// at least these.
inline constexpr double kRecommendSpeedDiffKmh = 2.0;
inline constexpr double kRecommendReductionDiffKpa = 10.0;
inline constexpr double kRecommendEbDiff = 0.05;

using KeyPointValues = std::map<std::string, double>;  // key point name -> value

// What the advice of one scene rests on.
struct SceneStats {
  std::string scene_id;
  std::string train_class;    // the class the driver drove most there ("" when none)
  KeyPointValues driver;      // the driver's medians
  KeyPointValues cohort_best; // the cohort's best trip (absent names: none)
  // The optimiser's verified, feasible recommendation (v_B, v_C, reduction, N_BC1,
  // N_C1C2); empty when there is none.
  KeyPointValues recommended;
};

// The advice lines of one scene, in order: the recommendation's sentence (when
// there is a recommendation), then one per threshold crossed (release speed vs the
// best trip, release speed vs the minimum, EB around the release, initial
// reduction, release-to-next), else — when none is crossed and the driver has a
// release speed — one sentence saying his key points are on a par. `lang` "en"
// (the default) or "zh": the same sentences, numbers and thresholds in Chinese.
std::vector<std::string> scene_advice(const SceneStats& s, const std::string& lang = "en");

// "On S, the optimised manipulation for C trains: brake at 67 km/h instead of
// 70 km/h, ...": each recommended value, quoted "instead of" the driver's median
// when they differ by at least the kRecommend* thresholds. lang "zh": "在S，C列车的
// 优化操纵：67 km/h 时制动（您为 70 km/h），…。"
std::string recommendation_advice(const std::string& scene_id, const std::string& train_class,
                                  const KeyPointValues& recommended,
                                  const KeyPointValues& driver, const std::string& lang = "en");

// A check-list item in the advice: its name and rule in the feedback's language,
// how often, and the trips (the first five listed).
struct ItemStats {
  std::string item;  // name in `lang`
  std::string rule;  // rule in plain words in `lang`
  std::int64_t count = 0;
  std::vector<std::int64_t> trips;
  std::optional<std::string> example;  // a break's message (top violation only)
};

// The costliest rule break: "Most costly rule break: I (n times, trips ...), e.g. M. R."
// lang "zh": "扣分最多的项点：I（n次，趟次 …）。R。"
std::string top_violation_advice(const ItemStats& i, const std::string& lang);
// A frequent fired item: "Frequent item: I (n times, trips ...). R."
// lang "zh": "常见项点：I（n次，趟次 …）。R。"
std::string fired_item_advice(const ItemStats& i, const std::string& lang);

// A number as the advice quotes it: rounded to 0.01 as the JSON numbers are, then
// printed with `decimals` decimals.
std::string advice_number(double v, int decimals = 0);

}  // namespace ltd::analysis
