#pragma once
// Subcommands of the `mvemcal` command line. Each Register* adds its CLI11 subcommand and
// sets a callback; errors are thrown (InputError -> exit 2) and mapped in RunMvemcal.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace mvemcal {

void RegisterFormsCommand(CLI::App& app);
void RegisterEngineCommand(CLI::App& app);
void RegisterInspectCommand(CLI::App& app);
void RegisterGenerateCommand(CLI::App& app);
// The full command line is recorded in fit results (provenance).
void RegisterFitCommand(CLI::App& app, const std::string& command_line);
void RegisterCompareCommand(CLI::App& app);
void RegisterSimulateCommand(CLI::App& app);
void RegisterValidateCommand(CLI::App& app);
void RegisterRunCommand(CLI::App& app);
void RegisterExportCommand(CLI::App& app);

// Checks of output paths as the command line is parsed, so a path that cannot be written
// is exit 2 before any work: a file's path must not be a directory and its directory must
// exist; a directory's path must not be a file, nor lie below one.
CLI::Validator OutputFile();
CLI::Validator OutputDirectory();

// --max-pressure-ratio: "auto" (empty: chosen from the data) or a number in (0, 1].
std::optional<double> PressureRatioCutOption(const std::string& text);

struct ValidationResult;
// The validation tables as one Markdown page, and all of them written into a directory.
std::string ValidationMarkdown(const ValidationResult& v);
void WriteValidation(const ValidationResult& v, const std::string& dir);

// The whole command line: parses, runs, maps errors to exit codes (0 ok, 2 bad usage or bad
// input, 3 a result written but not to be trusted, 1 internal failure), prints one line on
// stderr on failure.
int RunMvemcal(int argc, char** argv);

}  // namespace mvemcal
