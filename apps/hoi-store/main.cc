// hoi-store: create, fill, inspect and export a hoikit annotation store (.hoidb).
// Exit codes: 0 ok, 1 error, 2 usage error, 3 import / import-object finished but some samples failed,
// 4 verify found problems, 5 merge done but some rows conflicted. The subcommands: store_cli.h.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <vector>

#include "hoi/core/log.h"
#include "hoi/core/version.h"
#include "store_cli.h"

int main(int argc, char** argv) {
  using namespace hoi::store_cli;
  CLI::App app{
      "hoi-store: the hoikit annotation store — an SQLite file (.hoidb) or a PostgreSQL database "
      "(postgresql://user@host:port/dbname, or postgresql:///dbname?host=/socket/dir; the database must "
      "exist: createdb): create it, import and export dataset folders (Open3DHOI layout), list and "
      "inspect samples, copy a store between backends.\n"
      "Exit codes: 0 ok, 1 error, 2 usage error, 3 import or import-object done but some samples failed "
      "(import-object --coarse: or hoi-coarse failed for some), 4 verify found problems, 5 merge done but some "
      "rows conflicted (listed on stderr and in the report).\n"
      "list, status, show and verify open the store read-only: they never create or migrate it, and refuse "
      "a file that is not a hoikit store."};
  app.require_subcommand(1);
  app.set_version_flag("--version", hoi::VersionText("hoi-store"));
  GlobalOptions global;
  app.add_option("--log-level", global.log_level, "trace, debug, info, warn, error or off")->capture_default_str();
  app.add_option("--busy-timeout-ms", global.busy_timeout_ms,
                 "How long a write waits for another writer before failing with 'database is locked' (SQLite) "
                 "or 'lock timeout' (PostgreSQL; a URL's busy_timeout_ms overrides it, and its "
                 "statement_timeout_ms, reply_timeout_ms, connect_timeout bound the waits for the server: "
                 "schemas/README.md)")
      ->capture_default_str();

  // In the order --help lists them.
  const std::vector<Subcommand> subcommands = {AddInit(app),        AddImport(app),       AddExport(app),
                                               AddExportRecon(app), AddImportObject(app), AddImportPredictions(app),
                                               AddList(app),        AddStatus(app),       AddVerify(app),
                                               AddShow(app),        AddCopy(app),         AddMerge(app),
                                               AddAssign(app),      AddAgreement(app),    AddStats(app)};

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  try {
    hoi::InitLogging(global.log_level);
    for (const Subcommand& s : subcommands) {
      if (*s.cli) return s.run(global);
    }
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::cerr << "hoi-store: error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitUsage;
}
