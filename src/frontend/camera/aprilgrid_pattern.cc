#include "lvicalib/frontend/aprilgrid_pattern.h"

#include "aprilgrid_family.h"

namespace lvicalib {

std::vector<bool> KalibrTag36h11Cells(int id) {
  using internal::WideBorderFamily;
  WideBorderFamily f;
  const apriltag_family_t& fam = f.family;
  std::vector<bool> cells(100, true);
  if (id < 0 || static_cast<uint32_t>(id) >= fam.ncodes) return cells;
  const uint64_t code = fam.codes[id];
  // Bit k (most significant first) is white when set, at (bit_x, bit_y) of
  // the widened layout: 0 and 1 are the black border rings, so the 10x10
  // grid of the printed tag is indexed directly.
  for (uint32_t k = 0; k < fam.nbits; ++k) {
    const bool white = (code >> (fam.nbits - 1 - k)) & 1u;
    cells[fam.bit_y[k] * 10 + fam.bit_x[k]] = !white;
  }
  return cells;
}

}  // namespace lvicalib
