// Placeholder until the writers are merged from main.
#include "engine/io/write.h"

#include "engine/core/error.h"

namespace engine {

WriteFormat write_format_from_path(const std::string&)
{
    return WriteFormat::Auto;
}

void write_model(const IndexedSoup&, const std::string& path, const WriteOptions&)
{
    throw IoError(path + ": this build has no model writer (placeholder)");
}

} // namespace engine
