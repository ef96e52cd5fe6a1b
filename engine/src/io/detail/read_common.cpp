#include "read_common.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <numeric>

#include <sys/mman.h>
#include <zlib.h>

namespace engine::io_detail {

void fail(const ReadContext& ctx, const std::string& what)
{
    throw IoError(ctx.name + ": " + what);
}

std::string num(std::uint64_t v)
{
    return std::to_string(v);
}

void Ticker::update(std::uint64_t position)
{
    ctx_.progress.throw_if_stopped();
    if (position > last_)
    {
        ctx_.progress.advance(position - last_);
        last_ = position;
    }
}

// ------------------------------------------------------------------------------------ warnings

void Warnings::count(std::string_view what, std::uint64_t index, const char* unit)
{
    for (auto& k : kinds_)
    {
        if (k.what == what)
        {
            ++k.count;
            return;
        }
    }
    kinds_.push_back({std::string(what), 1, index, unit});
}

void Warnings::flush_into(std::vector<std::string>& out) const
{
    for (const auto& line : lines_)
        out.push_back(line);
    for (const auto& k : kinds_)
        out.push_back(k.what + ": " + num(k.count) + " (first: " + k.unit + " " + num(k.first) + ")");
}

std::string Warnings::first() const
{
    if (!lines_.empty())
        return lines_.front();
    if (!kinds_.empty())
        return kinds_.front().what + ": " + num(kinds_.front().count);
    return {};
}

// ---------------------------------------------------------------------------------- soup builder

void SoupBuilder::materialize_triangles()
{
    soup_.triangles.resize(count_);
    for (std::size_t f = 0; f < count_; ++f)
    {
        const auto b = static_cast<std::uint32_t>(3 * f);
        soup_.triangles[f] = {b, b + 1, b + 2};
    }
    explicit_triangles_ = true;
}

void SoupBuilder::add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t part,
                               std::uint32_t source)
{
    const std::size_t n = soup_.points.size();
    if (a >= n || b >= n || c >= n)
    {
        warnings_.count("facets with an out-of-range vertex index dropped", source);
        return;
    }
    if (!is_finite(soup_.points[a]) || !is_finite(soup_.points[b]) || !is_finite(soup_.points[c]))
    {
        warnings_.count("facets with NaN/Inf coordinates dropped", source);
        return;
    }
    if (count_ >= ctx_.options.max_elements)
        fail(ctx_, "more than " + num(ctx_.options.max_elements) + " facets (ReadOptions::max_elements)");

    // Stay implicit while the triangle is the one the empty vectors stand for.
    const std::size_t base = 3 * count_;
    if (!explicit_triangles_ && (a != base || b != base + 1 || c != base + 2))
        materialize_triangles();
    if (explicit_triangles_)
        soup_.triangles.push_back({a, b, c});
    if (!explicit_part_ && part != 0)
    {
        soup_.part.assign(count_, 0u);
        explicit_part_ = true;
    }
    if (explicit_part_)
        soup_.part.push_back(part);
    if (!explicit_source_ && source != count_)
    {
        soup_.source_facet.resize(count_);
        std::iota(soup_.source_facet.begin(), soup_.source_facet.end(), 0u);
        explicit_source_ = true;
    }
    if (explicit_source_)
        soup_.source_facet.push_back(source);
    ++count_;
}

void SoupBuilder::add_polygon(const std::uint32_t* corners, std::size_t n, std::uint32_t part,
                              std::uint32_t source)
{
    if (n < 3)
    {
        warnings_.count("polygons with fewer than 3 corners dropped", source);
        return;
    }
    // One bad index drops the whole polygon, not just the fan triangles that use it.
    const std::size_t np = soup_.points.size();
    for (std::size_t i = 0; i < n; ++i)
    {
        if (corners[i] >= np)
        {
            warnings_.count("polygons with an out-of-range or invalid vertex index dropped", source);
            return;
        }
    }
    if (n > 3)
        ++soup_.polygons_triangulated;
    for (std::size_t i = 1; i + 1 < n; ++i)
        add_triangle(corners[0], corners[i], corners[i + 1], part, source);
}

void SoupBuilder::reserve(std::size_t points, std::size_t triangles)
{
    reserve_huge(soup_.points, points);
    reserve_huge(soup_.triangles, triangles);
}

void SoupBuilder::finish()
{
    if (count_ == 0)
    {
        const std::string why = warnings_.first();
        fail(ctx_, "no facets" + (why.empty() ? std::string() : " (" + why + ")"));
    }
    if (!explicit_triangles_ && soup_.points.size() != 3 * count_)
        materialize_triangles();
    if (soup_.triangles.empty())
        std::vector<Tri>().swap(soup_.triangles); // give back an unused reservation
}

// ---------------------------------------------------------------------------------------- text

namespace {

// from_chars takes no leading '+'; "+1.5" is valid in every text format we read, "+-1" and "++1" are not.
std::string_view without_plus(std::string_view token)
{
    if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+')
        token.remove_prefix(1);
    return token;
}

} // namespace

bool parse_double(std::string_view token, double& out)
{
    token = without_plus(token);
    if (token.empty())
        return false;
    const char* b = token.data();
    const char* e = b + token.size();
    const auto r = std::from_chars(b, e, out);
    if (r.ec == std::errc() && r.ptr == e)
        return true;
    if (r.ec == std::errc::result_out_of_range && r.ptr == e && token.size() < 128)
    {
        // from_chars refuses 1e999 and 1e-400; strtod gives what a C reader would (inf / tiny).
        char buf[128];
        std::copy(b, e, buf);
        buf[token.size()] = '\0';
        out = std::strtod(buf, nullptr);
        return true;
    }
    return false;
}

bool parse_int(std::string_view token, std::int64_t& out)
{
    token = without_plus(token);
    const char* b = token.data();
    const char* e = b + token.size();
    const auto r = std::from_chars(b, e, out);
    return !token.empty() && r.ec == std::errc() && r.ptr == e;
}

namespace {
char lower_ascii(char c)
{
    return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}
bool is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}
} // namespace

bool iequals(std::string_view a, std::string_view b)
{
    if (a.size() != b.size())
        return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (lower_ascii(a[i]) != lower_ascii(b[i]))
            return false;
    return true;
}

bool istarts_with(std::string_view s, std::string_view prefix)
{
    return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

std::string_view trim(std::string_view s)
{
    while (!s.empty() && is_space(s.front()))
        s.remove_prefix(1);
    while (!s.empty() && is_space(s.back()))
        s.remove_suffix(1);
    return s;
}

std::string stem_of(const std::string& name)
{
    std::string base = name.substr(name.find_last_of('/') == std::string::npos ? 0 : name.find_last_of('/') + 1);
    if (base.size() > 3 && iequals(std::string_view(base).substr(base.size() - 3), ".gz"))
        base.resize(base.size() - 3);
    const auto dot = base.find_last_of('.');
    if (dot != std::string::npos && dot > 0)
        base.resize(dot);
    return base.empty() ? std::string("part") : base;
}

std::string_view TextCursor::scan()
{
    while (p_ < end_ && is_space(*p_))
    {
        if (*p_ == '\n')
            ++line_;
        ++p_;
    }
    const char* b = p_;
    while (p_ < end_ && !is_space(*p_))
        ++p_;
    return {b, static_cast<std::size_t>(p_ - b)};
}

std::string_view TextCursor::rest_of_line()
{
    unpeek();
    const char* b = p_;
    while (p_ < end_ && *p_ != '\n')
        ++p_;
    std::string_view line(b, static_cast<std::size_t>(p_ - b));
    if (p_ < end_)
    {
        ++p_;
        ++line_;
    }
    return trim(line);
}

void ByteBuffer::grow(std::size_t n)
{
    std::unique_ptr<char[]> bigger(new char[n]);
    advise_huge_pages(bigger.get(), n);
    if (size_ > 0)
        std::memcpy(bigger.get(), data_.get(), size_ < n ? size_ : n);
    data_ = std::move(bigger);
    size_ = n;
}

// ---------------------------------------------------------------------------------- compression

std::uint64_t decompressed_cap(const ReadOptions& options)
{
    constexpr std::uint64_t hard_cap = 4ull << 30;
    const std::uint64_t per_element = 256;
    if (options.max_elements > hard_cap / per_element)
        return hard_cap;
    return std::max<std::uint64_t>(options.max_elements * per_element, 4096);
}

namespace {
struct InflateGuard
{
    z_stream* s;
    ~InflateGuard() { inflateEnd(s); }
};
constexpr std::size_t max_chunk = 1u << 30; // zlib counts in 32-bit uInt
} // namespace

ByteBuffer gunzip(std::string_view data, std::uint64_t cap, const ReadContext& ctx, Warnings& warnings)
{
    auto byte = [&](std::size_t i) { return static_cast<unsigned char>(data[i]); };
    if (data.size() < 2 || byte(0) != 0x1f || byte(1) != 0x8b)
        fail(ctx, "not gzip data (no 1f 8b signature)");
    if (data.size() < 18)
        fail(ctx, "truncated gzip data (" + num(data.size()) + " bytes)");

    z_stream s{};
    if (inflateInit2(&s, 15 + 32) != Z_OK)
        fail(ctx, "cannot initialise zlib");
    InflateGuard guard{&s};

    // The trailer's ISIZE (size mod 2^32 of the last member) is only a hint for the first buffer.
    const std::size_t n = data.size();
    const std::uint64_t hint = std::uint64_t(byte(n - 4)) | std::uint64_t(byte(n - 3)) << 8 |
                               std::uint64_t(byte(n - 2)) << 16 | std::uint64_t(byte(n - 1)) << 24;
    // Deflate expands at most ~1032:1, which bounds a lying trailer too.
    const std::uint64_t most = std::uint64_t(n) * 1032 + (1u << 16);
    ByteBuffer out(static_cast<std::size_t>(
        std::clamp<std::uint64_t>(hint + 1, 1u << 16, std::min({cap + 1, most, std::uint64_t(1) << 28}))));
    std::size_t produced = 0;
    std::size_t consumed = 0;
    std::uint64_t steps = 0;
    for (;;)
    {
        if (produced == out.size())
        {
            if (produced > cap)
                fail(ctx, "decompressed data exceeds " + num(cap) +
                              " bytes (the limit is 256 bytes per ReadOptions::max_elements, at most 4 GiB)");
            out.grow(static_cast<std::size_t>(std::min<std::uint64_t>(cap + 1, 2 * std::uint64_t(out.size()))));
        }
        if (s.avail_in == 0 && consumed < n)
        {
            const std::size_t take = std::min(max_chunk, n - consumed);
            s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + consumed));
            s.avail_in = static_cast<uInt>(take);
            consumed += take;
        }
        s.next_out = reinterpret_cast<Bytef*>(out.data() + produced);
        s.avail_out = static_cast<uInt>(std::min(max_chunk, out.size() - produced));
        const uInt before_out = s.avail_out;
        const int ret = inflate(&s, Z_NO_FLUSH);
        produced += before_out - s.avail_out;
        if ((++steps & 63) == 0)
            ctx.progress.throw_if_stopped();
        if (ret == Z_STREAM_END)
        {
            const std::size_t left = s.avail_in + (n - consumed);
            if (left == 0)
                break;
            const std::size_t at = n - left;
            if (left >= 2 && byte(at) == 0x1f && byte(at + 1) == 0x8b)
            {
                inflateReset(&s); // the next member of a concatenated gzip file
                continue;
            }
            bool zeros = true;
            for (std::size_t i = at; i < n && zeros; ++i)
                zeros = data[i] == '\0';
            if (!zeros)
                warnings.once(num(left) + " bytes of trailing data after the gzip stream ignored");
            break;
        }
        if (ret == Z_OK)
            continue;
        if (ret == Z_BUF_ERROR && s.avail_out == 0)
            continue;
        if (ret == Z_BUF_ERROR && s.avail_in == 0 && consumed == n)
            fail(ctx, "truncated gzip data (the stream ends after " + num(produced) + " decompressed bytes)");
        fail(ctx, std::string("corrupt gzip data (") + (s.msg ? s.msg : "inflate error") + ")");
    }
    if (produced > cap)
        fail(ctx, "decompressed data exceeds " + num(cap) +
                      " bytes (the limit is 256 bytes per ReadOptions::max_elements, at most 4 GiB)");
    out.truncate(produced);
    return out;
}

std::string inflate_raw(std::string_view data, std::uint64_t out_size, const ReadContext& ctx,
                        const std::string& what)
{
    // Deflate cannot expand more than ~1032:1: a larger declared size is a corrupt header, and
    // allocating it would let a 100-byte file claim gigabytes.
    if (out_size > std::uint64_t(data.size()) * 1032 + 1024)
        fail(ctx, what + ": declares " + num(out_size) + " bytes, impossible for " + num(data.size()) +
                      " compressed bytes (corrupt archive)");
    z_stream s{};
    if (inflateInit2(&s, -MAX_WBITS) != Z_OK)
        fail(ctx, "cannot initialise zlib");
    InflateGuard guard{&s};
    // One spare byte tells "larger than declared" apart from "exactly as declared".
    std::string out(static_cast<std::size_t>(out_size + 1), '\0');
    std::size_t produced = 0;
    std::size_t consumed = 0;
    for (;;)
    {
        if (s.avail_in == 0 && consumed < data.size())
        {
            const std::size_t take = std::min(max_chunk, data.size() - consumed);
            s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + consumed));
            s.avail_in = static_cast<uInt>(take);
            consumed += take;
        }
        if (produced == out.size())
            fail(ctx, what + ": inflates to more than the " + num(out_size) + " bytes the archive declares");
        s.next_out = reinterpret_cast<Bytef*>(out.data() + produced);
        s.avail_out = static_cast<uInt>(std::min(max_chunk, out.size() - produced));
        const uInt before_out = s.avail_out;
        const int ret = inflate(&s, Z_NO_FLUSH);
        produced += before_out - s.avail_out;
        if (ret == Z_STREAM_END)
            break;
        if (ret == Z_OK || (ret == Z_BUF_ERROR && s.avail_out == 0))
            continue;
        if (ret == Z_BUF_ERROR && s.avail_in == 0 && consumed == data.size())
            fail(ctx, what + ": truncated compressed data");
        fail(ctx, what + ": corrupt compressed data (" + (s.msg ? s.msg : "inflate error") + ")");
    }
    if (produced != out_size)
        fail(ctx, what + ": inflates to " + num(produced) + " bytes, the archive declares " + num(out_size));
    out.resize(produced);
    return out;
}

std::uint32_t crc32_of(std::string_view data)
{
    uLong crc = crc32(0L, Z_NULL, 0);
    std::size_t done = 0;
    while (done < data.size())
    {
        const std::size_t take = std::min(max_chunk, data.size() - done);
        crc = crc32(crc, reinterpret_cast<const Bytef*>(data.data() + done), static_cast<uInt>(take));
        done += take;
    }
    return static_cast<std::uint32_t>(crc);
}

} // namespace engine::io_detail
