// Names in error messages, shared by both stages' settings readers: the did-you-mean of a
// misspelt key or choice, and a list of the known ones.
#pragma once

#include <string>
#include <vector>

namespace tait {

/// " (did you mean \"k\"?)" for the closest known name within two edits, else "".
std::string did_you_mean(const std::string& name, const std::vector<std::string>& known);

/// The names joined by ", ".
std::string join(const std::vector<std::string>& names);

} // namespace tait
