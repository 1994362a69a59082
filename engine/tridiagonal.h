#pragma once
// Thomas algorithm for a tridiagonal system, O(n), no pivoting, no allocation.
// Stable for the diagonally dominant matrices the Newmark iteration builds,
// M + γΔt C_T + βΔt² K_T (M > 0 diagonal, K_T and C_T assembled from
// non-negative connection tangents), and for rows replaced by identity rows.
// Source: Press et al., Numerical Recipes (3rd ed.) §2.4 "tridag".
//
// The two sweeps are exposed so a caller can build each row inside the
// forward sweep and use each unknown as the backward sweep produces it (the
// Newmark iteration does both: no matrix arrays, one pass each way).
#include <cstddef>

namespace ltd::engine {

// Forward elimination. `row(i, lower, diag, upper)` writes row i
// (lower x[i-1] + diag x[i] + upper x[i+1]; lower of row 0 and upper of row
// n-1 must be 0). rhs is overwritten with the eliminated right-hand side,
// cp (n entries) with the eliminated upper coefficients. One division per row.
template <class Row>
inline void thomas_forward(std::size_t n, Row&& row, double* rhs, double* cp) {
  double c_prev = 0.0, r_prev = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double lower, diag, upper;
    row(i, lower, diag, upper);
    const double inv = 1.0 / (diag - lower * c_prev);
    c_prev = upper * inv;
    cp[i] = c_prev;
    r_prev = (rhs[i] - lower * r_prev) * inv;
    rhs[i] = r_prev;
  }
}

// Back substitution after thomas_forward: x[i] = rhs[i] − cp[i] x[i+1], from
// i = n-1 down; rhs is overwritten with x and visit(i, x[i]) called for each.
template <class Visit>
inline void thomas_backward(std::size_t n, const double* cp, double* rhs, Visit&& visit) {
  double x = 0.0;
  for (std::size_t i = n; i-- > 0;) {
    x = rhs[i] - (i + 1 < n ? cp[i] * x : 0.0);
    rhs[i] = x;
    visit(i, x);
  }
}

// Solves lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i], i = 0..n-1
// (lower[0] and upper[n-1] are ignored). On return rhs holds x. `scratch`
// needs n entries; diag, lower and upper are not modified.
inline void solve_tridiagonal(std::size_t n, const double* lower, const double* diag,
                              const double* upper, double* rhs, double* scratch) {
  thomas_forward(
      n,
      [&](std::size_t i, double& lo, double& di, double& up) {
        lo = i > 0 ? lower[i] : 0.0;
        di = diag[i];
        up = i + 1 < n ? upper[i] : 0.0;
      },
      rhs, scratch);
  thomas_backward(n, scratch, rhs, [](std::size_t, double) {});
}

}  // namespace ltd::engine
