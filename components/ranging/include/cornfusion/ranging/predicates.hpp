// Exact geometric predicates in the plane: the signs of the orientation and in-circle determinants.
// A floating-point filter (Shewchuk 1997, error bounds A) answers almost every call; when it cannot
// decide, the determinant is evaluated exactly with expansion arithmetic (two-sum / two-product),
// so collinear and cocircular configurations (grids, rounded coordinates) get the true sign 0.
//
// Exact for finite coordinates that are 0 or of magnitude in [1e-30, 1e30] (so that no product of
// four coordinate differences, nor its round-off terms, overflows or underflows): any metric
// coordinate. Non-finite input gives an unspecified sign (callers filter it first).
#pragma once

#include <Eigen/Core>

namespace cornfusion::ranging {

/// Sign of det[b - a, c - a]: +1 when a, b, c turn counter-clockwise (c is left of the line a->b),
/// -1 clockwise, 0 exactly collinear (including coincident points).
int orient2d_sign(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c);

/// In-circle test for a counter-clockwise triangle a, b, c: +1 when d lies strictly inside its
/// circumcircle, -1 strictly outside, 0 exactly on it. For a clockwise a, b, c the sign flips; for
/// collinear a, b, c it is the sign of the (still exact) determinant, which has no circle meaning.
int incircle_sign(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                  const Eigen::Vector2d& d);

}  // namespace cornfusion::ranging
