#pragma once
// Writes a whole file or nothing: the text goes to PATH.tmp, then a rename puts it in place,
// so an error (or a crash) never leaves a half-written output behind.

#include <cstdio>
#include <fstream>
#include <string>

#include "model/common/error.h"

namespace mvemcal {

inline void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path, 0, 0, "cannot write the output file");
    out << text;
    out.flush();
    if (!out) {
      out.close();
      std::remove(temporary.c_str());
      throw InputError(path, 0, 0, "failed while writing the output file");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw InputError(path, 0, 0, "cannot move the output file into place");
  }
}

}  // namespace mvemcal
