#pragma once
//! \file script.h
//! \brief The viewer's batch commands (`--script FILE`, and what --screenshot/--frames expand
//! to). GL-free: a script is parsed and checked completely before any window opens.
//!
//! Script syntax: one command per line; blank lines and lines starting with '#' are ignored.
//!   open PATH            load a model (read + weld + diagnose), wait until it is loaded
//!   screenshot PATH      draw a few frames, then write the window as PNG (+ PATH.json)
//!   view iso|x|y|z       standard view, fitted
//!   wireframe on|off     wireframe overlay
//!   quit                 exit 0 (the end of the script does the same)
//!   orbit FRAMES [DEG]   turn the camera DEG (default 3) about the view's vertical axis every
//!                        frame for FRAMES frames, as a drag would; the frame times are printed
//!                        (`surfmend: orbit: ...`) and go to the next screenshot's sidecar
//!   wait FRAMES          draw FRAMES frames doing nothing
//!   lod on|off           a large model's coarse stand-in while the camera moves (default on)
//!   drop PATH            as if PATH were dropped on the window (through the GLFW drop callback);
//!                        waits until it is loaded
//!   recent N             File -> Recent files, entry N (1 = newest), as the menu does; the list
//!                        is the file named by SURFMEND_RECENT_FILE in scripts (none without it)
//!   click ITEM           move the mouse onto the UI item ITEM and click it: ImGui gets the
//!                        mouse as from the GLFW backend (ui_driver.h), so the widget's own
//!                        code runs as for a user's click. Items: "File" (the menu, while
//!                        closed), "File/Open...", "File/Export..." (its entries), "browser/Up",
//!                        "browser/Open", "browser/Save", "browser/Cancel", "browser/Overwrite
//!                        it", "browser/Keep it" (the input-file question), "browser/entry/NAME"
//!                        (a listed file or folder; the list is scrolled with the wheel first
//!                        when NAME is out of sight). Fails (exit 2) if the item does not show
//!                        within 120 frames.
//! Selection and edits (ids are those of the current surface; see app_state / viewer README):
//!   select facets ID...  select these facets (select add ID... adds to the selection)
//!   select none | select zone | select angle DEG   clear / grow the selection
//!   pick X Y [add]       ID-buffer pick at view pixel (X, Y), origin top-left of the 3D view
//!   box X0 Y0 X1 Y1 [add] box select (visible facets) in view pixels
//!   delete | flip        delete / flip the selected facets
//!   merge V1 V2 | collapse V1 V2 | swap V1 V2 | split-edge V1 V2
//!   split-facet F | move V X Y Z | fill-hole LOOP   (LOOP indexes the current boundary loops)
//!   undo | redo | run STAGE | run-all | step-back | step-forward
//!   export PATH          the surface (format from the extension: .stl .obj .ply .off)
//!   export-report PATH   the reports as JSON
//!   show KIND ITEM       frame + highlight item ITEM of the report set KIND (as a click in the
//!                        diagnostics list); KIND "hole" = the boundary loops, "zone" = the
//!                        zones, largest area first
//!   expect-facets N      fail (exit 2) unless the surface has N facets (checks in scripts)
//!   expect-closed        fail unless the surface has no boundary, non-manifold or inconsistent edge
//! Mesher (issue 6 §6-7):
//!   mesh SIZE [angle DEG] [curvature TOL] [gradation G] [pause-at PHASE]
//!                        mesh the current surface (SIZE 0 = 2 % of the diagonal; curvature is
//!                        the chord tolerance × diagonal, 0 = off); waits for the result, or with
//!                        pause-at until the worker is held at that phase (curves, fronts,
//!                        improvement, quality, deviation): the live preview can then be shot
//!   resume | cancel      let a held mesh go on / cancel the running job (the document stays)
//!   color shaded|deviation|quality|part|zone|shell   colour map of a mesher result
//!                        (deviation, quality) or one colour per part / zone / shell (any surface)
//!   show-before on|off   draw the input of the stage that made the model (with the part of
//!                        its overlay whose ids fit it) instead of its output
//!   features on|off      feature edges (blue) and corners (points) on or off
//! Features (the mesher's input; `mesh` uses them once detected):
//!   detect-features [DEG]            detect on the current surface (ridge angle, default 35)
//!   feature-add V1 V2 [V1 V2...]     make these edges features (undoable; edit_features)
//!   feature-remove V1 V2 [V1 V2...]  make them smooth
//!   curve-remove C...                remove whole feature curves (ids of the current features)
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "viewer/camera.h"

namespace app {

struct Command
{
    enum class Op
    {
        Open,       //!< text = path
        Screenshot, //!< text = path
        View,       //!< view
        Wireframe,  //!< on
        Wait,       //!< frames (`wait N`; also what --frames means without --screenshot)
        Quit,
        SelectFacets, //!< ids; on = add
        SelectNone,
        SelectZone,
        SelectAngle,  //!< numbers[0] = degrees
        Pick,         //!< numbers = x, y; on = add
        Box,          //!< numbers = x0, y0, x1, y1; on = add
        Delete,
        Flip,
        Merge,        //!< ids = v1, v2
        Collapse,
        Swap,
        SplitEdge,
        SplitFacet,   //!< ids[0]
        Move,         //!< ids[0], numbers = x, y, z
        FillHole,     //!< ids[0] = loop index
        Undo,
        Redo,
        Run,          //!< text = stage
        RunAll,
        StepBack,
        StepForward,
        Export,       //!< text = path
        ExportReport, //!< text = path
        ExpectFacets, //!< ids[0]
        Show,         //!< text = kind, ids[0] = item
        Mesh,         //!< numbers = size, angle, curvature, gradation; text = pause-at phase
        Cancel,
        Resume,
        Color,        //!< text = shaded|deviation|quality|part|zone|shell
        ShowBefore,   //!< on
        Features,     //!< on
        ExpectClosed,
        DetectFeatures, //!< numbers[0] = angle
        FeatureAdd,     //!< ids = vertex pairs
        FeatureRemove,  //!< ids = vertex pairs
        CurveRemove,    //!< ids = curves
        Orbit,          //!< frames; numbers[0] = degrees per frame
        Lod,            //!< on
        Drop,           //!< text = path: as if dropped on the window (the GLFW drop callback)
        Recent,         //!< ids[0] = N: File -> Recent files, entry N (1 = newest)
        Click,          //!< text = UI item: the scripted mouse clicks it (ui_driver.h)
    };
    Op op = Op::Quit;
    std::string text;
    ViewAxis view = ViewAxis::Iso;
    bool on = false;
    int frames = 0;
    std::vector<std::uint32_t> ids;
    std::vector<double> numbers;
    std::string where; //!< "file:line" for messages; empty for commands from the command line
};

//! A script that cannot be read or has a line that is not a command. what() is one line,
//! "FILE:LINE: unknown command 'x'" style.
class ScriptError : public std::runtime_error
{
public:
    using std::runtime_error::runtime_error;
};

//! \brief Parses script text; \p name is used in messages. \throw ScriptError on the first bad line.
std::vector<Command> parse_script(std::string_view text, const std::string& name);

//! \brief Reads and parses a script file. \throw ScriptError if unreadable or invalid.
std::vector<Command> read_script(const std::string& path);

} // namespace app
