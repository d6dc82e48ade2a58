#include <glog/logging.h>

#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/cli/option_checks.h"
#include "model/common/error.h"
#include "model/common/output_path.h"
#include "mvemcal/version.h"

namespace mvemcal {

namespace {

// The first existing ancestor of p (p itself if it exists), for the checks below.
std::filesystem::path ExistingAncestor(std::filesystem::path p) {
  std::error_code ec;
  p = std::filesystem::absolute(p, ec).lexically_normal();
  while (!p.empty() && !std::filesystem::exists(p, ec) && p != p.root_path()) p = p.parent_path();
  return p;
}

// 1 for an option checked by OutputFile, 2 by OutputDirectory, 0 for the others.
int OutputKind(CLI::Option* option) {
  for (int i = 0;; ++i) {
    try {
      const std::string& name = option->get_validator(i)->get_name();
      if (name == "OutputFile") return 1;
      if (name == "OutputDirectory") return 2;
    } catch (const CLI::OptionNotFound&) {
      return 0;
    }
  }
}

// Every output of the command given (its options checked by OutputFile or OutputDirectory)
// against every other value of it that names an existing file or directory, whichever
// option or positional argument it came from: those are what the command reads.
void CheckOutputsAgainstInputs(CLI::App& app) {
  struct Output {
    std::string option, path;
    int kind;
  };
  std::vector<Output> outputs;
  std::vector<std::string> inputs;
  for (CLI::App* sub = &app; sub != nullptr;) {
    for (CLI::Option* option : sub->get_options()) {
      if (option->count() == 0) continue;
      const int kind = OutputKind(option);
      for (const std::string& value : option->results()) {
        std::error_code ec;
        if (kind != 0) {
          outputs.push_back({option->get_name(), value, kind});
        } else if (std::filesystem::exists(value, ec)) {
          inputs.push_back(value);
        }
      }
    }
    const std::vector<CLI::App*> parsed = sub->get_subcommands();
    sub = parsed.empty() ? nullptr : parsed.front();
  }
  for (const Output& o : outputs) {
    if (o.kind == 1) {
      CheckOutputFile(o.option, o.path, inputs);
    } else {
      CheckOutputDirectory(o.option, o.path, inputs);
    }
  }
}

}  // namespace

CLI::Validator OutputFile() {
  return CLI::Validator(
      [](std::string& path) -> std::string {
        namespace fs = std::filesystem;
        std::error_code ec;
        if (path.empty()) return "give a file name";
        if (fs::is_directory(path, ec)) return "'" + path + "' is a directory, not a file";
        const fs::path parent = fs::absolute(path, ec).parent_path();
        if (!fs::is_directory(parent, ec)) {
          return "the directory '" + parent.string() + "' of '" + path + "' does not exist";
        }
        return "";
      },
      "FILE", "OutputFile");
}

CLI::Validator OutputDirectory() {
  return CLI::Validator(
      [](std::string& path) -> std::string {
        namespace fs = std::filesystem;
        std::error_code ec;
        if (path.empty()) return "give a directory";
        const fs::path existing = ExistingAncestor(path);
        if (!fs::is_directory(existing, ec)) {
          return "'" + existing.string() + "' is a file, so '" + path +
                 "' cannot be a directory";
        }
        return "";
      },
      "DIR", "OutputDirectory");
}

int RunMvemcal(int argc, char** argv) {
  // Ceres reports non-finite trial points and failed evaluations through glog on stderr; the
  // fit's own report says what came of them, and the command line owns stderr.
  FLAGS_minloglevel = google::GLOG_FATAL;
  CLI::App app{
      "mvemcal: calibrate mean value engine models of spark-ignition engines from "
      "dyno logs"};
  app.set_version_flag("--version", std::string("mvemcal ") + kVersion);
  app.require_subcommand(1);
  RegisterFormsCommand(app);
  RegisterEngineCommand(app);
  RegisterInspectCommand(app);
  RegisterGenerateCommand(app);
  std::string command_line;
  for (int i = 0; i < argc; ++i) command_line += (i > 0 ? " " : "") + std::string(argv[i]);
  RegisterFitCommand(app, command_line);
  RegisterCompareCommand(app);
  RegisterSimulateCommand(app);
  RegisterValidateCommand(app);
  RegisterRunCommand(app);
  RegisterExportCommand(app);
  RequireUtf8Arguments(&app);
  // After every value is parsed and checked, before the command runs.
  app.parse_complete_callback([&app] { CheckOutputsAgainstInputs(app); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RequiredError& e) {
    // CLI11 checks the required options before it looks for unknown ones; a misspelled option
    // is the likelier mistake, so it is named first.
    std::vector<std::string> extras;
    for (const CLI::App* sub = &app; sub != nullptr;) {
      for (const std::string& x : sub->remaining()) extras.push_back(x);
      const std::vector<const CLI::App*> parsed = sub->get_subcommands(
          [](const CLI::App* a) { return a->parsed(); });
      sub = parsed.empty() ? nullptr : parsed.front();
    }
    if (!extras.empty() && extras.front().rfind("-", 0) == 0) {
      std::cerr << "mvemcal: unknown option " << Printable(extras.front())
                << " (see mvemcal --help)\n";
    } else {
      std::cerr << "mvemcal: " << Printable(e.what()) << " (see mvemcal --help)\n";
    }
    return 2;
  } catch (const CLI::ParseError& e) {
    std::cerr << "mvemcal: " << Printable(e.what()) << " (see mvemcal --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "mvemcal: " << Printable(e.what()) << '\n';
    return 2;
  } catch (const UntrustedResult& e) {
    std::cerr << "mvemcal: not to be trusted: " << Printable(e.what()) << '\n';
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "mvemcal: internal error: " << Printable(e.what()) << '\n';
    return 1;
  }
  return 0;
}

}  // namespace mvemcal
