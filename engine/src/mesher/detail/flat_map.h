#pragma once
// Internal: open-addressing hash map from 64-bit edge keys to 32-bit values (linear probing,
// power-of-two capacity, tombstones on erase, rehash at half load). One flat array: no node per
// entry, so filling and freeing it are cheap (the front's edge maps hold ~1.5 entries per
// triangle; freeing std::unordered_map nodes was most of the cancel latency).
#include <cstdint>
#include <vector>

namespace engine::detail {

class FlatEdgeMap
{
public:
    static constexpr std::uint64_t empty_key = ~0ull;
    static constexpr std::uint64_t dead_key = ~0ull - 1;

    void reserve(std::size_t n)
    {
        std::size_t cap = 16;
        while (cap < 2 * n + 2)
            cap *= 2;
        if (cap > slots_.size())
            rehash(cap);
    }
    void clear()
    {
        for (Slot& s : slots_)
            s.key = empty_key;
        size_ = used_ = 0;
    }
    std::size_t size() const { return size_; }
    //! The value of \p key, or nullptr.
    std::uint32_t* find(std::uint64_t key)
    {
        if (slots_.empty())
            return nullptr;
        for (std::size_t i = hash(key);; i = (i + 1) & mask_)
        {
            Slot& s = slots_[i];
            if (s.key == key)
                return &s.value;
            if (s.key == empty_key)
                return nullptr;
        }
    }
    const std::uint32_t* find(std::uint64_t key) const { return const_cast<FlatEdgeMap*>(this)->find(key); }
    //! The value of \p key, inserted as 0 if missing.
    std::uint32_t& operator[](std::uint64_t key)
    {
        if (std::uint32_t* v = find(key))
            return *v;
        if (2 * (used_ + 1) > slots_.size())
            rehash(slots_.size() < 16 ? 16 : (2 * (size_ + 1) > slots_.size() / 2 ? 2 * slots_.size() : slots_.size()));
        for (std::size_t i = hash(key);; i = (i + 1) & mask_)
        {
            Slot& s = slots_[i];
            if (s.key == empty_key || s.key == dead_key)
            {
                if (s.key == empty_key)
                    ++used_;
                s.key = key;
                s.value = 0;
                ++size_;
                return s.value;
            }
        }
    }
    bool erase(std::uint64_t key)
    {
        if (slots_.empty())
            return false;
        for (std::size_t i = hash(key);; i = (i + 1) & mask_)
        {
            Slot& s = slots_[i];
            if (s.key == key)
            {
                s.key = dead_key;
                --size_;
                return true;
            }
            if (s.key == empty_key)
                return false;
        }
    }

private:
    struct Slot
    {
        std::uint64_t key = empty_key;
        std::uint32_t value = 0;
    };
    std::size_t hash(std::uint64_t k) const
    {
        k ^= k >> 33;
        k *= 0xff51afd7ed558ccdull;
        k ^= k >> 33;
        return static_cast<std::size_t>(k) & mask_;
    }
    void rehash(std::size_t cap)
    {
        std::vector<Slot> old;
        old.swap(slots_);
        slots_.assign(cap, Slot{});
        mask_ = cap - 1;
        size_ = used_ = 0;
        for (const Slot& s : old)
            if (s.key != empty_key && s.key != dead_key)
                (*this)[s.key] = s.value;
    }
    std::vector<Slot> slots_;
    std::size_t mask_ = 0, size_ = 0, used_ = 0;
};

} // namespace engine::detail
