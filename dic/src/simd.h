#pragma once
// Small SIMD helpers of the hot DIC loops, internal to grainflow_dic.
//
// Float8 is eight floats as one value (GCC and Clang vector extensions): two SSE registers
// in the portable x86-64 build, one AVX register where AVX is enabled. Its arithmetic is
// lane-wise IEEE single precision, never fused or reassociated, so a loop written with it
// gives the same bits whichever instruction set runs it.
//
// GRAINFLOW_SIMD_CLONES (grainflow/common/simd_clones.h) marks the functions that get an AVX2
// copy beside the portable one.

#include "grainflow/common/simd_clones.h"

namespace grainflow::dic {

using Float8 = float __attribute__((vector_size(32)));

}  // namespace grainflow::dic
