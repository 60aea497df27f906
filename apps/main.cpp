// icedem: calibrate the micro-parameters of a bonded-particle DEM of sea ice.
#include <cstdio>
#include <exception>

#include "apps/commands.h"
#include "apps/exit_codes.h"

int main(int argc, char** argv) {
  CLI::App app{"icedem: calibrate bonded-particle DEM micro-parameters of sea ice"};
  app.require_subcommand(1);
  app::add_run_command(app);
  app::add_sweep_command(app);
  app::add_analyze_command(app);
  app::add_study_command(app);
  app::add_ice_command(app);
  app::add_calibrate_command(app);
  app::add_invert_command(app);
  app::add_table_command(app);
  app::add_validate_command(app);
  app::add_reference_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return app::kExitBadInput;
  } catch (const std::exception& e) {
    const app::Exit x = app::exit_of(e);
    if (x.what()[0]) std::fprintf(stderr, "icedem: %s\n", x.what());
    return x.code;
  }
  return app::kExitOk;
}
