// The Scenario as JSON: how a scene crosses the controller plugin C ABI, and how trial records
// embed it. SI units and radians; keys are the C++ member names of scenario.hpp and limb.hpp
// (Scenario::noise is "noise", LimbModel::c is "c"); enums are their *_name() strings; a Vec2/Vec3
// is an array; a JointLimits is {"lo", "hi"}. Non-finite numbers (e.g. lost_below = -inf) are the
// strings "inf", "-inf", "nan", since JSON numbers cannot hold them.
// Reading is strict about types and unknown keys and lenient about omitted keys (they keep the
// struct defaults). Text is compact with keys sorted, and doubles are printed in the shortest
// form that parses back to the same bits, so the same Scenario always gives the same bytes and
// scenario_from_json_text(scenario_to_json_text(s)) equals s exactly.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "limbwave/scenario.hpp"

namespace limbwave {

/// The scenario as a JSON value (SI units, radians).
nlohmann::json to_json(const Scenario& s);
/// The scenario a JSON value describes; throws std::runtime_error naming the JSON path on bad input.
Scenario scenario_from_json(const nlohmann::json& j);

/// Compact, deterministic JSON text of the scenario (same Scenario → same bytes).
std::string scenario_to_json_text(const Scenario& s);
/// The scene a controller plugin receives (controller_abi.h): scenario_to_json_text without the
/// "physics" section (LimbPhysics: Bullet's link damping and the motor gains), the simulator's own
/// settings, on which no controller may rely; decoded, it gives the physics' defaults.
std::string controller_scene_json_text(const Scenario& s);
/// Parses scenario_to_json_text output; throws std::runtime_error on bad text or content.
Scenario scenario_from_json_text(const std::string& text);

}  // namespace limbwave
