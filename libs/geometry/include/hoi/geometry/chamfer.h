#pragma once
// Chamfer distance between point sets (BEHAVE convention: mean nearest-neighbour distance
// each way, summed, not squared).

#include "hoi/geometry/sim3.h"

namespace hoi::geometry {

struct ChamferResult {
  double a_to_b = 0;  // mean over rows of a of the distance to the nearest row of b, metres
  double b_to_a = 0;  // mean over rows of b of the distance to the nearest row of a, metres
  double Sum() const { return a_to_b + b_to_a; }
};

// Both directions; a and b are N×3 / M×3 (metres), both non-empty. Multi-threaded.
ChamferResult ChamferDistances(const Points& a, const Points& b);
// a_to_b + b_to_a, metres.
double ChamferDistance(const Points& a, const Points& b);

}  // namespace hoi::geometry
