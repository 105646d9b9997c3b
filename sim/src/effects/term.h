// What a pair term of the fused force pass is (forces.h composes them; terms.h lists them).
//
// A term is a class template on the floating-point type Real and the kernel set K, built once
// per task of the pass from the solver core (its constants then live in the task, where the
// compiler keeps them in registers); the kernel set is the pass's, handed to every lane function
// (so the gradient and Laplacian of one pair are computed once for all terms). Its member
// functions are always inlined into the pass: called, their sums would live in memory the
// compiler must assume the loads alias. It declares
//   effect          the kEffectTable row it belongs to (its step limit, its counter)
//   needs           effect_bit()s that must all be composed for the term to be (e.g. the wall
//                   half of the pressure force needs pressure and walls)
//   fluid_pairs     it has fluid_lane(): a per-lane term over fluid candidates, fused with the
//                   other terms in one vectorised lane loop
//   own_block       it has fluid_block() instead: its own lane loops per block (a term whose
//                   body in the fused loop would stop GCC if-converting it)
//   boundary_pairs  it has boundary_lane(): a per-lane term over boundary candidates
//   uses_gradient   fluid_lane() reads the kernel gradient factor g(r) (computed once per lane
//                   for all terms)
//   Sums            its per-particle partial sums (LaneSums), made by start()
// and finish(), which adds the term's acceleration into a: the terms finish in the order of the
// term list, and the order is part of the result (floating-point addition does not associate).
// step_limit() gives the time-step limit of the effect's row in kEffectTable (StepLimit::none:
// the default, never called); prepass() is a pass of its own over the particles before the
// force pass (Akinci's normals).
#pragma once

#include <cstddef>
#include <limits>
#include <tuple>
#include <type_traits>

#include "../core.h"
#include "../lane_loop.h"
#include "../time_step.h"

namespace tait::sim {

/// A force pass's bit for "the pass applies the pressure force" (not an effect: set unless the
/// pressure solver applies the pressure itself, as DFSPH's solves do; the pressure terms need it).
inline constexpr unsigned kPressureForceBit = 1u << 31;

/// The acceleration a term adds into, m/s^2.
template <typename Real> struct Accel { Real x = 0, y = 0, z = 0; };

/// Particle i's own values, loaded once per particle for every term.
template <typename Real> struct Particle {
  std::size_t i;
  Real x, y, z;    ///< position, m
  Real vx, vy, vz; ///< velocity, m/s
  Real pterm;      ///< pressure term (pressure_solver.h)
  Real rho;        ///< density, kg/m^3
  Real inv_rho;    ///< 1/rho
};

/// The fluid columns a fluid term reads (restrict: the pass writes only the accelerations).
template <typename Real> struct FluidView {
  const Real* __restrict x;
  const Real* __restrict y;
  const Real* __restrict z;
  const Real* __restrict vx;
  const Real* __restrict vy;
  const Real* __restrict vz;
  const Real* __restrict pterm;
  const Real* __restrict rho;
  const Real* __restrict inv_rho;
  const Real* __restrict nx;
  const Real* __restrict ny;
  const Real* __restrict nz;
};

/// The boundary columns a boundary term reads.
template <typename Real> struct BoundaryView {
  const Real* __restrict x;
  const Real* __restrict y;
  const Real* __restrict z;
  const Real* __restrict psi;
  const Real* __restrict vx; ///< velocity, m/s (0 but on a moving collider)
  const Real* __restrict vy;
  const Real* __restrict vz;
};

/// Defaults of the term interface (a term overrides what it has).
struct TermDefaults {
  static constexpr bool fluid_pairs = false;
  static constexpr bool own_block = false;
  static constexpr bool boundary_pairs = false;
  static constexpr bool uses_gradient = false;
  static double step_limit(const StepInputs&) { return std::numeric_limits<double>::infinity(); }
  /// A pass of the term's own before the force pass (the default: none).
  template <typename Real, class K> static void prepass(SolverCore<Real>&, const K&) {}
};

/// Position of T in the list Ts (a compile error when absent).
template <class T, class... Ts> constexpr std::size_t index_in() {
  constexpr bool matches[] = {std::is_same_v<T, Ts>...};
  for (std::size_t k = 0; k < sizeof...(Ts); ++k)
    if (matches[k]) return k;
  return sizeof...(Ts);
}

/// The per-particle sums of a list of terms, reachable by term type (a term's finish may read
/// another's: the wall half of the pressure force is applied with the fluid half).
template <class... Terms> struct TermSums {
  std::tuple<typename Terms::Sums...> sums;
  template <class T> static constexpr bool has() { return (std::is_same_v<T, Terms> || ...); }
  template <class T> const typename T::Sums& get() const {
    return std::get<index_in<T, Terms...>()>(sums);
  }
};

} // namespace tait::sim
