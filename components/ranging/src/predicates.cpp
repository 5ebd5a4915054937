// Exact orientation / in-circle signs: Shewchuk's static filter, then exact expansion arithmetic.
// This file is compiled with -ffp-contract=off (CMakeLists.txt): fusing a*b+c into an FMA would
// break the error-free transformations below.
#include "cornfusion/ranging/predicates.hpp"

#include <cmath>
#include <vector>

namespace cornfusion::ranging {
namespace {

// An expansion: a sum of doubles, non-overlapping, in increasing order of magnitude, without
// zeros (an empty expansion is 0). Its sign is the sign of its largest component.
using Expansion = std::vector<double>;

constexpr double kEpsilon = 1.1102230246251565e-16;  // 2^-53, half an ulp of 1
constexpr double kOrientErrBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
constexpr double kInCircleErrBound = (10.0 + 96.0 * kEpsilon) * kEpsilon;

/// x + y == a + b exactly, x = fl(a + b).
inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double b_virtual = x - a;
  const double a_virtual = x - b_virtual;
  y = (a - a_virtual) + (b - b_virtual);
}

/// x + y == a * b exactly, x = fl(a * b) (std::fma is correctly rounded by specification).
inline void two_product(double a, double b, double& x, double& y) {
  x = a * b;
  y = std::fma(a, b, -x);
}

/// The exact difference a - b as an expansion.
Expansion difference(double a, double b) {
  double x = 0.0, y = 0.0;
  two_sum(a, -b, x, y);
  Expansion e;
  if (y != 0.0) e.push_back(y);
  if (x != 0.0) e.push_back(x);
  return e;
}

/// e + b (Shewchuk's GROW-EXPANSION with zero elimination).
Expansion grow(const Expansion& e, double b) {
  Expansion h;
  h.reserve(e.size() + 1);
  double q = b;
  for (const double component : e) {
    double sum = 0.0, err = 0.0;
    two_sum(q, component, sum, err);
    q = sum;
    if (err != 0.0) h.push_back(err);
  }
  if (q != 0.0) h.push_back(q);
  return h;
}

/// e + f (EXPANSION-SUM: f's components grown into e one by one).
Expansion add(Expansion e, const Expansion& f) {
  for (const double component : f) e = grow(e, component);
  return e;
}

Expansion negate(Expansion e) {
  for (double& component : e) component = -component;
  return e;
}

/// e * b (SCALE-EXPANSION with zero elimination).
Expansion scale(const Expansion& e, double b) {
  Expansion h;
  if (e.empty() || b == 0.0) return h;
  h.reserve(2 * e.size());
  double q = 0.0, low = 0.0;
  two_product(e[0], b, q, low);
  if (low != 0.0) h.push_back(low);
  for (std::size_t i = 1; i < e.size(); ++i) {
    double product = 0.0, product_err = 0.0;
    two_product(e[i], b, product, product_err);
    double sum = 0.0, sum_err = 0.0;
    two_sum(q, product_err, sum, sum_err);
    if (sum_err != 0.0) h.push_back(sum_err);
    double total = 0.0, total_err = 0.0;
    two_sum(product, sum, total, total_err);
    if (total_err != 0.0) h.push_back(total_err);
    q = total;
  }
  if (q != 0.0) h.push_back(q);
  return h;
}

/// e * f.
Expansion multiply(const Expansion& e, const Expansion& f) {
  Expansion result;
  for (const double component : f) result = add(std::move(result), scale(e, component));
  return result;
}

int sign_of(const Expansion& e) {
  if (e.empty()) return 0;
  return e.back() > 0.0 ? 1 : -1;
}

int sign_of(double x) { return (x > 0.0) - (x < 0.0); }

int orient2d_exact(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Expansion acx = difference(a.x(), c.x());
  const Expansion acy = difference(a.y(), c.y());
  const Expansion bcx = difference(b.x(), c.x());
  const Expansion bcy = difference(b.y(), c.y());
  return sign_of(add(multiply(acx, bcy), negate(multiply(acy, bcx))));
}

int incircle_exact(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                   const Eigen::Vector2d& d) {
  const Expansion adx = difference(a.x(), d.x());
  const Expansion ady = difference(a.y(), d.y());
  const Expansion bdx = difference(b.x(), d.x());
  const Expansion bdy = difference(b.y(), d.y());
  const Expansion cdx = difference(c.x(), d.x());
  const Expansion cdy = difference(c.y(), d.y());
  const Expansion alift = add(multiply(adx, adx), multiply(ady, ady));
  const Expansion blift = add(multiply(bdx, bdx), multiply(bdy, bdy));
  const Expansion clift = add(multiply(cdx, cdx), multiply(cdy, cdy));
  const Expansion bc = add(multiply(bdx, cdy), negate(multiply(cdx, bdy)));
  const Expansion ca = add(multiply(cdx, ady), negate(multiply(adx, cdy)));
  const Expansion ab = add(multiply(adx, bdy), negate(multiply(bdx, ady)));
  return sign_of(add(add(multiply(alift, bc), multiply(blift, ca)), multiply(clift, ab)));
}

}  // namespace

int orient2d_sign(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const double det_left = (a.x() - c.x()) * (b.y() - c.y());
  const double det_right = (a.y() - c.y()) * (b.x() - c.x());
  const double det = det_left - det_right;
  double det_sum = 0.0;
  if (det_left > 0.0) {
    if (det_right <= 0.0) return sign_of(det);
    det_sum = det_left + det_right;
  } else if (det_left < 0.0) {
    if (det_right >= 0.0) return sign_of(det);
    det_sum = -det_left - det_right;
  } else {
    return sign_of(det);
  }
  const double err_bound = kOrientErrBound * det_sum;
  if (det >= err_bound || -det >= err_bound) return sign_of(det);
  return orient2d_exact(a, b, c);
}

int incircle_sign(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                  const Eigen::Vector2d& d) {
  const double adx = a.x() - d.x(), ady = a.y() - d.y();
  const double bdx = b.x() - d.x(), bdy = b.y() - d.y();
  const double cdx = c.x() - d.x(), cdy = c.y() - d.y();
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * alift +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * blift +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * clift;
  const double err_bound = kInCircleErrBound * permanent;
  if (det > err_bound || -det > err_bound) return sign_of(det);
  return incircle_exact(a, b, c, d);
}

}  // namespace cornfusion::ranging
