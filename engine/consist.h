#pragma once
// A consist: the ordered vehicles of one train, head first, with the facts the
// dynamics need (mass, length, connection kind, locomotive groups).
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "engine/catalogue.h"

namespace ltd::engine {

struct ConsistVehicle {
  const VehicleType* type = nullptr;  // owned by the Catalogue
  double mass_kg = 0.0;
  double length_m = 0.0;
  // Locomotive group (consecutive locomotives): 0 = master at or near the head,
  // 1.. = slave groups head to tail; -1 for non-locomotives.
  int loco_group = -1;
  // True when this vehicle is joined to the next one by a drawbar inside a
  // 2- or 3-car unit (no slack, no draft gear), false for a coupler.
  bool drawbar_to_next = false;
  // Number of identical vehicles this entry stands for: 1 in a real consist,
  // K in a coarse consist (coarse_consist) where mass_kg and length_m are the
  // totals of K vehicles and the brake (and traction) force is K times one
  // vehicle's.
  int count = 1;
};

struct Consist {
  std::vector<ConsistVehicle> vehicles;  // index 0 = head
  int loco_groups = 0;
  // An end-of-train device ("EOT" term) is an attribute, not a vehicle: its
  // mass is added to the last vehicle.
  bool end_of_train_device = false;
  double total_mass_kg() const;
  double total_length_m() const;
  // Distance from the front of the head vehicle to the centre of vehicle i.
  std::vector<double> centre_offsets_m() const;
};

// Whole-train limits (docs/scenario.md, "Formation limits"): the heaviest and
// longest trains ever run are about 100,000 t, 682 wagons + 8 locomotives and
// 7.3 km (BHP Iron Ore, 2001; ltd-model.md: "100,000 t+, over 1,000
// vehicles"). A formation or an equivalent consist beyond twice those figures
// is no train: parse_formation and equivalent_consist refuse it, checked term
// by term before any vehicle is built, so a hostile "99999*C80" x 12 costs
// nothing.
inline constexpr int kMaxTrainVehicles = 2000;
inline constexpr double kMaxTrainMassKg = 2.0e8;   // 200,000 t, locomotives included
inline constexpr double kMaxTrainLengthM = 30000.0;  // 30 km: 2,000 vehicles of 15 m

struct FormationOptions {
  int unit_size = 1;   // wagons per drawbar unit (1 = all couplers)
  bool loaded = true;  // wagons at rated load
};

class FormationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// A formation (or header facts) beyond a whole-train limit: no real train.
class FormationLimitError : public FormationError {
 public:
  using FormationError::FormationError;
};

// Parse "HXD1 + C80×105 + HXD1 + C80×105 + EOT" or "2*HXD1 + 105*C80B";
// "×", "x", "X" and "*" accepted on either side. Throws FormationError naming
// the offending term, or the whole-train limit a term exceeds.
Consist parse_formation(std::string_view formation, const Catalogue& catalogue,
                        const FormationOptions& options = {});

// A coarse consist for fast whole-train studies (the reconstruction's
// calibration): locomotives stay single; each run of consecutive wagons of one
// type is lumped into masses of up to `wagons_per_mass` wagons (count = the
// wagons lumped, mass and length their sums), joined by couplers. The total
// mass, length and brake force are those of `fine`, the grade is sampled at
// the lump centres; in-train forces are NOT those of the fine consist.
Consist coarse_consist(const Consist& fine, int wagons_per_mass);

// An equivalent consist from LKJ header facts when no formation is known:
// gross tonnes (总重), cars (辆数), length units (计长, 1 unit = 11 m) and payload
// (载重). Locomotive type from the header when known. Throws FormationError
// beyond the whole-train limits.
struct HeaderFacts {
  double gross_t = 0.0;
  int cars = 0;
  double length_units = 0.0;
  double payload_t = 0.0;
  std::string loco_type;  // empty -> HXD1
};
Consist equivalent_consist(const HeaderFacts& facts, const Catalogue& catalogue);

}  // namespace ltd::engine
