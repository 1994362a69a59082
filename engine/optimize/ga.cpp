#include "engine/optimize/ga.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "util/parallel_for.h"

namespace ltd::optimize {

Chromosome make_chromosome(int g0, int g1, int g2, int g3) {
  const int g[kGenes] = {g0, g1, g2, g3};
  unsigned c = 0;
  for (int i = 0; i < kGenes; ++i) {
    const int v = std::clamp(g[i], 0, kGeneLevels - 1);
    c |= static_cast<unsigned>(gray_encode(v)) << (kGeneBits * i);
  }
  return static_cast<Chromosome>(c);
}

std::uint64_t Rng::next() {  // splitmix64 (Steele, Lea, Flood 2014)
  std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint32_t Rng::below(std::uint32_t n) {
  // Lemire's multiply-shift with rejection: unbiased.
  const std::uint64_t limit = (std::uint64_t{1} << 32) - ((std::uint64_t{1} << 32) % n);
  for (;;) {
    const std::uint64_t x = next() >> 32;
    if (x < limit) return static_cast<std::uint32_t>(x % n);
  }
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

std::string to_string(GaOptions::Crossover c) {
  return c == GaOptions::Crossover::kSinglePoint ? "single_point" : "two_point";
}

GaOptions::Crossover crossover_from_string(const std::string& s) {
  if (s == "single_point" || s == "single") return GaOptions::Crossover::kSinglePoint;
  if (s == "two_point" || s == "two") return GaOptions::Crossover::kTwoPoint;
  throw std::invalid_argument("crossover '" + s + "': expected single_point or two_point");
}

namespace {

constexpr int kBits = kGenes * kGeneBits;
constexpr std::size_t kSpace = std::size_t{1} << kBits;

void validate(const GaOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("GaOptions: " + what); };
  if (o.population < 2) bad("population must be >= 2");
  if (o.generations < 1) bad("generations must be >= 1");
  if (o.tournament_size < 1) bad("tournament_size must be >= 1");
  if (o.elites < 0 || o.elites >= o.population) bad("elites must be in [0, population)");
  if (!(o.crossover_rate >= 0.0 && o.crossover_rate <= 1.0)) bad("crossover_rate not in [0, 1]");
  if (!(o.mutation_rate >= 0.0 && o.mutation_rate <= 1.0)) bad("mutation_rate not in [0, 1]");
  if (o.threads < 1) bad("threads must be >= 1");
}

// Evaluates `todo` with up to `threads` workers; out[i] = objective(todo[i]).
// Adds the section's wall time and the workers' idle time to *wall_s, *idle_s.
void evaluate_parallel(const Objective& objective, const std::vector<Chromosome>& todo, int threads,
                       std::vector<double>& out, double* wall_s, double* idle_s) {
  out.assign(todo.size(), 0.0);
  if (todo.empty()) return;
  const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(threads), todo.size());
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  std::vector<Clock::time_point> done(workers, t0);
  // The first objective that throws stops the evaluation; rethrown after the times.
  std::exception_ptr error;
  try {
    util::parallel_for(
        todo.size(), workers, [&](std::size_t i, std::size_t) { out[i] = objective(todo[i]); },
        [&](std::size_t w) { done[w] = Clock::now(); });
  } catch (...) {
    error = std::current_exception();
  }
  const Clock::time_point t1 = Clock::now();
  *wall_s += std::chrono::duration<double>(t1 - t0).count();
  for (const Clock::time_point& t : done) *idle_s += std::chrono::duration<double>(t1 - t).count();
  // Threads beyond the work available idle for the whole section.
  *idle_s += static_cast<double>(static_cast<std::size_t>(threads) - workers) *
             std::chrono::duration<double>(t1 - t0).count();
  if (error) std::rethrow_exception(error);
}

}  // namespace

GaResult run_ga(const Objective& objective, const GaOptions& o) {
  validate(o);
  Rng rng(o.seed);
  std::vector<double> cache(kSpace, 0.0);
  std::vector<unsigned char> known(kSpace, 0);
  GaResult result;
  result.best_value = std::numeric_limits<double>::infinity();

  const std::size_t n = static_cast<std::size_t>(o.population);
  std::vector<Chromosome> pop(n);
  for (Chromosome& c : pop)
    c = static_cast<Chromosome>(rng.below(static_cast<std::uint32_t>(kSpace)));
  std::vector<double> value(n);
  std::vector<Chromosome> todo;
  std::vector<double> todo_value;
  std::vector<unsigned char> queued(kSpace, 0);

  auto better = [&](std::size_t a, std::size_t b) {  // strict order: value, then index
    return value[a] < value[b] || (value[a] == value[b] && a < b);
  };
  auto tournament = [&]() {
    std::size_t best = rng.below(static_cast<std::uint32_t>(n));
    for (int k = 1; k < o.tournament_size; ++k) {
      const std::size_t c = rng.below(static_cast<std::uint32_t>(n));
      if (better(c, best)) best = c;
    }
    return pop[best];
  };
  auto mutate = [&](Chromosome c) {
    unsigned x = c;
    for (int b = 0; b < kBits; ++b)
      if (rng.uniform() < o.mutation_rate) x ^= 1u << b;
    return static_cast<Chromosome>(x);
  };

  for (int g = 0; g < o.generations; ++g) {
    // Evaluate the chromosomes not seen before, each once, in parallel.
    todo.clear();
    for (Chromosome c : pop) {
      if (!known[c] && !queued[c]) {
        queued[c] = 1;
        todo.push_back(c);
      }
    }
    evaluate_parallel(objective, todo, o.threads, todo_value, &result.evaluation_wall_s,
                      &result.idle_worker_s);
    for (std::size_t i = 0; i < todo.size(); ++i) {
      double v = todo_value[i];
      if (std::isnan(v)) v = std::numeric_limits<double>::infinity();
      cache[todo[i]] = v;
      known[todo[i]] = 1;
      queued[todo[i]] = 0;
    }
    result.evaluations += static_cast<int>(todo.size());
    result.cache_hits += static_cast<int>(n - todo.size());

    GenerationStats st;
    st.generation = g;
    st.new_evaluations = static_cast<int>(todo.size());
    double sum = 0.0;
    std::size_t best_i = 0;
    for (std::size_t i = 0; i < n; ++i) {
      value[i] = cache[pop[i]];
      sum += value[i];
      if (better(i, best_i)) best_i = i;
    }
    st.best = value[best_i];
    st.mean = sum / static_cast<double>(n);
    st.best_chromosome = pop[best_i];
    result.curve.push_back(st);
    if (o.on_generation) o.on_generation(st);
    if (value[best_i] < result.best_value) {
      result.best_value = value[best_i];
      result.best = pop[best_i];
    }
    if (g + 1 == o.generations) break;

    // Breed the next generation (all random draws on this thread, in order).
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), better);
    std::vector<Chromosome> next;
    next.reserve(n);
    for (int e = 0; e < o.elites; ++e) next.push_back(pop[order[static_cast<std::size_t>(e)]]);
    while (next.size() < n) {
      Chromosome a = tournament(), b = tournament();
      if (rng.uniform() < o.crossover_rate) {
        unsigned mask;
        if (o.crossover == GaOptions::Crossover::kSinglePoint) {
          const unsigned p = 1 + rng.below(kBits - 1);  // 1..15
          mask = (1u << p) - 1u;
        } else {
          unsigned p = 1 + rng.below(kBits - 1), q = 1 + rng.below(kBits - 2);
          if (q >= p) ++q;  // distinct cut points in 1..15
          if (p > q) std::swap(p, q);
          mask = ((1u << q) - 1u) & ~((1u << p) - 1u);
        }
        const unsigned x = a, y = b;
        a = static_cast<Chromosome>((x & ~mask) | (y & mask));
        b = static_cast<Chromosome>((y & ~mask) | (x & mask));
      }
      next.push_back(mutate(a));
      if (next.size() < n) next.push_back(mutate(b));
    }
    pop.swap(next);
  }
  return result;
}

}  // namespace ltd::optimize
