#pragma once
// Test support: two diagnoses compared field by field (Catch2 REQUIREs), for the tests of the
// incremental diagnosis (tests/repair/rediagnose_test.cpp, tests/app/edits_test.cpp).
#include "engine/repair/diagnose.h"

namespace fixtures {

//! Every field of the two diagnoses, the floating sums bit for bit (report.seconds apart), and
//! every flagged set (kind, type, description, ids, offsets); \p inc changes nothing.
void require_same_diagnosis(const engine::Diagnosis& inc, const engine::Diagnosis& full);

} // namespace fixtures
