// The 8-lane (AVX-512F) bond kernel (dem/bond_kernel.h). This file alone is compiled with
// -mavx512f -ffp-contract=off (dem/CMakeLists.txt) and runs only where the CPU has it.
// It instantiates only templates on LanesOf<8>, which no baseline code shares.
#include "dem/bond_kernel_impl.h"

namespace dem {

void bond_kernel_avx512(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<8>, false>(a, begin, end);
}
void bond_kernel_avx512_viscous(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<8>, true>(a, begin, end);
}

}  // namespace dem
