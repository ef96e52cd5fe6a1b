// PLY: ascii, binary_little_endian and binary_big_endian, any elements and properties (unknown
// ones are skipped), faces from the `vertex_indices`/`vertex_index` list (else the first list),
// `tristrips` (-1 restarts a strip).
#include <bit>
#include <cstring>
#include <limits>

#include "detail/read_common.h"

namespace engine::io_detail {

namespace {

enum class Type : std::uint8_t
{
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
};

bool type_from_name(std::string_view s, Type& t)
{
    static const struct
    {
        const char* name;
        Type type;
    } names[] = {{"char", Type::I8},     {"int8", Type::I8},     {"uchar", Type::U8},    {"uint8", Type::U8},
                 {"short", Type::I16},   {"int16", Type::I16},   {"ushort", Type::U16},  {"uint16", Type::U16},
                 {"int", Type::I32},     {"int32", Type::I32},   {"uint", Type::U32},    {"uint32", Type::U32},
                 {"float", Type::F32},   {"float32", Type::F32}, {"double", Type::F64},  {"float64", Type::F64}};
    for (const auto& n : names)
    {
        if (s == n.name)
        {
            t = n.type;
            return true;
        }
    }
    return false;
}

std::size_t size_of(Type t)
{
    switch (t)
    {
    case Type::I8:
    case Type::U8:
        return 1;
    case Type::I16:
    case Type::U16:
        return 2;
    case Type::I32:
    case Type::U32:
    case Type::F32:
        return 4;
    case Type::F64:
        return 8;
    }
    return 1;
}

struct Property
{
    std::string name;
    bool list = false;
    Type type = Type::F32;       // the value type (the index type for lists)
    Type count_type = Type::U8;  // lists only
};

struct Element
{
    std::string name;
    std::uint64_t count = 0;
    std::vector<Property> props;
};

enum class Encoding
{
    Ascii,
    Little,
    Big,
};

//! Reads binary values with bounds checks; every getter returns false past the end.
class BinaryReader
{
public:
    BinaryReader(std::string_view body, bool big) : data_(body), big_(big) {}

    template <class T>
    T raw(std::size_t at) const
    {
        T v;
        std::memcpy(&v, data_.data() + at, sizeof v);
        if (big_ != (std::endian::native == std::endian::big))
        {
            if constexpr (sizeof(T) == 2)
                v = std::bit_cast<T>(__builtin_bswap16(std::bit_cast<std::uint16_t>(v)));
            else if constexpr (sizeof(T) == 4)
                v = std::bit_cast<T>(__builtin_bswap32(std::bit_cast<std::uint32_t>(v)));
            else if constexpr (sizeof(T) == 8)
                v = std::bit_cast<T>(__builtin_bswap64(std::bit_cast<std::uint64_t>(v)));
        }
        return v;
    }

    bool number(Type t, double& out)
    {
        const std::size_t n = size_of(t);
        if (data_.size() - pos_ < n)
            return false;
        out = value_at(t, pos_);
        pos_ += n;
        return true;
    }

    double value_at(Type t, std::size_t at) const
    {
        switch (t)
        {
        case Type::I8:
            return raw<std::int8_t>(at);
        case Type::U8:
            return raw<std::uint8_t>(at);
        case Type::I16:
            return raw<std::int16_t>(at);
        case Type::U16:
            return raw<std::uint16_t>(at);
        case Type::I32:
            return raw<std::int32_t>(at);
        case Type::U32:
            return raw<std::uint32_t>(at);
        case Type::F32:
            return raw<float>(at);
        case Type::F64:
            return raw<double>(at);
        }
        return 0.0;
    }

    bool skip(std::uint64_t n)
    {
        if (data_.size() - pos_ < n)
            return false;
        pos_ += static_cast<std::size_t>(n);
        return true;
    }
    std::size_t pos() const { return pos_; }
    std::size_t left() const { return data_.size() - pos_; }

private:
    std::string_view data_;
    bool big_;
    std::size_t pos_ = 0;
};

//! A list index as read (double holds every 32-bit integer exactly) -> vertex id or invalid_id.
std::uint32_t to_index(double v, std::uint64_t nv)
{
    if (!(v >= 0.0) || v >= double(nv) || v != static_cast<double>(static_cast<std::uint64_t>(v)))
        return invalid_id;
    return static_cast<std::uint32_t>(v);
}

} // namespace

void read_ply(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    SoupBuilder builder(soup, warnings, ctx);
    Ticker ticker(ctx);
    const std::uint64_t limit = ctx.options.max_elements;

    // ---- header
    std::size_t pos = 0;
    std::size_t line_no = 0;
    auto next_line = [&](std::string_view& line) {
        if (pos >= bytes.size())
            return false;
        const std::size_t nl = bytes.find('\n', pos);
        const std::size_t e = nl == std::string_view::npos ? bytes.size() : nl;
        line = trim(bytes.substr(pos, e - pos));
        pos = nl == std::string_view::npos ? bytes.size() : nl + 1;
        ++line_no;
        return true;
    };
    std::string_view line;
    if (!next_line(line) || line != "ply")
        fail(ctx, "not a PLY file: the first line is not 'ply'");
    Encoding enc = Encoding::Ascii;
    std::string format_name;
    std::vector<Element> elements;
    bool ended = false;
    while (next_line(line))
    {
        TextCursor words(line);
        const std::string_view key = words.next();
        if (key.empty() || key == "comment" || key == "obj_info")
            continue;
        if (key == "end_header")
        {
            ended = true;
            break;
        }
        if (key == "format")
        {
            const std::string_view f = words.next();
            format_name.assign(f);
            if (f == "ascii")
                enc = Encoding::Ascii;
            else if (f == "binary_little_endian")
                enc = Encoding::Little;
            else if (f == "binary_big_endian")
                enc = Encoding::Big;
            else
                fail(ctx, "PLY header: unknown format '" + std::string(f.substr(0, 40)) + "'");
        }
        else if (key == "element")
        {
            Element e;
            e.name.assign(words.next());
            std::int64_t count = -1;
            if (e.name.empty() || !parse_int(words.next(), count) || count < 0)
                fail(ctx, "PLY header line " + num(line_no) + ": element name and count expected");
            if (std::uint64_t(count) > limit)
                fail(ctx, "PLY header claims " + num(std::uint64_t(count)) + " " + e.name +
                              " records, more than the limit of " + num(limit) + " (ReadOptions::max_elements)");
            e.count = std::uint64_t(count);
            elements.push_back(std::move(e));
        }
        else if (key == "property")
        {
            if (elements.empty())
                fail(ctx, "PLY header line " + num(line_no) + ": property before any element");
            Property p;
            const std::string_view t = words.next();
            bool ok = true;
            if (t == "list")
            {
                p.list = true;
                ok = type_from_name(words.next(), p.count_type) && type_from_name(words.next(), p.type);
                ok = ok && p.count_type != Type::F32 && p.count_type != Type::F64;
            }
            else
            {
                ok = type_from_name(t, p.type);
            }
            p.name.assign(words.next());
            if (!ok || p.name.empty())
                fail(ctx, "PLY header line " + num(line_no) + ": unknown property type in '" +
                              std::string(line.substr(0, 60)) + "'");
            elements.back().props.push_back(std::move(p));
        }
        else
        {
            warnings.count("unknown PLY header lines ignored", line_no, "line");
        }
    }
    if (!ended)
        fail(ctx, "PLY header has no end_header line");
    if (format_name.empty())
        fail(ctx, "PLY header has no format line");
    const std::string_view body = bytes.substr(pos);

    // ---- what to keep
    int vertex_el = -1;
    int x = -1, y = -1, z = -1;
    std::uint64_t nv = 0;
    for (std::size_t e = 0; e < elements.size() && vertex_el < 0; ++e)
    {
        if (elements[e].name != "vertex")
            continue;
        vertex_el = static_cast<int>(e);
        nv = elements[e].count;
        for (std::size_t i = 0; i < elements[e].props.size(); ++i)
        {
            const Property& p = elements[e].props[i];
            if (p.list)
                continue;
            if (p.name == "x")
                x = static_cast<int>(i);
            else if (p.name == "y")
                y = static_cast<int>(i);
            else if (p.name == "z")
                z = static_cast<int>(i);
        }
    }
    if (vertex_el < 0)
        fail(ctx, "PLY file has no vertex element");
    if (x < 0 || y < 0 || z < 0)
        fail(ctx, "PLY vertex element lacks an x, y or z property");
    if (nv >= 0xfffffff0u)
        fail(ctx, "too many vertices for 32-bit indices");
    //! The list property holding corner indices, per element (-1 = not a face element).
    std::vector<int> index_list(elements.size(), -1);
    bool strips = false, faces = false;
    for (std::size_t e = 0; e < elements.size(); ++e)
    {
        if (elements[e].name != "face" && elements[e].name != "tristrips")
            continue;
        int first = -1, named = -1;
        for (std::size_t i = 0; i < elements[e].props.size(); ++i)
        {
            const Property& p = elements[e].props[i];
            if (!p.list)
                continue;
            if (first < 0)
                first = static_cast<int>(i);
            if (named < 0 && (p.name == "vertex_indices" || p.name == "vertex_index"))
                named = static_cast<int>(i);
        }
        index_list[e] = named >= 0 ? named : first;
        if (index_list[e] >= 0)
            (elements[e].name == "face" ? faces : strips) = true;
    }
    soup.format = "ply-" + format_name + (strips && !faces ? "-tristrips" : "");
    if (!faces && !strips)
        fail(ctx, "PLY file has no face or tristrips element with a vertex index list (a point cloud?)");

    reserve_huge(soup.points, static_cast<std::size_t>(std::min<std::uint64_t>(nv, body.size() / 3 + 1)));
    soup.points.resize(static_cast<std::size_t>(std::min<std::uint64_t>(nv, body.size() / 3 + 1)));
    std::vector<std::uint32_t> corners;
    struct Poly
    {
        std::size_t start;
        std::uint32_t element;
    };
    std::vector<Poly> polys;
    {
        // Sized from the header, bounded by the body (a face takes at least 2 bytes).
        std::uint64_t nf = 0;
        for (std::size_t e = 0; e < elements.size(); ++e)
            if (index_list[e] >= 0)
                nf += elements[e].count;
        nf = std::min<std::uint64_t>(nf, body.size() / 2 + 1);
        reserve_huge(polys, static_cast<std::size_t>(nf));
        reserve_huge(corners, static_cast<std::size_t>(std::min<std::uint64_t>(3 * nf, body.size())));
        builder.reserve(0, static_cast<std::size_t>(nf));
    }

    // ---- body
    auto short_data = [&](const Element& el, std::uint64_t r) {
        if (static_cast<int>(&el - elements.data()) == vertex_el)
            fail(ctx, "PLY header declares " + num(el.count) + " vertices but the data ends at vertex " + num(r));
        warnings.once("PLY header declares " + num(el.count) + " " + el.name + " records but the data ends at " +
                      num(r));
    };
    bool stopped = false;
    if (enc == Encoding::Ascii)
    {
        TextCursor cur(body);
        for (std::size_t e = 0; e < elements.size() && !stopped; ++e)
        {
            const Element& el = elements[e];
            const bool is_vertex = static_cast<int>(e) == vertex_el;
            for (std::uint64_t r = 0; r < el.count && !stopped; ++r)
            {
                ticker.step(cur.offset());
                if (cur.at_end() || (is_vertex && r >= soup.points.size()))
                {
                    short_data(el, r);
                    stopped = true;
                    break;
                }
                if (!is_vertex && index_list[e] >= 0)
                    polys.push_back({corners.size(), static_cast<std::uint32_t>(e)});
                for (std::size_t i = 0; i < el.props.size(); ++i)
                {
                    const Property& p = el.props[i];
                    double v = 0.0;
                    std::string_view tok = cur.next();
                    if (tok.empty())
                    {
                        short_data(el, r);
                        stopped = true;
                        break;
                    }
                    if (!parse_double(tok, v))
                        fail(ctx, "PLY data line " + num(line_no + cur.line() - 1) + ": number expected, found '" +
                                      std::string(tok.substr(0, 40)) + "'");
                    if (!p.list)
                    {
                        if (is_vertex)
                        {
                            if (static_cast<int>(i) == x)
                                soup.points[r].x = v;
                            else if (static_cast<int>(i) == y)
                                soup.points[r].y = v;
                            else if (static_cast<int>(i) == z)
                                soup.points[r].z = v;
                        }
                        continue;
                    }
                    if (!(v >= 0.0) || v > 1e9)
                        fail(ctx, "PLY data line " + num(line_no + cur.line() - 1) + ": bad list length '" +
                                      std::string(tok.substr(0, 40)) + "'");
                    const auto k = static_cast<std::uint64_t>(v);
                    const bool keep = static_cast<int>(i) == index_list[e];
                    for (std::uint64_t j = 0; j < k; ++j)
                    {
                        tok = cur.next();
                        double iv = 0.0;
                        if (tok.empty())
                        {
                            short_data(el, r);
                            stopped = true;
                            break;
                        }
                        if (!parse_double(tok, iv))
                            fail(ctx, "PLY data line " + num(line_no + cur.line() - 1) +
                                          ": number expected, found '" + std::string(tok.substr(0, 40)) + "'");
                        if (keep)
                            corners.push_back(el.name == "tristrips" && iv < 0 ? invalid_id - 1 : to_index(iv, nv));
                    }
                    if (stopped)
                        break;
                }
                if (stopped && !is_vertex && index_list[e] >= 0)
                {
                    corners.resize(polys.back().start); // drop the incomplete record
                    polys.pop_back();
                }
            }
        }
        if (!stopped && !cur.at_end())
            warnings.once("data after the last PLY element ignored (from line " + num(line_no + cur.line() - 1) + ")");
    }
    else
    {
        BinaryReader in(body, enc == Encoding::Big);
        for (std::size_t e = 0; e < elements.size() && !stopped; ++e)
        {
            const Element& el = elements[e];
            const bool is_vertex = static_cast<int>(e) == vertex_el;
            bool fixed = true;
            std::size_t record = 0;
            std::vector<std::size_t> offset;
            for (const Property& p : el.props)
            {
                offset.push_back(record);
                fixed = fixed && !p.list;
                record += size_of(p.type);
            }
            if (fixed)
            {
                // Whole element at once: check the size first, so a lying count costs nothing.
                const std::uint64_t have = record == 0 ? el.count : in.left() / record;
                const std::uint64_t n = std::min(el.count, have);
                if (is_vertex)
                {
                    if (n < el.count)
                        short_data(el, n);
                    const std::size_t base = in.pos();
                    for (std::uint64_t r = 0; r < n; ++r)
                    {
                        ticker.step(base + r * record);
                        const std::size_t at = base + static_cast<std::size_t>(r) * record;
                        soup.points[r] = Vec3(in.value_at(el.props[x].type, at + offset[x]),
                                              in.value_at(el.props[y].type, at + offset[y]),
                                              in.value_at(el.props[z].type, at + offset[z]));
                    }
                }
                in.skip(n * record);
                if (n < el.count)
                {
                    short_data(el, n);
                    stopped = true;
                }
                continue;
            }
            for (std::uint64_t r = 0; r < el.count && !stopped; ++r)
            {
                ticker.step(in.pos());
                if (is_vertex && r >= soup.points.size())
                    short_data(el, r); // throws
                const bool face_like = index_list[e] >= 0;
                if (face_like)
                    polys.push_back({corners.size(), static_cast<std::uint32_t>(e)});
                for (std::size_t i = 0; i < el.props.size() && !stopped; ++i)
                {
                    const Property& p = el.props[i];
                    if (!p.list)
                    {
                        double v = 0.0;
                        if (!in.number(p.type, v))
                            stopped = true;
                        else if (is_vertex && static_cast<int>(i) == x)
                            soup.points[r].x = v;
                        else if (is_vertex && static_cast<int>(i) == y)
                            soup.points[r].y = v;
                        else if (is_vertex && static_cast<int>(i) == z)
                            soup.points[r].z = v;
                        continue;
                    }
                    double count = 0.0;
                    if (!in.number(p.count_type, count))
                    {
                        stopped = true;
                        break;
                    }
                    if (count < 0.0)
                        fail(ctx, "PLY " + el.name + " record " + num(r) + " has a negative list length");
                    const auto k = static_cast<std::uint64_t>(count);
                    const std::size_t isz = size_of(p.type);
                    if (k > in.left() / isz)
                    {
                        stopped = true;
                        break;
                    }
                    if (static_cast<int>(i) != index_list[e])
                    {
                        in.skip(k * isz);
                        continue;
                    }
                    for (std::uint64_t j = 0; j < k; ++j)
                    {
                        double iv = 0.0;
                        in.number(p.type, iv);
                        corners.push_back(el.name == "tristrips" && iv < 0 ? invalid_id - 1 : to_index(iv, nv));
                    }
                }
                if (stopped)
                {
                    if (face_like)
                    {
                        corners.resize(polys.back().start);
                        polys.pop_back();
                    }
                    short_data(el, r);
                }
            }
        }
        if (!stopped && in.left() > 0)
            warnings.once(num(in.left()) + " bytes after the last PLY element ignored");
    }
    ticker.update(bytes.size());
    if (nv > soup.points.size())
        fail(ctx, "PLY header declares " + num(nv) + " vertices but the data holds at most " + num(soup.points.size()));

    // ---- triangles
    soup.source_facets = polys.size();
    std::vector<std::uint32_t> run;
    for (std::size_t f = 0; f < polys.size(); ++f)
    {
        const std::size_t b = polys[f].start;
        const std::size_t e = f + 1 < polys.size() ? polys[f + 1].start : corners.size();
        const auto source = static_cast<std::uint32_t>(f);
        if (elements[polys[f].element].name != "tristrips")
        {
            builder.add_polygon(corners.data() + b, e - b, 0, source);
            continue;
        }
        // A strip alternates orientation; a negative index (here invalid_id - 1) restarts it.
        run.clear();
        for (std::size_t i = b; i < e; ++i)
        {
            if (corners[i] == invalid_id - 1)
            {
                run.clear();
                continue;
            }
            run.push_back(corners[i]);
            const std::size_t n = run.size();
            if (n >= 3)
            {
                if (n % 2 == 1)
                    builder.add_triangle(run[n - 3], run[n - 2], run[n - 1], 0, source);
                else
                    builder.add_triangle(run[n - 2], run[n - 3], run[n - 1], 0, source);
            }
        }
    }
    builder.finish();
}

} // namespace engine::io_detail
