#pragma once
//! \file app_state.h
//! \brief Everything the panels may read or change. One instance, owned by the Viewer; no
//! globals and no function-local statics (STYLE.md §3.2, §3.8).
#include <memory>
#include <string>

#include "viewer/camera.h"
#include "viewer/document.h"
#include "viewer/job.h"
#include "viewer/view_options.h"

namespace app {

struct AppState
{
    Document document;
    ViewOptions view;
    Camera camera;
    //! The running load, if any (read + weld + diagnose on a worker thread).
    std::unique_ptr<Job<ModelPtr>> load_job;
    std::string loading_path;
    std::string error;  //!< last failure, shown in the panel until the next load
    std::string status; //!< last notice ("loading cancelled"...)
};

} // namespace app
