// A fixed-size array for the structure-of-arrays particle storage: 64-byte aligned for the
// vectorised pair loops, and each column of a set starts at a different offset within its page
// ("stagger"), because large arrays that share a page offset make the reordering scatter and
// the pair loops about 3x slower through 4K aliasing of loads and stores.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

namespace tait::sim {

/// Page size the stagger is computed for, bytes.
inline constexpr std::size_t kPageBytes = 4096;
/// Offset step between columns, bytes: a multiple of the cache line, and 4096/kStaggerBytes = 16
/// distinct offsets, more than the columns any pair loop touches at once.
inline constexpr std::size_t kStaggerBytes = 256;

/// A heap array of trivially copyable T, page-staggered (see the file comment). At least
/// kPageBytes of zeroed padding follow the last element.
template <typename T> class Column {
public:
  Column() = default;
  /// n elements (uninitialised), starting `stagger` * kStaggerBytes into a page.
  Column(std::size_t n, unsigned stagger) { allocate(n, stagger); }
  ~Column() { std::free(raw_); }
  Column(const Column&) = delete;
  Column& operator=(const Column&) = delete;
  Column(Column&& o) noexcept { swap(o); }
  Column& operator=(Column&& o) noexcept {
    swap(o);
    return *this;
  }
  void swap(Column& o) noexcept {
    std::swap(raw_, o.raw_);
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    std::swap(stagger_, o.stagger_);
  }

  /// Reallocates to n elements (contents lost), keeping the stagger.
  void allocate(std::size_t n, unsigned stagger) {
    std::free(raw_);
    raw_ = nullptr;
    data_ = nullptr;
    size_ = n;
    stagger_ = stagger;
    const std::size_t offset = (stagger * kStaggerBytes) % kPageBytes;
    const std::size_t bytes = ((n * sizeof(T) + offset + kPageBytes) / kPageBytes + 1) * kPageBytes;
    raw_ = std::aligned_alloc(kPageBytes, bytes);
    if (!raw_) throw std::bad_alloc();
    // Zeroed, padding included: the vectorised pair loops read up to one SIMD block past the
    // last element (and mask it out), so the padding must be readable and harmless.
    std::memset(raw_, 0, bytes);
    data_ = reinterpret_cast<T*>(static_cast<char*>(raw_) + offset);
  }

  T* data() { return data_; }
  const T* data() const { return data_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  std::size_t size() const { return size_; }
  unsigned stagger() const { return stagger_; }
  /// Bytes held (including the page padding).
  std::size_t bytes() const {
    return raw_ ? ((size_ * sizeof(T) + (stagger_ * kStaggerBytes) % kPageBytes + kPageBytes) /
                       kPageBytes +
                   1) *
                      kPageBytes
                : 0;
  }

private:
  void* raw_ = nullptr;
  T* data_ = nullptr;
  std::size_t size_ = 0;
  unsigned stagger_ = 0;
};

} // namespace tait::sim
