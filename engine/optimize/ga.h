#pragma once
// Genetic algorithm over 16-bit chromosomes (ltd-model §9; docs/optimize.md
// "Genetic algorithm"): four 4-bit genes, tournament selection, single- or
// two-point crossover, bit-flip mutation, elitism, a cache of evaluated
// chromosomes and a parallel evaluation of each generation.
//
// Determinism: every random draw happens on the calling thread, in a fixed
// order; worker threads only evaluate chromosomes and write their result into
// the slot of that chromosome. For a given seed the best chromosome and the
// convergence curve are therefore identical for any number of threads, as long
// as the objective is a pure function of the chromosome.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ltd::optimize {

using Chromosome = std::uint16_t;
inline constexpr int kGenes = 4;
inline constexpr int kGeneBits = 4;
inline constexpr int kGeneLevels = 1 << kGeneBits;  // 16 values per gene

// Gene g (0..3) of c occupies bits [4g, 4g+3], Gray-coded: neighbouring
// values differ in one bit, so a single bit flip can step a gene by one (plain
// binary has Hamming cliffs, 3 -> 4 = 0011 -> 0100, on which the GA stalls).
inline int raw_gene(Chromosome c, int g) { return (c >> (kGeneBits * g)) & (kGeneLevels - 1); }
inline int gray_decode(int x) { return x ^ (x >> 1) ^ (x >> 2) ^ (x >> 3); }  // 4 bits
inline int gray_encode(int v) { return v ^ (v >> 1); }
inline int gene(Chromosome c, int g) { return gray_decode(raw_gene(c, g)); }  // value 0..15
Chromosome make_chromosome(int g0, int g1, int g2, int g3);  // values, each clamped to 0..15

// Portable, seedable generator (splitmix64): the same stream on every platform
// and standard library (std::uniform_int_distribution is not specified bit-exactly).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next();
  std::uint32_t below(std::uint32_t n);  // uniform in [0, n), n >= 1
  double uniform();                      // [0, 1)

 private:
  std::uint64_t s_;
};

struct GenerationStats;

struct GaOptions {
  int population = 30;
  int generations = 40;  // generations evaluated, the random initial one included
  int tournament_size = 3;
  enum class Crossover { kSinglePoint, kTwoPoint } crossover = Crossover::kTwoPoint;
  double crossover_rate = 0.9;
  double mutation_rate = 1.0 / 16.0;  // per bit
  int elites = 2;                     // best individuals copied unchanged
  std::uint64_t seed = 1;
  int threads = 1;  // evaluation threads (>= 1)
  // Called on the calling thread after each generation (progress reports).
  std::function<void(const GenerationStats&)> on_generation;
};

struct GenerationStats {
  int generation = 0;
  double best = 0.0;  // best J in this generation's population
  double mean = 0.0;  // mean J of this generation's population
  Chromosome best_chromosome = 0;
  int new_evaluations = 0;  // chromosomes not found in the cache
};

struct GaResult {
  Chromosome best = 0;
  double best_value = 0.0;
  std::vector<GenerationStats> curve;  // one entry per generation
  int evaluations = 0;                 // distinct chromosomes evaluated
  int cache_hits = 0;                  // individuals answered by the cache
  // Work split of the parallel evaluations, summed over the generations:
  // wall time of the evaluation sections, and the time workers sat idle in
  // them (done with the queue while another worker still evaluated).
  double evaluation_wall_s = 0.0;
  double idle_worker_s = 0.0;
};

// The objective is minimised. It must be safe to call concurrently from
// `threads` threads. An exception thrown by it is rethrown by run_ga.
using Objective = std::function<double(Chromosome)>;

// Throws std::invalid_argument for options out of range (population < 2,
// generations < 1, tournament_size < 1, elites outside [0, population),
// rates outside [0, 1], threads < 1).
GaResult run_ga(const Objective& objective, const GaOptions& options);

std::string to_string(GaOptions::Crossover c);                     // "single_point" | "two_point"
GaOptions::Crossover crossover_from_string(const std::string& s);  // throws invalid_argument

}  // namespace ltd::optimize
