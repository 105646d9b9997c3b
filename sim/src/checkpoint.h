// Checkpoints: the complete dynamic state of a solver, written field by field.
//
// A checkpoint is the 8-byte magic "TAITCKP3", the digest of its layout, the scalar fields of
// CheckpointImage (each named in checkpoint_fields(), the one list the writer, the reader and
// the layout digest all walk), then the particle columns in their sorted order and native
// precision (checkpoint_columns()). The derived arrays (density, pressure term, 1/rho) and the
// grid are not stored: a restore recomputes them from the positions. The format's name,
// checkpoint_format(), is "tait-checkpoint-" and the hex digest of the layout description, so
// any change to what a checkpoint holds (a field added, an effect's counter, a type) renames the
// format, and a checkpoint of another layout is refused by name.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "tait/errors.h"

#include "core.h"

namespace tait::sim {

/// The first bytes of a checkpoint (this layout generation), and of the memcpy'd format
/// before it, which is refused with its name.
inline constexpr char kCheckpointMagic[8] = {'T', 'A', 'I', 'T', 'C', 'K', 'P', '3'};
inline constexpr char kLegacyCheckpointMagic[8] = {'T', 'A', 'I', 'T', 'C', 'K', 'P', '2'};
inline constexpr const char* kLegacyCheckpointFormat = "tait-checkpoint-2";

/// The scalar state of a checkpoint.
struct CheckpointImage {
  std::uint32_t real_bytes = 0; ///< sizeof(Real) of the particle columns
  std::string scene_hash;
  std::string pressure_solver;            ///< PressureSolver::name()
  std::uint64_t solver_state_columns = 0; ///< its columns after the state columns
  std::uint64_t particles = 0;            ///< present now (fewer than id_limit after removals)
  std::uint64_t id_limit = 0;             ///< ids run below this
  double time = 0, v2max = 0, a2max = 0, last_dt = 0, pressure_interval = 0;
  std::uint64_t steps = 0;
  WorkCounters counters;
  std::vector<NozzleState> nozzles;
  std::uint64_t next_probe_sample = 0;
  std::vector<ProbeState> probes;
};

/// Every field of a checkpoint image, in order: ar(name, value) for scalars and strings,
/// ar.sequence(name, vector, fn) for a list whose elements fn(ar, element) walks.
template <class Archive> void checkpoint_fields(Archive& ar, CheckpointImage& c) {
  ar("real_bytes", c.real_bytes);
  ar("scene_hash", c.scene_hash);
  ar("pressure_solver", c.pressure_solver);
  ar("solver_state_columns", c.solver_state_columns);
  ar("particles", c.particles);
  ar("id_limit", c.id_limit);
  ar("time", c.time);
  ar("v2max", c.v2max);
  ar("a2max", c.a2max);
  ar("last_dt", c.last_dt);
  ar("pressure_interval", c.pressure_interval);
  ar("steps", c.steps);
  WorkCounters& k = c.counters;
  ar("counters.steps", k.steps);
  for (const EffectInfo& row : kEffectTable)
    ar(std::string("counters.evaluations.") + row.name, k.evaluations[effect_index(row.effect)]);
  ar("counters.density_pairs", k.density_pairs);
  ar("counters.wall_clamps", k.wall_clamps);
  ar("counters.dt_floor_hits", k.dt_floor_hits);
  ar("counters.removed", k.removed);
  ar("counters.relaxation_steps", k.relaxation_steps);
  ar("counters.emitted", k.emitted);
  ar.sequence("nozzles", c.nozzles, [](Archive& a, NozzleState& s) {
    a("emitted", s.emitted);
    a("travelled", s.travelled);
  });
  ar("next_probe_sample", c.next_probe_sample);
  ar.sequence("probes", c.probes, [](Archive& a, ProbeState& s) {
    a("pressure_sum", s.pressure_sum);
    a("weight", s.weight);
  });
}

/// Names of the particle columns after the image, in order: the state columns
/// (FluidParticles::state_columns(), Real), the pressure solver's (solver_state_columns of them,
/// Real) and the ids (int32).
inline const std::vector<std::string>& checkpoint_columns() {
  static const std::vector<std::string> names = {
      "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "solver_state[]", "id"};
  return names;
}

/// Appends the image's fields as bytes.
class CheckpointWriter {
public:
  explicit CheckpointWriter(std::vector<char>& out) : out_(out) {}
  template <class T> void operator()(const std::string&, const T& value) {
    if constexpr (std::is_same_v<T, std::string>) {
      (*this)("", static_cast<std::uint64_t>(value.size()));
      out_.insert(out_.end(), value.begin(), value.end());
    } else {
      static_assert(std::is_arithmetic_v<T>, "checkpoint fields are numbers or strings");
      const char* p = reinterpret_cast<const char*>(&value);
      out_.insert(out_.end(), p, p + sizeof value);
    }
  }
  template <class T, class Fn> void sequence(const std::string&, std::vector<T>& items, Fn&& fn) {
    (*this)("", static_cast<std::uint64_t>(items.size()));
    for (T& item : items)
      fn(*this, item);
  }

private:
  std::vector<char>& out_;
};

/// Reads the image's fields back, refusing truncated bytes; a sequence must have the length the
/// vector has (the scene's nozzle count).
class CheckpointReader {
public:
  CheckpointReader(const std::vector<char>& bytes, std::size_t offset)
      : bytes_(bytes), offset_(offset) {}
  template <class T> void operator()(const std::string& name, T& value) {
    if constexpr (std::is_same_v<T, std::string>) {
      std::uint64_t length = 0;
      (*this)(name, length);
      if (length > bytes_.size() - offset_) damaged(name);
      value.assign(bytes_.data() + offset_, static_cast<std::size_t>(length));
      offset_ += static_cast<std::size_t>(length);
    } else {
      if (sizeof value > bytes_.size() - offset_) damaged(name);
      std::memcpy(&value, bytes_.data() + offset_, sizeof value);
      offset_ += sizeof value;
    }
  }
  template <class T, class Fn>
  void sequence(const std::string& name, std::vector<T>& items, Fn&& fn) {
    std::uint64_t count = 0;
    (*this)(name, count);
    if (count != items.size())
      throw InputError("checkpoint: " + name + ": " + std::to_string(count) +
                       " entries, the scene has " + std::to_string(items.size()) + " (damaged)");
    for (T& item : items)
      fn(*this, item);
  }
  std::size_t offset() const { return offset_; }

private:
  [[noreturn]] static void damaged(const std::string& name) {
    throw InputError("checkpoint: truncated at " + name + " (damaged)");
  }
  const std::vector<char>& bytes_;
  std::size_t offset_;
};

/// The layout description the format name digests: "name:type;" per field.
class CheckpointLayout {
public:
  template <class T> void operator()(const std::string& name, const T&) {
    text += name + ":" + type_name<T>() + ";";
  }
  template <class T, class Fn> void sequence(const std::string& name, std::vector<T>&, Fn&& fn) {
    text += name + "[]{";
    T element{};
    fn(*this, element);
    text += "};";
  }
  std::string text;

private:
  template <class T> static std::string type_name() {
    if constexpr (std::is_same_v<T, std::string>)
      return "str";
    else if constexpr (std::is_floating_point_v<T>)
      return "f" + std::to_string(8 * sizeof(T));
    else if constexpr (std::is_signed_v<T>)
      return "i" + std::to_string(8 * sizeof(T));
    else
      return "u" + std::to_string(8 * sizeof(T));
  }
};

/// The layout's digest (FNV-1a 64 of its description), as written after the magic.
std::uint64_t checkpoint_layout_digest();
/// The format name of a layout digest ("tait-checkpoint-" and 16 hex digits).
std::string checkpoint_format_of(std::uint64_t digest);

/// The Real columns a checkpoint holds, in its order: the state columns, then the pressure
/// solver's (checkpoint_columns()).
template <typename Particles> auto checkpointed_columns(Particles& f) {
  using Col = std::remove_reference_t<decltype((f.x))>; // const with a const f
  std::vector<Col*> columns;
  for (Col* c : f.state_columns())
    columns.push_back(c);
  for (std::size_t k = 0; k < f.solver_state_count; ++k)
    columns.push_back(&f.solver_state[k]);
  return columns;
}

template <typename Real> std::vector<char> write_checkpoint(const SolverCore<Real>& core) {
  const FluidParticles<Real>& f = core.fluid;
  CheckpointImage image;
  image.real_bytes = sizeof(Real);
  image.scene_hash = core.scene.hash;
  image.particles = f.n;
  image.id_limit = f.id_limit;
  image.time = core.time, image.v2max = core.v2max, image.a2max = core.a2max;
  image.last_dt = core.last_dt;
  image.pressure_interval = core.pressure_interval;
  image.steps = core.steps;
  image.counters = core.counters;
  image.nozzles = core.nozzle_state;
  image.next_probe_sample = core.next_probe_sample;
  image.probes = core.probe_state;
  image.pressure_solver = core.pressure->name();
  image.solver_state_columns = f.solver_state_count;
  std::vector<char> out(kCheckpointMagic, kCheckpointMagic + sizeof kCheckpointMagic);
  CheckpointWriter writer(out);
  writer("layout", checkpoint_layout_digest());
  checkpoint_fields(writer, image);
  for (const Column<Real>* c : checkpointed_columns(f))
    out.insert(out.end(), reinterpret_cast<const char*>(c->data()),
               reinterpret_cast<const char*>(c->data() + f.n));
  out.insert(out.end(), reinterpret_cast<const char*>(f.id.data()),
             reinterpret_cast<const char*>(f.id.data() + f.n));
  return out;
}

/// Reads and checks a checkpoint's image; throws InputError naming what does not fit `core`.
template <typename Real>
CheckpointImage read_checkpoint_image(const SolverCore<Real>& core, const std::vector<char>& bytes,
                                      std::size_t& columns_offset) {
  if (bytes.size() >= sizeof kLegacyCheckpointMagic &&
      std::memcmp(bytes.data(), kLegacyCheckpointMagic, sizeof kLegacyCheckpointMagic) == 0)
    throw InputError(std::string("checkpoint: format ") + kLegacyCheckpointFormat +
                     ", written by an earlier tait; this build reads " + checkpoint_format() +
                     " only: rerun without --resume");
  if (bytes.size() < sizeof kCheckpointMagic ||
      std::memcmp(bytes.data(), kCheckpointMagic, sizeof kCheckpointMagic) != 0)
    throw InputError("checkpoint: not a tait checkpoint (magic)");
  CheckpointReader reader(bytes, sizeof kCheckpointMagic);
  std::uint64_t layout = 0;
  reader("layout", layout);
  if (layout != checkpoint_layout_digest())
    throw InputError("checkpoint: format " + checkpoint_format_of(layout) +
                     " is not this build's " + checkpoint_format() + ": rerun without --resume");
  CheckpointImage image;
  image.nozzles.resize(core.nozzle_state.size());
  image.probes.resize(core.probe_state.size());
  checkpoint_fields(reader, image);
  if (image.real_bytes != sizeof(Real))
    throw InputError("checkpoint: written in another precision than solver.precision");
  if (image.scene_hash != core.scene.hash)
    throw InputError("checkpoint: written for another scene (scene hash)");
  if (image.pressure_solver != core.pressure->name() ||
      image.solver_state_columns != core.fluid.solver_state_count)
    throw InputError("checkpoint: written by the pressure solver \"" + image.pressure_solver +
                     "\", the scene's is \"" + core.pressure->name() + "\"");
  // The ids of a checkpoint run below the count the scene samples plus what its emitters added
  // (at most their caps); fewer particles than that are present after some left through an
  // open face.
  const FluidParticles<Real>& f = core.fluid;
  if (image.id_limit < f.sampled || image.id_limit > f.x.size() || image.particles > image.id_limit)
    throw InputError("checkpoint: holds " + std::to_string(image.particles) + " of " +
                     std::to_string(image.id_limit) + " particles, the scene samples " +
                     std::to_string(f.sampled) + " and may emit up to " +
                     std::to_string(f.x.size() - f.sampled));
  const std::size_t count = static_cast<std::size_t>(image.particles);
  columns_offset = reader.offset();
  const std::size_t real_columns = checkpointed_columns(f).size();
  if (bytes.size() != columns_offset + count * (real_columns * sizeof(Real) + sizeof(std::int32_t)))
    throw InputError("checkpoint: wrong size (damaged)");
  // Ids checked before anything is changed: each below id_limit and present once.
  const char* ids = bytes.data() + columns_offset + real_columns * count * sizeof(Real);
  std::vector<char> seen(static_cast<std::size_t>(image.id_limit), 0);
  for (std::size_t i = 0; i < count; ++i) {
    std::int32_t id;
    std::memcpy(&id, ids + i * sizeof id, sizeof id);
    if (id < 0 || static_cast<std::uint64_t>(id) >= image.id_limit || seen[id])
      throw InputError("checkpoint: particle id out of range or repeated (damaged)");
    seen[id] = 1;
  }
  return image;
}

/// Loads a checkpoint into the core (unchanged when it is refused). The densities and pressures
/// of the restored positions are recomputed for stats and frames by the caller
/// (refresh_densities), the accelerations are the checkpoint's.
template <typename Real>
void read_checkpoint(SolverCore<Real>& core, const std::vector<char>& bytes) {
  std::size_t offset = 0;
  const CheckpointImage image = read_checkpoint_image(core, bytes, offset);
  FluidParticles<Real>& f = core.fluid;
  f.n = static_cast<std::size_t>(image.particles);
  const char* p = bytes.data() + offset;
  for (Column<Real>* c : checkpointed_columns(f)) {
    std::memcpy(c->data(), p, f.n * sizeof(Real));
    p += f.n * sizeof(Real);
  }
  std::memcpy(f.id.data(), p, f.n * sizeof(std::int32_t));
  f.id_limit = static_cast<std::size_t>(image.id_limit);
  core.nozzle_state = image.nozzles;
  core.next_probe_sample = image.next_probe_sample;
  core.probe_state = image.probes;
  core.time = image.time, core.v2max = image.v2max, core.a2max = image.a2max;
  core.last_dt = image.last_dt;
  core.pressure_interval = image.pressure_interval;
  core.steps = image.steps;
  core.counters = image.counters;
}

} // namespace tait::sim
