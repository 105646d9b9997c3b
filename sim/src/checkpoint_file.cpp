// Checkpoint files: a one-line JSON header (format, frame, the frame records so far, byte count)
// followed by the solver's state bytes (Solver::checkpoint()), written atomically.
#include <fstream>

#include "tait/atomic_file.h"
#include "tait/errors.h"
#include "tait/sim/run.h"

namespace tait::sim {

void write_checkpoint_file(const std::string& path, const FrameRecord& record,
                           const std::vector<char>& state,
                           const std::vector<FrameRecord>& records) {
  nlohmann::json header;
  header["format"] = checkpoint_format();
  header["frame"] = record.frame;
  header["time"] = record.time;
  header["state_bytes"] = state.size();
  nlohmann::json list = nlohmann::json::array();
  for (const FrameRecord& r : records)
    list.push_back(frame_record_json(r));
  header["records"] = list;
  std::string contents = header.dump();
  contents += '\n';
  contents.append(state.begin(), state.end());
  write_file_atomically(path, contents);
}

ResumePoint read_checkpoint_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the checkpoint");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ": empty checkpoint");
  ResumePoint point;
  try {
    const nlohmann::json header = nlohmann::json::parse(line);
    const std::string format = header.at("format").get<std::string>();
    if (format != checkpoint_format())
      throw InputError(path + ": checkpoint format " + format +
                       " (written by another tait version) is not this build's " +
                       checkpoint_format() + ": rerun without --resume");
    point.frame = header.at("frame").get<int>();
    const std::size_t bytes = header.at("state_bytes").get<std::size_t>();
    for (const nlohmann::json& r : header.at("records"))
      point.records.push_back(frame_record_from_json(r));
    if (point.records.size() != static_cast<std::size_t>(point.frame) + 1)
      throw InputError(path + ": records: " + std::to_string(point.records.size()) +
                       " records for frame " + std::to_string(point.frame));
    point.state.resize(bytes);
    in.read(point.state.data(), static_cast<std::streamsize>(bytes));
    if (static_cast<std::size_t>(in.gcount()) != bytes || in.peek() != EOF)
      throw InputError(path + ": state: truncated or oversized checkpoint");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": header: " + e.what());
  }
  return point;
}

} // namespace tait::sim
