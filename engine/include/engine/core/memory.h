#pragma once
//! \file memory.h
//! \brief Large-buffer helpers shared by the readers and the stages.
#include <cstddef>
#include <vector>

namespace engine {

//! Hints the kernel to back [p, p + bytes) with transparent huge pages before it is first
//! touched: fresh memory otherwise faults in one 4 KB page at a time, and on this project's VMs
//! those faults cost more than parsing or hashing (perf, 2 M-facet binary STL: 80 % of the read,
//! half of the weld). Only a hint; ignored below 8 MB.
void advise_huge_pages(const void* p, std::size_t bytes);

//! reserve() plus advise_huge_pages() for an empty vector about to be filled.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n)
{
    if (!v.empty() || n <= v.capacity())
        return;
    v.reserve(n);
    advise_huge_pages(v.data(), n * sizeof(T));
}

//! resize() of an empty vector with the huge-page hint first.
template <class T>
void resize_huge(std::vector<T>& v, std::size_t n)
{
    reserve_huge(v, n);
    v.resize(n);
}

} // namespace engine
