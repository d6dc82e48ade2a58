#pragma once
// `mvemcal run` of the bundled campaign without figures (RunPipeline, as `run --no-figures`),
// once per test process, into TempDir()/bundled_report: the tests of a binary that read the
// bundled report share this one run (ctest runs such a binary as one process). Its readers
// must leave the directory as it is.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "app/pipeline/pipeline.h"

namespace mvemcal::testing {

inline const std::filesystem::path& BundledReportWithoutFigures() {
  static const std::filesystem::path out = [] {
    const std::filesystem::path dir =
        std::filesystem::path(::testing::TempDir()) / "bundled_report";
    std::filesystem::remove_all(dir);
    RunOptions o;
    o.dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
    o.out = dir.string();
    o.figures = false;
    RunPipeline(o);
    return dir;
  }();
  return out;
}

}  // namespace mvemcal::testing
