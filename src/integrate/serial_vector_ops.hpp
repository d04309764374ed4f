#pragma once
// Optimised replacements for the serial N_Vector's operations (private to turbojav_sim).
//
// Why: Debian 12's libsundials_nvecserial / libsundials_cvode 6.4.1 are compiled without
// optimisation (the disassembly keeps every local on the stack), and callgrind puts ~45 % of a
// CVODE Adams step's instructions in those vector kernels. These replacements compute exactly
// the same floating-point operations in the same order, including the serial vector's special
// cases (z = x + y, z = c (x + y), y += a x, ...) and the generic fallbacks CVODE uses for the
// fused operations, so every result stays bit-identical; they are only compiled with our flags.
#include <nvector/nvector_serial.h>

namespace turbojav::detail {

/// Install the replacements into v's ops table. Clones (N_VClone) copy the table, so calling
/// this on the vector given to CVodeInit covers every vector CVODE allocates from it.
void use_fast_serial_ops(N_Vector v);

}  // namespace turbojav::detail
