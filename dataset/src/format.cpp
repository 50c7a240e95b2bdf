#include "omnidp/dataset/format.hpp"

#include <charconv>
#include <cstdio>
#include <system_error>

#include "omnidp/version.hpp"

namespace omnidp::dataset {

std::string episode_file_name(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "episode_%06d.h5", index);
  return buf;
}

std::optional<int> parse_episode_index(std::string_view name) {
  constexpr std::string_view kPrefix = "episode_";
  if (!name.starts_with(kPrefix)) return std::nullopt;
  name.remove_prefix(kPrefix.size());
  if (name.size() < 6) return std::nullopt;
  const std::string_view digits = name.substr(0, 6);
  const std::string_view rest = name.substr(6);
  if (rest != ".h5" && rest != ".h5.partial") return std::nullopt;
  int index = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
  if (ec != std::errc() || ptr != digits.data() + digits.size() || index < 0) return std::nullopt;
  return index;
}

bool is_partial_file_name(std::string_view name) {
  return name.ends_with(".h5.partial") && parse_episode_index(name).has_value();
}

std::optional<int> temporary_file_index(std::string_view name) {
  for (const std::string_view suffix :
       {std::string_view(".recovering"), std::string_view(".compacting")})
    if (name.ends_with(suffix)) {
      name.remove_suffix(suffix.size());
      return name.ends_with(".h5") ? parse_episode_index(name) : std::nullopt;
    }
  return std::nullopt;
}

int next_free_episode_index(const std::filesystem::path& dir) {
  int next = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    // A recovery or a finalize in progress holds its index too.
    auto index = parse_episode_index(name);
    if (!index) index = temporary_file_index(name);
    if (index) next = std::max(next, *index + 1);
  }
  return next;
}

std::string created_by() { return std::string("omnidp ") + kVersion; }

}  // namespace omnidp::dataset
