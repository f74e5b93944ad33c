// The single registration table of contact sub-model keywords (LAMMPS gran_sub_mod_register style).
#include <string>

#include "core/model.hpp"
#include "util/errors.hpp"

namespace demlab::dem {

namespace {
struct RollingEntry {
  const char* name;
  RollingModelKind kind;
};
constexpr RollingEntry kRollingModels[] = {
    {"none", RollingModelKind::kNone},   // LIGGGHTS rolling_friction off
    {"cdt", RollingModelKind::kCdt},     // LIGGGHTS rolling_friction cdt
    {"epsd2", RollingModelKind::kEpsd2}, // LIGGGHTS rolling_friction epsd2
};
}  // namespace

RollingModelKind rolling_model_from_name(const std::string& name, const std::string& where) {
  for (const auto& e : kRollingModels)
    if (name == e.name) return e.kind;
  std::string known;
  for (const auto& e : kRollingModels) known += std::string(known.empty() ? "" : ", ") + e.name;
  throw InputError(where + ": unknown rolling model '" + name + "'; known: " + known);
}

const char* rolling_model_name(RollingModelKind k) {
  for (const auto& e : kRollingModels)
    if (e.kind == k) return e.name;
  return "?";
}

}  // namespace demlab::dem
