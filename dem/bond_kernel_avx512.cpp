// The 8-lane (AVX-512F) bond and integration kernels (dem/bond_kernel.h,
// dem/integrate_kernel.h). This file alone is compiled with -mavx512f -ffp-contract=off
// (dem/CMakeLists.txt) and runs only where the CPU has it. It instantiates only templates on
// LanesOf<8>, which no baseline code shares.
#include "dem/bond_kernel_impl.h"
#include "dem/integrate_kernel_impl.h"

namespace dem {

void bond_kernel_avx512(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<8>, false>(a, begin, end);
}
void bond_kernel_avx512_viscous(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<8>, true>(a, begin, end);
}
IntegrateSums integrate_kernel_avx512(const IntegrateKernelArgs& a, Index begin, Index end) {
  return integrate_kernel_body<LanesOf<8>, false>(a, begin, end);
}
IntegrateSums integrate_kernel_avx512_local(const IntegrateKernelArgs& a, Index begin, Index end) {
  return integrate_kernel_body<LanesOf<8>, true>(a, begin, end);
}

}  // namespace dem
