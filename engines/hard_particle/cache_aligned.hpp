#pragma once
// CacheAligned<T>: a std::vector allocator whose blocks start on a cache line (64 bytes). malloc's
// blocks start 16 bytes into one, so records of 64-byte groups (a heap node's four children, a
// neighbour row of 16 indices) straddled two lines each and every access cost two misses beyond the
// caches.
#include <cstddef>
#include <new>

namespace bagnold::hard {

inline constexpr std::size_t cache_line = 64;

template <class T>
struct CacheAligned {
  using value_type = T;
  CacheAligned() = default;
  template <class U>
  explicit CacheAligned(const CacheAligned<U>& /*other*/) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{cache_line})); }
  void deallocate(T* p, std::size_t /*n*/) { ::operator delete (p, std::align_val_t{cache_line}); }
  template <class U>
  friend bool operator==(const CacheAligned& /*a*/, const CacheAligned<U>& /*b*/) {
    return true;
  }
};

} // namespace bagnold::hard
