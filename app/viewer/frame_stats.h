#pragma once
//! \file frame_stats.h
//! \brief Frame times of one stretch of frames (a mesh run, an orbit, idle frames): count, mean,
//! max and percentiles. Issue 6 asks for frames <= 50 ms while the mesher runs and for large
//! models that stay interactive; these figures are what the viewer prints and writes to the
//! screenshot sidecar to show it. GL-free.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace app {

class FrameStats
{
public:
    //! Adds one frame of \p ms milliseconds.
    void add(double ms)
    {
        samples_.push_back(ms);
        total_ms_ += ms;
        max_ms_ = std::max(max_ms_, ms);
    }
    void clear() { *this = FrameStats(); }

    std::size_t frames() const { return samples_.size(); }
    double total_ms() const { return total_ms_; }
    double mean_ms() const { return samples_.empty() ? 0.0 : total_ms_ / static_cast<double>(samples_.size()); }
    double max_ms() const { return max_ms_; }
    //! The nearest-rank percentile \p p (0..100] of the frame times: the smallest time t such
    //! that at least p % of the frames took <= t. 0 without frames.
    double percentile_ms(double p) const
    {
        if (samples_.empty())
            return 0.0;
        std::vector<double> sorted = samples_;
        std::sort(sorted.begin(), sorted.end());
        // The epsilon keeps 0.95 * 20 (18.999...) at rank 19.
        const double rank =
            std::ceil(std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(sorted.size()) - 1e-9);
        const std::size_t index = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
        return sorted[std::min(index, sorted.size() - 1)];
    }
    double p95_ms() const { return percentile_ms(95.0); }
    //! Frames slower than \p ms.
    std::size_t count_over(double ms) const
    {
        const auto slower = [ms](double t) { return t > ms; };
        return static_cast<std::size_t>(std::count_if(samples_.begin(), samples_.end(), slower));
    }

private:
    std::vector<double> samples_;
    double total_ms_ = 0.0, max_ms_ = 0.0;
};

} // namespace app
