#pragma once
// Generated fixtures and paths for the headless tests.
#include <string>
#include <vector>

#include "engine/core/soup.h"
#include "engine/pipeline.h"

namespace fixtures {

//! Path of a corpus model, e.g. corpus("trimesh/box.STL") -> ../shared/data/models/trimesh/box.STL
std::string corpus(const std::string& relative);
//! The corpus model at \p relative, read and repaired with the default options (throws
//! std::runtime_error naming the path if the file is missing).
engine::IndexedSoup repaired_corpus(const std::string& relative);
//! Path of a file in tests/data/.
std::string test_data(const std::string& relative);
//! A fresh empty directory under the system temp dir, removed at process exit.
std::string temp_dir();
//! Writes bytes to a file (binary).
void write_file(const std::string& path, const std::string& bytes);
std::string read_file(const std::string& path);

//! Unit cube [0,1]^3 as a soup of 12 outward facets, 3 points per facet (as an STL holds it).
engine::TriangleSoup cube_soup(engine::Vec3 offset = {0, 0, 0}, double size = 1.0);
//! Indexed unit cube, 8 vertices, 12 outward triangles.
engine::IndexedSoup cube_surface(engine::Vec3 offset = {0, 0, 0}, double size = 1.0);
//! Appends \p piece to \p s as part \p part (its vertices after those of s, its triangles
//! re-indexed); a non-empty \p name is added to s.part_names.
void append_part(engine::IndexedSoup& s, const engine::IndexedSoup& piece, std::uint32_t part,
                 const std::string& name);
//! Icosphere of radius 20 at the origin: 20 * 4^levels facets, closed and outward.
engine::IndexedSoup icosphere(int levels);
//! The same facets on shuffled vertex positions (a fixed LCG, the same soup on every platform):
//! what a mutated index list does to a PLY. Still closed and balanced by index, but its long
//! random facets each cross hundreds of others (the union's work bound passes it through).
engine::IndexedSoup scrambled(engine::IndexedSoup s);
//! Makes a raw soup from an indexed surface (3 points per facet).
engine::TriangleSoup to_soup(const engine::IndexedSoup& surface);

//! The repair options `surfmend-cli repair` uses for an STL output: the union's points and its
//! inputs rounded to float32, as the file will hold them.
engine::RepairOptions stl_repair_options();
//! The repair as `surfmend-cli repair` runs it for an STL output (the union's points and its
//! inputs rounded to float32), stopping after \p until when given.
engine::RepairRun repaired_as_stl(const engine::TriangleSoup& raw, const std::string& until = "");
//! The count \p key of the report of \p stage in \p run; -1 when that stage did not run.
double stage_count(const engine::RepairRun& run, const std::string& stage, const std::string& key);

} // namespace fixtures
