#pragma once
//! \file load.h
//! \brief Loading a model for the viewer: read_model + weld_vertices + diagnose. GL-free and
//! pure, so it runs on a worker thread (see job.h).
#include <string>

#include "engine/core/progress.h"
#include "viewer/document.h"

namespace app {

//! \brief Reads, welds (exact, ε = 0) and diagnoses \p path.
//! \throw engine::IoError if the file cannot be read (one-line message naming the file).
//! \throw engine::Cancelled on a stop request.
ModelPtr load_model(const std::string& path, engine::Progress& progress);

} // namespace app
