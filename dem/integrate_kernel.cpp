// The 2-lane (SSE2) integration kernel, and the kernel of each width (dem/integrate_kernel.h).
#include "dem/integrate_kernel.h"

#include "dem/bond_kernel.h"
#include "dem/integrate_kernel_impl.h"

namespace dem {

#ifdef ICEDEM_WIDE_LANES  // dem/bond_kernel_avx2.cpp, dem/bond_kernel_avx512.cpp
IntegrateSums integrate_kernel_avx2(const IntegrateKernelArgs&, Index, Index);
IntegrateSums integrate_kernel_avx2_local(const IntegrateKernelArgs&, Index, Index);
IntegrateSums integrate_kernel_avx512(const IntegrateKernelArgs&, Index, Index);
IntegrateSums integrate_kernel_avx512_local(const IntegrateKernelArgs&, Index, Index);
#endif

namespace {
IntegrateSums integrate_kernel_sse2(const IntegrateKernelArgs& a, Index begin, Index end) {
  return integrate_kernel_body<LanesOf<2>, false>(a, begin, end);
}
IntegrateSums integrate_kernel_sse2_local(const IntegrateKernelArgs& a, Index begin, Index end) {
  return integrate_kernel_body<LanesOf<2>, true>(a, begin, end);
}
}  // namespace

IntegrateKernel integrate_kernel(int width, bool local_damping) {
  require_lane_width(width, "integration");
#ifdef ICEDEM_WIDE_LANES
  if (width == 8) return local_damping ? integrate_kernel_avx512_local : integrate_kernel_avx512;
  if (width == 4) return local_damping ? integrate_kernel_avx2_local : integrate_kernel_avx2;
#endif
  return local_damping ? integrate_kernel_sse2_local : integrate_kernel_sse2;
}

}  // namespace dem
