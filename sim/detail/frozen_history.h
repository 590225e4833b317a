// SPDX-License-Identifier: MIT
// Contact history of contacts that no list holds: both bodies are sleeping grains outside the
// active block (sim/README.md, "Sleeping grains"). Keyed by the pair of particle ids (or a grain id
// and a wall), so that the history survives any reordering of the store and comes back, bit for
// bit, when one of the two grains is listed again. Open addressing with linear probing and
// backward-shift deletion: no tombstones, no allocation once the table has reached its size.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace cratersim::sim::detail {

class FrozenHistory {
public:
    static constexpr int kWidth = 6;  ///< history values kept per contact (the widest model)
    struct Entry {
        std::uint64_t key = kEmpty;
        double h[kWidth] = {0, 0, 0, 0, 0, 0};
        double energy_j = 0.0;  ///< its elastic energy when it was frozen (the solver's energy sum)
    };

    /// Key of the contact of grains with ids a and b (in either order).
    static std::uint64_t pair_key(std::uint32_t a, std::uint32_t b)
    {
        const std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
        return (static_cast<std::uint64_t>(lo) << 32) | hi;
    }
    /// Key of the contact of grain `id` with wall `w`: the high half is above any particle id.
    static std::uint64_t wall_key(std::uint32_t id, std::uint8_t w)
    {
        return (static_cast<std::uint64_t>(0xFFFFFF00u | w) << 32) | id;
    }

    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }

    void insert(const Entry& e)
    {
        if (2 * (size_ + 1) > slots_.size()) grow();
        std::size_t s = slot_of(e.key);
        while (slots_[s].key != kEmpty) {
            if (slots_[s].key == e.key) {
                slots_[s] = e;
                return;
            }
            s = (s + 1) & mask_;
        }
        slots_[s] = e;
        ++size_;
    }

    /// Copies out and removes the entry of `key`; false when there is none.
    bool take(std::uint64_t key, Entry& out)
    {
        if (size_ == 0) return false;
        std::size_t s = slot_of(key);
        while (slots_[s].key != kEmpty) {
            if (slots_[s].key == key) {
                out = slots_[s];
                erase_slot(s);
                return true;
            }
            s = (s + 1) & mask_;
        }
        return false;
    }

    void clear()
    {
        for (Entry& e : slots_) e.key = kEmpty;
        size_ = 0;
    }

    /// Every entry, sorted by key (a canonical order for checkpoints and sums).
    std::vector<Entry> sorted() const
    {
        std::vector<Entry> out;
        out.reserve(size_);
        for (const Entry& e : slots_)
            if (e.key != kEmpty) out.push_back(e);
        std::sort(out.begin(), out.end(), [](const Entry& a, const Entry& b) { return a.key < b.key; });
        return out;
    }

    std::size_t memory_bytes() const { return slots_.capacity() * sizeof(Entry); }

private:
    static constexpr std::uint64_t kEmpty = ~0ull;

    std::size_t slot_of(std::uint64_t key) const
    {
        std::uint64_t z = key * 0x9E3779B97F4A7C15ull;  // Fibonacci hashing
        z ^= z >> 29;
        return static_cast<std::size_t>(z) & mask_;
    }

    void grow()
    {
        std::vector<Entry> old;
        old.swap(slots_);
        const std::size_t cap = std::max<std::size_t>(64, 2 * old.size());
        slots_.assign(cap, Entry{});
        mask_ = cap - 1;
        size_ = 0;
        for (const Entry& e : old)
            if (e.key != kEmpty) insert(e);
    }

    // Backward-shift deletion: the entries after the hole that probed past it move up.
    void erase_slot(std::size_t hole)
    {
        std::size_t s = hole;
        for (;;) {
            s = (s + 1) & mask_;
            if (slots_[s].key == kEmpty) break;
            const std::size_t home = slot_of(slots_[s].key);
            // Move s into the hole when its home is not in (hole, s] (cyclically).
            const bool between = hole <= s ? (hole < home && home <= s) : (hole < home || home <= s);
            if (!between) {
                slots_[hole] = slots_[s];
                hole = s;
            }
        }
        slots_[hole].key = kEmpty;
        --size_;
    }

    std::vector<Entry> slots_;
    std::size_t mask_ = 0;
    std::size_t size_ = 0;
};

}  // namespace cratersim::sim::detail
