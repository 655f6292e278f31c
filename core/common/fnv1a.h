#pragma once
// FNV-1a, 64 bits, over a stream of bytes: the same value on every platform and in every run, unlike
// std::hash, for keys whose numbers must repeat (a simulated cell's draws, a cached estimate's digest).

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace tandem {

class Fnv1a {
 public:
  Fnv1a& Add(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) hash_ = (hash_ ^ bytes[i]) * 0x100000001b3ULL;
    return *this;
  }
  Fnv1a& Add(std::string_view text) { return Add(text.data(), text.size()); }
  Fnv1a& AddByte(unsigned char byte) { return Add(&byte, 1); }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace tandem
