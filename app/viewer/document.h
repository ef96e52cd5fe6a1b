#pragma once
//! \file document.h
//! \brief What the viewer shows: the loaded model (immutable, shared) and a revision counter
//! the render cache compares against. GL-free.
//!
//! A Model is never modified after it is built (on the worker thread): a later edit or repair
//! stage produces a new Model and commits it, which bumps the revision. Undo/redo will keep
//! older Models as checkpoints (STYLE.md §2.5).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/repair/diagnose.h"

namespace app {

struct Model
{
    std::string path;
    std::string format;                //!< TriangleSoup::format, e.g. "stl-binary"
    std::uint64_t source_facets = 0;   //!< facets/polygons in the file
    std::vector<std::string> warnings; //!< the reader's
    engine::IndexedSoup surface;       //!< after weld_vertices
    engine::StageReport weld_report;
    engine::Diagnosis diagnosis;       //!< of surface
    double load_seconds = 0.0;

    //! The file name without its folder.
    std::string file_name() const;
};

using ModelPtr = std::shared_ptr<const Model>;

class Document
{
public:
    const Model* model() const { return model_.get(); }
    const ModelPtr& share_model() const { return model_; }
    //! Changes every time the content changes (0 = never set).
    std::uint64_t revision() const { return revision_; }

    void set_model(ModelPtr model);
    void clear();

private:
    ModelPtr model_;
    std::uint64_t revision_ = 0;
};

} // namespace app
