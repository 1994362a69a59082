#pragma once
// Compressible flow through an orifice (ltd-model §3, "Fluid model"): the mass
// flow from a volume at absolute pressure P1 to one at P2 < P1 through an
// effective area Ae (the discharge coefficient folded in), gas at temperature T.
//
//   ṁ = (P1 Ae / a1) sqrt( 2k²/(k-1) (P2/P1)^(2/k) (1 - (P2/P1)^((k-1)/k)) )   subsonic
//   ṁ = (P1 Ae / a1) k (2/(k+1))^((k+1)/(2(k-1)))                               choked
//   choked when P2/P1 <= (2/(k+1))^(k/(k-1))        (a1 = sqrt(k R T), upstream)
//
// The flow through an orifice is fast and adiabatic: k = 1.4 here even where
// the pipe itself is treated as isothermal (brake_pipe_fluid.h).
namespace ltd::engine {

inline constexpr double kAirGasConstant = 287.05;  // J/(kg K), dry air
inline constexpr double kAirHeatRatio = 1.4;       // cp/cv of air
inline constexpr double kAtmospherePa = 101325.0;  // standard atmosphere

// Mass flow (kg/s) from side 1 to side 2; negative when P2 > P1 (flow reverses).
// Ae in m², pressures absolute in Pa.
double orifice_mass_flow_kg_s(double p1_pa, double p2_pa, double area_m2, double temperature_k);

// Effective area (m²) of a circular orifice of diameter d_mm.
double orifice_area_m2(double diameter_mm);

}  // namespace ltd::engine
