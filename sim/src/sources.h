// Sources and sinks of fluid: emitters (scene "emitters") and the open container faces
// (container.open) through which fluid leaves.
//
// Emitters: each nozzle's opening holds a lattice of points at the particle spacing in its
// plane (circle: the points within the radius; rectangle: width x height, centred). A layer
// is emitted at the nozzle each time the fluid leaving it has travelled one spacing
// (speed x emitting time), so the jet is a lattice at the spacing too; a layer is placed
// ahead of the opening by the part of a spacing it has already travelled. A point is
// skipped while fluid closer than kEmitClearance spacings blocks it (a nozzle into a full
// tank adds nothing instead of stacking particles), and nothing is emitted past the cap.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "core.h"

namespace tait::sim {

// Emitters: a nozzle point is skipped while a particle is closer than this, in spacings (a
// lattice neighbour is 1 spacing away; half of that would start a pair at ~1.5x rest density).
inline constexpr double kEmitClearance = 0.5;

/// Builds the nozzles of the scene's emitters (local coordinates) and their fresh state.
template <typename Real> void setup_emitters(SolverCore<Real>& core) {
  core.nozzles.clear();
  core.nozzle_state.clear();
  core.emitter_speed = 0;
  const double s = core.scene.particle_spacing;
  for (const Emitter& e : core.scene.emitters) {
    Nozzle z;
    z.velocity = e.velocity;
    z.speed = std::sqrt(e.velocity[0] * e.velocity[0] + e.velocity[1] * e.velocity[1] +
                        e.velocity[2] * e.velocity[2]);
    for (int a = 0; a < 3; ++a)
      z.normal[a] = e.velocity[a] / z.speed;
    // In-plane axes: u = normalize(ref x n) with ref = +y unless n is nearly vertical (then
    // +x), v = n x u. Documented in docs/scene-format.md (emitters).
    const Vec3 ref = std::abs(z.normal[1]) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
    Vec3 u{ref[1] * z.normal[2] - ref[2] * z.normal[1], ref[2] * z.normal[0] - ref[0] * z.normal[2],
           ref[0] * z.normal[1] - ref[1] * z.normal[0]};
    const double lu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double& c : u)
      c /= lu;
    const Vec3 v{z.normal[1] * u[2] - z.normal[2] * u[1], z.normal[2] * u[0] - z.normal[0] * u[2],
                 z.normal[0] * u[1] - z.normal[1] * u[0]};
    for (const auto& [a, b] : nozzle_lattice(e, s)) {
      Vec3 p;
      for (int c = 0; c < 3; ++c)
        p[c] = e.center[c] - core.origin[c] + a * u[c] + b * v[c];
      z.points.push_back(p);
    }
    z.start = e.start;
    z.end = e.end;
    z.cap = e.max_particles;
    core.emitter_speed = std::max(core.emitter_speed, z.speed);
    core.nozzles.push_back(std::move(z));
    core.nozzle_state.push_back({0, s});
  }
}

/// True when no particle of the last sort (indices below `sorted`) lies within kEmitClearance
/// spacings of p (the grid is the one of the step's start; positions moved by less than a CFL
/// fraction of h since).
template <typename Real>
bool clear_at(const SolverCore<Real>& core, const Vec3& p, std::size_t sorted) {
  const FluidParticles<Real>& f = core.fluid;
  const double limit = kEmitClearance * core.scene.particle_spacing;
  typename NeighbourGrid<Real>::CandidateRows rows;
  f.grid.candidate_rows(Real(p[0]), Real(p[1]), Real(p[2]), Real(core.H), rows);
  for (int k = 0; k < rows.count; ++k)
    for (std::uint32_t j = rows.begin[k]; j < rows.end[k] && j < sorted; ++j) {
      const double dx = double(f.x[j]) - p[0], dy = double(f.y[j]) - p[1],
                   dz = double(f.z[j]) - p[2];
      if (dx * dx + dy * dy + dz * dz < limit * limit) return false;
    }
  return true;
}

/// Appends the particles the nozzles emit during the step [time, time + dt] (serial and in a
/// fixed order: nozzle, layer, point; ids continue from id_limit).
template <typename Real> void emit(SolverCore<Real>& core, double dt) {
  FluidParticles<Real>& f = core.fluid;
  const double s = core.scene.particle_spacing;
  const std::size_t sorted = f.n; // particles the grid indexes
  for (std::size_t k = 0; k < core.nozzles.size(); ++k) {
    const Nozzle& z = core.nozzles[k];
    NozzleState& st = core.nozzle_state[k];
    const double from = std::max(core.time, z.start), to = std::min(core.time + dt, z.end);
    if (!(to > from) || st.emitted >= z.cap) continue;
    // A layer is due when a spacing has been travelled; the first at the start time.
    st.travelled += z.speed * (to - from);
    while (st.travelled >= s && st.emitted < z.cap) {
      st.travelled -= s;
      const double ahead = st.travelled; // the layer has moved this far out already
      for (const Vec3& q : z.points) {
        if (st.emitted >= z.cap || f.n >= f.x.size()) break;
        const Vec3 p{q[0] + ahead * z.normal[0], q[1] + ahead * z.normal[1],
                     q[2] + ahead * z.normal[2]};
        if (!clear_at(core, p, sorted)) continue;
        const std::size_t n = f.n;
        f.x[n] = Real(p[0]), f.y[n] = Real(p[1]), f.z[n] = Real(p[2]);
        f.vx[n] = Real(z.velocity[0]), f.vy[n] = Real(z.velocity[1]), f.vz[n] = Real(z.velocity[2]);
        f.ax[n] = f.ay[n] = f.az[n] = Real(0);
        for (std::size_t c = 0; c < f.solver_state_count; ++c)
          f.solver_state[c][n] = Real(0);
        f.iscratch[n] = 0; // not marked for removal
        f.id[n] = static_cast<std::int32_t>(f.id_limit++);
        ++f.n;
        ++st.emitted;
        ++core.counters.emitted;
      }
    }
  }
}

/// Drops the particles the drift marked as gone through an open face (boundaries.h), keeping
/// the order of the rest (a serial stable compaction: deterministic, and only run on the steps
/// where something left). The accelerations are not kept: the sort and force evaluation that
/// follow recompute them.
template <typename Real> void remove_departed(SolverCore<Real>& core) {
  FluidParticles<Real>& f = core.fluid;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    if (f.iscratch[i]) continue;
    if (kept != i) {
      f.x[kept] = f.x[i], f.y[kept] = f.y[i], f.z[kept] = f.z[i];
      f.vx[kept] = f.vx[i], f.vy[kept] = f.vy[i], f.vz[kept] = f.vz[i];
      f.id[kept] = f.id[i];
      for (std::size_t c = 0; c < f.solver_state_count; ++c)
        f.solver_state[c][kept] = f.solver_state[c][i];
    }
    ++kept;
  }
  core.counters.removed += f.n - kept;
  f.n = kept;
}

} // namespace tait::sim
