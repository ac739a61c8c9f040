#include "update/chi2.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "tdvio/core/error.h"

namespace tdvio {

namespace {

// Series: P(a,x) = e^-x x^a / Gamma(a+1) * sum_n x^n / ((a+1)...(a+n)), good for x < a+1.
double GammaSeries(double a, double x) {
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < 1000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-16) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Continued fraction for Q(a,x) = 1 - P(a,x) (modified Lentz), good for x >= a+1.
double GammaContinuedFraction(double a, double x) {
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double RegularizedLowerGamma(double a, double x) {
  if (!(a > 0) || !(x >= 0)) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0) return 0.0;
  if (x < a + 1.0) return GammaSeries(a, x);
  return 1.0 - GammaContinuedFraction(a, x);
}

double ChiSquareCdf(double x, int dof) {
  if (x <= 0) return 0.0;
  return RegularizedLowerGamma(0.5 * dof, 0.5 * x);
}

double ChiSquareQuantile(double p, int dof) {
  if (!(p > 0 && p < 1) || dof < 1) {
    std::ostringstream os;
    os << "ChiSquareQuantile: need 0 < p < 1 and dof >= 1 (got p=" << p << ", dof=" << dof << ")";
    throw InputError(os.str());
  }
  // Bracket: the CDF is increasing; grow hi until it exceeds p.
  double lo = 0.0, hi = std::max(1.0, 2.0 * dof);
  while (ChiSquareCdf(hi, dof) < p) {
    lo = hi;
    hi *= 2.0;
  }
  for (int i = 0; i < 200 && (hi - lo) > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquareCdf(mid, dof) < p ? lo : hi) = mid;
  }
  double x = 0.5 * (lo + hi);
  // Newton polish with the chi2 density.
  const double k2 = 0.5 * dof;
  for (int i = 0; i < 3; ++i) {
    const double pdf = std::exp((k2 - 1.0) * std::log(x) - 0.5 * x - k2 * std::log(2.0) -
                                std::lgamma(k2));
    if (!(pdf > 0)) break;
    const double xn = x - (ChiSquareCdf(x, dof) - p) / pdf;
    if (!(xn > lo && xn < hi)) break;
    x = xn;
  }
  return x;
}

}  // namespace tdvio
