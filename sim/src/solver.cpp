// The Solver facade: samples the scene and forwards to the implementation of its precision.
#include <memory>
#include <string>

#include "solver_impl.h"

namespace tait::sim {

Solver::Solver(const Scene& scene) {
  InitialState state = sample_scene(scene);
  impl_ = scene.solver.precision == Precision::double_precision
              ? make_solver_double(scene, std::move(state))
              : make_solver_float(scene, std::move(state));
}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

AdvanceReport Solver::advance_to(double time) {
  return impl_->advance_to(time);
}
double Solver::step(double max_dt) {
  return impl_->step(max_dt);
}
double Solver::time() const {
  return impl_->time();
}
std::uint64_t Solver::steps() const {
  return impl_->steps();
}
const WorkCounters& Solver::counters() const {
  return impl_->counters();
}
StateStats Solver::stats() const {
  return impl_->stats();
}
std::size_t Solver::fluid_count() const {
  return impl_->fluid_count();
}
std::size_t Solver::boundary_count() const {
  return impl_->boundary_count();
}
double Solver::particle_mass() const {
  return impl_->particle_mass();
}
double Solver::support_radius() const {
  return impl_->scene().support_radius();
}
double Solver::speed_of_sound() const {
  return impl_->speed_of_sound();
}
std::string Solver::pressure_solver() const {
  return impl_->pressure_solver();
}

double Solver::surface_tension_sigma() const {
  return impl_->surface_tension_sigma();
}

double Solver::surface_tension_coefficient() const {
  return impl_->surface_tension_coefficient();
}
const Scene& Solver::scene() const {
  return impl_->scene();
}
std::size_t Solver::memory_bytes() const {
  return impl_->memory_bytes();
}
std::string Solver::kernel_name() const {
  return impl_->scene().solver.kernel == KernelFamily::muller ? "muller" : "cubic_spline";
}
void Solver::fill_frame(cache::ParticleFrame& frame, int index) const {
  impl_->fill_frame(frame, index);
}
std::vector<Vec3> Solver::positions() const {
  return impl_->positions();
}
std::vector<ProbeSample> Solver::start_probes() {
  return impl_->start_probes();
}
std::vector<double> Solver::probe_values() const {
  return impl_->probe_values();
}
const std::vector<std::string>& Solver::setup_warnings() const {
  return impl_->setup_warnings();
}
std::vector<std::int32_t> Solver::ids() const {
  return impl_->ids();
}
std::vector<Vec3> Solver::velocities() const {
  return impl_->velocities();
}
std::vector<Vec3> Solver::accelerations() const {
  return impl_->accelerations();
}
std::vector<double> Solver::densities() const {
  return impl_->densities();
}
std::vector<double> Solver::pressures() const {
  return impl_->pressures();
}
std::vector<Vec3> Solver::boundary_positions() const {
  return impl_->boundary_positions();
}
std::vector<double> Solver::boundary_volumes() const {
  return impl_->boundary_volumes();
}
void Solver::set_particles(const std::vector<Vec3>& positions,
                           const std::vector<Vec3>& velocities) {
  impl_->set_particles(positions, velocities);
}
void Solver::set_warning_handler(std::function<void(const std::string&)> handler) {
  impl_->set_warning_handler(std::move(handler));
}

std::vector<char> Solver::checkpoint() const {
  return impl_->checkpoint();
}

void Solver::restore(const std::vector<char>& bytes) {
  impl_->restore(bytes);
}

} // namespace tait::sim
