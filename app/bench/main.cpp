// surfmend-bench: read + weld throughput and peak memory on binary STL, against OpenMesh's STL
// reader and admesh, measured in the same run. Not a test: it prints figures (docs/benchmarks.md).
//
// Every configuration runs in a fresh child process (this program re-executed with the hidden
// `--one KIND FILE` mode, or admesh itself), pinned to one CPU, so each peak is that run's own.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench.h"

#ifndef SURFMEND_BENCH_ADMESH
#define SURFMEND_BENCH_ADMESH "/usr/bin/admesh"
#endif
#ifndef SURFMEND_BENCH_PYTHON
#define SURFMEND_BENCH_PYTHON "/usr/bin/python3"
#endif
#ifndef SURFMEND_BENCH_MESHSTATS
#define SURFMEND_BENCH_MESHSTATS "/work/shared/tools/meshstats.py"
#endif

namespace fs = std::filesystem;

namespace {

constexpr const char* usage_text =
    "usage: surfmend-bench [options] FILE...\n"
    "  Read + weld throughput and peak memory per file, against OpenMesh and admesh.\n"
    "  --repeat N        runs per configuration, best time is kept (default 3)\n"
    "  --json OUT        also write every figure to OUT\n"
    "  --cpu K           CPU every run is pinned to (default: the last one allowed)\n"
    "  --tools LIST      comma list of exact,tol,openmesh,admesh (default: all)\n"
    "  --admesh PATH     admesh executable (default " SURFMEND_BENCH_ADMESH ")\n"
    "  --python PATH     python with numpy, for meshstats.py convert\n"
    "                    (default " SURFMEND_BENCH_PYTHON ")\n"
    "  --meshstats PATH  meshstats.py, converts non-STL inputs\n"
    "                    (default " SURFMEND_BENCH_MESHSTATS ")\n"
    "  --tmp DIR         where converted inputs go (default $TMPDIR/surfmend-bench)\n"
    "  --no-warm         skip the memory warm-up before each run (see docs/benchmarks.md)\n"
    "  --thp             run every tool with GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (malloc asks\n"
    "                    for transparent huge pages): shows what page faults cost\n";

struct Settings
{
    int repeat = 3;
    std::string json_path;
    int cpu = -1;
    std::vector<std::string> tools{"exact", "tol", "openmesh", "admesh"};
    std::string admesh = SURFMEND_BENCH_ADMESH;
    std::string python = SURFMEND_BENCH_PYTHON;
    std::string meshstats = SURFMEND_BENCH_MESHSTATS;
    std::string tmp_dir;
    bool thp = false;
    bool warm = true;
    std::vector<std::string> files;
};

// Every run of every configuration of one input file.
struct FileRuns
{
    std::string input;    // as given on the command line
    std::string measured; // the STL all tools read (input itself, or its conversion)
    std::string note;
    std::map<std::string, std::vector<bench::Figures>> runs; // configuration -> repetitions
    std::map<std::string, std::string> errors;               // configuration -> last error
};

bool has_tool(const Settings& s, const std::string& tool)
{
    return std::find(s.tools.begin(), s.tools.end(), tool) != s.tools.end();
}

std::string lower(std::string s)
{
    for (char& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// A file OpenMesh and admesh read as it is: an uncompressed .stl.
bool is_plain_stl(const std::string& path)
{
    const std::string p = lower(path);
    return p.size() > 4 && p.compare(p.size() - 4, 4, ".stl") == 0;
}

std::string self_exe()
{
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("surfmend-bench") : p.string();
}

double min_of(const std::vector<bench::Figures>& runs, const std::string& key)
{
    double best = std::numeric_limits<double>::quiet_NaN();
    for (const auto& r : runs)
    {
        const auto it = r.find(key);
        if (it != r.end() && !(it->second >= best))
            best = it->second;
    }
    return best;
}

double max_of(const std::vector<bench::Figures>& runs, const std::string& key)
{
    double worst = std::numeric_limits<double>::quiet_NaN();
    for (const auto& r : runs)
    {
        const auto it = r.find(key);
        if (it != r.end() && !(it->second <= worst))
            worst = it->second;
    }
    return worst;
}

std::string fixed(double v, int digits)
{
    if (v != v)
        return "—";
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
    return buffer;
}

std::string grouped(double v)
{
    if (v != v)
        return "—";
    const std::string digits = std::to_string(static_cast<long long>(v));
    std::string out;
    for (std::size_t i = 0; i < digits.size(); ++i)
    {
        if (i > 0 && (digits.size() - i) % 3 == 0)
            out += ' ';
        out += digits[i];
    }
    return out;
}

std::string now_text()
{
    const std::time_t t = std::time(nullptr);
    char buffer[64];
    std::strftime(buffer, sizeof buffer, "%Y-%m-%d %H:%M:%S %Z", std::localtime(&t));
    return buffer;
}

std::string load_text()
{
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) != 3)
        return "unknown";
    return fixed(load[0], 2) + " " + fixed(load[1], 2) + " " + fixed(load[2], 2);
}

std::string cpu_model()
{
    std::ifstream info("/proc/cpuinfo");
    std::string line;
    while (std::getline(info, line))
    {
        if (line.rfind("model name", 0) == 0)
        {
            const auto colon = line.find(':');
            return colon == std::string::npos ? line : line.substr(colon + 2);
        }
    }
    return "unknown CPU";
}

// The first count admesh prints after "Number of facets" (the file's, before any repair).
double admesh_facets(const std::string& out)
{
    static const std::regex pattern(R"(Number of facets\s*:\s*(\d+))");
    std::smatch m;
    if (std::regex_search(out, m, pattern))
        return std::stod(m[1].str());
    return std::numeric_limits<double>::quiet_NaN();
}

// A tetrahedron as binary STL (admesh refuses files under 4 facets): admesh's peak on it is its
// baseline, subtracted from its peaks as ours is.
std::string write_tiny_stl(const std::string& dir)
{
    const std::string path = dir + "/tetrahedron.stl";
    std::ofstream out(path, std::ios::binary);
    char header[80] = "surfmend-bench baseline: a tetrahedron";
    out.write(header, sizeof header);
    const std::uint32_t n = 4;
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    const float p[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
    for (const auto& f : faces)
    {
        const float normal[3] = {0, 0, 0}; // readers recompute it; admesh checks nothing here
        out.write(reinterpret_cast<const char*>(normal), sizeof normal);
        for (int c : f)
            out.write(reinterpret_cast<const char*>(p[c]), sizeof p[c]);
        const std::uint16_t attribute = 0;
        out.write(reinterpret_cast<const char*>(&attribute), sizeof attribute);
    }
    return path;
}

// The hidden child mode: one configuration on one file, figures on stdout.
int run_one(const std::string& kind, const std::string& path, int cpu)
{
    if (cpu >= 0 && !bench::pin_to_cpu(cpu))
        std::cerr << "surfmend-bench: cannot pin to CPU " << cpu << "\n";
    try
    {
        bench::Figures figures;
        if (kind == "warm")
        {
            bench::touch_memory(static_cast<std::size_t>(std::stoull(path)));
            return 0;
        }
        if (kind == "exact" || kind == "tol")
            figures = bench::run_ours(path, kind == "tol");
        else if (kind == "openmesh")
            figures = bench::run_openmesh(path);
        else
        {
            std::cerr << "surfmend-bench: unknown --one kind " << kind << "\n";
            return 2;
        }
        std::cout << bench::format_figures(figures) << std::endl;
        return 0;
    }
    catch (const std::exception& e)
    {
        std::cerr << "surfmend-bench --one " << kind << ": " << e.what() << "\n";
        return 1;
    }
}

// Converts a non-STL input once (meshstats.py convert: fan triangulation, float32) and
// returns the STL; reuses a conversion newer than the input.
std::string converted_stl(const Settings& s, const std::string& input, std::string& note)
{
    const std::string out = s.tmp_dir + "/" + fs::path(input).filename().string() + ".stl";
    std::error_code ec;
    const bool fresh = fs::exists(out, ec) &&
                       fs::last_write_time(out, ec) >= fs::last_write_time(input, ec);
    if (!fresh)
    {
        std::cerr << "converting " << input << " -> " << out << " (meshstats.py convert)\n";
        // Through a temporary name, so an interrupted conversion is never taken for a fresh one.
        const std::string partial = out + ".partial.stl";
        const bench::ChildRun run =
            bench::spawn_and_wait({s.python, s.meshstats, "convert", input, partial}, -1, false);
        std::error_code rename_error;
        if (run.ok)
            fs::rename(partial, out, rename_error);
        if (!run.ok || rename_error)
        {
            note = "conversion failed (" + (run.ok ? rename_error.message() : run.error) + ")";
            fs::remove(partial, rename_error);
            return "";
        }
    }
    note = "converted once to binary STL " + out +
           " with meshstats.py convert; every tool read that";
    return out;
}

void measure_child(const Settings& s, const std::string& kind, const std::string& stl,
                   FileRuns& file)
{
    const bench::ChildRun run =
        bench::spawn_and_wait({self_exe(), "--one", kind, "--cpu", std::to_string(s.cpu), stl},
                              s.cpu, true);
    if (!run.ok)
    {
        file.errors[kind] = run.error;
        return;
    }
    bench::Figures figures = bench::parse_figures(run.out);
    figures["wall_s"] = run.wall_s;
    figures["max_rss"] = static_cast<double>(run.max_rss);
    file.runs[kind].push_back(figures);
}

void measure_admesh(const Settings& s, const std::string& stl, FileRuns& file)
{
    // --exact: read + exact edge matching only. Without an option admesh runs every repair
    // (nearby, remove-unconnected, fill-holes, normals), which is not what we compare.
    const bench::ChildRun run =
        bench::spawn_and_wait({s.admesh, "--exact", stl}, s.cpu, true, true);
    if (!run.ok)
    {
        file.errors["admesh"] = run.error;
        return;
    }
    file.runs["admesh"].push_back({{"wall_s", run.wall_s},
                                   {"cpu_s", run.cpu_s},
                                   {"hwm_end", static_cast<double>(run.exit_hwm)},
                                   {"max_rss", static_cast<double>(run.max_rss)},
                                   {"facets", admesh_facets(run.out)}});
}

// What the tables show for one file: wall seconds, and CPU seconds (user + system) of the same
// runs as a check on load from elsewhere.
struct Summary
{
    double facets = 0;
    double read_s = 0, weld_exact_s = 0, weld_tol_s = 0, total_s = 0, rate = 0;
    double read_cpu = 0, weld_exact_cpu = 0, weld_tol_cpu = 0, total_cpu = 0, rate_cpu = 0;
    double peak_abs = 0, peak_net = 0, read_net = 0, tol_net = 0;
    double openmesh_s = 0, openmesh_cpu = 0, openmesh_net = 0, openmesh_abs = 0;
    double admesh_s = 0, admesh_cpu = 0, admesh_net = 0, admesh_abs = 0;
};

// Best over \p runs of the sum of \p a and \p b in one run (not the sum of two bests).
double min_sum(const std::vector<bench::Figures>& runs, const std::string& a, const std::string& b)
{
    double best = std::numeric_limits<double>::quiet_NaN();
    for (const auto& r : runs)
    {
        const auto ia = r.find(a);
        const auto ib = r.find(b);
        if (ia == r.end() || ib == r.end())
            continue;
        const double v = ia->second + ib->second;
        if (!(v >= best))
            best = v;
    }
    return best;
}

// Worst over \p runs of \p end_key minus the run's own baseline \p base_key.
double max_net(const std::vector<bench::Figures>& runs, const std::string& end_key,
               const std::string& base_key)
{
    double worst = std::numeric_limits<double>::quiet_NaN();
    for (const auto& r : runs)
    {
        const auto ie = r.find(end_key);
        const auto ib = r.find(base_key);
        if (ie == r.end() || ib == r.end())
            continue;
        const double v = ie->second - ib->second;
        if (!(v <= worst))
            worst = v;
    }
    return worst;
}

const std::vector<bench::Figures>& runs_of(const FileRuns& file, const std::string& kind)
{
    static const std::vector<bench::Figures> none;
    const auto it = file.runs.find(kind);
    return it == file.runs.end() ? none : it->second;
}

Summary summarize(const FileRuns& file, double admesh_base)
{
    const auto& exact = runs_of(file, "exact");
    const auto& tol = runs_of(file, "tol");
    const auto& om = runs_of(file, "openmesh");
    const auto& am = runs_of(file, "admesh");

    Summary m;
    m.facets = max_of(exact, "facets");
    if (m.facets != m.facets)
        m.facets = max_of(tol, "facets");
    if (m.facets != m.facets)
        m.facets = max_of(am, "facets");

    // Both of our configurations read the same file: best read time over all of them.
    std::vector<bench::Figures> ours = exact;
    ours.insert(ours.end(), tol.begin(), tol.end());
    m.read_s = min_of(ours, "read_s");
    m.read_cpu = min_of(ours, "read_cpu_s");
    m.weld_exact_s = min_of(exact, "weld_s");
    m.weld_exact_cpu = min_of(exact, "weld_cpu_s");
    m.weld_tol_s = min_of(tol, "weld_s");
    m.weld_tol_cpu = min_of(tol, "weld_cpu_s");
    m.total_s = min_sum(exact, "read_s", "weld_s");
    m.total_cpu = min_sum(exact, "read_cpu_s", "weld_cpu_s");
    m.rate = m.facets / m.total_s;
    m.rate_cpu = m.facets / m.total_cpu;

    m.peak_abs = max_of(exact, "hwm_end");
    m.peak_net = max_net(exact, "hwm_end", "hwm_base");
    m.read_net = max_net(ours, "hwm_read", "hwm_base");
    m.tol_net = max_net(tol, "hwm_end", "hwm_base");

    m.openmesh_s = min_of(om, "read_s");
    m.openmesh_cpu = min_of(om, "read_cpu_s");
    m.openmesh_abs = max_of(om, "hwm_end");
    m.openmesh_net = max_net(om, "hwm_end", "hwm_base");

    m.admesh_s = min_of(am, "wall_s");
    m.admesh_cpu = min_of(am, "cpu_s");
    m.admesh_abs = max_of(am, "hwm_end");
    m.admesh_net = m.admesh_abs - admesh_base;
    return m;
}

std::string mib(double bytes)
{
    return fixed(bytes / (1024.0 * 1024.0), 1);
}

// "wall (cpu)" with \p digits decimals.
std::string pair(double wall, double cpu, int digits)
{
    return fixed(wall, digits) + " (" + fixed(cpu, digits) + ")";
}

void print_tables(const std::vector<FileRuns>& files, const std::vector<Summary>& sums)
{
    std::cout << "\n### read + weld (surfmend); times: wall s (CPU s)\n\n"
                 "| file | facets | read s | weld s exact | weld s ε=1e-7·diag"
                 " | read+weld Mfacets/s | peak MiB | peak B/facet | after read B/facet"
                 " | ε-weld peak B/facet |\n"
                 "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (std::size_t i = 0; i < files.size(); ++i)
    {
        const Summary& m = sums[i];
        std::cout << "| " << fs::path(files[i].input).filename().string() << " | "
                  << grouped(m.facets) << " | " << pair(m.read_s, m.read_cpu, 3) << " | "
                  << pair(m.weld_exact_s, m.weld_exact_cpu, 3) << " | "
                  << pair(m.weld_tol_s, m.weld_tol_cpu, 3) << " | "
                  << pair(m.rate / 1e6, m.rate_cpu / 1e6, 2) << " | " << mib(m.peak_abs) << " | "
                  << fixed(m.peak_net / m.facets, 1) << " | " << fixed(m.read_net / m.facets, 1)
                  << " | " << fixed(m.tol_net / m.facets, 1) << " |\n";
    }

    std::cout << "\n### against OpenMesh and admesh (same run, same STL, same CPU); "
                 "times: wall s (CPU s)\n\n"
                 "| file | ours s | OpenMesh s | admesh -e s | OpenMesh/ours time"
                 " | admesh/ours time | ours B/facet | OpenMesh B/facet | admesh B/facet"
                 " | OpenMesh/ours mem | admesh/ours mem |\n"
                 "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (std::size_t i = 0; i < files.size(); ++i)
    {
        const Summary& m = sums[i];
        std::cout << "| " << fs::path(files[i].input).filename().string() << " | "
                  << pair(m.total_s, m.total_cpu, 3) << " | "
                  << pair(m.openmesh_s, m.openmesh_cpu, 3) << " | "
                  << pair(m.admesh_s, m.admesh_cpu, 3) << " | "
                  << pair(m.openmesh_s / m.total_s, m.openmesh_cpu / m.total_cpu, 2) << " | "
                  << pair(m.admesh_s / m.total_s, m.admesh_cpu / m.total_cpu, 2) << " | "
                  << fixed(m.peak_net / m.facets, 1) << " | "
                  << fixed(m.openmesh_net / m.facets, 1) << " | "
                  << fixed(m.admesh_net / m.facets, 1) << " | "
                  << fixed(m.openmesh_net / m.peak_net, 2) << " | "
                  << fixed(m.admesh_net / m.peak_net, 2) << " |\n";
    }

    std::cout << "\n";
    for (std::size_t i = 0; i < files.size(); ++i)
    {
        const Summary& m = sums[i];
        const std::string name = fs::path(files[i].input).filename().string();
        if (!files[i].note.empty())
            std::cout << "- " << name << ": " << files[i].note << "\n";
        for (const auto& [kind, error] : files[i].errors)
            std::cout << "- " << name << ": " << kind << " failed: " << error << "\n";
        if (m.rate == m.rate)
        {
            std::cout << "- " << name << ": target ≥ 5 Mfacets/s "
                      << (m.rate >= 5e6 ? "met" : "MISSED") << " (" << fixed(m.rate / 1e6, 2)
                      << " wall, " << fixed(m.rate_cpu / 1e6, 2) << " CPU), target ≤ 120 B/facet "
                      << (m.peak_net / m.facets <= 120 ? "met" : "MISSED") << " ("
                      << fixed(m.peak_net / m.facets, 1) << ")\n";
        }
    }
}

nlohmann::json to_json(const FileRuns& file, const Summary& m)
{
    nlohmann::json j;
    j["input"] = file.input;
    j["measured"] = file.measured;
    j["note"] = file.note;
    j["errors"] = file.errors;
    j["runs"] = file.runs;
    const auto num = [](double v) { return v == v ? nlohmann::json(v) : nlohmann::json(nullptr); };
    j["summary"] = {{"facets", num(m.facets)},
                    {"read_s", num(m.read_s)},
                    {"read_cpu_s", num(m.read_cpu)},
                    {"weld_exact_s", num(m.weld_exact_s)},
                    {"weld_exact_cpu_s", num(m.weld_exact_cpu)},
                    {"weld_tol_s", num(m.weld_tol_s)},
                    {"weld_tol_cpu_s", num(m.weld_tol_cpu)},
                    {"read_weld_s", num(m.total_s)},
                    {"read_weld_cpu_s", num(m.total_cpu)},
                    {"facets_per_s", num(m.rate)},
                    {"facets_per_cpu_s", num(m.rate_cpu)},
                    {"peak_bytes", num(m.peak_abs)},
                    {"peak_net_bytes", num(m.peak_net)},
                    {"peak_bytes_per_facet", num(m.peak_net / m.facets)},
                    {"read_net_bytes", num(m.read_net)},
                    {"tol_peak_net_bytes", num(m.tol_net)},
                    {"openmesh_s", num(m.openmesh_s)},
                    {"openmesh_cpu_s", num(m.openmesh_cpu)},
                    {"openmesh_peak_bytes", num(m.openmesh_abs)},
                    {"openmesh_peak_net_bytes", num(m.openmesh_net)},
                    {"admesh_s", num(m.admesh_s)},
                    {"admesh_cpu_s", num(m.admesh_cpu)},
                    {"admesh_peak_bytes", num(m.admesh_abs)},
                    {"admesh_peak_net_bytes", num(m.admesh_net)}};
    return j;
}

bool parse_args(int argc, char** argv, Settings& s, std::string& one_kind)
{
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        const auto value = [&]() -> std::string
        {
            if (i + 1 >= argc)
                throw std::invalid_argument(a + " needs a value");
            return argv[++i];
        };
        if (a == "-h" || a == "--help")
            return false;
        else if (a == "--repeat")
            s.repeat = std::max(1, std::stoi(value()));
        else if (a == "--json")
            s.json_path = value();
        else if (a == "--cpu")
            s.cpu = std::stoi(value());
        else if (a == "--admesh")
            s.admesh = value();
        else if (a == "--python")
            s.python = value();
        else if (a == "--meshstats")
            s.meshstats = value();
        else if (a == "--tmp")
            s.tmp_dir = value();
        else if (a == "--no-warm")
            s.warm = false;
        else if (a == "--thp")
            s.thp = true;
        else if (a == "--one")
            one_kind = value();
        else if (a == "--tools")
        {
            s.tools.clear();
            std::istringstream list(value());
            std::string tool;
            while (std::getline(list, tool, ','))
            {
                if (tool != "exact" && tool != "tol" && tool != "openmesh" && tool != "admesh")
                    throw std::invalid_argument("unknown tool " + tool);
                s.tools.push_back(tool);
            }
        }
        else if (!a.empty() && a[0] == '-')
            throw std::invalid_argument("unknown option " + a);
        else
            s.files.push_back(a);
    }
    return !s.files.empty();
}

} // namespace

int main(int argc, char** argv)
{
    Settings s;
    std::string one_kind;
    try
    {
        if (!parse_args(argc, argv, s, one_kind))
        {
            std::cerr << usage_text;
            return 2;
        }
    }
    catch (const std::exception& e)
    {
        std::cerr << "surfmend-bench: " << e.what() << "\n" << usage_text;
        return 2;
    }
    if (!one_kind.empty())
        return run_one(one_kind, s.files.front(), s.cpu);

    if (s.cpu < 0)
    {
        const std::vector<int> cpus = bench::allowed_cpus();
        s.cpu = cpus.empty() ? 0 : cpus.back();
    }
    if (s.tmp_dir.empty())
    {
        const char* tmp = std::getenv("TMPDIR");
        s.tmp_dir = std::string(tmp && *tmp ? tmp : "/tmp") + "/surfmend-bench";
    }
    std::error_code ec;
    fs::create_directories(s.tmp_dir, ec);
    if (s.thp)
    {
        // Children inherit it (posix_spawn and execv pass environ); malloc then madvises its
        // mmap'd blocks MADV_HUGEPAGE, which matters where first-touch page faults are dear.
        const char* old = std::getenv("GLIBC_TUNABLES");
        const std::string value =
            std::string(old && *old ? std::string(old) + ":" : "") + "glibc.malloc.hugetlb=1";
        setenv("GLIBC_TUNABLES", value.c_str(), 1);
    }

    const std::string load_before = load_text();
    std::cout << "surfmend-bench  " << now_text() << "\n"
              << "CPU: " << cpu_model() << ", every run pinned to CPU " << s.cpu << "; "
              << s.repeat << " runs per configuration, best time kept, worst peak kept"
              << (s.warm ? ", memory warmed before each run" : ", no memory warm-up") << "\n"
              << "load average before: " << load_before << "\n";
    if (s.thp)
        std::cout << "every tool run with GLIBC_TUNABLES=" << std::getenv("GLIBC_TUNABLES") << "\n";
#ifndef NDEBUG
    std::cout << "WARNING: assertions are on (not a Release build): times are not representative\n";
#endif
    std::cout.flush();

    // admesh's own baseline (its peak on a tetrahedron), subtracted from its peaks.
    double admesh_base = 0;
    if (has_tool(s, "admesh"))
    {
        const bench::ChildRun base = bench::spawn_and_wait(
            {s.admesh, "--exact", write_tiny_stl(s.tmp_dir)}, s.cpu, false, true);
        if (base.ok)
            admesh_base = static_cast<double>(base.exit_hwm);
        else
            std::cerr << "admesh baseline run failed: " << base.error << "\n";
    }

    std::vector<FileRuns> files;
    for (const std::string& input : s.files)
    {
        FileRuns file;
        file.input = input;
        file.measured = input;
        if (!fs::is_regular_file(input, ec))
        {
            file.errors["input"] = "not a readable file";
            files.push_back(file);
            continue;
        }
        if (!is_plain_stl(input))
            file.measured = converted_stl(s, input, file.note);
        if (file.measured.empty())
        {
            files.push_back(file);
            continue;
        }
        std::cerr << "measuring " << file.measured << "\n";
        // Enough for the largest peak (the ε-weld: ~250 B/facet, 5 x the STL's size).
        const std::uintmax_t size = fs::file_size(file.measured, ec);
        const std::uintmax_t warm_bytes = std::clamp<std::uintmax_t>(
            8 * size, std::uintmax_t{256} << 20, std::uintmax_t{4} << 30);
        const auto warm_up = [&]
        {
            if (s.warm)
                bench::spawn_and_wait(
                    {self_exe(), "--one", "warm", "--cpu", std::to_string(s.cpu),
                     std::to_string(warm_bytes)},
                    s.cpu, false);
        };
        // Repetitions outermost, so a burst of load from elsewhere hits every tool alike.
        for (int rep = 0; rep < s.repeat; ++rep)
        {
            for (const char* kind : {"exact", "tol", "openmesh"})
            {
                if (!has_tool(s, kind))
                    continue;
                warm_up();
                measure_child(s, kind, file.measured, file);
            }
            if (has_tool(s, "admesh"))
            {
                warm_up();
                measure_admesh(s, file.measured, file);
            }
        }
        files.push_back(file);
    }

    std::vector<Summary> sums;
    for (const auto& file : files)
        sums.push_back(summarize(file, admesh_base));
    print_tables(files, sums);
    const std::string load_after = load_text();
    std::cout << "\nload average after: " << load_after << "; admesh baseline peak (tetrahedron): "
              << mib(admesh_base) << " MiB\n";

    if (!s.json_path.empty())
    {
        nlohmann::json j;
        j["date"] = now_text();
        j["cpu"] = cpu_model();
        j["pinned_cpu"] = s.cpu;
        j["repeat"] = s.repeat;
        j["thp"] = s.thp;
        j["warm"] = s.warm;
        j["load_before"] = load_before;
        j["load_after"] = load_after;
        j["admesh_baseline_bytes"] = admesh_base;
        for (std::size_t i = 0; i < files.size(); ++i)
            j["files"].push_back(to_json(files[i], sums[i]));
        std::ofstream out(s.json_path);
        out << j.dump(2) << "\n";
        if (!out)
        {
            std::cerr << "surfmend-bench: cannot write " << s.json_path << "\n";
            return 1;
        }
    }
    // Figures were printed for whatever worked; a failed run still fails the command.
    const bool any_error = std::any_of(files.begin(), files.end(),
                                       [](const FileRuns& f) { return !f.errors.empty(); });
    return any_error ? 1 : 0;
}
