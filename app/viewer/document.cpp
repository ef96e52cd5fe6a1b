#include "viewer/document.h"

#include <filesystem>

namespace app {

std::string Model::file_name() const
{
    return std::filesystem::path(path).filename().string();
}

void Document::set_model(ModelPtr model)
{
    model_ = std::move(model);
    ++revision_;
}

void Document::clear()
{
    model_.reset();
    ++revision_;
}

} // namespace app
