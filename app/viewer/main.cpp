// surfmend: the viewer. See options.h for the command line, script.h for --script.
#include <cstdio>
#include <exception>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "viewer/options.h"
#include "viewer/script.h"
#include "viewer/viewer.h"

namespace {

//! Mesa's software rasteriser (llvmpipe, what Xvfb and most VMs give) mallocs its bins anew
//! every frame: ~30 MB for 150 k triangles. glibc hands the freed top of the heap back to the
//! kernel (trim threshold 128 KiB), so every frame faults those pages in again, and a page
//! fault is expensive in a VM: measured here, 75 % of a 150 k-triangle frame (420 ms -> 120 ms
//! with the heap kept). Keep up to 512 MiB of free heap, serve blocks up to 64 MiB from the
//! heap; larger ones (a big model's arrays) still come from mmap and go back when freed.
void keep_freed_heap()
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    mallopt(M_TOP_PAD, 32 << 20);
#endif
}

} // namespace

int main(int argc, char** argv)
{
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
