// The effects a scene may call for, as one table: the scene parser's names and dependency
// checks, the solver's masks and counters, the time-step limits, the start-up relaxation's
// choice of effects, run.json and the benchmark rows are all read from kEffectTable.
// docs/architecture.md ("How to add an effect") says what else a new effect needs: its term
// in sim/src/effects/ and a line in sim/src/effects/terms.h.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace tait::sim {

/// An effect: a piece of physics composed into the solver only when the scene lists it. The
/// value is the effect's row in kEffectTable (and its bit in an EffectSet).
enum class Effect : unsigned {
  gravity,              ///< body force rho g
  pressure,             ///< the pressure solve (Tait equation) and the symmetric pressure force
  viscosity,            ///< mu laplacian(v), (v_j - v_i) form
  artificial_viscosity, ///< Monaghan (1992) artificial viscosity
  walls,                ///< container box as Akinci (2012) boundary particles
  /// Viscous coupling of the fluid to the boundary particles (walls and colliders) with the
  /// coefficient material.wall_friction.
  wall_friction,
  /// Surface tension (material.surface_tension): Akinci et al. 2013 cohesion and curvature, or
  /// Becker & Teschner 2007 cohesion.
  surface_tension,
  /// The shear of the law of the wall (Spalding 1961) on the fluid next to the boundary
  /// particles: the friction of a boundary layer too thin for the particle spacing to resolve.
  wall_law,
};

/// Which neighbours an effect's term sums over: what its evaluation counter counts.
enum class EffectPairs {
  none,     ///< no pair term (a body force): the counter counts particle updates
  fluid,    ///< fluid-fluid candidate pairs of the fused force pass
  boundary, ///< fluid-boundary candidate pairs of the fused force pass
};

/// What limited the time step (run.json dt_limit). cfl, force, dt_max, frame and floor hold for
/// every scene; an effect may add a limit of its own (kEffectTable's step_limit).
enum class StepLimit { cfl, force, viscous, dt_max, frame, floor, capillary, density, none };
/// Number of StepLimit reasons a step can have (none excluded).
inline constexpr std::size_t kStepLimitCount = 8;
/// Name of a StepLimit ("cfl", "force", ...).
const char* step_limit_name(StepLimit limit);

/// Bit of an effect in an EffectSet mask.
constexpr unsigned effect_bit(Effect e) {
  return 1u << static_cast<unsigned>(e);
}

/// One row of the effect table.
struct EffectInfo {
  Effect effect;
  const char* name;         ///< the scene's (and run.json's) name of it
  unsigned needs;           ///< effect_bit()s of the effects it needs listed too
  const char* needs_reason; ///< why, for the scene error ("couples the fluid to the walls")
  EffectPairs pairs;        ///< what its term sums over (its evaluation counter)
  /// The time-step limit it adds when listed (its term computes it), or StepLimit::none.
  StepLimit step_limit;
  /// Composed in the start-up relaxation's pseudo-steps (which move only overlapping particles
  /// apart: no gravity, no surface tension, whose cohesion could keep it from converging).
  bool in_relaxation;
  /// The material key that sets its strength ("" when none), and a typical value of it as
  /// JSON, for the benchmark rows (bench_sim EffectCost) and examples.
  const char* parameter;
  const char* example;
  const char* summary; ///< one line: what it is and where it comes from
};

/// The effect table, one row per Effect in enumeration order (which is also the order of
/// names in run.json and of the time-step limits' precedence).
inline constexpr EffectInfo kEffectTable[] = {
    {Effect::gravity, "gravity", 0, "", EffectPairs::none, StepLimit::none, false, "", "",
     "body force g (the scene's gravity vector)"},
    {Effect::pressure, "pressure", 0, "", EffectPairs::fluid, StepLimit::none, true, "", "",
     "pressure solve and symmetric pressure force (Becker & Teschner 2007 eqs. 6-7)"},
    {Effect::viscosity, "viscosity", 0, "", EffectPairs::fluid, StepLimit::viscous, true,
     "viscosity", "0.1", "mu laplacian(v) (Mueller, Charypar & Gross 2003 eq. 14)"},
    {Effect::artificial_viscosity, "artificial_viscosity", 0, "", EffectPairs::fluid,
     StepLimit::cfl, true, "artificial_viscosity", "0.1",
     "Monaghan 1992 eq. 4.1 artificial viscosity (beta = 0)"},
    {Effect::walls, "walls", 0, "", EffectPairs::boundary, StepLimit::none, true, "", "",
     "container walls and colliders as boundary particles (Akinci et al. 2012)"},
    {Effect::wall_friction, "wall_friction", effect_bit(Effect::walls),
     "couples the fluid to the walls", EffectPairs::boundary, StepLimit::viscous, true,
     "wall_friction", "0.1", "viscous coupling to the boundary particles (Akinci et al. 2012)"},
    {Effect::surface_tension, "surface_tension", effect_bit(Effect::pressure),
     "acts on a pressure-bound fluid", EffectPairs::fluid, StepLimit::capillary, false,
     "surface_tension", R"({"model": "akinci", "coefficient": 0.05})",
     "Akinci et al. 2013 cohesion and curvature, or Becker & Teschner 2007 eq. 13 cohesion"},
    // Its strength is the fluid's own viscosity (the law's only material input); the viscous
    // limit bounds its sublayer drag, the CFL condition its log-layer drag (effects/wall_law.h).
    {Effect::wall_law, "wall_law", effect_bit(Effect::walls), "is the shear on the walls",
     EffectPairs::boundary, StepLimit::viscous, false, "viscosity", "0.001",
     "smooth-wall law of the wall (Spalding 1961) on the fluid next to the boundary particles"},
};

/// Number of effects (the size of per-effect counter arrays, indexed by effect_index()).
inline constexpr std::size_t kEffectCount = std::size(kEffectTable);

/// Row of an effect in kEffectTable, 0..kEffectCount-1.
constexpr std::size_t effect_index(Effect e) {
  return static_cast<std::size_t>(e);
}
/// The table row of an effect.
constexpr const EffectInfo& effect_info(Effect e) {
  return kEffectTable[effect_index(e)];
}

namespace detail {
constexpr bool table_in_enum_order() {
  for (std::size_t i = 0; i < kEffectCount; ++i)
    if (effect_index(kEffectTable[i].effect) != i) return false;
  return true;
}
} // namespace detail
static_assert(detail::table_in_enum_order(), "kEffectTable rows must follow the Effect order");
static_assert(kEffectCount <= 32, "EffectSet holds the effects in 32 bits");

/// Mask of every effect whose row satisfies `predicate`.
template <class Predicate> constexpr unsigned effects_where(Predicate predicate) {
  unsigned bits = 0;
  for (const EffectInfo& row : kEffectTable)
    if (predicate(row)) bits |= effect_bit(row.effect);
  return bits;
}

/// The largest subset of `bits` in which every effect's requirements are present (an effect
/// whose requirement is missing is dropped, and so on until nothing changes).
constexpr unsigned close_requirements(unsigned bits) {
  for (bool changed = true; changed;) {
    changed = false;
    for (const EffectInfo& row : kEffectTable) {
      const unsigned bit = effect_bit(row.effect);
      if ((bits & bit) && (bits & row.needs) != row.needs) bits &= ~bit, changed = true;
    }
  }
  return bits;
}

/// A set of effects (bit mask of effect_bit()s).
struct EffectSet {
  unsigned bits = 0;
  constexpr bool has(Effect e) const { return (bits & effect_bit(e)) != 0; }
  constexpr void add(Effect e) { bits |= effect_bit(e); }
  constexpr void remove(Effect e) { bits &= ~effect_bit(e); }
  /// Names of the effects in the set, in table order (as in run.json).
  std::vector<std::string> names() const;
};

/// The JSON name of an effect ("gravity", "pressure", ...).
const char* effect_name(Effect e);
/// Every effect, in table order.
const std::vector<Effect>& all_effects();

} // namespace tait::sim
