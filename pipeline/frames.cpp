#include "frames.h"

#include <filesystem>
#include <regex>

#include "tait/errors.h"

namespace tait::cli {

FrameRange parse_frame_range(const std::string& text, const std::string& option) {
  static const std::regex pattern(R"(^\s*(\d+)\s*(?::\s*(\d+)\s*(?::\s*(-?\d+)\s*)?)?$)");
  std::smatch match;
  if (!std::regex_match(text, match, pattern))
    throw InputError(option + " '" + text + "': expected A:B or A:B:S (frames, inclusive)");
  FrameRange range;
  try {
    range.first = std::stoi(match[1].str());
    range.last = match[2].matched ? std::stoi(match[2].str()) : range.first;
    range.step = match[3].matched ? std::stoi(match[3].str()) : 1;
  } catch (const std::out_of_range&) {
    throw InputError(option + " '" + text + "': frame number out of range");
  }
  if (range.step <= 0) throw InputError(option + " '" + text + "': the step must be at least 1");
  if (range.last < range.first)
    throw InputError(option + " '" + text + "': inverted range (last frame " +
                     std::to_string(range.last) + " before first " + std::to_string(range.first) +
                     ")");
  return range;
}

std::vector<std::pair<int, std::string>>
select_frames(const std::vector<std::pair<int, std::string>>& available,
              const std::optional<FrameRange>& range, const std::string& where) {
  std::vector<std::pair<int, std::string>> selected;
  for (const auto& frame : available)
    if (!range || range->contains(frame.first)) selected.push_back(frame);
  if (selected.empty()) {
    std::string what = available.empty()
                           ? std::string("it holds no frames")
                           : "it holds frames " + std::to_string(available.front().first) + " to " +
                                 std::to_string(available.back().first);
    if (range)
      throw InputError(where + ": --frames " + std::to_string(range->first) + ":" +
                       std::to_string(range->last) + ":" + std::to_string(range->step) +
                       " selects no frame (" + what + ")");
    throw InputError(where + ": no frames to process (" + what + ")");
  }
  return selected;
}

bool output_is_up_to_date(const std::string& output, const std::string& input) {
  namespace fs = std::filesystem;
  std::error_code ec_out, ec_in;
  const auto out_time = fs::last_write_time(output, ec_out);
  const auto in_time = fs::last_write_time(input, ec_in);
  return !ec_out && !ec_in && out_time >= in_time;
}

} // namespace tait::cli
