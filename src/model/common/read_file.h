#pragma once
// Reading a user's input file, in one place for every reader (engine.json, column maps,
// parameter sets, scenarios, dataset manifests, CSV logs and tables): a name that is not
// UTF-8, a path that is not a regular file (a FIFO would block, a device such as /dev/zero
// would be read until memory runs out) and a file above its size cap are each an InputError
// naming the file, before a byte is read.

#include <sys/types.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

namespace mvemcal {

// The caps (docs/limits.md): a JSON input is a page of settings, a log a campaign's rows.
inline constexpr std::uint64_t kMaxJsonFileBytes = std::uint64_t{64} << 20;  // 64 MiB
inline constexpr std::uint64_t kMaxLogFileBytes = std::uint64_t{2} << 30;  // 2 GiB

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using UniqueFile = std::unique_ptr<std::FILE, FileCloser>;

// What a file that is not a regular one is, for a message: "a FIFO (named pipe)", "a
// character device", ...
const char* FileKindOf(mode_t mode);

// Opens path for reading: a regular file of at most max_bytes, else an InputError(path, 0, 0,
// ...) that says what was expected. `what` names the input: "engine file", "log file".
UniqueFile OpenInputFile(const std::string& path, const char* what, std::uint64_t max_bytes);

// The whole content of such a file (and an InputError if it grew past max_bytes meanwhile).
std::string ReadInputFile(const std::string& path, const char* what, std::uint64_t max_bytes);

}  // namespace mvemcal
