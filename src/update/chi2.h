// Chi-square distribution for the Mahalanobis gates of the updaters: CDF through the
// regularised lower incomplete gamma function P(k/2, x/2) (series / continued fraction),
// quantile by bracketed bisection refined with Newton steps. Any dof >= 1.
#pragma once

namespace tdvio {

/// P(a, x) = gamma(a, x) / Gamma(a), a > 0, x >= 0.
double RegularizedLowerGamma(double a, double x);

/// P(X <= x) for X ~ chi2(dof).
double ChiSquareCdf(double x, int dof);

/// x such that ChiSquareCdf(x, dof) = p, for 0 < p < 1 and dof >= 1 (relative accuracy
/// ~1e-10). Throws InputError otherwise.
double ChiSquareQuantile(double p, int dof);

}  // namespace tdvio
