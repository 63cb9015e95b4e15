// The printed pattern of one tag of a Kalibr AprilGrid: libapriltag's
// tag36h11 code with Kalibr's two-bit black border (createTargetPDF.py,
// borderBits = 2). For the simulator, which draws the grid from it, and for
// the tests.
#pragma once

#include <vector>

namespace lvicalib {

/// 10x10 cells of tag36h11 code `id` (0..586), row 0 at the top of the
/// printed tag, column 0 at its left, true = black: the two outer rings
/// black, the 6x6 data bits inside. An id out of range gives all black.
std::vector<bool> KalibrTag36h11Cells(int id);

}  // namespace lvicalib
