#pragma once
// Transparent huge pages for a fresh (not yet touched) buffer: first-touch 4 KiB page
// faults on large buffers cost more than the work done in them. Harmless where
// unsupported (a hint; the kernel may ignore it).
#include <sys/mman.h>

#include <cstddef>
#include <cstdint>

namespace ltd::util {

inline void advise_huge_pages(const void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t k2M = std::uintptr_t{2} << 20;
  std::uintptr_t b = reinterpret_cast<std::uintptr_t>(p);
  std::uintptr_t e = b + bytes;
  b = (b + k2M - 1) & ~(k2M - 1);
  e &= ~(k2M - 1);
  if (e > b) ::madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace ltd::util
