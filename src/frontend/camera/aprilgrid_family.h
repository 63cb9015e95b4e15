// libapriltag's tag36h11 family widened to Kalibr's two-bit black border
// (see aprilgrid_detector.h). Internal; includes libapriltag.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

namespace lvicalib::internal {

/// libapriltag's tag36h11 with Kalibr's two-bit black border. Owns the bit
/// arrays; the codes stay the library family's.
struct WideBorderFamily {
  apriltag_family_t* base = nullptr;
  apriltag_family_t family{};
  std::vector<uint32_t> bit_x, bit_y;
  std::string name = "tag36h11_border2";

  WideBorderFamily() : base(tag36h11_create()) {
    family = *base;
    family.width_at_border = base->width_at_border + 2;
    family.total_width = base->total_width + 2;
    bit_x.resize(base->nbits);
    bit_y.resize(base->nbits);
    for (uint32_t k = 0; k < base->nbits; ++k) {
      bit_x[k] = base->bit_x[k] + 1;
      bit_y[k] = base->bit_y[k] + 1;
    }
    family.bit_x = bit_x.data();
    family.bit_y = bit_y.data();
    family.name = name.data();
    family.impl = nullptr;  // the detector's decode table, built by add_family
  }
  ~WideBorderFamily() { tag36h11_destroy(base); }
  WideBorderFamily(const WideBorderFamily&) = delete;
  WideBorderFamily& operator=(const WideBorderFamily&) = delete;
};

}  // namespace lvicalib::internal
