#pragma once
//! \file ui_driver.h
//! \brief The scripted mouse (`click ITEM` in scripts): clicks ImGui widgets the way a user does.
//!
//! The widgets that a script may click name themselves after they are submitted
//! (`ui_driver::note("browser/Open")`; recorded only while a click is pending, so free otherwise).
//! A click moves the mouse onto the item's centre for one frame (hover), holds the left button
//! for one frame and releases it, by writing io.MousePos / io.MouseDown after the GLFW backend's
//! NewFrame, where the backend writes what GLFW reports: ImGui's hit tests, hover, active and
//! release logic and the widget's own code run unchanged. An item outside its list's visible
//! part is first scrolled to with mouse-wheel ticks over the list. Once a script has clicked,
//! the mouse stays where the last click left it (a real mouse does too), so the frames in
//! between see the same hover state every run.
#include <string>

namespace app::ui_driver {

//! After ImGui_ImplGlfw_NewFrame(), before ImGui::NewFrame(): writes the scripted mouse (if a
//! script has clicked) into ImGui's io, and forgets the items of the previous frame.
void begin_frame();
//! After the UI of the frame is built: advances a pending click using the items noted in it.
void end_frame();
//! Names the item just submitted (ImGui's last item) as \p name, when a click looks for it.
void note(const std::string& name);
//! Starts clicking \p item (the script's `click ITEM`).
void click(const std::string& item);
//! A click is under way (the batch waits).
bool busy();
//! Non-empty once a click gave up (the item did not show): a one-line message. Cleared by click().
const std::string& failure();

} // namespace app::ui_driver
