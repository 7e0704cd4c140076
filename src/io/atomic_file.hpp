// Writing a file so that it is never seen half-written: the bytes go to a temporary file in the
// same folder (rename is atomic only within one file system), are flushed to disk with fsync,
// and the temporary file is then renamed over the destination.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "tridem/core/result.hpp"

namespace tridem::io_detail {

// On failure the temporary file is removed, the destination is left as it was, and the error
// names `path` and the reason.
Result<void> write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// The whole file's bytes; the error names `path` and the reason.
Result<std::string> read_file(const std::filesystem::path& path);

// Writes all of `bytes` to the open descriptor, retrying short writes and EINTR; false with the
// errno in `err` on failure.
bool write_all(int fd, std::string_view bytes, int& err);

}  // namespace tridem::io_detail
