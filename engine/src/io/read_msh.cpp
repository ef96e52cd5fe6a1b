// Gmsh MSH, ASCII, versions 2.x and 4.1: the surface elements (triangles of any order by their
// three corners, quadrangles fan-triangulated) become facets; points, lines and volume elements
// are counted and left out. Parts: one per physical surface group (named by $PhysicalNames, else
// "physical N"), else one per surface entity ("surface N"). Points are stored in node-tag order,
// so a file surfmend wrote (tags = vertex index + 1) reads back with its vertex ids. Binary MSH
// and MSH 4.0 are refused with a message that says so.
#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <unordered_map>

#include "detail/read_common.h"

namespace engine::io_detail {

namespace {

//! Nodes per element of the Gmsh element types up to order 5 (0 = unknown).
int nodes_of_type(std::int64_t type)
{
    static const int table[] = {0,  2,  3,  4,  4,  8,  6,  5,  3,  6,  9,  10, 27, 18, 14, 1,  8,
                                20, 15, 13, 9,  10, 12, 15, 15, 21, 4,  5,  6,  20, 35, 56};
    if (type >= 0 && type < static_cast<std::int64_t>(sizeof table / sizeof table[0]))
        return table[type];
    if (type == 92)
        return 64;
    if (type == 93)
        return 125;
    return 0;
}

//! Corners of a surface element type: 3 (triangles of every order), 4 (quadrangles), else 0.
int surface_corners(std::int64_t type)
{
    switch (type)
    {
    case 2: case 9: case 20: case 21: case 22: case 23: case 24: case 25:
        return 3;
    case 3: case 10: case 16:
        return 4;
    default:
        return 0;
    }
}

int dimension_of_type(std::int64_t type)
{
    if (surface_corners(type) > 0)
        return 2;
    switch (type)
    {
    case 15:
        return 0;
    case 1: case 8: case 26: case 27: case 28:
        return 1;
    default:
        return 3;
    }
}

class MshReader
{
public:
    MshReader(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
        : ctx_(ctx), soup_(soup), warnings_(warnings), lines_(bytes), builder_(soup, warnings, ctx), ticker_(ctx)
    {
    }

    void run()
    {
        soup_.format = "msh";
        std::string_view line;
        if (!lines_.next(line) || line != "$MeshFormat")
            fail(ctx_, "not a Gmsh MSH file: it does not start with $MeshFormat");
        if (!lines_.next(line))
            truncated("$MeshFormat");
        std::string_view rest = line;
        const std::string version(next_word(rest));
        std::int64_t file_type = -1;
        if (!parse_int(next_word(rest), file_type))
            fail(ctx_, "$MeshFormat: version, file type and data size expected at line " + num(lines_.line()));
        if (file_type != 0)
            fail(ctx_, "binary MSH is not supported: save it as ASCII (Gmsh: Mesh.Binary = 0)");
        if (version.rfind("2.", 0) == 0)
            v4_ = false;
        else if (version == "4.1")
            v4_ = true;
        else
            fail(ctx_, "MSH version " + version + " is not supported (2.x and 4.1 ASCII are)");
        soup_.format = v4_ ? "msh-4.1" : "msh-2";
        expect_end("MeshFormat");

        bool have_nodes = false, have_elements = false;
        while (lines_.next(line))
        {
            if (line.empty() || line.front() != '$')
                fail(ctx_, "a section name ($...) expected at line " + num(lines_.line()));
            const std::string name(line.substr(1));
            if (name.rfind("End", 0) == 0)
                fail(ctx_, "$" + name + " without its section at line " + num(lines_.line()));
            if (name == "PhysicalNames")
                physical_names();
            else if (name == "Entities" && v4_)
                entities();
            else if (name == "Nodes")
            {
                if (have_nodes)
                    fail(ctx_, "a second $Nodes section at line " + num(lines_.line()));
                nodes();
                have_nodes = true;
            }
            else if (name == "Elements")
            {
                if (!have_nodes)
                    fail(ctx_, "$Elements before $Nodes at line " + num(lines_.line()));
                if (have_elements)
                    fail(ctx_, "a second $Elements section at line " + num(lines_.line()));
                elements();
                have_elements = true;
            }
            else
                skip_section(name);
        }
        if (!have_elements)
            fail(ctx_, "no $Elements section (truncated?)");
        if (ignored_[0] + ignored_[1] + ignored_[3] > 0)
            warnings_.once("left out " + num(ignored_[0]) + " point, " + num(ignored_[1]) + " line and " +
                           num(ignored_[3]) + " volume elements (only surface elements are read)");
        if (unknown_types_ > 0)
            warnings_.once(num(unknown_types_) + " elements of unknown types skipped");
        soup_.source_facets = elements_read_;
        builder_.finish();
    }

private:
    [[noreturn]] void truncated(const char* where)
    {
        fail(ctx_, std::string("truncated MSH file: it ends inside ") + where);
    }
    void next_line(std::string_view& line, const char* where)
    {
        if (!lines_.next(line))
            truncated(where);
        ticker_.step(lines_.offset());
    }
    void expect_end(const std::string& name)
    {
        std::string_view line;
        next_line(line, name.c_str());
        if (line != "$End" + name)
            fail(ctx_, "$End" + name + " expected at line " + num(lines_.line()));
    }
    void skip_section(const std::string& name)
    {
        std::string_view line;
        const std::string end = "$End" + name;
        while (lines_.next(line))
        {
            ticker_.step(lines_.offset());
            if (line == end)
                return;
        }
        truncated(("$" + name).c_str());
    }
    std::int64_t count(std::string_view& rest, const char* what)
    {
        std::int64_t n = 0;
        if (!parse_int(next_word(rest), n) || n < 0)
            fail(ctx_, std::string(what) + ": a count expected at line " + num(lines_.line()));
        if (std::uint64_t(n) > ctx_.options.max_elements)
            fail(ctx_, std::string(what) + " claims " + num(std::uint64_t(n)) + " entries, more than the limit of " +
                           num(ctx_.options.max_elements) + " (ReadOptions::max_elements)");
        return n;
    }
    std::int64_t tag(std::string_view& rest, const char* what)
    {
        std::int64_t t = 0;
        if (!parse_int(next_word(rest), t))
            fail(ctx_, std::string(what) + ": a number expected at line " + num(lines_.line()));
        return t;
    }

    void physical_names()
    {
        std::string_view line;
        next_line(line, "$PhysicalNames");
        std::string_view rest = line;
        const std::int64_t n = count(rest, "$PhysicalNames");
        for (std::int64_t i = 0; i < n; ++i)
        {
            next_line(line, "$PhysicalNames");
            rest = line;
            const std::int64_t dim = tag(rest, "$PhysicalNames");
            const std::int64_t t = tag(rest, "$PhysicalNames");
            std::string_view name = trim(rest);
            if (name.size() >= 2 && name.front() == '"' && name.back() == '"')
                name = name.substr(1, name.size() - 2);
            if (dim == 2)
                physical_name_[t] = std::string(name);
        }
        expect_end("PhysicalNames");
    }

    void entities()
    {
        std::string_view line;
        next_line(line, "$Entities");
        std::string_view rest = line;
        std::int64_t n[4];
        for (auto& k : n)
            k = count(rest, "$Entities");
        for (int dim = 0; dim < 4; ++dim)
            for (std::int64_t i = 0; i < n[dim]; ++i)
            {
                next_line(line, "$Entities");
                if (dim != 2)
                    continue;
                rest = line;
                const std::int64_t t = tag(rest, "$Entities");
                for (int k = 0; k < 6; ++k)
                    skip_number(rest);
                const std::int64_t np = count(rest, "$Entities");
                if (np > 0)
                    surface_physical_[t] = tag(rest, "$Entities");
            }
        expect_end("Entities");
    }
    void skip_number(std::string_view& rest)
    {
        double x = 0.0;
        if (!parse_double(next_word(rest), x))
            fail(ctx_, "$Entities: a bounding box expected at line " + num(lines_.line()));
    }

    //! The node tag at the start of \p rest, which must be 1 or more.
    void push_tag(std::string_view& rest)
    {
        const std::int64_t t = tag(rest, "$Nodes");
        if (t < 1)
            fail(ctx_, "node tag " + std::to_string(t) + " (tags start at 1) at line " + num(lines_.line()));
        tags_.push_back(static_cast<std::uint64_t>(t));
    }
    Vec3 coordinates(std::string_view& rest)
    {
        double x[3];
        bool ok = true;
        for (double& c : x)
            ok = ok && parse_double(next_word(rest), c);
        if (!ok)
        {
            warnings_.count("malformed node lines (read as NaN)", lines_.line(), "line");
            return Vec3(std::numeric_limits<double>::quiet_NaN());
        }
        return Vec3(x[0], x[1], x[2]);
    }

    void nodes()
    {
        std::string_view line;
        next_line(line, "$Nodes");
        std::string_view rest = line;
        if (!v4_)
        {
            const std::int64_t n = count(rest, "$Nodes");
            reserve(n);
            for (std::int64_t i = 0; i < n; ++i)
            {
                next_line(line, "$Nodes");
                rest = line;
                push_tag(rest);
                positions_.push_back(coordinates(rest));
            }
        }
        else
        {
            const std::int64_t blocks = count(rest, "$Nodes");
            const std::int64_t n = count(rest, "$Nodes");
            reserve(n);
            std::int64_t seen = 0;
            for (std::int64_t b = 0; b < blocks; ++b)
            {
                next_line(line, "$Nodes");
                rest = line;
                tag(rest, "$Nodes");
                tag(rest, "$Nodes");
                tag(rest, "$Nodes"); // parametric: u, v follow x y z on the node lines (ignored)
                const std::int64_t k = count(rest, "$Nodes");
                if (seen + k > n)
                    fail(ctx_, "$Nodes: the blocks hold more than the " + num(std::uint64_t(n)) + " nodes declared");
                seen += k;
                for (std::int64_t i = 0; i < k; ++i)
                {
                    next_line(line, "$Nodes");
                    rest = line;
                    push_tag(rest);
                }
                for (std::int64_t i = 0; i < k; ++i)
                {
                    next_line(line, "$Nodes");
                    rest = line;
                    positions_.push_back(coordinates(rest));
                }
            }
            if (seen != n)
                warnings_.once("$Nodes declares " + num(std::uint64_t(n)) + " nodes but its blocks hold " +
                               num(std::uint64_t(seen)));
        }
        expect_end("Nodes");
        if (tags_.size() >= 0xfffffff0u)
            fail(ctx_, "too many nodes for 32-bit indices");
        // Points in tag order; corners map tags to ranks.
        std::vector<std::uint32_t> order(tags_.size());
        for (std::uint32_t i = 0; i < order.size(); ++i)
            order[i] = i;
        if (!std::is_sorted(tags_.begin(), tags_.end()))
            std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b)
                             { return tags_[a] < tags_[b]; });
        const std::uint64_t max_tag = tags_.empty() ? 0 : tags_[order.back()];
        dense_ = max_tag <= 2 * tags_.size() + 1024;
        if (dense_)
            dense_index_.assign(static_cast<std::size_t>(max_tag) + 1, invalid_id);
        for (std::uint32_t r = 0; r < order.size(); ++r)
        {
            const std::uint64_t t = tags_[order[r]];
            if (r > 0 && tags_[order[r - 1]] == t)
                fail(ctx_, "node tag " + num(t) + " appears twice in $Nodes");
            builder_.add_point(positions_[order[r]]);
            if (dense_)
                dense_index_[static_cast<std::size_t>(t)] = r;
            else
                sparse_index_.emplace(t, r);
        }
        tags_ = {};
        positions_ = {};
    }
    void reserve(std::int64_t n)
    {
        // Each node line needs at least 6 bytes: a lying count cannot make us reserve more.
        const auto k = static_cast<std::size_t>(std::min<std::uint64_t>(std::uint64_t(n), lines_.left() / 6 + 1));
        tags_.reserve(k);
        positions_.reserve(k);
    }
    std::uint32_t index_of(std::int64_t t) const
    {
        if (t < 1)
            return invalid_id;
        if (dense_)
            return std::uint64_t(t) < dense_index_.size() ? dense_index_[static_cast<std::size_t>(t)] : invalid_id;
        const auto it = sparse_index_.find(static_cast<std::uint64_t>(t));
        return it == sparse_index_.end() ? invalid_id : it->second;
    }
    //! The part of a surface element: its physical group's, else its entity's (a name is built
    //! once per group or entity, not per element).
    std::uint32_t part_for(std::int64_t physical, std::int64_t entity)
    {
        const std::pair<std::int64_t, std::int64_t> key{physical, physical != 0 ? 0 : entity};
        if (const auto hit = part_of_key_.find(key); hit != part_of_key_.end())
            return hit->second;
        std::string name;
        if (physical != 0)
        {
            const auto it = physical_name_.find(physical);
            name = it != physical_name_.end() && !it->second.empty() ? it->second
                                                                      : "physical " + std::to_string(physical);
        }
        else
            name = "surface " + std::to_string(entity);
        auto [it, added] = part_of_name_.emplace(name, static_cast<std::uint32_t>(soup_.part_names.size()));
        if (added)
            soup_.part_names.push_back(name);
        part_of_key_.emplace(key, it->second);
        return it->second;
    }
    void element(std::int64_t type, std::string_view& rest, std::uint32_t part)
    {
        const int corners = surface_corners(type); // the corners come first, at every order
        std::uint32_t c[4];
        for (int k = 0; k < corners; ++k)
        {
            std::int64_t t = 0;
            c[k] = parse_int(next_word(rest), t) ? index_of(t) : invalid_id;
        }
        builder_.add_polygon(c, static_cast<std::size_t>(corners), part, static_cast<std::uint32_t>(elements_read_));
        ++elements_read_;
    }
    void skip_element(std::int64_t type)
    {
        if (nodes_of_type(type) == 0)
            ++unknown_types_;
        else
            ++ignored_[dimension_of_type(type)];
    }

    void elements()
    {
        std::string_view line;
        next_line(line, "$Elements");
        std::string_view rest = line;
        if (!v4_)
        {
            const std::int64_t n = count(rest, "$Elements");
            for (std::int64_t i = 0; i < n; ++i)
            {
                next_line(line, "$Elements");
                rest = line;
                tag(rest, "$Elements");
                const std::int64_t type = tag(rest, "$Elements");
                const std::int64_t ntags = tag(rest, "$Elements");
                if (ntags < 0 || ntags > 64)
                    fail(ctx_, "$Elements: " + std::to_string(ntags) + " tags at line " + num(lines_.line()));
                std::int64_t physical = 0, entity = 0;
                for (std::int64_t k = 0; k < ntags; ++k)
                {
                    const std::int64_t v = tag(rest, "$Elements");
                    if (k == 0)
                        physical = v;
                    else if (k == 1)
                        entity = v;
                }
                if (surface_corners(type) == 0)
                {
                    skip_element(type);
                    continue;
                }
                element(type, rest, part_for(physical, entity));
            }
        }
        else
        {
            const std::int64_t blocks = count(rest, "$Elements");
            const std::int64_t n = count(rest, "$Elements");
            std::int64_t seen = 0;
            for (std::int64_t b = 0; b < blocks; ++b)
            {
                next_line(line, "$Elements");
                rest = line;
                tag(rest, "$Elements");
                const std::int64_t entity = tag(rest, "$Elements");
                const std::int64_t type = tag(rest, "$Elements");
                const std::int64_t k = count(rest, "$Elements");
                if (seen + k > n)
                    fail(ctx_, "$Elements: the blocks hold more than the " + num(std::uint64_t(n)) +
                                   " elements declared");
                seen += k;
                const bool surface = surface_corners(type) > 0;
                std::uint32_t part = 0;
                if (surface)
                {
                    const auto it = surface_physical_.find(entity);
                    part = part_for(it == surface_physical_.end() ? 0 : it->second, entity);
                }
                for (std::int64_t i = 0; i < k; ++i)
                {
                    next_line(line, "$Elements");
                    if (!surface)
                    {
                        skip_element(type);
                        continue;
                    }
                    rest = line;
                    tag(rest, "$Elements");
                    element(type, rest, part);
                }
            }
            if (seen != n)
                warnings_.once("$Elements declares " + num(std::uint64_t(n)) + " elements but its blocks hold " +
                               num(std::uint64_t(seen)));
        }
        expect_end("Elements");
    }

    const ReadContext& ctx_;
    TriangleSoup& soup_;
    Warnings& warnings_;
    LineCursor lines_;
    SoupBuilder builder_;
    Ticker ticker_;
    bool v4_ = true;
    std::map<std::int64_t, std::string> physical_name_;      // dimension-2 physical groups
    std::map<std::int64_t, std::int64_t> surface_physical_;  // 4.1: surface entity -> its first physical tag
    std::map<std::string, std::uint32_t> part_of_name_;
    std::map<std::pair<std::int64_t, std::int64_t>, std::uint32_t> part_of_key_; // (physical, entity or 0)
    std::vector<std::uint64_t> tags_;
    std::vector<Vec3> positions_;
    bool dense_ = true;
    std::vector<std::uint32_t> dense_index_;
    std::unordered_map<std::uint64_t, std::uint32_t> sparse_index_;
    std::uint64_t elements_read_ = 0, unknown_types_ = 0;
    std::uint64_t ignored_[4] = {0, 0, 0, 0};
};

} // namespace

void read_msh(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    MshReader(bytes, ctx, soup, warnings).run();
}

} // namespace engine::io_detail
