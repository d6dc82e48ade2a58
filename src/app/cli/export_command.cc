// `mvemcal export dcm --params P.json --out ENGINE.dcm [--grid data|engine]`: the fitted
// model for ECU calibration tools (export/dcm.h); `mvemcal export fmu --params P.json --out
// ENGINE.fmu [--name N]`: an FMI 2.0 FMU for system simulation (export/fmu/fmu_archive.h).

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "app/cli/commands.h"
#include "export/dcm.h"
#include "export/fmu/fmu_archive.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/params/parameter_set.h"
#include "mvemcal/version.h"

namespace mvemcal {

namespace {

// The FMI shared library the build puts beside the executable.
std::string DefaultFmuBinary() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? "mvemcal_fmi2.so" : (exe.parent_path() / "mvemcal_fmi2.so").string();
}

void RegisterExportFmu(CLI::App& cmd) {
  struct Options {
    std::string params, out, name, binary;
  };
  auto o = std::make_shared<Options>();
  CLI::App* fmu = cmd.add_subcommand(
      "fmu", "FMI 2.0 FMU (Model Exchange and Co-Simulation, linux64) of the fitted MVEM");
  fmu->add_option("--params", o->params, "Parameter set JSON (mvemcal fit all)")->required();
  fmu->add_option("--out", o->out, "FMU file")->required()->check(OutputFile());
  fmu->add_option("--name", o->name,
                  "Model identifier (a C identifier; default: the engine's name)");
  fmu->add_option("--binary", o->binary,
                  "The FMI 2.0 shared library to pack (default: mvemcal_fmi2.so beside this "
                  "executable)");
  fmu->callback([o]() {
    std::string name = o->name;
    if (name.empty()) name = FmuIdentifierOf(LoadParameterSet(o->params).engine.name);
    const FmuSummary s =
        WriteFmu(o->params, name, o->binary.empty() ? DefaultFmuBinary() : o->binary, o->out);
    std::cout << fmt::format("wrote {} ({}: {} variables, {} states, GUID {})\n",
                             Printable(o->out), Printable(name),
                             s.variables, s.states, s.guid);
  });
}

}  // namespace

void RegisterExportCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "export",
      "The fitted model for other tools: dcm (ASAM DCM 2.0 maps, curves and values), fmu (FMI "
      "2.0 FMU)");
  cmd->require_subcommand(1);
  struct Options {
    std::string params, out, grid = "data";
  };
  auto o = std::make_shared<Options>();
  CLI::App* dcm = cmd->add_subcommand(
      "dcm", "ASAM DCM 2.0: eta_v, eta_i and spark maps, throttle curves, every fitted value");
  dcm->add_option("--params", o->params, "Parameter set JSON (mvemcal fit all)")->required();
  dcm->add_option("--out", o->out, "DCM file")->required()->check(OutputFile());
  dcm->add_option("--grid", o->grid,
                  "Map axes: data (the set's map grid) or engine (1000-6000 rpm x 20-100 kPa "
                  "by engine.json's map_grid spacings)")
      ->check(CLI::IsMember({"data", "engine"}))
      ->capture_default_str();
  dcm->callback([o]() {
    const ParameterSet set = LoadParameterSet(o->params);
    const std::vector<DcmEntry> entries =
        DcmOfParameterSet(set, o->grid == "engine" ? DcmGrid::kEngine : DcmGrid::kData);
    const std::vector<std::string> header = {
        fmt::format("mvemcal {}: {} of {}", kVersion, set.engine.name,
                    std::filesystem::path(o->params).filename().string()),
        fmt::format("maps at lambda 1, manifold {:g} K, ambient {:g} kPa and {:g} K; grid: {}",
                    set.engine.manifold_temperature, set.engine.ambient_pressure * 1e-3,
                    set.engine.ambient_temperature, o->grid),
    };
    WriteFileAtomically(o->out, WriteDcm(entries, header));
    std::cout << fmt::format("wrote {} entries to {}\n", entries.size(), Printable(o->out));
  });
  RegisterExportFmu(*cmd);
}

}  // namespace mvemcal
