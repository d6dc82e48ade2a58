#include <glog/logging.h>

#include <exception>
#include <iostream>

#include "app/cli/commands.h"
#include "model/common/error.h"
#include "mvemcal/version.h"

namespace mvemcal {

int RunMvemcal(int argc, char** argv) {
  // Ceres reports non-finite trial points through glog warnings on stderr; a trial step into
  // overflow is routine for a trust-region method, and the command line owns stderr.
  FLAGS_minloglevel = google::GLOG_ERROR;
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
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
