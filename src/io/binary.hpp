#pragma once
/// \file binary.hpp
/// Exact binary serialisation of numbers for the partial statistics that shards and MPI
/// ranks exchange (docs/distributed.md): values are copied byte for byte (a double goes
/// and comes back with all its bits, NaN payloads included), in the machine's byte order,
/// which the shard header records. A reader that runs past its data throws, never reads
/// beyond it.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace platalign {

/// Raised by ByteReader for data that ends early or holds an impossible size.
struct BinaryFormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ByteWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof(T));
  }
  /// A count, then the elements.
  template <class T, class A>
  void put_vector(const std::vector<T, A>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(v.size());
    put_array(v.data(), v.size());
  }
  template <class T>
  void put_array(const T* p, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(p), n * sizeof(T));
  }
  void put_string(std::string_view s) {
    put<std::uint64_t>(s.size());
    bytes_.append(s.data(), s.size());
  }
  void reserve(std::size_t n) { bytes_.reserve(n); }
  const std::string& bytes() const { return bytes_; }
  std::string release() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  /// A count (at most `max_count`, else BinaryFormatError), then the elements.
  template <class T, class A>
  void get_vector(std::vector<T, A>& v, std::uint64_t max_count) {
    const auto n = count(max_count, sizeof(T));
    v.resize(n);
    get_array(v.data(), n);
  }
  template <class T>
  void get_array(T* p, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (n > 0) std::memcpy(p, take(n * sizeof(T)), n * sizeof(T));
  }
  std::string get_string(std::uint64_t max_size) {
    const auto n = count(max_size, 1);
    return std::string(take(n), n);
  }
  /// A count of elements of `size` bytes, checked against the limit and the data left.
  std::size_t count(std::uint64_t max_count, std::size_t size) {
    const auto n = get<std::uint64_t>();
    if (n > max_count || n * size > bytes_.size() - at_)
      throw BinaryFormatError("a count of " + std::to_string(n) + " at byte " +
                              std::to_string(at_) + " is beyond the data");
    return static_cast<std::size_t>(n);
  }
  bool done() const { return at_ == bytes_.size(); }
  std::size_t offset() const { return at_; }

 private:
  const char* take(std::size_t n) {
    if (n > bytes_.size() - at_)
      throw BinaryFormatError("the data ends at byte " + std::to_string(bytes_.size()) + ", " +
                              std::to_string(n) + " more were expected at byte " +
                              std::to_string(at_));
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  std::string_view bytes_;
  std::size_t at_ = 0;
};

/// FNV-1a, 64 bits (offset basis 14695981039346656037, prime 2^40 + 2^8 + 0xb3, as
/// published: "" -> cbf29ce484222325): the shard payload's checksum (against truncated or
/// damaged files, not against tampering), /recording/fnv1a64, the run fingerprints. It
/// seeds no random numbers (rng.cpp has its own scheme).
inline constexpr std::uint64_t kFnv1a64OffsetBasis = 14695981039346656037ull;
/// `h`: the hash of the bytes before `s` (the offset basis for none), so that a stream
/// hashed chunk by chunk has the hash of its whole.
inline std::uint64_t fnv1a64(std::string_view s, std::uint64_t h = kFnv1a64OffsetBasis) {
  for (const unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace platalign
