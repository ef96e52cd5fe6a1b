#include "engine/core/memory.h"

#include <cstdint>

#include <sys/mman.h>

namespace engine {

void advise_huge_pages(const void* p, std::size_t bytes)
{
#ifdef MADV_HUGEPAGE
    constexpr std::uintptr_t page = 4096;
    constexpr std::size_t worth_it = 8u << 20;
    const auto b = (reinterpret_cast<std::uintptr_t>(p) + page - 1) & ~(page - 1);
    const auto e = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(page - 1);
    if (bytes >= worth_it && e > b)
        (void)::madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE); // only a hint
#else
    (void)p;
    (void)bytes;
#endif
}

} // namespace engine
