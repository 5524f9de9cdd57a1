#include "io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <system_error>

#include "core/error.hpp"

namespace vgrade::io {

namespace {
std::filesystem::path temp_name_for(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = target;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return tmp;
}
}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target, bool binary)
    : target_(std::move(target)), temp_(temp_name_for(target_)) {
  std::ios::openmode mode = std::ios::out | std::ios::trunc;
  if (binary) mode |= std::ios::binary;
  out_.open(temp_, mode);
  if (!out_) {
    const auto folder = target_.parent_path().empty() ? std::filesystem::path(".")
                                                      : target_.parent_path();
    throw InputError(target_.string(), "",
                     std::filesystem::is_directory(folder)
                         ? "cannot write here (folder not writable?)"
                         : "cannot write here: folder " + folder.string() + " does not exist");
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  std::error_code ec;
  if (!ok || out_.fail()) {
    std::filesystem::remove(temp_, ec);
    committed_ = true;
    throw InputError(target_.string(), "", "write failed (disk full?)");
  }
  std::filesystem::rename(temp_, target_, ec);
  committed_ = true;
  if (ec) {
    std::filesystem::remove(temp_, ec);
    throw InputError(target_.string(), "", "cannot rename into place: " + ec.message());
  }
}

void write_file_atomically(const std::filesystem::path& target, std::string_view contents) {
  AtomicFile file(target, true);
  file.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  file.commit();
}

std::string read_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(path.string(), "", "file not found");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path.string(), "", "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open for reading");
  std::string data;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size > 0) {
    data.resize(static_cast<std::size_t>(size));
    in.seekg(0);
    in.read(data.data(), size);
  }
  if (!in && size > 0) throw InputError(path.string(), "", "read failed");
  return data;
}

}  // namespace vgrade::io
