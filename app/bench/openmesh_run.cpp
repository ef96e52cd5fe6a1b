// One run of OpenMesh's own STL reader, the comparison point (its own translation unit: the
// OpenMesh headers are slow to compile and the rest of the bench does not need them).
#include <chrono>
#include <stdexcept>

// MeshIO.hh must come before the mesh type, or read_mesh finds no reader.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include "bench.h"

namespace bench {

Figures run_openmesh(const std::string& path)
{
    using clock = std::chrono::steady_clock;
    // Non-manifold input makes add_face print one line per rejected face; printing is not
    // what we measure.
    omerr().disable();
    omlog().disable();
    omout().disable();

    Figures figures;
    figures["hwm_base"] = static_cast<double>(vm_hwm_bytes());
    OpenMesh::TriMesh_ArrayKernelT<> mesh;
    const double c0 = process_cpu_seconds();
    const auto t0 = clock::now();
    if (!OpenMesh::IO::read_mesh(mesh, path))
        throw std::runtime_error("OpenMesh::IO::read_mesh failed on " + path);
    const auto t1 = clock::now();
    const double c1 = process_cpu_seconds();
    figures["hwm_end"] = static_cast<double>(vm_hwm_bytes());
    figures["facets"] = static_cast<double>(mesh.n_faces());
    figures["vertices"] = static_cast<double>(mesh.n_vertices());
    figures["read_s"] = std::chrono::duration<double>(t1 - t0).count();
    figures["read_cpu_s"] = c1 - c0;
    return figures;
}

} // namespace bench
