// Frames in flight: a batch over frames as a three-stage TBB pipeline — read (in order), process
// (in parallel, with parallelism inside each frame too), write (as frames finish) — so reading,
// meshing and writing overlap while at most `max_in_flight` frames are held in memory.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <tbb/parallel_pipeline.h>

namespace tait::cli {

/// How a batch is scheduled.
struct BatchSettings {
  /// Frames held in memory at once (read, being processed or waiting to be written). Bounds
  /// memory: peak is about this many times one frame's particles plus mesh.
  std::size_t max_in_flight = 2;
};

/// Runs read(i) -> process(i, input) -> write(i, result) for i in [0, count). read runs serially
/// in order; process in parallel; write serially as results arrive. The first exception thrown
/// by any stage stops the batch (frames already written stay written) and is rethrown.
template <typename Input, typename Result>
void run_batch(std::size_t count, const BatchSettings& settings,
               const std::function<Input(std::size_t)>& read,
               const std::function<Result(std::size_t, Input&)>& process,
               const std::function<void(std::size_t, Result&)>& write) {
  struct Item {
    std::size_t index;
    std::optional<Input> input;
    std::optional<Result> result;
  };
  std::size_t next = 0;
  const std::size_t tokens = settings.max_in_flight > 0 ? settings.max_in_flight : 1;
  tbb::parallel_pipeline(
      tokens,
      tbb::make_filter<void, std::shared_ptr<Item>>(
          tbb::filter_mode::serial_in_order,
          [&](tbb::flow_control& control) -> std::shared_ptr<Item> {
            if (next >= count) {
              control.stop();
              return nullptr;
            }
            auto item = std::make_shared<Item>();
            item->index = next++;
            item->input.emplace(read(item->index));
            return item;
          }) &
          tbb::make_filter<std::shared_ptr<Item>, std::shared_ptr<Item>>(
              tbb::filter_mode::parallel,
              [&](std::shared_ptr<Item> item) {
                item->result.emplace(process(item->index, *item->input));
                item->input.reset(); // free the particles before the mesh waits to be written
                return item;
              }) &
          tbb::make_filter<std::shared_ptr<Item>, void>(
              tbb::filter_mode::serial_out_of_order,
              [&](std::shared_ptr<Item> item) { write(item->index, *item->result); }));
}

} // namespace tait::cli
