#pragma once
//! \file report_json.h
//! \brief JSON form of a StageReport (what the CLI writes and the viewer could load).
#include <nlohmann/json.hpp>

#include "engine/core/report.h"

namespace engine {

//! {"stage", "seconds", "counts": {...}, "warnings": [...], "flagged": [...], "changed": [...]};
//! each element set as {"kind", "type", "description", "count", "ids", ["offsets"]}.
//! With \p max_ids >= 0, each id list is cut to that many ids (and "truncated": true is set).
nlohmann::json to_json(const StageReport& report, long max_ids = -1);

} // namespace engine

namespace engine {

//! The inverse of to_json (for reports that cross a process boundary).
//! \throw InvalidInput on JSON that is not a report.
StageReport report_from_json(const nlohmann::json& j);

} // namespace engine
