// The pair terms the fused force pass composes, in the order they add into the acceleration,
// and the compile-time selection of the active ones. A new pair effect is a row in
// kEffectTable (tait/sim/effects.h), a term header in this folder (term.h says what a term
// offers) and a line in PairTerms below.
#pragma once

#include <algorithm>
#include <limits>
#include <type_traits>

#include "artificial_viscosity.h"
#include "boundary_pressure.h"
#include "gravity.h"
#include "pressure.h"
#include "surface_tension.h"
#include "term.h"
#include "viscosity.h"
#include "wall_friction.h"
#include "wall_law.h"

namespace tait::sim {

/// A list of term types.
template <class... Ts> struct TermList {};

/// Every term, in finishing order (pressure first, gravity last: the order of the sums into the
/// acceleration is part of the result, so a new term goes where its sum should be added).
template <typename Real, class K, PressureForm F>
using PairTerms = TermList<PressureTerm<Real, K, F>, BoundaryPressureTerm<Real, K>,
                           ArtificialViscosityTerm<Real, K>, SurfaceTensionTerm<Real, K>,
                           WallFrictionTerm<Real, K>, WallLawTerm<Real, K>, ViscosityTerm<Real, K>,
                           GravityTerm<Real, K>>;

/// True when term T is composed for the effect set `mask`.
template <class T> constexpr bool term_active(unsigned mask) {
  return (mask & T::needs) == T::needs;
}

/// The sub-list of the terms composed for `mask`.
template <unsigned Mask, class List> struct ActiveTerms;
template <unsigned Mask> struct ActiveTerms<Mask, TermList<>> { using type = TermList<>; };
template <unsigned Mask, class T, class... Ts> struct ActiveTerms<Mask, TermList<T, Ts...>> {
  template <class U, class List> struct Prepend;
  template <class U, class... Us> struct Prepend<U, TermList<Us...>> {
    using type = TermList<U, Us...>;
  };
  using Rest = typename ActiveTerms<Mask, TermList<Ts...>>::type;
  using type = std::conditional_t<term_active<T>(Mask), typename Prepend<T, Rest>::type, Rest>;
};

/// Effects with a pair term (kEffectTable's pairs column), and the pass's own bit that says the
/// pass applies the pressure force (set unless the pressure solver applies it itself, as DFSPH's
/// solves do): the bits a force pass is compiled for.
static_assert(kEffectCount < 31, "kPressureForceBit must not be an effect's");
inline constexpr unsigned kPairEffects =
    effects_where([](const EffectInfo& e) { return e.pairs != EffectPairs::none; }) |
    kPressureForceBit;
inline constexpr int kPairEffectCount = __builtin_popcount(kPairEffects);

/// The pair-effect bits of `mask` (and kPressureForceBit) packed into 0 .. 2^kPairEffectCount - 1
/// (the index of the compiled pass), and back.
constexpr unsigned pack_pair_effects(unsigned mask) {
  unsigned index = 0;
  int k = 0;
  for (unsigned bit = 0; bit < 32; ++bit)
    if (kPairEffects & (1u << bit)) index |= ((mask >> bit) & 1u) << k++;
  return index;
}
constexpr unsigned unpack_pair_effects(unsigned index) {
  unsigned mask = 0;
  int k = 0;
  for (unsigned bit = 0; bit < 32; ++bit)
    if (kPairEffects & (1u << bit)) mask |= ((index >> k++) & 1u) << bit;
  return mask;
}

/// The time-step limit effect `e` adds (its terms' step_limit; infinity if none).
template <class... Ts> double effect_step_limit(Effect e, const StepInputs& in, TermList<Ts...>) {
  double limit = std::numeric_limits<double>::infinity();
  ((Ts::effect == e ? limit = std::min(limit, Ts::step_limit(in)) : limit), ...);
  return limit;
}

} // namespace tait::sim
