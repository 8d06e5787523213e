// ductile — command line entry point: one executable, one subcommand per job.
#include <cstdio>

#include "app/cli/cli_common.hpp"
#include "core/util/io.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ductile: shape control of elastoplastic wires (simulation, verification, benchmarks)"};
  app.require_subcommand(1);
  // the build: "native" (-march=native, bit for bit only against builds alike) or "portable"
  app.set_version_flag("--version", DUCTILE_NATIVE_BUILD ? "ductile 0.1.0 (native build)" : "ductile 0.1.0 (portable build)");
  ductile::register_sim_commands(app);
  ductile::register_bench_commands(app);
  ductile::register_render_commands(app);
  ductile::register_agent_commands(app);
  ductile::register_benchmark_commands(app);
  ductile::register_gui_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // one line, whatever the arguments held (a newline in a value is shown escaped)
    std::fprintf(stderr, "ductile: %s (see ductile --help)\n", ductile::printable(e.what(), 2000).c_str());
    return 2;
  }
  return ductile::cli::exit_code();
}
