// Frame selection for batch commands: `--frames A:B[:S]`, inclusive at both ends as render farms
// count (`0:5` is six frames), and resume decisions.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tait::cli {

/// A parsed `--frames` value: first..last inclusive, every `step`-th frame.
struct FrameRange {
  int first = 0;
  int last = 0;
  int step = 1;
  /// True when `frame` is selected.
  bool contains(int frame) const {
    return frame >= first && frame <= last && (frame - first) % step == 0;
  }
};

/// Parses "A:B", "A:B:S" or a single frame "A". Throws InputError naming `option` for anything
/// else, for negative frames, a zero or negative step, or an inverted range (B < A).
FrameRange parse_frame_range(const std::string& text, const std::string& option = "--frames");

/// The (frame, path) pairs of `available` that `range` selects (all of them without a range).
/// Throws InputError when the selection is empty, naming the range and what exists.
std::vector<std::pair<int, std::string>>
select_frames(const std::vector<std::pair<int, std::string>>& available,
              const std::optional<FrameRange>& range, const std::string& where);

/// Resume rule: an output is up to date when it exists and is not older than its input.
bool output_is_up_to_date(const std::string& output, const std::string& input);

} // namespace tait::cli
