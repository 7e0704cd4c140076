// VTK XML PolyData (.vtp) snapshots and their ParaView collections (.pvd).
//
// One series is a folder and a base name. Snapshot n (0, 1, 2, ...; six digits or more) writes:
// - <base>_particles_<n>.vtp: every mesh particle's triangles. Cell data `body_id` (Int32); point
//   data `velocity` (Float64 x3), the rigid-body velocity of that vertex, v + w x (p - centre).
// - <base>_spheres_<n>.vtp: one point (and one vertex cell) per sphere. Point data `radius`,
//   `diameter`, `velocity`, `angular_velocity` (Float64) and `body_id` (Int32). In ParaView:
//   Glyph, type Sphere, scale array `diameter` with factor 1 (the glyph sphere has radius 0.5) or
//   `radius` with factor 2, glyph mode "All Points" (the default mode draws only a sample).
// - <base>_obstacles_<n>.vtp: the obstacles, laid out like the particles. Written only when the
//   content differs from the last obstacles file written; until then the .pvd entries of later
//   snapshots name that earlier file, so a fixed hopper is stored once and a moving one every
//   snapshot. These files carry no time (one may stand for many snapshots).
// The particle and sphere files also have field data `TimeValue` (Float64, the simulated time,
// which ParaView reads when a single file is opened) and `step` (Int64).
//
// Collections, rewritten after every snapshot; the `timestep` of an entry is the simulated time
// in seconds:
// - <base>.pvd: the three files of each snapshot as parts 0, 1, 2 of one time step. ParaView
//   (checked with 5.11) shows them as one multiblock data set with blocks named particles,
//   spheres and obstacles (Extract Block splits it).
// - <base>_particles.pvd, <base>_spheres.pvd, <base>_obstacles.pvd: one kind each, for filters
//   that want a single data set (Glyph on the spheres).
//
// Crash safety: every file is written atomically (temporary file, fsync, rename), the .vtp files
// of a snapshot before the collections that name them, the per-kind collections before
// <base>.pvd. A run killed at any moment leaves collections that are valid XML and list only
// complete snapshots; at worst a stray hidden temporary file (".<name>.tmp-<pid>-<k>") and .vtp
// files of the unfinished snapshot remain, named by no collection.
//
// Encoding: `binary` (the default) is VTK's "appended raw" layout: an XML header followed by the
// arrays as raw bytes in this machine's byte order (declared in the header), each block led by a
// UInt64 byte count. It is exact, about a third of the size of text and the fastest for ParaView
// to read. `ascii` writes the numbers as shortest round-trip decimal text (exact as well), for
// reading by eye. Both are read by VTK's vtkXMLPolyDataReader (ParaView, python3-vtk).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tridem/core/result.hpp"
#include "tridem/math/vec3.hpp"
#include "tridem/output/frame.hpp"

namespace tridem {

enum class VtkEncoding { binary, ascii };

class VtkSeriesWriter {
 public:
  // Nothing is touched until the first write() or resume_after(); `dir` is created then if needed.
  VtkSeriesWriter(std::filesystem::path dir, std::string basename,
                  VtkEncoding encoding = VtkEncoding::binary);

  // Writes snapshot number snapshot_count() and rewrites the collections. Errors: an unwritable
  // folder or file (the message names the path), a base name that is empty or holds a '/', a
  // time that is not finite or not after the previous snapshot's (ParaView would merge equal
  // time steps), a triangle index outside its mesh, a body id above 2^31 - 1 (`body_id` is
  // Int32). Bad input is found before any file is written. After an error the writer is as it
  // was before the call (it will write the same snapshot number next); a failed write may leave
  // files of that snapshot, which the next snapshot overwrites.
  Result<void> write(const Frame& frame);

  // For a run resumed from a checkpoint at simulated time `time`: reads <base>.pvd (when there is
  // one; a missing file starts an empty series), keeps the snapshots with timestep <= time,
  // deletes the .vtp files only the dropped snapshots named, rewrites the collections, and goes
  // on numbering after the kept snapshots. Errors: a .pvd that this writer did not write.
  Result<void> resume_after(double time);

  std::size_t snapshot_count() const { return snapshots_.size(); }
  std::filesystem::path pvd_path() const { return dir_ / (basename_ + ".pvd"); }

 private:
  struct Snapshot {
    double time;
    std::string particles, spheres, obstacles;  // file names, relative to dir_
  };
  Result<void> check_basename() const;
  Result<void> write_collections() const;

  std::filesystem::path dir_;
  std::string basename_;
  VtkEncoding encoding_;
  std::vector<Snapshot> snapshots_;
  std::string last_obstacles_xml_;   // content of the last obstacles file written
  std::string last_obstacles_file_;  // its name; empty: write at the next snapshot
};

// One triangle mesh as a .vtp file (points and triangles, no data arrays), written atomically.
// Errors: a triangle index outside `vertices`, an unwritable path (the message names it).
Result<void> write_vtp_mesh(const std::filesystem::path& path, std::span<const Vec3> vertices,
                            std::span<const std::array<std::uint32_t, 3>> triangles,
                            VtkEncoding encoding = VtkEncoding::binary);

}  // namespace tridem
