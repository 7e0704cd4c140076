// CSV traces: the state of a few chosen bodies over time, one row per body per call.
//
//   time,body,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz
//
// position x,y,z (m, the centre of mass), velocity (m/s), angular velocity (rad/s, world frame),
// orientation quaternion (w first). Numbers as printf's "%.17g" prints them (exact round trip),
// but independent of the C locale (std::to_chars), so a decimal comma never sneaks in.
//
// Appending to a CSV file cannot be atomic, so the writer keeps a weaker promise: each call goes
// to the file as one write(2) of whole lines, straight to the kernel (no user-space buffer is left
// behind when the process is killed). A run killed between calls leaves only whole lines; a
// power loss or a kill during the call may leave a last line without its newline, which
// truncate_after() drops. The file is not fsynced per call (that would cost a disk flush per
// trace step): after a power loss the tail since the last checkpoint may be gone, which the resume
// rewrites anyway.
//
// Resuming from a checkpoint at time t: construct the writer on the same path and call
// truncate_after(t) before the first write(); rows with time > t (and any partial last line) are
// dropped and later writes append.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tridem/core/result.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/vec3.hpp"

namespace tridem {

struct TraceRow {
  std::uint32_t body;
  Vec3 position;          // m
  Vec3 velocity;          // m/s
  Vec3 angular_velocity;  // rad/s
  Quat orientation;
};

// A CSV time series with a fixed header, appended row by row with the promises above; the first
// column of every row is the time. TraceWriter and the hopper run's discharge series use it.
class CsvSeriesWriter {
 public:
  // Nothing is touched until the first write_rows() or truncate_after().
  CsvSeriesWriter(std::filesystem::path path, std::string header);
  ~CsvSeriesWriter();
  CsvSeriesWriter(CsvSeriesWriter&& other) noexcept;
  CsvSeriesWriter& operator=(CsvSeriesWriter&& other) noexcept;
  CsvSeriesWriter(const CsvSeriesWriter&) = delete;
  CsvSeriesWriter& operator=(const CsvSeriesWriter&) = delete;

  // The first call (without truncate_after) creates the file, replacing any old one, and writes
  // the header. Appends values.size() / columns rows ("%.17g", locale-independent) and hands them
  // to the kernel before it returns. Errors name the path.
  Result<void> write_rows(std::span<const double> values, std::size_t columns);

  // Keeps the header and the rows with time <= `time` (the file is rewritten atomically), then
  // opens it for appending. A missing file is started afresh. Errors: a file whose first line is
  // not the header (the writer will not clobber someone else's file), an unwritable path.
  Result<void> truncate_after(double time);

  const std::filesystem::path& path() const { return path_; }

 private:
  Result<void> open_append();

  std::filesystem::path path_;
  std::string header_;
  int fd_ = -1;
};

class TraceWriter {
 public:
  static constexpr const char* header = "time,body,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz";

  // Nothing is touched until the first write() or truncate_after().
  explicit TraceWriter(std::filesystem::path path);

  // The first call (without truncate_after) creates the file, replacing any old one, and writes
  // the header. Each call appends one row per element of `rows` and hands them to the kernel
  // before it returns. Errors name the path.
  Result<void> write(double time, std::span<const TraceRow> rows);

  // See CsvSeriesWriter::truncate_after.
  Result<void> truncate_after(double time) { return csv_.truncate_after(time); }

  const std::filesystem::path& path() const { return csv_.path(); }

 private:
  CsvSeriesWriter csv_;
  std::vector<double> values_;
};

}  // namespace tridem
