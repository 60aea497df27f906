// The 2-lane (SSE2) contact kernel, and the kernel of each width (dem/contact_kernel.h).
#include "dem/contact_kernel.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "dem/bond_kernel.h"
#include "dem/contact_kernel_impl.h"

namespace dem {

#ifdef ICEDEM_WIDE_LANES  // dem/bond_kernel_avx2.cpp, dem/bond_kernel_avx512.cpp
void contact_kernel_avx2(const ContactKernelArgs&, Index, Index);
void contact_kernel_avx2_viscous(const ContactKernelArgs&, Index, Index);
void contact_kernel_avx512(const ContactKernelArgs&, Index, Index);
void contact_kernel_avx512_viscous(const ContactKernelArgs&, Index, Index);
#endif

namespace {
void contact_kernel_sse2(const ContactKernelArgs& a, Index begin, Index end) {
  contact_kernel_body<LanesOf<2>, false>(a, begin, end);
}
void contact_kernel_sse2_viscous(const ContactKernelArgs& a, Index begin, Index end) {
  contact_kernel_body<LanesOf<2>, true>(a, begin, end);
}
}  // namespace

ContactKernel contact_kernel(int width, bool viscous) {
  const std::vector<int> w = available_lane_widths();
  if (std::find(w.begin(), w.end(), width) == w.end())
    throw std::invalid_argument("contact lane width " + std::to_string(width) +
                                " is not available on this CPU");
#ifdef ICEDEM_WIDE_LANES
  if (width == 8) return viscous ? contact_kernel_avx512_viscous : contact_kernel_avx512;
  if (width == 4) return viscous ? contact_kernel_avx2_viscous : contact_kernel_avx2;
#endif
  return viscous ? contact_kernel_sse2_viscous : contact_kernel_sse2;
}

}  // namespace dem
