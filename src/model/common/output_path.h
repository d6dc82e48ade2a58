#pragma once
// Where an output goes, checked before anything is written: no command replaces a file it
// was given to read, a file that is not a regular one (a FIFO, a device, a socket) or a
// symbolic link. A symbolic link given as an output file is written through: the file it
// names is replaced, the link stays. Files are compared by device and inode, so a hard link,
// a symbolic link or another spelling of an input's path is the input.

#include <string>
#include <vector>

namespace mvemcal {

// The file an output written at `path` replaces: `path` itself, or the file a symbolic link
// there names (followed to the end). InputError (naming `option`, e.g. "--out") for a link
// that names nothing, and for an existing file that is not a regular one.
std::string ResolveOutputFile(const std::string& option, const std::string& path);

// InputError unless output file `path` is none of `inputs` (files or directories that exist;
// others are ignored), with ResolveOutputFile's checks.
void CheckOutputFile(const std::string& option, const std::string& path,
                     const std::vector<std::string>& inputs);

// InputError if output directory `path` (replaced whole by the report written there) is one
// of `inputs` or holds one: replacing it would remove them.
void CheckOutputDirectory(const std::string& option, const std::string& path,
                          const std::vector<std::string>& inputs);

}  // namespace mvemcal
