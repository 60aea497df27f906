// The 2-lane (SSE2) bond kernel, and the choice of width at run time (dem/bond_kernel.h).
#include "dem/bond_kernel.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "dem/bond_kernel_impl.h"

namespace dem {

#ifdef ICEDEM_WIDE_LANES  // dem/bond_kernel_avx2.cpp, dem/bond_kernel_avx512.cpp
void bond_kernel_avx2(const BondKernelArgs&, Index, Index);
void bond_kernel_avx2_viscous(const BondKernelArgs&, Index, Index);
void bond_kernel_avx512(const BondKernelArgs&, Index, Index);
void bond_kernel_avx512_viscous(const BondKernelArgs&, Index, Index);
#endif

namespace {
void bond_kernel_sse2(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<2>, false>(a, begin, end);
}
void bond_kernel_sse2_viscous(const BondKernelArgs& a, Index begin, Index end) {
  bond_kernel_body<LanesOf<2>, true>(a, begin, end);
}
}  // namespace

std::vector<int> available_lane_widths() {
  std::vector<int> w{2};
#ifdef ICEDEM_WIDE_LANES
  // Both test the CPU and that the operating system saves the wide registers.
  if (__builtin_cpu_supports("avx2")) w.push_back(4);
  if (__builtin_cpu_supports("avx512f")) w.push_back(8);
#endif
  return w;
}

int default_lane_width() {
  const std::vector<int> w = available_lane_widths();
  const char* env = std::getenv("ICEDEM_LANES");
  if (env == nullptr || *env == '\0') return w.back();
  const std::string s = env;
  const int asked = s == "2" ? 2 : s == "4" ? 4 : s == "8" ? 8 : 0;
  if (asked == 0 || std::find(w.begin(), w.end(), asked) == w.end()) {
    std::string allowed;
    for (int v : w) allowed += (allowed.empty() ? "" : ", ") + std::to_string(v);
    throw std::invalid_argument("environment variable ICEDEM_LANES = \"" + s +
                                "\": allowed on this CPU: " + allowed +
                                " (lanes: 2 SSE2, 4 AVX2, 8 AVX-512F), or unset for the widest");
  }
  return asked;
}

void require_lane_width(int width, const char* kernel) {
  const std::vector<int> w = available_lane_widths();
  if (std::find(w.begin(), w.end(), width) == w.end())
    throw std::invalid_argument(std::string(kernel) + " lane width " + std::to_string(width) +
                                " is not available on this CPU");
}

BondKernel bond_kernel(int width, bool viscous) {
  require_lane_width(width, "bond");
#ifdef ICEDEM_WIDE_LANES
  if (width == 8) return viscous ? bond_kernel_avx512_viscous : bond_kernel_avx512;
  if (width == 4) return viscous ? bond_kernel_avx2_viscous : bond_kernel_avx2;
#endif
  return viscous ? bond_kernel_sse2_viscous : bond_kernel_sse2;
}

}  // namespace dem
