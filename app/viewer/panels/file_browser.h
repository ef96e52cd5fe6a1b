#pragma once
//! \file file_browser.h
//! \brief File → Open / Export: an ImGui window listing a folder (Debian 12 has no native
//! dialog package), with a name field, the export format and an overwrite confirmation for the
//! input file. The listing itself is files.h (GL-free, tested).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "engine/io/write.h"
#include "viewer/files.h"

namespace app {

class Session;

struct FileChoice
{
    enum class Mode
    {
        Open,
        Export,
        ExportReport,
    };
    Mode mode = Mode::Open;
    std::string path;
    engine::WriteFormat format = engine::WriteFormat::Auto;
    bool force = false; //!< the user confirmed overwriting the input file
};

struct FileBrowser
{
    bool visible = false;
    FileChoice::Mode mode = FileChoice::Mode::Open;
    std::string dir;
    std::array<char, 512> name{};
    int format = 0; //!< index into the export formats
    std::vector<DirEntry> entries;
    std::string error;
    bool stale = true;
    std::string confirm_path; //!< asking whether to overwrite the input file

    //! Opens the window in \p open_mode, in \p start_dir (the current folder if empty).
    void show(FileChoice::Mode open_mode, const std::string& start_dir);
    //! Draws the window when visible; returns the user's choice once made.
    std::optional<FileChoice> draw(const Session& session);
};

} // namespace app
