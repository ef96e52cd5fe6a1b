#pragma once
//! \file report.h
//! \brief The stage report: what a stage flagged and what it changed, by kind, with element ids
//! *in the stage's output* (the viewer highlights from exactly this; the CLI writes it as JSON).
//! Provenance back to the input goes through the output's `source_facet`.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace engine {

enum class ElementType
{
    Vertex, //!< ids are vertex ids
    Edge,   //!< ids come in pairs (v0, v1), one pair per edge
    Facet,  //!< ids are facet (triangle) ids
    Part,   //!< ids are part ids
};

const char* to_string(ElementType type);

//! A set of elements of one kind, e.g. all boundary edges, or every cluster of merged vertices.
//! With `offsets` empty, each id (each pair for edges) is one item. With `offsets` set, item i is
//! ids[offsets[i] .. offsets[i+1]) (a loop, a cluster, a zone) and offsets has items+1 entries.
struct ElementSet
{
    std::string kind;        //!< machine name, e.g. "boundary_edge", "degenerate_facet"
    ElementType type = ElementType::Facet;
    std::string description; //!< one human line, e.g. "edges used by exactly one facet"
    std::vector<std::uint32_t> ids;
    std::vector<std::uint32_t> offsets;

    std::size_t item_count() const;
};

struct StageReport
{
    std::string stage;                      //!< e.g. "read", "weld", "diagnose"
    std::vector<ElementSet> flagged;        //!< found and left as they are
    std::vector<ElementSet> changed;        //!< modified by the stage (ids in the output)
    std::vector<std::pair<std::string, double>> counts; //!< ordered named figures
    std::vector<std::string> warnings;      //!< recoverable problems, one line each
    double seconds = 0.0;                   //!< wall time of the stage

    //! Sets (or replaces) a named count.
    void set_count(const std::string& name, double value);
    //! The named count, or \p fallback when absent.
    double count(const std::string& name, double fallback = 0.0) const;
    //! The flagged/changed set of that kind, or nullptr.
    const ElementSet* find_flagged(const std::string& kind) const;
    const ElementSet* find_changed(const std::string& kind) const;
};

} // namespace engine
