#pragma once
//! \file mesher.h
//! \brief The viewer's side of the engine mesher (issue 6 §6-7): settings → MeshOptions, the
//! live state a running mesh shares with the UI (the engine's MeshSnapshot for the preview, and
//! a gate that can hold the worker at a named phase so scripts can look at a run in progress
//! deterministically), and what the viewer keeps of a result to judge it (quality report,
//! deviation per vertex, min angle per facet). GL-free.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/mesh_quality.h"
#include "viewer/draw_data.h"

namespace app {

struct Model;

//! The Mesher panel's controls (and the `mesh` script command's arguments).
struct MesherSettings
{
    double size = 0.0;           //!< target edge length h; <= 0 = 2 % of the diagonal
    double feature_angle = 35.0; //!< degrees (FeatureOptions::feature_angle_degrees)
    //! Curvature sizing, × diagonal; 0 = off. The engine's default, as the CLI's (the viewer
    //! had 4e-4 until session 20, the engine's value before session 12).
    double chord_tolerance = engine::SizeOptions{}.chord_tolerance;
    double gradation = 0.3; //!< size gradation limit
    //! Creases from 25° up to the feature angle are ridges where the faces on both sides stay
    //! flat this far from them (× diagonal; FeatureOptions::wide_crease_width_fraction); 0 = off.
    double wide_crease_width = engine::FeatureOptions{}.wide_crease_width_fraction;
    //! Hold the worker when the mesher begins this phase ("curves", "fronts", "improvement",
    //! "quality"), until resume() or cancel. Empty = never (the interactive case).
    std::string pause_at;
};

engine::MeshOptions to_mesh_options(const MesherSettings& settings);

//! What a running mesh shares with the UI thread. The worker writes, the UI reads.
class MeshLive
{
public:
    engine::MeshSnapshot snapshot; //!< the growing mesh (engine side, thread-safe)
    //! True while the worker is held at settings.pause_at.
    bool paused() const { return paused_.load(); }
    //! Lets a held worker go on (and never hold it again).
    void resume() { released_.store(true); }
    //! Name of the phase the worker last began (mesher phases, then "deviation", "diagnose").
    std::string phase() const;

    //! The Progress the worker passes to the engine: forwards to \p inner and holds at \p pause_at.
    class Gate final : public engine::Progress
    {
    public:
        Gate(engine::Progress& inner, MeshLive& live, std::string pause_at)
            : inner_(inner), live_(live), pause_at_(std::move(pause_at))
        {
        }
        void begin_phase(std::string_view name, std::uint64_t total_steps) override;
        void advance(std::uint64_t steps) override { inner_.advance(steps); }
        bool stop_requested() const noexcept override { return inner_.stop_requested(); }

    private:
        engine::Progress& inner_;
        MeshLive& live_;
        std::string pause_at_;
    };

private:
    std::atomic<bool> paused_{false}, released_{false};
    mutable std::mutex mutex_;
    std::string phase_;
};

//! What a meshed Model keeps to be judged (Model::mesh).
struct MeshInfo
{
    MesherSettings settings;
    engine::MeshQuality quality;
    engine::StageReport report; //!< the mesher's ("advancing_front")
    std::vector<float> vertex_deviation; //!< distance of each vertex to the input surface
    double max_deviation = 0.0;
    double mean_deviation = 0.0;
    double input_diagonal = 0.0; //!< of the input surface (deviation / diagonal = relative)
    //! Vertices closer than clearance_tolerance to a facet not their own (engine/analysis/clearance.h).
    std::size_t near_contacts = 0;
    double clearance_tolerance = 0.0;
    std::vector<float> facet_min_angle; //!< degrees
    std::vector<std::pair<std::uint32_t, std::uint32_t>> feature_edges; //!< output vertex pairs
    //! Feature edges of the input the mesher worked with (detected, or the model's edited ones).
    std::size_t input_feature_edges = 0;
    double seconds = 0.0; //!< wall time of the whole run (mesh + deviation + diagnosis)
};

//! Lowers the calling (worker) thread's scheduling priority (Linux nice 10), so the UI thread
//! and the GL driver's threads (llvmpipe renders on the CPU) win the cores while a long mesh
//! runs. No-op elsewhere.
void lower_thread_priority();

//! Smallest angle of each facet, in degrees (0 for a degenerate one).
std::vector<float> facet_min_angles(const engine::IndexedSoup& surface);

//! \brief Adds what \p model carries beyond its diagnosis to \p data (built by to_draw_data()
//! from model.surface): the colour-map values of a mesher result (corner_deviation,
//! corner_min_angle), the feature edges (the mesher's, else Model::features') and corners, and
//! the intersection curves of an intersections stage report. Sets whose ids do not fit the
//! surface are skipped.
void add_model_draw_data(DrawData& data, const Model& model);

//! Colour ramp of the colour maps: t in [0,1] → blue, cyan, green, yellow, red. Shared by the
//! shader (shaders/mesh.frag.glsl has the same stops), the legend and the tests.
glm::vec3 color_ramp(float t);

} // namespace app
