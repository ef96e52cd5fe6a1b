// Placeholder until the readers are merged from main: every call reports that this build has no
// reader. The repair branch's tests and tools read binary/ASCII STL with their own helper.
#include "engine/io/read.h"

#include "engine/core/error.h"

namespace engine {

TriangleSoup read_model(const std::string& path, const ReadOptions&, Progress&)
{
    throw IoError(path + ": this build has no model reader (placeholder)");
}

TriangleSoup read_model_from_memory(std::string_view, const std::string& name, const ReadOptions&,
                                    Progress&)
{
    throw IoError(name + ": this build has no model reader (placeholder)");
}

FileFormat format_from_extension(const std::string&)
{
    return FileFormat::Auto;
}

} // namespace engine
