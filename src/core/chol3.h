// Cholesky factorisation of a symmetric 3x3 matrix and its solve, inline, for the potential
// kernels' Newton steps (two solves per iteration, millions of iterations per trial).
//
// It performs exactly the operations of Eigen's LLT<Matrix3d, Lower> (llt_inplace::unblocked,
// then the forward and the back substitution of its solve, which Eigen unrolls row by row for a
// fixed-size vector) in the same order, so its results are Eigen's bit for bit on a build without
// fused multiply-add (the default; `SS_NATIVE` may contract them differently). It leaves out
// only work whose result the kernels never read (Eigen's L1 norm of the matrix, for rcond) and
// the calls. tests/contact/chol3_test.cpp compares both on random, near-singular and indefinite
// matrices.
#pragma once

#include "core/types.h"

#include <cmath>

namespace ss {

struct Chol3 {
  double l00 = 0, l10 = 0, l20 = 0, l11 = 0, l21 = 0, l22 = 0;
  /// Eigen's info() == Success: every pivot was > 0 (a NaN pivot passes, as in Eigen).
  bool ok = false;

  /// Factorises the lower triangle of H.
  explicit Chol3(const Mat3& H) {
    double x = H(0, 0);
    if (x <= 0.0) return;
    l00 = std::sqrt(x);
    l10 = H(1, 0) / l00;
    l20 = H(2, 0) / l00;
    x = H(1, 1) - l10 * l10;
    if (x <= 0.0) return;
    l11 = std::sqrt(x);
    l21 = (H(2, 1) - l20 * l10) / l11;
    x = H(2, 2) - (l20 * l20 + l21 * l21);
    if (x <= 0.0) return;
    l22 = std::sqrt(x);
    ok = true;
  }

  /// H^-1 b (valid when ok).
  Vec3 solve(const Vec3& b) const {
    // L y = b, row by row from the first.
    const double y0 = b.x() / l00;
    const double y1 = (b.y() - l10 * y0) / l11;
    const double y2 = (b.z() - (l20 * y0 + l21 * y1)) / l22;
    // L^T x = y, row by row from the last.
    const double x2 = y2 / l22;
    const double x1 = (y1 - l21 * x2) / l11;
    const double x0 = (y0 - (l10 * x1 + l20 * x2)) / l00;
    return Vec3(x0, x1, x2);
  }
};

}  // namespace ss
