#pragma once
// Writes a whole file or nothing: the text goes to a temporary file of a name of its own
// beside PATH (mkstemp: two writers never share one), is synced to the disk, and a rename
// puts it in place; the directory is synced after the rename. An error, a crash or a power
// cut therefore leaves either the old file or the new one, never a part of it.
//
// A temporary ("PATH.mvemcal-tmp.XXXXXX") is locked (flock) by its writer for its whole life, so the temporaries of a
// writer that was killed (SIGKILL, a power cut) are provably dead: the next write of the
// same PATH removes them. PATH is resolved as ResolveOutputFile does (output_path.h): a
// symbolic link is written through, a file that is not a regular one is never replaced.

#include <string>

namespace mvemcal {

void WriteFileAtomically(const std::string& path, const std::string& text);

// fsync of a file or directory, so what was written (or renamed in it) survives a power cut
// (best effort for directories: some file systems refuse to open them for this).
void SyncPath(const std::string& path);

}  // namespace mvemcal
