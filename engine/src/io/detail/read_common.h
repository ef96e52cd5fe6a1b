#pragma once
// Internal helpers shared by the readers (not installed, not part of the engine's API).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/progress.h"
#include "engine/core/memory.h"
#include "engine/core/soup.h"
#include "engine/io/read.h"

namespace engine::io_detail {

//! What every reader needs: the name for messages, the limits and the progress sink.
struct ReadContext
{
    std::string name;
    const ReadOptions& options;
    Progress& progress;
};

//! Throws IoError("<name>: <what>"); \p what must be one line.
[[noreturn]] void fail(const ReadContext& ctx, const std::string& what);

//! Decimal text of an unsigned number (shorter to write than std::to_string + casts).
std::string num(std::uint64_t v);

//! Cancellation and progress for a reader walking through a buffer: every 65536 steps (and at the
//! first) it checks for a stop and reports how far it got, in the phase's unit (bytes).
class Ticker
{
public:
    explicit Ticker(const ReadContext& ctx) : ctx_(ctx) {}
    void step(std::uint64_t position)
    {
        if ((n_++ & 0xffffu) == 0)
            update(position);
    }
    void update(std::uint64_t position);

private:
    const ReadContext& ctx_;
    std::uint64_t n_ = 0;
    std::uint64_t last_ = 0;
};

//! Recoverable problems counted by kind: a file with a million bad facets gives one line per kind.
class Warnings
{
public:
    //! Counts one occurrence of \p what (e.g. "facets with NaN/Inf coordinates dropped") at
    //! \p index of \p unit ("facet", "line"...); the first index is kept for the message.
    void count(std::string_view what, std::uint64_t index, const char* unit = "facet");
    //! A warning that happens at most once.
    void once(std::string line) { lines_.push_back(std::move(line)); }
    bool empty() const { return lines_.empty() && kinds_.empty(); }
    //! The first warning, as a short reason for a "no facets" error.
    std::string first() const;
    //! Appends one line per kind and the single lines to \p out.
    void flush_into(std::vector<std::string>& out) const;

private:
    struct Kind
    {
        std::string what;
        std::uint64_t count = 0;
        std::uint64_t first = 0;
        const char* unit = "facet";
    };
    std::vector<Kind> kinds_;
    std::vector<std::string> lines_;
};

//! Builds a TriangleSoup, keeping `triangles`, `part` and `source_facet` empty for as long as
//! they equal their implicit values (identity / all 0 / identity), so a plain STL stays at
//! 72 bytes a facet. Facets with non-finite corners or out-of-range indices are dropped here, in
//! one place, with a counted warning.
class SoupBuilder
{
public:
    SoupBuilder(TriangleSoup& soup, Warnings& warnings, const ReadContext& ctx)
        : soup_(soup), warnings_(warnings), ctx_(ctx)
    {
    }

    void add_point(const Vec3& p) { soup_.points.push_back(p); }
    //! Adds a triangle of corner indices into soup.points (which must already hold them).
    void add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t part,
                      std::uint32_t source);
    //! Fan-triangulates a polygon (counts it in polygons_triangulated when it has > 3 corners);
    //! polygons with fewer than 3 corners are dropped with a warning.
    void add_polygon(const std::uint32_t* corners, std::size_t n, std::uint32_t part,
                     std::uint32_t source);
    std::size_t triangle_count() const { return count_; }
    //! Capacity hints (upper bounds are fine: untouched capacity costs address space, not memory).
    void reserve(std::size_t points, std::size_t triangles);
    //! Makes the implicit vectors consistent with the final point count; throws IoError "no
    //! facets" (with the first warning as the likely reason) when nothing was kept.
    void finish();

private:
    void materialize_triangles();

    TriangleSoup& soup_;
    Warnings& warnings_;
    const ReadContext& ctx_;
    std::size_t count_ = 0;
    bool explicit_triangles_ = false;
    bool explicit_part_ = false;
    bool explicit_source_ = false;
};

inline bool is_finite(const Vec3& p)
{
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

//! Parses a whole token as a double: accepts a leading '+', "nan", "inf" (any case).
bool parse_double(std::string_view token, double& out);
//! Parses a whole token as a signed integer (leading '+' accepted).
bool parse_int(std::string_view token, std::int64_t& out);

bool iequals(std::string_view a, std::string_view b);
bool istarts_with(std::string_view s, std::string_view prefix);
std::string_view trim(std::string_view s);
//! File name without directories and without the model/".gz" extensions, for default part names.
std::string stem_of(const std::string& name);

//! Whitespace-separated tokens over a buffer, with line numbers for messages.
class TextCursor
{
public:
    explicit TextCursor(std::string_view text) : p_(text.data()), end_(text.data() + text.size()), begin_(p_) {}
    //! Next token, or an empty view at the end.
    std::string_view next()
    {
        if (peeked_)
        {
            peeked_ = false;
            return peek_;
        }
        return scan();
    }
    //! The token next() would return, without consuming it (scanned once, then cached).
    std::string_view peek()
    {
        if (!peeked_)
        {
            peek_begin_ = p_;
            peek_line_ = line_;
            peek_ = scan();
            peeked_ = true;
        }
        return peek_;
    }
    //! The rest of the current line (trimmed), consumed up to and including the newline.
    std::string_view rest_of_line();
    bool at_end() { return peek().empty(); }
    std::size_t line() const { return peeked_ ? peek_line_ : line_; }
    std::size_t offset() const { return static_cast<std::size_t>((peeked_ ? peek_begin_ : p_) - begin_); }

private:
    std::string_view scan();
    void unpeek()
    {
        if (peeked_)
        {
            p_ = peek_begin_;
            line_ = peek_line_;
            peeked_ = false;
        }
    }
    const char* p_;
    const char* end_;
    const char* begin_;
    std::size_t line_ = 1;
    bool peeked_ = false;
    std::string_view peek_;
    const char* peek_begin_ = nullptr;
    std::size_t peek_line_ = 1;
};

//! Lines of a text with their numbers: next() gives the non-empty, trimmed ones (with a
//! \p comment character, what follows it on a line is dropped first: OFF's '#'); next_raw()
//! gives every line as it is, without its '\n' (OBJ, whose lines may continue).
class LineCursor
{
public:
    explicit LineCursor(std::string_view text, char comment = '\0')
        : p_(text.data()), end_(text.data() + text.size()), begin_(p_), comment_(comment)
    {
    }
    bool next_raw(std::string_view& line)
    {
        if (p_ >= end_)
            return false;
        const char* nl = static_cast<const char*>(std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_)));
        const char* e = nl ? nl : end_;
        line = std::string_view(p_, static_cast<std::size_t>(e - p_));
        p_ = nl ? nl + 1 : end_;
        ++line_;
        return true;
    }
    bool next(std::string_view& line)
    {
        std::string_view l;
        while (next_raw(l))
        {
            if (comment_ != '\0')
                l = l.substr(0, l.find(comment_));
            l = trim(l);
            if (!l.empty())
            {
                line = l;
                return true;
            }
        }
        return false;
    }
    std::size_t line() const { return line_; }
    std::uint64_t offset() const { return static_cast<std::uint64_t>(p_ - begin_); }
    std::uint64_t left() const { return static_cast<std::uint64_t>(end_ - p_); }

private:
    const char* p_;
    const char* end_;
    const char* begin_;
    char comment_;
    std::size_t line_ = 0;
};

using engine::advise_huge_pages; // engine/core/memory.h
using engine::reserve_huge;

//! A blank within a line (not a line break).
inline bool is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

//! Splits off the next blank-separated word of \p line.
inline std::string_view next_word(std::string_view& line)
{
    std::size_t i = 0;
    while (i < line.size() && is_blank(line[i]))
        ++i;
    std::size_t j = i;
    while (j < line.size() && !is_blank(line[j]))
        ++j;
    const std::string_view w = line.substr(i, j - i);
    line.remove_prefix(j);
    return w;
}

//! ASCII lower case (file names and keywords; no locale).
inline std::string lower(std::string s)
{
    for (auto& c : s)
        if (c >= 'A' && c <= 'Z')
            c = static_cast<char>(c - 'A' + 'a');
    return s;
}

//! An uninitialised byte buffer: std::string would zero it first, a wasted pass over the file.
class ByteBuffer
{
public:
    ByteBuffer() = default;
    explicit ByteBuffer(std::size_t n) { grow(n); }
    char* data() { return data_.get(); }
    std::size_t size() const { return size_; }
    std::string_view view() const { return {data_.get(), size_}; }
    //! Reallocates to \p n bytes, keeping the content (only used to grow).
    void grow(std::size_t n);
    void truncate(std::size_t n) { size_ = n < size_ ? n : size_; }

private:
    std::unique_ptr<char[]> data_;
    std::size_t size_ = 0;
};

//! Decompresses gzip data (several members allowed), refusing output beyond \p cap bytes.
//! \throw IoError naming ctx.name: not gzip, corrupt, truncated, or too large.
ByteBuffer gunzip(std::string_view data, std::uint64_t cap, const ReadContext& ctx, Warnings& warnings);
//! Raw-deflate decompression of exactly \p out_size bytes (a ZIP entry); \p what names the entry.
std::string inflate_raw(std::string_view data, std::uint64_t out_size, const ReadContext& ctx,
                        const std::string& what);
std::uint32_t crc32_of(std::string_view data);
//! The most bytes a decompressed stream may hold: 256 bytes per allowed element (an ASCII STL
//! facet is ~250 bytes), at most 4 GiB, so a gzip/zip bomb fails instead of eating the machine.
std::uint64_t decompressed_cap(const ReadOptions& options);

// The format readers, each from bytes in memory. They fill soup (points, triangles, part,
// source_facet, part_names, format, counts) and warnings.
void read_stl_memory(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);
void read_obj(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);
void read_off(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);
void read_ply(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);
void read_dxf(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);
void read_3mf(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);
void read_msh(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings);

//! Binary STL straight from an open file descriptor in ~1 MB chunks (no whole-file buffer).
//! \p head holds the first bytes already read (at least 84), \p file_size the size from stat.
void read_stl_binary_fd(int fd, std::uint64_t file_size, std::string_view head, const ReadContext& ctx,
                        TriangleSoup& soup, Warnings& warnings);

//! How an STL file must be read, decided from its size and first bytes.
enum class StlKind
{
    Ascii,
    Binary,
};
//! Decides binary vs ASCII from the size and the first (up to 1024) bytes; throws for files too
//! short to be either.
StlKind classify_stl(std::string_view head, std::uint64_t size, const ReadContext& ctx);

} // namespace engine::io_detail
