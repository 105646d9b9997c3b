// The effect table's names (tait/sim/effects.h).
#include "tait/sim/effects.h"

namespace tait::sim {

const std::vector<Effect>& all_effects() {
  static const std::vector<Effect> effects = [] {
    std::vector<Effect> out;
    for (const EffectInfo& row : kEffectTable)
      out.push_back(row.effect);
    return out;
  }();
  return effects;
}

const char* effect_name(Effect e) {
  return effect_info(e).name;
}

std::vector<std::string> EffectSet::names() const {
  std::vector<std::string> out;
  for (const EffectInfo& row : kEffectTable)
    if (has(row.effect)) out.emplace_back(row.name);
  return out;
}

const char* step_limit_name(StepLimit limit) {
  switch (limit) {
  case StepLimit::cfl:
    return "cfl";
  case StepLimit::force:
    return "force";
  case StepLimit::viscous:
    return "viscous";
  case StepLimit::dt_max:
    return "dt_max";
  case StepLimit::frame:
    return "frame";
  case StepLimit::floor:
    return "floor";
  case StepLimit::capillary:
    return "capillary";
  case StepLimit::density:
    return "density";
  case StepLimit::none:
    return "none";
  }
  return "?";
}

} // namespace tait::sim
