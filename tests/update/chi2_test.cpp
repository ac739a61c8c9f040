#include "update/chi2.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"

namespace tdvio {
namespace {

struct Row { double p; int dof; double x; };

TEST(Chi2, QuantileMatchesTables) {
  // Standard chi-square table values (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.4).
  const Row rows[] = {
      {0.95, 1, 3.841459}, {0.99, 1, 6.634897}, {0.95, 2, 5.991465}, {0.99, 2, 9.210340},
      {0.95, 3, 7.814728}, {0.99, 6, 16.811894}, {0.95, 10, 18.307038}, {0.05, 10, 3.940299},
      {0.999, 100, 149.449252}, {0.5, 1, 0.454936}, {0.01, 2, 0.0201007}, {0.95, 30, 43.772972},
  };
  for (const Row& r : rows) {
    EXPECT_NEAR(ChiSquareQuantile(r.p, r.dof), r.x, 1e-6 + 1e-7 * r.x) << "p=" << r.p << " dof=" << r.dof;
  }
}

TEST(Chi2, CdfInvertsQuantile) {
  for (int dof : {1, 2, 5, 17, 300}) {
    for (double p : {1e-6, 0.1, 0.5, 0.9, 0.999999}) {
      EXPECT_NEAR(ChiSquareCdf(ChiSquareQuantile(p, dof), dof), p, 1e-9) << dof << " " << p;
    }
  }
}

TEST(Chi2, KnownClosedForms) {
  // dof 2: CDF = 1 - exp(-x/2).
  for (double x : {0.1, 1.0, 5.0, 30.0}) EXPECT_NEAR(ChiSquareCdf(x, 2), 1 - std::exp(-x / 2), 1e-13);
  EXPECT_EQ(ChiSquareCdf(0.0, 3), 0.0);
  EXPECT_EQ(ChiSquareCdf(-1.0, 3), 0.0);
}

TEST(Chi2, BadArgumentsThrow) {
  EXPECT_THROW(ChiSquareQuantile(0.0, 2), InputError);
  EXPECT_THROW(ChiSquareQuantile(1.0, 2), InputError);
  EXPECT_THROW(ChiSquareQuantile(0.5, 0), InputError);
}

}  // namespace
}  // namespace tdvio
