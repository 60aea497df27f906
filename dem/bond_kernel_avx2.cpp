// The 4-lane (AVX2) bond kernel (dem/bond_kernel.h). This file alone is compiled with
// -mavx2 -ffp-contract=off (dem/CMakeLists.txt) and runs only where the CPU has it.
// It instantiates only templates on LanesOf<4>, which no baseline code shares.
#include "dem/bond_kernel_impl.h"

namespace dem {

void bond_kernel_avx2(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<4>, false>(a, begin, end);
}
void bond_kernel_avx2_viscous(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<4>, true>(a, begin, end);
}

}  // namespace dem
