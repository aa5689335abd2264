// SPDX-License-Identifier: MIT
// An uninitialised array for the pool posterior's V matrices (hundreds of MB), backed by
// transparent huge pages where the kernel offers them.
//
// Each first write to a 4 KiB page costs a page fault; on virtual machines a fault costs
// microseconds, so filling 700 MB of fresh V spent longer in the kernel than in arithmetic.
// The buffer is aligned to 2 MiB and advised MADV_HUGEPAGE, which turns 512 faults into one
// when /sys/kernel/mm/transparent_hugepage/enabled is "always" or "madvise"; elsewhere the
// advice is ignored and the buffer behaves as plain memory. Memory stays untouched (and out
// of the resident set) until written.
#pragma once

#include <cstddef>
#include <memory>

namespace twincal::calib {

template <typename T>
class LargeBuffer {
 public:
  LargeBuffer() = default;
  /// Room for `count` elements of T, uninitialised. Throws std::bad_alloc when out of memory.
  explicit LargeBuffer(std::size_t count);

  T* get() { return data_.get(); }
  const T* get() const { return data_.get(); }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  std::size_t size() const { return size_; }
  explicit operator bool() const { return static_cast<bool>(data_); }

 private:
  struct Free {
    void operator()(T* p) const;
  };
  std::unique_ptr<T[], Free> data_;
  std::size_t size_ = 0;
};

extern template class LargeBuffer<float>;
extern template class LargeBuffer<double>;

}  // namespace twincal::calib
