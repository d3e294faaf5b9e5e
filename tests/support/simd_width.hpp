#pragma once
// The SIMD width cap of a test's scope: kernels run at most `w` lanes while it lives (1: one
// double at a time), and the full width again after.

#include <bedload/core/simd.hpp>
#include <cstddef>

namespace bedload_test {

struct WidthLimit {
  explicit WidthLimit(std::size_t w) { bedload::simd::limit_width(w); }
  ~WidthLimit() { bedload::simd::limit_width(8); }
  WidthLimit(const WidthLimit&) = delete;
  WidthLimit& operator=(const WidthLimit&) = delete;
};

}  // namespace bedload_test
