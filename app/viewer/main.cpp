// surfmend: the viewer. See options.h for the command line, script.h for --script.
#include <cstdio>
#include <cstdlib>
#include <exception>
#if defined(__GLIBC__)
#include <malloc.h>
#include <unistd.h>
#endif

#include "viewer/options.h"
#include "viewer/script.h"
#include "viewer/viewer.h"

namespace {

//! Mesa's software rasteriser (llvmpipe, what Xvfb and most VMs give) mallocs its bins anew
//! every frame: ~30 MB for 150 k triangles. glibc hands the freed top of the heap back to the
//! kernel (trim threshold 128 KiB), so every frame faults those pages in again, and a page
//! fault is expensive in a VM: measured here, 75 % of a 150 k-triangle frame (420 ms -> 120 ms
//! with the heap kept). Keep up to 512 MiB of free heap, serve blocks up to 32 MiB (glibc's
//! largest mmap threshold) from the heap; larger ones (a big model's arrays) still come from
//! mmap and go back when freed.
void keep_freed_heap()
{
#if defined(__GLIBC__)
    // Best effort: under a sanitizer (its own allocator) these are refused, and that is fine.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    mallopt(M_TOP_PAD, 32 << 20);
#endif
}

//! The large blocks (a big model's GL buffers, which llvmpipe allocates and zero-fills) are
//! mmap'd and faulted in 4 KiB at a time: uploading 2 M facets took 4.1 s, 0.8 s with glibc's
//! transparent huge pages for malloc (the tunable glibc.malloc.hugetlb=1, read only at start,
//! and the kernel's THP mode here is "madvise"). So the viewer starts itself again once with it,
//! unless GLIBC_TUNABLES is set already (then it is the user's choice) or SURFMEND_NO_REEXEC is.
void restart_with_huge_pages(char** argv)
{
#if defined(__GLIBC__) && defined(__linux__)
    if (std::getenv("GLIBC_TUNABLES") || std::getenv("SURFMEND_NO_REEXEC"))
        return;
    if (setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 0) != 0)
        return;
    execv("/proc/self/exe", argv);
    unsetenv("GLIBC_TUNABLES"); // exec failed: go on as we are
#else
    (void)argv;
#endif
}

} // namespace

int main(int argc, char** argv)
{
    restart_with_huge_pages(argv);
    keep_freed_heap();
    try
    {
        app::Options options;
        if (const auto code = app::parse_options(argc, argv, options))
            return *code;
        std::vector<app::Command> commands;
        try
        {
            // The whole script is checked before a window opens.
            commands = app::batch_commands(options);
        }
        catch (const app::ScriptError& e)
        {
            std::fprintf(stderr, "surfmend: %s\n", e.what());
            return 2;
        }
        app::Viewer viewer(std::move(options), std::move(commands));
        return viewer.run();
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "surfmend: %s\n", e.what());
        return 1;
    }
}
