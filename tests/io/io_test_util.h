#pragma once
// Helpers shared by the io tests: byte builders for STL/gzip/ZIP and error assertions.
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <zlib.h>

#include "engine/core/error.h"
#include "fixtures.h"

namespace io_test {

inline std::string le32(std::uint32_t v)
{
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i)
        s[static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xffu);
    return s;
}

inline std::string le16(std::uint16_t v)
{
    return std::string{static_cast<char>(v & 0xffu), static_cast<char>(v >> 8)};
}

template <class T>
std::string raw_bytes(T v)
{
    std::string s(sizeof v, '\0');
    std::memcpy(s.data(), &v, sizeof v);
    return s;
}

//! One binary STL facet: normal then three corners.
using Facet = std::array<float, 12>;

//! Binary STL bytes; \p count overrides the header count (to make it lie).
inline std::string binary_stl(const std::vector<Facet>& facets, std::int64_t count = -1,
                              const std::string& header = "binary test")
{
    std::string h = header.substr(0, 80);
    h.resize(80, '\0');
    std::string s = h + le32(count < 0 ? static_cast<std::uint32_t>(facets.size()) : static_cast<std::uint32_t>(count));
    for (const Facet& f : facets)
    {
        for (float x : f)
            s += raw_bytes(x);
        s += le16(0);
    }
    return s;
}

//! A facet with corners (x0,0,0), (x0+1,0,0), (x0,1,0) and normal +z.
inline Facet unit_facet(float x0 = 0.0f)
{
    return {0, 0, 1, x0, 0, 0, x0 + 1, 0, 0, x0, 1, 0};
}

//! Writes \p bytes to a fresh temp file called \p name and returns its path.
inline std::string temp_file(const std::string& name, const std::string& bytes)
{
    const std::string path = fixtures::temp_dir() + "/" + name;
    fixtures::write_file(path, bytes);
    return path;
}

// window_bits 15 + 16: a gzip member; -MAX_WBITS: a raw deflate stream (as in a zip entry).
inline std::string deflate_with(const std::string& data, int window_bits)
{
    z_stream s{};
    REQUIRE(deflateInit2(&s, Z_DEFAULT_COMPRESSION, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY) == Z_OK);
    std::string out(deflateBound(&s, static_cast<uLong>(data.size())) + 64, '\0');
    s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    s.avail_in = static_cast<uInt>(data.size());
    s.next_out = reinterpret_cast<Bytef*>(out.data());
    s.avail_out = static_cast<uInt>(out.size());
    REQUIRE(deflate(&s, Z_FINISH) == Z_STREAM_END);
    out.resize(s.total_out);
    deflateEnd(&s);
    return out;
}

inline std::string gzip(const std::string& data) { return deflate_with(data, 15 + 16); }

inline std::string raw_deflate(const std::string& data) { return deflate_with(data, -MAX_WBITS); }

struct ZipFile
{
    std::string name;
    std::string data;
    bool deflate = true;
};

//! A minimal ZIP archive (what a 3MF is), entries stored or deflated.
inline std::string zip(const std::vector<ZipFile>& files)
{
    std::string out, central;
    for (const ZipFile& f : files)
    {
        const std::string body = f.deflate ? raw_deflate(f.data) : f.data;
        const auto crc = static_cast<std::uint32_t>(
            crc32(0, reinterpret_cast<const Bytef*>(f.data.data()), static_cast<uInt>(f.data.size())));
        const auto offset = static_cast<std::uint32_t>(out.size());
        const std::uint16_t method = f.deflate ? 8 : 0;
        std::string common = le16(20) + le16(0) + le16(method) + le16(0) + le16(0) + le32(crc) +
                             le32(static_cast<std::uint32_t>(body.size())) +
                             le32(static_cast<std::uint32_t>(f.data.size())) +
                             le16(static_cast<std::uint16_t>(f.name.size())) + le16(0);
        out += le32(0x04034b50u) + common + f.name + body;
        central += le32(0x02014b50u) + le16(20) + common + le16(0) + le16(0) + le16(0) + le32(0) + le32(offset) +
                   f.name;
    }
    const auto cd_offset = static_cast<std::uint32_t>(out.size());
    out += central;
    out += le32(0x06054b50u) + le16(0) + le16(0) + le16(static_cast<std::uint16_t>(files.size())) +
           le16(static_cast<std::uint16_t>(files.size())) + le32(static_cast<std::uint32_t>(central.size())) +
           le32(cd_offset) + le16(0);
    return out;
}

//! Runs \p f, requires an engine::IoError whose message names \p path and contains \p fragment.
template <class F>
void require_io_error(F&& f, const std::string& path, const std::string& fragment)
{
    try
    {
        f();
        FAIL("no IoError for " << path);
    }
    catch (const engine::IoError& e)
    {
        const std::string what = e.what();
        INFO(what);
        CHECK(what.find(path) != std::string::npos);
        CHECK(what.find(fragment) != std::string::npos);
        CHECK(what.find('\n') == std::string::npos);
    }
}

//! Two cubes (fixtures::cube_surface) as parts 0 and 1 of one surface, named \p names.
inline engine::IndexedSoup two_cube_parts(engine::Vec3 a_offset, double a_size, engine::Vec3 b_offset, double b_size,
                                          std::vector<std::string> names)
{
    engine::IndexedSoup a = fixtures::cube_surface(a_offset, a_size);
    const engine::IndexedSoup b = fixtures::cube_surface(b_offset, b_size);
    const auto base = static_cast<std::uint32_t>(a.positions.size());
    a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
    a.part.assign(a.triangles.size(), 0u);
    for (const auto& t : b.triangles)
    {
        a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
        a.part.push_back(1u);
    }
    a.part_names = std::move(names);
    return a;
}

//! True if some warning contains \p fragment.
inline bool has_warning(const std::vector<std::string>& warnings, const std::string& fragment)
{
    for (const auto& w : warnings)
        if (w.find(fragment) != std::string::npos)
            return true;
    return false;
}

} // namespace io_test
