#include "viewer/ui_driver.h"

#include <cmath>
#include <unordered_map>

#include "imgui.h"
#include "imgui_internal.h"

namespace app::ui_driver {

namespace {

constexpr int max_wait_frames = 120;  // for the item to show (a window opening, a listing read)
constexpr int max_scroll_ticks = 400; // wheel ticks to bring it into its list's visible part

struct Item
{
    ImVec2 min, max;           // the item's rectangle
    ImVec2 clip_min, clip_max; // the visible part of the window it is in
};

enum class Phase
{
    Idle,
    Seek,    // waiting for the item, or scrolling to it
    Hover,   // the mouse is on it, button up
    Press,   // button down this frame
    Release, // button up this frame: the widget fires
};

struct Driver
{
    std::unordered_map<std::string, Item> items; // noted in the current frame
    std::string target;
    std::string failure;
    Phase phase = Phase::Idle;
    int waited = 0, scrolls = 0, settles = 0;
    bool engaged = false; // a script has clicked: the mouse is ours from now on
    ImVec2 pos{0.0f, 0.0f};
    bool down = false;
    float wheel = 0.0f;
    double last_press = -1e9;
};

Driver& driver()
{
    static Driver d;
    return d;
}

bool visible(const Item& item)
{
    return item.min.y >= item.clip_min.y - 0.5f && item.max.y <= item.clip_max.y + 0.5f &&
           item.min.x < item.clip_max.x && item.max.x > item.clip_min.x;
}

// The middle of the item's visible part (a Selectable spans its list; a button is small).
ImVec2 aim(const Item& item)
{
    const float x0 = std::max(item.min.x, item.clip_min.x), x1 = std::min(item.max.x, item.clip_max.x);
    const float y0 = std::max(item.min.y, item.clip_min.y), y1 = std::min(item.max.y, item.clip_max.y);
    return ImVec2(std::floor(0.5f * (x0 + x1)), std::floor(0.5f * (y0 + y1)));
}

} // namespace

void begin_frame()
{
    Driver& d = driver();
    d.items.clear();
    if (!d.engaged)
        return;
    ImGuiIO& io = ImGui::GetIO();
    io.MousePos = d.pos;
    for (bool& button : io.MouseDown)
        button = false;
    io.MouseDown[0] = d.down;
    io.MouseWheel += d.wheel;
    d.wheel = 0.0f;
}

void note(const std::string& name)
{
    Driver& d = driver();
    if (d.phase != Phase::Seek && d.phase != Phase::Hover)
        return;
    const ImGuiWindow* window = ImGui::GetCurrentWindowRead();
    if (!window)
        return;
    d.items[name] = Item{ImGui::GetItemRectMin(), ImGui::GetItemRectMax(), window->ClipRect.Min, window->ClipRect.Max};
}

void click(const std::string& item)
{
    Driver& d = driver();
    d.target = item;
    d.failure.clear();
    d.phase = Phase::Seek;
    d.waited = d.scrolls = d.settles = 0;
}

bool busy()
{
    return driver().phase != Phase::Idle;
}

const std::string& failure()
{
    return driver().failure;
}

void end_frame()
{
    Driver& d = driver();
    const auto found = d.items.find(d.target);
    switch (d.phase)
    {
    case Phase::Idle:
        return;
    case Phase::Seek:
        if (found == d.items.end())
        {
            if (++d.waited > max_wait_frames)
            {
                d.failure = "click: no item '" + d.target + "' on screen";
                d.phase = Phase::Idle;
            }
            return;
        }
        d.engaged = true;
        if (!visible(found->second))
        {
            // Scroll its list as a user does: the wheel over the list's visible part.
            if (++d.scrolls > max_scroll_ticks)
            {
                d.failure = "click: cannot scroll to '" + d.target + "'";
                d.phase = Phase::Idle;
                return;
            }
            const Item& item = found->second;
            d.pos = ImVec2(std::floor(0.5f * (item.clip_min.x + item.clip_max.x)),
                           std::floor(0.5f * (item.clip_min.y + item.clip_max.y)));
            d.wheel = item.min.y < item.clip_min.y ? 1.0f : -1.0f;
            return;
        }
        d.pos = aim(found->second);
        d.phase = Phase::Hover;
        return;
    case Phase::Hover:
    {
        // A window that has just appeared may still move (it is placed once its size is known):
        // follow the item until it stays put.
        if (found != d.items.end())
        {
            const ImVec2 now = aim(found->second);
            if ((std::fabs(now.x - d.pos.x) > 0.5f || std::fabs(now.y - d.pos.y) > 0.5f) && ++d.settles < 10)
            {
                d.pos = now;
                return;
            }
        }
        // Two clicks closer than the double-click time would be a double click: a user's
        // separate clicks are not.
        const double now = ImGui::GetTime();
        if (now - d.last_press <= ImGui::GetIO().MouseDoubleClickTime + 0.05)
            return;
        d.down = true;
        d.last_press = now;
        d.phase = Phase::Press;
        return;
    }
    case Phase::Press:
        d.down = false;
        d.phase = Phase::Release;
        return;
    case Phase::Release:
        d.phase = Phase::Idle;
        return;
    }
}

} // namespace app::ui_driver
