#pragma once
/// The states of one layer of the exact dynamic program: a flat open-addressing table from
/// waiting sets to how they were best reached. Millions of states are stored and dropped
/// per solve, so they live in one array (a node-based map spent over a second freeing
/// them when a limit stopped the search).

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "model/lane_mask.hpp"

namespace platoon {

template <class Key, class Value>
class StateTable {
 public:
  struct Entry {
    Key key;
    Value value;
    bool used;
  };

  std::size_t size() const { return size_; }
  /// True when the next insertion of a new key grows the table.
  bool full() const { return (size_ + 1) * 4 > entries_.size() * 3; }
  /// Bytes the table holds after its next growth.
  std::size_t bytes_after_growth() const { return std::max<std::size_t>(16, 2 * entries_.size()) * sizeof(Entry); }
  /// Seconds the next growth should take: the last one's time per entry, at the next size
  /// (0 before the first). A growth of millions of states takes seconds (from 8.4 million
  /// wide entries, 6.3 million states: 4.3 s, measured), so a search under a time limit
  /// asks before it starts one.
  double seconds_to_grow() const { return seconds_per_entry_ * static_cast<double>(2 * entries_.size()); }

  /// The value of `key`, inserted as `value` when new; `second` tells whether it was new.
  std::pair<Value*, bool> try_emplace(const Key& key, const Value& value) {
    if (full()) grow();
    Entry& e = find_slot(key);
    if (e.used) return {&e.value, false};
    e = Entry{key, value, true};
    ++size_;
    return {&e.value, true};
  }
  const Value* find(const Key& key) const {
    if (entries_.empty()) return nullptr;
    const Entry& e = const_cast<StateTable*>(this)->find_slot(key);
    return e.used ? &e.value : nullptr;
  }

  /// Visits every (key, value), in table order (fixed by the hash, so runs repeat).
  template <class Visit>
  bool for_each(Visit visit) const {
    for (const Entry& e : entries_) {
      if (e.used && !visit(e.key, e.value)) return false;
    }
    return true;
  }

 private:
  Entry& find_slot(const Key& key) {
    const std::size_t mask = entries_.size() - 1;
    for (std::size_t at = static_cast<std::size_t>(mask_hash(key)) & mask;; at = (at + 1) & mask) {
      Entry& e = entries_[at];
      if (!e.used || e.key == key) return e;
    }
  }
  void grow() {
    const auto start = std::chrono::steady_clock::now();
    std::vector<Entry> old = std::move(entries_);
    entries_.assign(std::max<std::size_t>(16, 2 * old.size()), Entry{Key{}, Value{}, false});
    for (const Entry& e : old) {
      if (e.used) find_slot(e.key) = e;
    }
    seconds_per_entry_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
                         static_cast<double>(entries_.size());
  }

  std::vector<Entry> entries_;
  std::size_t size_ = 0;
  double seconds_per_entry_ = 0;
};

}  // namespace platoon
