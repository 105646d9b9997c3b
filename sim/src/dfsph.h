// DFSPH, Divergence-Free SPH (Bender & Koschier 2015, "Divergence-Free Smoothed Particle
// Hydrodynamics", SCA; 2017, TVCG). The pressure is solved for instead of taken from an
// equation of state, so the time step follows the flow speed (CFL on v_max alone) instead of a
// speed of sound. One step (2017, Algorithm 1, started at the prediction):
//   v += dt a_nonpressure                              (the last force pass's accelerations)
//   constant-density solve: correct v until the density the drift would give is rho0 within
//                           solver.density_tolerance (Algorithm 3)
//   x += dt v, the container's clamps; colliders, sources, sort
//   density, factors alpha; divergence-free solve: correct v until the density's rate of change
//                           is zero within solver.divergence_tolerance (Algorithm 2)
//   the non-pressure forces of the new state (the fused pass without the pressure force)
// Both solves are Jacobi iterations on kappa_i (2017 eqs. 10-12): kappa_i = (rho*_i - rho0)
// alpha_i / dt^2 and kappa^v_i = (D rho_i / Dt) alpha_i / dt from the predicted compression
// (only compression is corrected: a particle short of neighbours at the free surface is not
// pulled back), each warm-started with half the previous step's kappa inside the fluid and, at
// the surface, where the particle is predicted compressed (SPlisHSPlasH gates every particle so),
// never as a larger impulse than the step before's,
// and each stops on the mean error over the fluid (and, for the density, the largest),
// deterministic reductions, so the iteration counts and the results are the same for any
// thread count. The next step is bounded by what this step's drift added to the predicted
// density (prediction_step_limit).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tait/numbers.h"

#include "core.h"
#include "density.h"
#include "dfsph_passes.h"
#include "integrate.h"
#include "neighbour_lists.h"
#include "pressure_solver.h"
#include "step.h"

namespace tait::sim {

// The constant-density solve also stops only when its largest predicted compression is within
// this many times the mean tolerance (1% at the default 0.1%): the mean over a large calm body
// hides a splash being crushed against a wall, and a particle left 10-20% compressed for a few
// steps is shot out when its pressure finally comes (measured in a 0.3 m dam break: 25 m/s
// particles from a 4.6 m/s splash into the ceiling before this bound, none after).
inline constexpr double kLargestDensityErrorFactor = 10.0;
// The compression the drift may add beyond the constant-density solve's prediction, in
// tolerances (prediction_step_limit): twice the largest compression the solve leaves, 2% at the
// default. Measured: a block thrown into a wall at 20 m/s is compressed by 10.3% between frames
// without the bound, 3.9-4.6% with it and 2.3% at 1%; but at 1% the bound holds most of a sloshing
// tank's steps (corner_dam_break_preview over 4 s: 2,830 steps against 1,965 without it), at 2%
// it costs 3% (2,030 steps) and keeps every frame's largest error below 3% (2.7%); measured
// while the warm-start gate still left interior particles out (commit a6386f4).
inline constexpr double kDensityStepErrorFactor = 2 * kLargestDensityErrorFactor;
// The fraction of this step the density prediction's bound may shrink the next one to. The
// next constant-density solve removes the compression this step left within the next step, as a
// velocity of (compression) h / dt': shrunk at once, the shorter step removes it faster, which
// leaves a larger excess for a still shorter step. Measured: a block started against a wall at
// 20 m/s with a 1e-5 tolerance went from dt 2.5e-4 s with 6% left to 1.4e-5 s and then 1.6e-6 s,
// at 160 and then 300 m/s, with 22x its kinetic energy; halving at most, the same block's kinetic
// energy never rises above 0.88 of its start at tolerances from 1e-3 to 1e-5 (a third still let
// it rise by 3%). The preview and the wall and corner impacts take the same steps; the head-on
// impact's fastest particle, the most sensitive of them, went from 19.7 to 23.2 m/s.
inline constexpr double kStepShrinkFactor = 0.5;
// Fraction of the previous step's pressure a solve starts from (SPlisHSPlasH's warm start: the
// whole of it overshoots where the flow has changed since). Both solves take it: without it the
// divergence-free solve (0.3 iterations a step on average) saves two passes a step (measured on
// corner_dam_break_preview's first 0.5 s: 10.8 s against 12.1 s), but the 1 cm hydrostatic tank
// then holds 9% of its peak kinetic energy after 1.5 s instead of settling below 5%.
inline constexpr double kDensityWarmStart = 0.5;
inline constexpr double kDivergenceWarmStart = 0.5;
// The divergence-free solve leaves alone particles with fewer neighbours than this fraction of a
// full neighbourhood (4/3 pi (H/dx)^3; 20 of 33 at H = 2 spacings, SPlisHSPlasH's 20): at the free
// surface the kernel deficit would read as expansion that is not there.
inline constexpr double kDivergenceNeighbourFraction = 0.6;

template <typename Real> class DfsphSolver final : public PressureSolver<Real> {
  // solver_state columns: 0 the density solve's kappa, 1 the divergence solve's, 2 the sum of
  // dt (kappa + kappa^v) over the interval the frames' pressure averages, 3 the density the
  // constant-density solve predicted for the drift, rho*_i - rho0 (0 for an emitted particle).
  static constexpr std::size_t kImpulse = 2;
  static constexpr std::size_t kPredicted = 3;

public:
  explicit DfsphSolver(const Scene& scene)
      // No sound speed: the artificial viscosity's c is the flow speed. The speed of a WCSPH fluid
      // as compressible as the tolerance, v_max / sqrt(tol), would bring back WCSPH's step
      // through the term's CFL limit (measured: 2,838 steps for 0.15 s of a small scene with
      // every effect, CFL-limited at 3e-5 s).
      : settings_(scene.solver), viscosity_sound_speed_(scene.material.max_speed) {
    const double cells = scene.solver.support_radius;
    min_neighbours_ =
        static_cast<int>(kDivergenceNeighbourFraction * 4.0 / 3.0 * kPi * cells * cells * cells);
  }
  const char* name() const override { return "dfsph"; }
  double signal_speed() const override { return 0.0; }
  double viscosity_sound_speed() const override { return viscosity_sound_speed_; }
  bool pressure_in_force_pass() const override { return false; }
  std::size_t state_columns() const override { return 4; }
  const SolveReport& last_solve() const override { return report_; }
  std::size_t bytes() const override { return lists_.bytes() + gradients_.bytes(); }

  /// After the density pass: the factors and, once a step has been taken, the divergence-free
  /// solve on the velocities.
  void solve(SolverCore<Real>& core) override {
    factors(core);
    if (core.last_dt > 0) divergence_solve(core, core.last_dt);
  }

  /// The neighbour lists of the new positions (every pass until the next drift reads them: the
  /// density, the factors, the divergence-free solve, and the next step's constant-density
  /// solve), then the density over them.
  void density(SolverCore<Real>& core) override {
    const FluidParticles<Real>& f = core.fluid;
    const BoundaryParticles<Real>& b = core.boundary;
    const SortedPoints<Real> fluid{&f.grid, f.x.data(), f.y.data(), f.z.data(), f.n};
    const SortedPoints<Real> walls{&b.grid, b.x.data(), b.y.data(), b.z.data(), b.n};
    build_neighbour_lists(fluid, core.has(Effect::walls) ? &walls : nullptr, Real(core.H), lists_);
    with_walls(core, [&](const auto& kernels, auto walls) {
      listed_density_pass<Real, std::decay_t<decltype(kernels)>, decltype(walls)::value>(
          core, lists_, kernels, gradients_);
    });
    step_limit_ = prediction_step_limit(core);
  }

  double step_limit() const override { return step_limit_; }

  // p_i = (kappa_i + kappa^v_i) rho_i, as frame_pressure's mean (DFSPH needs the
  // density-weighted form, so pterm = p / rho^2).
  double step_pressure(const SolverCore<Real>& core, std::size_t i) const override {
    const FluidParticles<Real>& f = core.fluid;
    return (double(f.solver_state[0][i]) + double(f.solver_state[1][i])) * double(f.rho[i]);
  }

  void refresh(SolverCore<Real>& core) override {
    factors(core);
    frame_pressure(core, 0.0);
  }

  void begin_interval(SolverCore<Real>& core) override {
    FluidParticles<Real>& f = core.fluid;
    std::fill(f.solver_state[kImpulse].data(), f.solver_state[kImpulse].data() + f.n, Real(0));
    core.pressure_interval = 0;
  }

  void advance(SolverCore<Real>& core, double dt) override {
    report_ = SolveReport{};
    if (core.last_dt > 0 && dt > core.last_dt) limit_warm_starts(core, core.last_dt / dt);
    kick(core, Real(dt));
    density_solve(core, dt);
    drift(core, Real(dt));
    after_drift(core, dt);
    core.last_dt = dt;
    evaluate_forces(core);
    frame_pressure(core, dt);
  }

private:
  // fn(kernels, walls) with the scene's kernel set and walls as std::bool_constant.
  // fn(walls) with the scene's walls as std::bool_constant: the passes after the density read
  // the stored gradient factors instead of the kernel set.
  template <class Fn> static void with_walls_only(SolverCore<Real>& core, Fn&& fn) {
    if (core.has(Effect::walls))
      fn(std::true_type{});
    else
      fn(std::false_type{});
  }
  template <class Fn> static void with_walls(SolverCore<Real>& core, Fn&& fn) {
    with_kernels(core, [&](const auto& kernels) {
      if (core.has(Effect::walls))
        fn(kernels, std::true_type{});
      else
        fn(kernels, std::false_type{});
    });
  }

  // A warm start carries a pressure: right for a standing load at a steady step, but after a
  // step shorter than this one (an impact's, a frame's landing step) the same kappa over the
  // longer dt is a larger impulse than the one that stopped the flow, and no Jacobi step takes
  // it back. Measured: a lone particle stopped in a corner at dt = 1.9e-4 s was shot out at
  // 58 m/s (it came in at 24) by the warm start over the next step's 1.4e-3 s. So before a
  // longer step both solves' kappa is scaled by last_dt / dt (`ratio`): at most the impulse of
  // the step before.
  void limit_warm_starts(SolverCore<Real>& core, double ratio) {
    FluidParticles<Real>& f = core.fluid;
    const Real w = Real(ratio);
    Real* __restrict density_kappa = f.solver_state[0].data();
    Real* __restrict divergence_kappa = f.solver_state[1].data();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          density_kappa[i] *= w;
                          divergence_kappa[i] *= w;
                        }
                      });
  }

  // v -= dt grad(pressure of solve_scratch = kappa / rho); adds kappa to the total if `accumulate`.
  void kick_pressure(SolverCore<Real>& core, double dt, std::size_t state, bool accumulate) {
    FluidParticles<Real>& f = core.fluid;
    Column<Real>& total = f.solver_state[state];
    with_walls_only(core, [&](auto walls) {
      pressure_kick_pass<Real, decltype(walls)::value>(
          core, lists_, gradients_, Real(dt), [&](std::size_t i) {
            if (accumulate) total[i] += f.solve_scratch[i] * f.rho[i];
          });
    });
  }

  // The mean and the largest, over the fluid, of a rate pass's rule.
  template <class Rule> SolveError rate_error(SolverCore<Real>& core, Rule&& rule) {
    SolveError e;
    with_walls_only(core, [&](auto walls) {
      e = density_rate_pass<Real, decltype(walls)::value>(core, lists_, gradients_, rule);
    });
    if (core.fluid.n > 0) e.mean /= double(core.fluid.n);
    return e;
  }

  // Where a solve stops: its mean error within `mean` and its largest within `largest`, or
  // after `cap` iterations.
  struct StopRule {
    double mean, largest;
    int cap;
  };
  // What a solve ended with.
  struct Outcome {
    std::uint64_t iterations = 0;
    SolveError error;
    bool capped = false;
  };
  // One particle's part in a solve, from its density's rate of change: the kappa increment of a
  // full Jacobi step (signed: negative where the particle is predicted to expand) and its error
  // (compression only).
  struct Residual {
    double kappa;
    double error;
  };

  // The Jacobi iterations of both solves on the kappa of solver_state[state] (the total over
  // the step): `rule(i, S, neighbours)` gives particle i's Residual, whose increment is applied
  // only where positive (only compression is resisted; letting increments go negative, to give
  // an overshoot back, made the head-on hard case blow up). The first pass is the gate of the
  // warm start: a particle inside the fluid (at least min_neighbours_ with itself, counting fluid
  // neighbours only: the walls around a spray particle do not make it interior) or predicted
  // compressed before any pressure of this step starts
  // from `fraction` of its last kappa, any other from 0. Inside, the warm start is the standing
  // load of the column above (gated there too, the 1 cm hydrostatic tank and the deep column
  // kept 13-26% of their peak kinetic energy instead of settling); at the surface and in spray a
  // pressure comes from an impact, which does not last: ungated, a particle that had bounced off
  // a wall was kicked again by the halves of its last pressure after it had left (measured:
  // 24 m/s in, 30 m/s out), and no later iteration takes an overshoot back.
  template <class Rule>
  Outcome iterate(SolverCore<Real>& core, double dt, std::size_t state, const StopRule& stop,
                  double fraction, Rule&& rule) {
    FluidParticles<Real>& f = core.fluid;
    Column<Real>& total = f.solver_state[state];
    const Real w = Real(fraction);
    Outcome out;
    out.error = rate_error(core, [&](std::size_t i, double S, int neighbours) {
      const Residual r = rule(i, S, neighbours);
      const bool inside = int(lists_.fluid.of(i).count) + 1 >= min_neighbours_;
      total[i] = (r.error > 0 || inside) ? w * total[i] : Real(0);
      f.solve_scratch[i] = total[i] * f.inv_rho[i];
      return r.error;
    });
    auto met = [&] { return out.error.mean <= stop.mean && out.error.largest <= stop.largest; };
    // Applied even where the gate's error is already within the tolerance: the warm start is
    // what holds a resting column up (skipping it there, the 1 cm hydrostatic tank kept 23% of its
    // peak kinetic energy instead of settling below 5%).
    if (fraction > 0) kick_pressure(core, dt, state, false);
    auto jacobi = [&](std::size_t i, double S, int neighbours) {
      const Residual r = rule(i, S, neighbours);
      const double increment = std::max(r.kappa, 0.0);
      f.solve_scratch[i] = Real(increment * double(f.inv_rho[i]));
      return r.error;
    };
    for (;;) {
      out.error = rate_error(core, jacobi);
      if (met()) break;
      if (out.iterations >= std::uint64_t(stop.cap)) {
        out.capped = true;
        break;
      }
      kick_pressure(core, dt, state, true);
      ++out.iterations;
    }
    return out;
  }

  // Bender & Koschier 2017, Algorithm 3: rho*_i = rho_i + dt S_i, kappa_i = max(rho*_i - rho0, 0)
  // alpha_i / dt^2, until the mean of max(rho*_i / rho0 - 1, 0) is within the tolerance and the
  // largest within kLargestDensityErrorFactor times it.
  void density_solve(SolverCore<Real>& core, double dt) {
    FluidParticles<Real>& f = core.fluid;
    const double dt2 = dt * dt, rho0 = core.rho0;
    const double tolerance = settings_.density_tolerance;
    Column<Real>& predicted = f.solver_state[kPredicted];
    auto rule = [&](std::size_t i, double S, int) {
      const double compression = double(f.rho[i]) + dt * S - rho0;
      predicted[i] = Real(compression);
      return Residual{compression * double(f.alpha[i]) / dt2, std::max(compression, 0.0) / rho0};
    };
    const Outcome o = iterate(
        core, dt, 0,
        {tolerance, kLargestDensityErrorFactor * tolerance, settings_.max_density_iterations},
        kDensityWarmStart, rule);
    report_.density_iterations = o.iterations;
    report_.density_error = o.error.mean;
    report_.density_error_max = o.error.largest;
    report_.density_capped = o.capped;
  }

  // Bender & Koschier 2017, Algorithm 2: kappa^v_i = max(D rho_i / Dt, 0) alpha_i / dt, until the
  // mean of max(D rho_i / Dt, 0) dt / rho0 is within the tolerance.
  void divergence_solve(SolverCore<Real>& core, double dt) {
    FluidParticles<Real>& f = core.fluid;
    const double rho0 = core.rho0;
    auto rule = [&](std::size_t i, double S, int neighbours) {
      const double rate = neighbours < min_neighbours_ ? 0.0 : S;
      return Residual{rate * double(f.alpha[i]) / dt, std::max(rate, 0.0) * dt / rho0};
    };
    const Outcome o =
        iterate(core, dt, 1,
                {settings_.divergence_tolerance, std::numeric_limits<double>::infinity(),
                 settings_.max_divergence_iterations},
                kDivergenceWarmStart, rule);
    report_.divergence_iterations = o.iterations;
    report_.divergence_error = o.error.mean;
    report_.divergence_capped = o.capped;
  }

  // The step the density prediction allows next. The constant-density solve bounds the density
  // it predicts, rho_i + dt S_i, linear in the drift; what the drift then adds on top of that
  // grows as dt^2 (the second-order term of the positions' change in the summation). Where a
  // fast sheet runs into a wall or a corner at the CFL step (0.4 h a step for the fastest
  // particle), that excess reached 10% (measured: a block thrown into a wall at 20 m/s), which
  // the next solve then removed in one step as a velocity of ~0.1 h / dt: particles shot out
  // of the corner at over 4x the impact speed. So the next step is the one at which the largest
  // excess of this step, scaled by (dt'/dt)^2, would be kDensityStepErrorFactor x the tolerance.
  // Never below kStepShrinkFactor x this step. Depends only on the state and last_dt, so a
  // restored checkpoint gives the same step. Not with the Mueller set: its rate S_i takes the
  // spiky gradient and its density poly6, so the prediction is off by a first-order term
  // (measured in a 0.3 m dam break: the bound pinned the step at 7e-5 s instead of 3e-4 s, and
  // the energy rose by 2.4% of what the fall released).
  double prediction_step_limit(const SolverCore<Real>& core) const {
    const double dt = core.last_dt;
    if (dt <= 0 || core.scene.solver.kernel == KernelFamily::muller)
      return std::numeric_limits<double>::infinity();
    const FluidParticles<Real>& f = core.fluid;
    const Column<Real>& predicted = f.solver_state[kPredicted];
    const Real rho0 = Real(core.rho0);
    const Real excess = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4), Real(0),
        [&](const tbb::blocked_range<std::size_t>& r, Real m) {
          for (std::size_t i = r.begin(); i != r.end(); ++i)
            m = std::max(m, f.rho[i] - rho0 - predicted[i]);
          return m;
        },
        [](Real a, Real b) { return std::max(a, b); }); // a maximum: the same for any split
    const double bound = kDensityStepErrorFactor * settings_.density_tolerance * core.rho0;
    if (excess <= 0) return std::numeric_limits<double>::infinity();
    return std::max(dt * std::sqrt(bound / double(excess)), kStepShrinkFactor * dt);
  }

  void factors(SolverCore<Real>& core) {
    with_walls_only(core, [&](auto walls) {
      factor_pass<Real, decltype(walls)::value>(core, lists_, gradients_);
    });
  }

  // The pressure frames report: the mean over the interval (begin_interval) of both solves'
  // pressure, p_i = (kappa_i + kappa^v_i) rho_i weighted by each step's dt (pterm = p / rho^2).
  // Both, because which of the two removes gravity's compression depends on the step; the mean,
  // because a solve's kappa is an impulse over its step: a short step (the one landing on a
  // frame) corrects the same standing compression with kappa ~ 1/dt^2 (measured in the
  // hydrostatic tank: 30% above rho0 g H after a half step, within 3% after a full one). Adds a
  // step of dt seconds first (none when 0); with no step in the interval, the last step's.
  static void frame_pressure(SolverCore<Real>& core, double dt) {
    FluidParticles<Real>& f = core.fluid;
    core.pressure_interval += dt;
    const double interval = core.pressure_interval;
    const Real w = Real(dt), inv_interval = interval > 0 ? Real(1.0 / interval) : Real(0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const Real kappa = f.solver_state[0][i] + f.solver_state[1][i];
                          Real& impulse = f.solver_state[kImpulse][i];
                          impulse += w * kappa;
                          f.pterm[i] =
                              (interval > 0 ? impulse * inv_interval : kappa) * f.inv_rho[i];
                        }
                      });
  }

  SolverSettings settings_;
  double viscosity_sound_speed_;
  int min_neighbours_ = 0;
  double step_limit_ = std::numeric_limits<double>::infinity();
  SolveReport report_;
  NeighbourLists lists_;
  PairGradients<Real> gradients_;
};

} // namespace tait::sim
