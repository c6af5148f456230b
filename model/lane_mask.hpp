#pragma once
/// Sets of lanes (see Subgame): a 64-bit word where the frontier fits, and a fixed row of
/// words past it. The searches are written once against the free functions below, which
/// both kinds provide; the one-word kind stays a plain integer, so its inner loops are the
/// same machine code as before there were wider ones.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace platoon {

/// Words x 64 lanes.
template <std::size_t Words>
struct WideMask {
  std::array<std::uint64_t, Words> word{};

  friend WideMask operator&(WideMask a, const WideMask& b) { return a &= b; }
  friend WideMask operator|(WideMask a, const WideMask& b) { return a |= b; }
  friend WideMask operator~(WideMask a) {
    for (std::uint64_t& w : a.word) w = ~w;
    return a;
  }
  WideMask& operator&=(const WideMask& b) {
    for (std::size_t j = 0; j < Words; ++j) word[j] &= b.word[j];
    return *this;
  }
  WideMask& operator|=(const WideMask& b) {
    for (std::size_t j = 0; j < Words; ++j) word[j] |= b.word[j];
    return *this;
  }
  friend bool operator==(const WideMask& a, const WideMask& b) = default;
};

/// How many lanes a mask type holds.
template <class Mask>
inline constexpr int kLanesOf = 64;
template <std::size_t Words>
inline constexpr int kLanesOf<WideMask<Words>> = static_cast<int>(64 * Words);

/// The mask of one lane.
template <class Mask>
Mask lane_bit(int lane) {
  if constexpr (std::is_same_v<Mask, std::uint64_t>) {
    return std::uint64_t{1} << lane;
  } else {
    Mask m;
    m.word[static_cast<std::size_t>(lane) / 64] = std::uint64_t{1} << (lane % 64);
    return m;
  }
}

inline bool any(std::uint64_t m) { return m != 0; }
inline int lane_count(std::uint64_t m) { return std::popcount(m); }
inline int lowest_lane(std::uint64_t m) { return std::countr_zero(m); }
inline void drop_lowest(std::uint64_t& m) { m &= m - 1; }
inline bool has_lane(std::uint64_t m, int lane) { return ((m >> lane) & 1) != 0; }
/// splitmix64's finaliser: waiting sets differ in few bits, the hash's low bits must not.
inline std::uint64_t mask_hash(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

template <std::size_t Words>
bool any(const WideMask<Words>& m) {
  for (std::uint64_t w : m.word) {
    if (w != 0) return true;
  }
  return false;
}
template <std::size_t Words>
int lane_count(const WideMask<Words>& m) {
  int n = 0;
  for (std::uint64_t w : m.word) n += std::popcount(w);
  return n;
}
/// The lowest lane of a non-empty mask.
template <std::size_t Words>
int lowest_lane(const WideMask<Words>& m) {
  std::size_t j = 0;
  while (m.word[j] == 0) ++j;
  return static_cast<int>(64 * j) + std::countr_zero(m.word[j]);
}
template <std::size_t Words>
void drop_lowest(WideMask<Words>& m) {
  std::size_t j = 0;
  while (m.word[j] == 0) ++j;
  m.word[j] &= m.word[j] - 1;
}
template <std::size_t Words>
bool has_lane(const WideMask<Words>& m, int lane) {
  return ((m.word[static_cast<std::size_t>(lane) / 64] >> (lane % 64)) & 1) != 0;
}
template <std::size_t Words>
std::uint64_t mask_hash(const WideMask<Words>& m) {
  std::uint64_t h = 0;
  for (std::uint64_t w : m.word) h = mask_hash(h ^ w);
  return h;
}

/// The lanes of a mask, lowest first: `for (int lane : lanes_of(m))`.
template <class Mask>
class LaneRange {
 public:
  explicit LaneRange(const Mask& m) : mask_(m) {}
  class Iterator {
   public:
    explicit Iterator(const Mask& m) : rest_(m) {}
    int operator*() const { return lowest_lane(rest_); }
    Iterator& operator++() {
      drop_lowest(rest_);
      return *this;
    }
    bool operator!=(const Iterator& /*end*/) const { return any(rest_); }

   private:
    Mask rest_;
  };
  Iterator begin() const { return Iterator(mask_); }
  Iterator end() const { return Iterator(Mask{}); }

 private:
  Mask mask_;
};
template <class Mask>
LaneRange<Mask> lanes_of(const Mask& m) {
  return LaneRange<Mask>(m);
}

}  // namespace platoon
