// 3MF: a ZIP container whose 3D/*.model XML parts hold mesh objects (vertices, triangles),
// components (object references with transforms) and build items. As in meshstats' read_3mf,
// every build item emits its object, components recursively (depth < 16), with the item and
// component transforms applied; without build items every object with triangles is emitted once.
// One part per build item.
#include <array>
#include <cstring>
#include <limits>
#include <map>
#include <unordered_map>

#include "detail/read_common.h"

namespace engine::io_detail {

namespace {

// ------------------------------------------------------------------------------------------ ZIP

std::uint16_t le16(std::string_view d, std::size_t at)
{
    return static_cast<std::uint16_t>(static_cast<unsigned char>(d[at]) | static_cast<unsigned char>(d[at + 1]) << 8);
}
std::uint32_t le32(std::string_view d, std::size_t at)
{
    return std::uint32_t(le16(d, at)) | std::uint32_t(le16(d, at + 2)) << 16;
}
std::uint64_t le64(std::string_view d, std::size_t at)
{
    return std::uint64_t(le32(d, at)) | std::uint64_t(le32(d, at + 4)) << 32;
}

struct ZipEntry
{
    std::string name;
    std::uint16_t method = 0;
    std::uint16_t flags = 0;
    std::uint32_t crc = 0;
    std::uint64_t compressed = 0;
    std::uint64_t size = 0;
    std::uint64_t local_offset = 0;
};

std::vector<ZipEntry> zip_directory(std::string_view d, const ReadContext& ctx)
{
    if (d.size() < 22)
        fail(ctx, "not a 3MF (ZIP) file: too short");
    // The end-of-central-directory record is within the last 64 KiB + 22 bytes (its comment).
    std::size_t eocd = std::string_view::npos;
    const std::size_t lowest = d.size() > 22 + 65535 ? d.size() - 22 - 65535 : 0;
    for (std::size_t i = d.size() - 22 + 1; i-- > lowest;)
    {
        if (le32(d, i) == 0x06054b50u)
        {
            eocd = i;
            break;
        }
    }
    if (eocd == std::string_view::npos)
        fail(ctx, std::string(le32(d, 0) == 0x04034b50u ? "truncated ZIP archive" : "not a 3MF (ZIP) file") +
                      ": no end-of-central-directory record");
    std::uint64_t entries = le16(d, eocd + 10);
    std::uint64_t cd_size = le32(d, eocd + 12);
    std::uint64_t cd_offset = le32(d, eocd + 16);
    if ((entries == 0xffff || cd_size == 0xffffffffu || cd_offset == 0xffffffffu) && eocd >= 20 &&
        le32(d, eocd - 20) == 0x07064b50u)
    {
        const std::uint64_t z64 = le64(d, eocd - 20 + 8);
        if (z64 + 56 > d.size() || le32(d, static_cast<std::size_t>(z64)) != 0x06064b50u)
            fail(ctx, "corrupt ZIP64 end-of-central-directory record");
        entries = le64(d, static_cast<std::size_t>(z64) + 32);
        cd_size = le64(d, static_cast<std::size_t>(z64) + 40);
        cd_offset = le64(d, static_cast<std::size_t>(z64) + 48);
    }
    if (cd_offset > d.size() || cd_size > d.size() - cd_offset)
        fail(ctx, "corrupt ZIP archive: the central directory lies outside the file (truncated?)");
    if (entries > cd_size / 46)
        fail(ctx, "corrupt ZIP archive: " + num(entries) + " entries cannot fit the central directory");

    std::vector<ZipEntry> out;
    std::size_t p = static_cast<std::size_t>(cd_offset);
    const std::size_t cd_end = static_cast<std::size_t>(cd_offset + cd_size);
    for (std::uint64_t i = 0; i < entries; ++i)
    {
        if (p + 46 > cd_end || le32(d, p) != 0x02014b50u)
            fail(ctx, "corrupt ZIP central directory at entry " + num(i));
        ZipEntry e;
        e.flags = le16(d, p + 8);
        e.method = le16(d, p + 10);
        e.crc = le32(d, p + 16);
        e.compressed = le32(d, p + 20);
        e.size = le32(d, p + 24);
        const std::size_t name_len = le16(d, p + 28);
        const std::size_t extra_len = le16(d, p + 30);
        const std::size_t comment_len = le16(d, p + 32);
        e.local_offset = le32(d, p + 42);
        if (p + 46 + name_len + extra_len + comment_len > cd_end)
            fail(ctx, "corrupt ZIP central directory at entry " + num(i));
        e.name.assign(d.substr(p + 46, name_len));
        // ZIP64 sizes/offset live in extra field 0x0001, in this order, only for saturated values.
        for (std::size_t x = p + 46 + name_len; x + 4 <= p + 46 + name_len + extra_len;)
        {
            const std::uint16_t id = le16(d, x);
            const std::size_t len = le16(d, x + 2);
            if (x + 4 + len > p + 46 + name_len + extra_len)
                break;
            if (id == 0x0001)
            {
                std::size_t q = x + 4;
                auto take = [&](std::uint64_t& v) {
                    if (v == 0xffffffffu && q + 8 <= x + 4 + len)
                    {
                        v = le64(d, q);
                        q += 8;
                    }
                };
                take(e.size);
                take(e.compressed);
                take(e.local_offset);
            }
            x += 4 + len;
        }
        out.push_back(std::move(e));
        p += 46 + name_len + extra_len + comment_len;
    }
    return out;
}

std::string zip_extract(std::string_view d, const ZipEntry& e, const ReadContext& ctx)
{
    const std::string what = "ZIP entry '" + e.name + "'";
    if (e.flags & 1u)
        fail(ctx, what + " is encrypted");
    if (e.local_offset + 30 > d.size() || le32(d, static_cast<std::size_t>(e.local_offset)) != 0x04034b50u)
        fail(ctx, what + ": bad local header (corrupt or truncated archive)");
    const auto lo = static_cast<std::size_t>(e.local_offset);
    const std::uint64_t data_at = e.local_offset + 30 + le16(d, lo + 26) + le16(d, lo + 28);
    if (data_at > d.size() || e.compressed > d.size() - data_at)
        fail(ctx, what + ": data runs past the end of the file (truncated archive)");
    const std::uint64_t cap = decompressed_cap(ctx.options);
    if (e.size > cap)
        fail(ctx, what + " declares " + num(e.size) + " bytes, more than the limit of " + num(cap) +
                      " (256 bytes per ReadOptions::max_elements, at most 4 GiB)");
    const std::string_view raw = d.substr(static_cast<std::size_t>(data_at), static_cast<std::size_t>(e.compressed));
    std::string out;
    if (e.method == 0)
    {
        if (e.compressed != e.size)
            fail(ctx, what + ": stored entry with different sizes");
        out.assign(raw);
    }
    else if (e.method == 8)
    {
        out = inflate_raw(raw, e.size, ctx, what);
    }
    else
    {
        fail(ctx, what + ": unsupported compression method " + num(e.method));
    }
    if (crc32_of(out) != e.crc)
        fail(ctx, what + ": CRC mismatch (corrupt archive)");
    return out;
}

// ------------------------------------------------------------------------------------------ XML

struct Attribute
{
    std::string_view name;
    std::string_view value;
};

std::string_view local_name(std::string_view qname)
{
    const auto colon = qname.rfind(':');
    return colon == std::string_view::npos ? qname : qname.substr(colon + 1);
}

std::string_view attr(const std::vector<Attribute>& attrs, std::string_view name)
{
    for (const auto& a : attrs)
        if (a.name == name)
            return a.value;
    return {};
}

std::string decode_entities(std::string_view v)
{
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i)
    {
        if (v[i] != '&')
        {
            out += v[i];
            continue;
        }
        const auto semi = v.find(';', i);
        if (semi == std::string_view::npos)
        {
            out += v[i];
            continue;
        }
        const std::string_view ent = v.substr(i + 1, semi - i - 1);
        if (ent == "amp")
            out += '&';
        else if (ent == "lt")
            out += '<';
        else if (ent == "gt")
            out += '>';
        else if (ent == "quot")
            out += '"';
        else if (ent == "apos")
            out += '\'';
        else
            out.append(v.substr(i, semi - i + 1));
        i = semi;
    }
    return out;
}

bool is_xml_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

//! A minimal non-validating XML scanner: start tags (with attributes) and end tags in document
//! order; text, comments, processing instructions, CDATA and DOCTYPE are skipped.
template <class Start, class End>
void scan_xml(std::string_view x, const ReadContext& ctx, const std::string& part, Ticker& ticker, Start&& on_start,
              End&& on_end)
{
    std::vector<Attribute> attrs;
    std::size_t i = 0;
    auto malformed = [&](std::size_t at) {
        fail(ctx, part + ": malformed XML at byte " + num(at));
    };
    auto skip_past = [&](std::string_view terminator, std::size_t from) {
        const auto e = x.find(terminator, from);
        if (e == std::string_view::npos)
            malformed(from);
        return e + terminator.size();
    };
    while (true)
    {
        const auto lt = x.find('<', i);
        if (lt == std::string_view::npos)
            break;
        ticker.step(lt);
        if (x.compare(lt, 4, "<!--") == 0)
        {
            i = skip_past("-->", lt + 4);
            continue;
        }
        if (x.compare(lt, 9, "<![CDATA[") == 0)
        {
            i = skip_past("]]>", lt + 9);
            continue;
        }
        if (x.compare(lt, 2, "<?") == 0)
        {
            i = skip_past("?>", lt + 2);
            continue;
        }
        if (x.compare(lt, 2, "<!") == 0)
        {
            i = skip_past(">", lt + 2);
            continue;
        }
        std::size_t p = lt + 1;
        const bool closing = p < x.size() && x[p] == '/';
        if (closing)
            ++p;
        const std::size_t name_begin = p;
        while (p < x.size() && !is_xml_space(x[p]) && x[p] != '>' && x[p] != '/')
            ++p;
        if (p >= x.size() || p == name_begin)
            malformed(lt);
        const std::string_view name = local_name(x.substr(name_begin, p - name_begin));
        if (closing)
        {
            i = skip_past(">", p);
            on_end(name);
            continue;
        }
        attrs.clear();
        bool self_closing = false;
        for (;;)
        {
            while (p < x.size() && is_xml_space(x[p]))
                ++p;
            if (p >= x.size())
                malformed(lt);
            if (x[p] == '>')
            {
                ++p;
                break;
            }
            if (x[p] == '/')
            {
                if (p + 1 >= x.size() || x[p + 1] != '>')
                    malformed(p);
                self_closing = true;
                p += 2;
                break;
            }
            const std::size_t an = p;
            while (p < x.size() && !is_xml_space(x[p]) && x[p] != '=' && x[p] != '>' && x[p] != '/')
                ++p;
            const std::string_view aname = x.substr(an, p - an);
            while (p < x.size() && is_xml_space(x[p]))
                ++p;
            if (p >= x.size() || x[p] != '=' || aname.empty())
                malformed(p);
            ++p;
            while (p < x.size() && is_xml_space(x[p]))
                ++p;
            if (p >= x.size() || (x[p] != '"' && x[p] != '\''))
                malformed(p);
            const char q = x[p++];
            const auto close = x.find(q, p);
            if (close == std::string_view::npos)
                malformed(p);
            attrs.push_back({aname, x.substr(p, close - p)});
            p = close + 1;
        }
        i = p;
        on_start(name, attrs);
        if (self_closing)
            on_end(name);
    }
}

// ------------------------------------------------------------------------------- 3MF semantics

using Mat = std::array<double, 12>; // rows of 3x3 (column-vector convention) then translation

Mat identity()
{
    return {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
}

//! 3MF "m00 m01 m02 m10 m11 m12 m20 m21 m22 m30 m31 m32" acts on row vectors: p' = p M.
bool parse_transform(std::string_view s, Mat& m)
{
    m = identity();
    s = trim(s);
    if (s.empty())
        return true;
    double v[12];
    TextCursor cur(s);
    for (double& x : v)
        if (!parse_double(cur.next(), x))
            return false;
    if (!cur.at_end())
        return false;
    // Stored transposed, so that apply() reads as a matrix-vector product.
    m = {v[0], v[3], v[6], v[1], v[4], v[7], v[2], v[5], v[8], v[9], v[10], v[11]};
    return true;
}

//! a * b: apply b first, then a.
Mat compose(const Mat& a, const Mat& b)
{
    Mat r{};
    for (int i = 0; i < 3; ++i)
    {
        for (int j = 0; j < 3; ++j)
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        r[9 + i] = a[3 * i] * b[9] + a[3 * i + 1] * b[10] + a[3 * i + 2] * b[11] + a[9 + i];
    }
    return r;
}

Vec3 apply(const Mat& m, const Vec3& p)
{
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[9], m[3] * p.x + m[4] * p.y + m[5] * p.z + m[10],
            m[6] * p.x + m[7] * p.y + m[8] * p.z + m[11]};
}

struct Object
{
    std::string name;
    std::vector<Vec3> vertices;
    std::vector<std::array<std::int64_t, 3>> triangles;
    std::vector<std::pair<std::string, Mat>> components;
    std::uint64_t first_triangle = 0; // index of its first triangle among all in the file
};

struct Item
{
    std::string object;
    Mat transform;
    std::string name;
};

} // namespace

void read_3mf(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    soup.format = "3mf";
    const std::vector<ZipEntry> entries = zip_directory(bytes, ctx);
    std::unordered_map<std::string, Object> objects;
    std::vector<std::string> object_order;
    std::vector<Item> build;
    std::uint64_t file_triangles = 0;
    std::uint64_t file_vertices = 0;
    const std::uint64_t limit = ctx.options.max_elements;
    bool any_model = false;
    Ticker ticker(ctx);

    for (const ZipEntry& e : entries)
    {
        if (e.name.size() < 6 || !iequals(std::string_view(e.name).substr(e.name.size() - 6), ".model"))
            continue;
        any_model = true;
        const std::string xml = zip_extract(bytes, e, ctx);
        Object* current = nullptr;
        int depth_in_object = 0;
        auto on_start = [&](std::string_view tag, const std::vector<Attribute>& attrs) {
            if (tag == "object")
            {
                const std::string id = decode_entities(attr(attrs, "id"));
                if (!objects.count(id))
                    object_order.push_back(id);
                current = &objects[id];
                *current = Object{};
                current->name = decode_entities(attr(attrs, "name"));
                current->first_triangle = file_triangles;
                depth_in_object = 1;
                return;
            }
            if (current)
                ++depth_in_object;
            if (tag == "vertex" && current)
            {
                double v[3];
                const char* names[3] = {"x", "y", "z"};
                bool ok = true;
                for (int k = 0; k < 3; ++k)
                    ok = ok && parse_double(trim(attr(attrs, names[k])), v[k]);
                if (!ok)
                {
                    warnings.count("3MF vertices with a missing or malformed coordinate (read as NaN)",
                                   current->vertices.size(), "vertex");
                    v[0] = v[1] = v[2] = std::numeric_limits<double>::quiet_NaN();
                }
                if (++file_vertices > limit)
                    fail(ctx, "more than " + num(limit) + " vertices (ReadOptions::max_elements)");
                current->vertices.emplace_back(v[0], v[1], v[2]);
            }
            else if (tag == "triangle" && current)
            {
                std::array<std::int64_t, 3> t{-1, -1, -1};
                const char* names[3] = {"v1", "v2", "v3"};
                for (int k = 0; k < 3; ++k)
                    if (!parse_int(trim(attr(attrs, names[k])), t[static_cast<std::size_t>(k)]))
                        t[static_cast<std::size_t>(k)] = -1;
                if (++file_triangles > limit)
                    fail(ctx, "more than " + num(limit) + " triangles (ReadOptions::max_elements)");
                current->triangles.push_back(t);
            }
            else if (tag == "component" && current)
            {
                Mat m;
                if (!parse_transform(attr(attrs, "transform"), m))
                {
                    warnings.count("3MF components with a malformed transform (identity used)", 0, "component");
                    m = identity();
                }
                current->components.emplace_back(decode_entities(attr(attrs, "objectid")), m);
            }
            else if (tag == "item" && !current)
            {
                Item it;
                it.object = decode_entities(attr(attrs, "objectid"));
                if (!parse_transform(attr(attrs, "transform"), it.transform))
                {
                    warnings.count("3MF build items with a malformed transform (identity used)", build.size(),
                                   "item");
                    it.transform = identity();
                }
                it.name = decode_entities(attr(attrs, "partnumber"));
                build.push_back(std::move(it));
            }
        };
        auto on_end = [&](std::string_view) {
            if (current && --depth_in_object == 0)
                current = nullptr;
        };
        scan_xml(xml, ctx, e.name, ticker, on_start, on_end);
    }
    if (!any_model)
        fail(ctx, "no 3D model part (*.model) in the 3MF archive");

    if (build.empty())
    {
        for (const std::string& id : object_order)
            if (!objects[id].triangles.empty())
                build.push_back({id, identity(), {}});
    }

    SoupBuilder builder(soup, warnings, ctx);
    std::uint32_t part = 0;
    std::uint64_t emitted = 0;
    std::uint64_t calls = 0;
    auto emit = [&](auto&& self, const std::string& id, const Mat& m, int depth) -> void {
        // Components may form cycles or a wide DAG: bound the work, not just the depth.
        if (++calls > 1'000'000)
            fail(ctx, "the 3MF component graph expands to more than a million object instances (a cycle?)");
        const auto found = objects.find(id);
        if (found == objects.end())
        {
            warnings.count("3MF references to missing objects skipped", part, "build item");
            return;
        }
        const Object& o = found->second;
        if (!o.triangles.empty())
        {
            emitted += o.triangles.size();
            if (emitted > limit)
                fail(ctx, "the build emits more than " + num(limit) + " triangles (ReadOptions::max_elements)");
            if (soup.points.size() + o.vertices.size() >= 0xfffffff0u)
                fail(ctx, "too many vertices for 32-bit indices");
            const auto base = static_cast<std::int64_t>(soup.points.size());
            for (const Vec3& v : o.vertices)
                builder.add_point(apply(m, v));
            const auto nv = static_cast<std::int64_t>(o.vertices.size());
            for (std::size_t t = 0; t < o.triangles.size(); ++t)
            {
                std::uint32_t c[3];
                for (int k = 0; k < 3; ++k)
                {
                    const std::int64_t i = o.triangles[t][static_cast<std::size_t>(k)];
                    c[k] = i >= 0 && i < nv ? static_cast<std::uint32_t>(base + i) : invalid_id;
                }
                builder.add_polygon(c, 3, part, static_cast<std::uint32_t>(o.first_triangle + t));
            }
        }
        if (depth < 16)
            for (const auto& [cid, cm] : o.components)
                self(self, cid, compose(m, cm), depth + 1);
    };
    for (const Item& it : build)
    {
        const auto found = objects.find(it.object);
        std::string name = it.name;
        if (name.empty() && found != objects.end())
            name = found->second.name;
        if (name.empty())
            name = "object " + it.object;
        soup.part_names.push_back(name);
        emit(emit, it.object, it.transform, 0);
        ++part;
    }
    soup.source_facets = file_triangles;
    builder.finish();
}

} // namespace engine::io_detail
