// Process helpers of surfmend-bench: peak memory from /proc, CPU pinning, child processes.
#include <fcntl.h>
#include <sched.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/ptrace.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include "bench.h"

extern char** environ;

namespace bench {

std::string format_figures(const Figures& figures)
{
    std::ostringstream out;
    out.precision(17);
    for (const auto& [key, value] : figures)
        out << key << '=' << value << ' ';
    return out.str();
}

Figures parse_figures(const std::string& line)
{
    Figures figures;
    std::istringstream in(line);
    std::string item;
    while (in >> item)
    {
        const auto eq = item.find('=');
        if (eq == std::string::npos)
            continue;
        figures[item.substr(0, eq)] = std::stod(item.substr(eq + 1));
    }
    return figures;
}

std::uint64_t vm_hwm_bytes()
{
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
    {
        if (line.rfind("VmHWM:", 0) == 0)
            return std::stoull(line.substr(6)) * 1024; // the kernel prints kB
    }
    return 0;
}

double process_cpu_seconds()
{
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void touch_memory(std::size_t bytes)
{
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED)
        return;
#ifdef MADV_HUGEPAGE
    madvise(p, bytes, MADV_HUGEPAGE);
#endif
    auto* bytes_p = static_cast<volatile char*>(p);
    for (std::size_t i = 0; i < bytes; i += 4096)
        bytes_p[i] = 1;
    munmap(p, bytes);
}

bool pin_to_cpu(int cpu)
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return sched_setaffinity(0, sizeof set, &set) == 0;
}

std::vector<int> allowed_cpus()
{
    std::vector<int> cpus;
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) != 0)
        return cpus;
    for (int i = 0; i < CPU_SETSIZE; ++i)
    {
        if (CPU_ISSET(i, &set))
            cpus.push_back(i);
    }
    return cpus;
}

namespace {

std::uint64_t vm_hwm_of(pid_t pid)
{
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(status, line))
    {
        if (line.rfind("VmHWM:", 0) == 0)
            return std::stoull(line.substr(6)) * 1024;
    }
    return 0;
}

std::string read_all(int fd)
{
    std::string out;
    lseek(fd, 0, SEEK_SET);
    char buffer[4096];
    for (;;)
    {
        const ssize_t n = read(fd, buffer, sizeof buffer);
        if (n > 0)
            out.append(buffer, static_cast<std::size_t>(n));
        else if (n == 0 || errno != EINTR)
            break;
    }
    return out;
}

// fork + PTRACE_TRACEME + exec: the child stops at its exec and we ask for an exit stop.
pid_t start_traced(char* const* args, int cpu, int out_fd)
{
    const pid_t pid = fork();
    if (pid != 0)
        return pid;
    // In the child: async-signal-safe calls only until exec.
    dup2(out_fd, STDOUT_FILENO);
    if (cpu >= 0)
        pin_to_cpu(cpu);
    ptrace(PTRACE_TRACEME, 0, nullptr, nullptr);
    execv(args[0], args);
    _exit(127);
}

} // namespace

ChildRun spawn_and_wait(const std::vector<std::string>& argv, int cpu, bool capture_stdout,
                        bool trace_exit)
{
    ChildRun run;
    std::vector<char*> args;
    for (const auto& a : argv)
        args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);

    // stdout goes to an anonymous file read after the end, not a pipe: a traced child stops
    // before writing anything, and a pipe would need reading while we wait.
    const int out_fd = capture_stdout ? memfd_create("surfmend-bench-out", MFD_CLOEXEC)
                                      : open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (out_fd < 0)
    {
        run.error = std::string("cannot open the child's stdout: ") + std::strerror(errno);
        return run;
    }

    const auto start = std::chrono::steady_clock::now();
    pid_t pid = -1;
    if (trace_exit)
    {
        pid = start_traced(args.data(), cpu, out_fd);
        if (pid < 0)
        {
            run.error = std::string("fork: ") + std::strerror(errno);
            close(out_fd);
            return run;
        }
    }
    else
    {
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
        // The child inherits the affinity at creation; restore ours right after.
        cpu_set_t saved;
        CPU_ZERO(&saved);
        const bool have_saved = sched_getaffinity(0, sizeof saved, &saved) == 0;
        if (cpu >= 0)
            pin_to_cpu(cpu);
        const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
        if (have_saved)
            sched_setaffinity(0, sizeof saved, &saved);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0)
        {
            run.error = argv[0] + ": " + std::strerror(rc);
            close(out_fd);
            return run;
        }
    }

    int status = 0;
    rusage usage{};
    bool exec_seen = false;
    for (;;)
    {
        if (wait4(pid, &status, 0, &usage) < 0)
        {
            if (errno == EINTR)
                continue;
            run.error = std::string("wait4: ") + std::strerror(errno);
            close(out_fd);
            return run;
        }
        if (!WIFSTOPPED(status))
            break;
        // Traced child: the exec stop, the exit stop, or a signal to pass on.
        long forward = 0;
        if (status >> 8 == (SIGTRAP | (PTRACE_EVENT_EXIT << 8)))
            run.exit_hwm = vm_hwm_of(pid);
        else if (!exec_seen && WSTOPSIG(status) == SIGTRAP)
        {
            exec_seen = true;
            ptrace(PTRACE_SETOPTIONS, pid, nullptr,
                   reinterpret_cast<void*>(PTRACE_O_TRACEEXIT | PTRACE_O_EXITKILL));
        }
        else
            forward = WSTOPSIG(status);
        ptrace(PTRACE_CONT, pid, nullptr, reinterpret_cast<void*>(forward));
    }
    run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    run.max_rss = static_cast<std::uint64_t>(usage.ru_maxrss) * 1024; // Linux reports KiB
    const auto seconds = [](const timeval& t)
    { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
    run.cpu_s = seconds(usage.ru_utime) + seconds(usage.ru_stime);
    if (capture_stdout)
        run.out = read_all(out_fd);
    close(out_fd);

    if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
        run.ok = true;
    else if (WIFEXITED(status))
        run.error = "exit status " + std::to_string(WEXITSTATUS(status));
    else if (WIFSIGNALED(status))
        run.error = std::string("killed by signal ") + strsignal(WTERMSIG(status));
    else
        run.error = "abnormal end";
    return run;
}

} // namespace bench
