#pragma once
//! \file bench.h
//! \brief Pieces of surfmend-bench shared by its translation units: the one-configuration runs
//! done in a fresh child process, and the process helpers the parent uses to start them.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace bench {

//! What one run measured, as named numbers (seconds, bytes, counts). The child prints it as one
//! `key=value ...` line on stdout and the parent parses it back.
using Figures = std::map<std::string, double>;

std::string format_figures(const Figures& figures);
Figures parse_figures(const std::string& line);

//! VmHWM (peak resident set) of this process in bytes, from /proc/self/status; 0 if unknown.
std::uint64_t vm_hwm_bytes();

//! CPU time (user + system) this process has used, in seconds. Under load from elsewhere it is
//! a steadier estimate of the time on an idle core than the wall time.
double process_cpu_seconds();

//! Touches \p bytes of fresh anonymous memory (huge pages asked for) and frees them. Run in a
//! child just before a measured run, it leaves that much memory backed and free, so every tool
//! starts from the same state: on a VM whose host reclaims free guest memory, the first touch
//! of reclaimed memory costs far more than the run's own work.
void touch_memory(std::size_t bytes);

//! Pins the calling process to \p cpu. \return false (errno set) if the kernel refused.
bool pin_to_cpu(int cpu);

//! The CPUs this process may run on, in increasing order.
std::vector<int> allowed_cpus();

//! Our read_model + weld_vertices, exact (\p tolerant false) or with a relative tolerance of
//! 1e-7 of the bounding-box diagonal. Figures: facets, vertices, read_s, weld_s (wall),
//! read_cpu_s, weld_cpu_s, hwm_base, hwm_read, hwm_end. \throw whatever the engine throws.
Figures run_ours(const std::string& path, bool tolerant);

//! OpenMesh::IO::read_mesh into a TriMesh_ArrayKernelT<> (its STL reader welds exactly).
//! Figures: facets, vertices, read_s, read_cpu_s, hwm_base, hwm_end.
//! \throw std::runtime_error if read_mesh fails.
Figures run_openmesh(const std::string& path);

//! The outcome of a child process.
struct ChildRun
{
    bool ok = false;            //!< started, exited with status 0
    std::string error;          //!< why not, when !ok
    double wall_s = 0;          //!< from just before starting it to the end of wait4()
    double cpu_s = 0;           //!< its user + system time (rusage)
    std::uint64_t max_rss = 0;  //!< bytes, rusage ru_maxrss of the child (see spawn_and_wait)
    std::uint64_t exit_hwm = 0; //!< bytes, its VmHWM read at its exit (only with trace_exit)
    std::string out;            //!< its stdout (empty unless captured)
};

//! Starts \p argv (argv[0] is the program path), pinned to \p cpu (-1: not pinned), and waits.
//! Without \p trace_exit it uses posix_spawn (vfork-like, no copy of our pages); the child's
//! ru_maxrss then also counts our own peak (the kernel records the pre-exec peak at exec), which
//! is why our own runs read VmHWM themselves. With \p trace_exit the child is forked, pins itself
//! and is traced (PTRACE_O_TRACEEXIT) so its VmHWM can be read from /proc when it exits: the
//! peak of the program itself, for tools that cannot report it (admesh).
ChildRun spawn_and_wait(const std::vector<std::string>& argv, int cpu, bool capture_stdout,
                        bool trace_exit = false);

} // namespace bench
