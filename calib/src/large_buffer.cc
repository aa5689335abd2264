// SPDX-License-Identifier: MIT
#include "twincal/calib/large_buffer.h"

#include <sys/mman.h>

#include <cstdlib>
#include <new>

namespace twincal::calib {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;  // 2 MiB, x86-64 and arm64 THP size

}  // namespace

template <typename T>
LargeBuffer<T>::LargeBuffer(std::size_t count) : size_(count) {
  if (count == 0) return;
  const std::size_t bytes = (count * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, bytes);
  if (p == nullptr) throw std::bad_alloc();
  // Advice only: a kernel without THP returns an error and the memory works as usual.
  (void)madvise(p, bytes, MADV_HUGEPAGE);
  data_.reset(static_cast<T*>(p));
}

template <typename T>
void LargeBuffer<T>::Free::operator()(T* p) const {
  std::free(p);
}

template class LargeBuffer<float>;
template class LargeBuffer<double>;

}  // namespace twincal::calib
