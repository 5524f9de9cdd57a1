#pragma once
/// \file atomic_file.hpp
/// Output files are written to a temporary name in the same folder and renamed into place on
/// success, so a failed or interrupted run never leaves a partial file behind.

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace vgrade::io {

/// A file being written. Write through stream(), then commit(); if the object is destroyed
/// without commit() the temporary is removed. Throws InputError when the folder is not writable.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target, bool binary = false);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  const std::filesystem::path& temp_path() const { return temp_; }
  /// Flushes, closes and renames onto the target. Throws InputError on I/O failure.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Writes `contents` to `target` atomically.
void write_file_atomically(const std::filesystem::path& target, std::string_view contents);

/// Reads a whole file; throws InputError naming the file when it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

}  // namespace vgrade::io
