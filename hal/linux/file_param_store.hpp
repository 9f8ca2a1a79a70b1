// File-backed bf::hal::ParamStore. save() writes PATH.tmp, fsyncs it, renames it over PATH and
// fsyncs the directory: after a power cut at any point PATH holds the old or the new record
// (rename is atomic on POSIX file systems; the directory fsync makes the rename itself durable).
// A stale PATH.tmp from an interrupted save is ignored and overwritten.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "hal/param_store.hpp"

namespace bf::hal {

class FileParamStore {
 public:
  explicit FileParamStore(std::string path) : path_(std::move(path)) {}

  std::int32_t load(std::span<std::uint8_t> out) const;
  IoResult save(std::span<const std::uint8_t> rec);

  const std::string& path() const { return path_; }
  const std::string& error() const { return error_; }  // why the last save/load failed

 private:
  std::string path_;
  mutable std::string error_;
};
static_assert(ParamStore<FileParamStore>);

}  // namespace bf::hal
