#include "atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

namespace tridem::io_detail {

namespace {

std::string reason(int err) { return std::generic_category().message(err); }

// Distinguishes the temporary files of concurrent writers in one process.
std::atomic<unsigned> temp_counter{0};

}  // namespace

Result<std::string> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot open: " + reason(errno)};
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Error{path.string() + ": cannot read"};
  return bytes;
}

bool write_all(int fd, std::string_view bytes, int& err) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

Result<void> write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  const std::string p = path.string();
  const std::filesystem::path file_name = path.filename();
  if (file_name.empty() || file_name == "." || file_name == "..")
    return Error{p + ": cannot write: not a file name"};
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";

  // A hidden name next to the destination. O_EXCL makes the name ours alone; mode 0666 lets the
  // umask decide the final permissions, as for any newly created file.
  std::filesystem::path temp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    std::string temp_name = ".";
    temp_name += file_name.string();
    temp_name +=
        ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(temp_counter.fetch_add(1));
    temp = dir / temp_name;
    fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0)
    return Error{p + ": cannot create a temporary file in '" + dir.string() +
                 "': " + reason(errno)};

  int err = 0;
  bool ok = write_all(fd, bytes, err);
  const char* step = "cannot write";
  // fsync before rename: otherwise a crash could leave the new name pointing at empty data.
  if (ok && ::fsync(fd) != 0) {
    ok = false, err = errno, step = "cannot flush to disk (fsync)";
  }
  if (::close(fd) != 0 && ok) {
    ok = false, err = errno, step = "cannot close";
  }
  if (ok && ::rename(temp.c_str(), path.c_str()) != 0) {
    ok = false, err = errno, step = "cannot rename the temporary file into place";
  }
  if (!ok) {
    ::unlink(temp.c_str());
    return Error{p + ": " + step + ": " + reason(err)};
  }
  // Make the rename itself durable. Best effort: some file systems refuse fsync on a folder.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return {};
}

}  // namespace tridem::io_detail
