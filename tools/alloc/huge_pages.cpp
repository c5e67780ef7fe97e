// Large allocations on transparent huge pages, for bbn's executables (the CLI, tests, benchmarks).
//
// Why: on the virtual machines bbn is built and measured on, a page fault is expensive, and a
// stippling run first-touches hundreds of MiB (rasters of the image, the fit, the dart grid) in
// 4 KiB pages: the faults were a third of the time of 1,000,000 dots on 4096² (docs/BENCHMARKS.md).
// The kernels' usual THP setting is "madvise", so a buffer gets 2 MiB pages only if it asks.
// Replacing the global operator new is the standard C++ way to reach every std::vector of the
// program (rasters, sample sets, dart-throwing grids) without changing their types; no library
// does this one job (glibc's own switch, GLIBC_TUNABLES=glibc.malloc.hugetlb=1, must be set
// before the process starts). It lives in the executables, not in libbbn: a library should not
// impose an allocator on the programs that link it.
#include <sys/mman.h>

#include <cstdlib>
#include <new>

namespace {

constexpr std::size_t kHugePage = std::size_t(2) << 20;

void* allocate(std::size_t n) noexcept {
  if (n >= kHugePage) {
    const std::size_t size = (n + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, size);
    if (p) madvise(p, size, MADV_HUGEPAGE);  // advice: if refused, the pages are simply small
    return p;
  }
  return std::malloc(n ? n : 1);
}

void* allocate_or_throw(std::size_t n) {
  for (;;) {
    if (void* p = allocate(n)) return p;
    const std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

}  // namespace

void* operator new(std::size_t n) {
  return allocate_or_throw(n);
}
void* operator new[](std::size_t n) {
  return allocate_or_throw(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return allocate(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return allocate(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
