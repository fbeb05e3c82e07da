/// @file controllers.cpp
/// `pamctl controllers`: one line per registered type; `pamctl controllers TYPE`: every
/// parameter with its default on `--plant`, unit, allowed values and help (control/registry.hpp).

#include <algorithm>
#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"

namespace pamctl::cli {

namespace {

struct ControllersArgs {
  std::string type;
  std::string plant = "two-link";  ///< --plant (controller_parameters' default plant, named in the output)
  bool markdown = false;
};

/// --markdown: the README's table (tests/cli/test_readme.cpp checks that they agree).
void print_markdown() {
  std::printf("| `controller.type` | what it is | plants |\n|---|---|---|\n");
  for (const auto& r : controller_registry())
    std::printf("| `%s` | %s | %s |\n", r.name.c_str(), r.summary.c_str(),
                r.needs_two_link_model ? "two-link, pam-rig" : "every plant");
}

int controllers(const ControllersArgs& a) {
  if (a.markdown) {
    if (!a.type.empty()) throw InputError("controllers --markdown: lists every type; drop '" + a.type + "'");
    print_markdown();
    return kExitOk;
  }
  if (a.type.empty()) {
    std::size_t w = 0;
    for (const auto& r : controller_registry()) w = std::max(w, r.name.size());
    for (const auto& r : controller_registry()) {
      const auto from = plugin_of(r.name);  // a plug-in's row says which file brought it
      std::printf("%-*s  %s%s%s\n", static_cast<int>(w), r.name.c_str(), r.summary.c_str(),
                  r.needs_two_link_model ? " [two-link and pam-rig plants]" : "",
                  from.empty() ? "" : (" [plug-in " + from.string() + "]").c_str());
    }
    std::printf("\n'pamctl controllers TYPE' lists a type's parameters (scenario keys under controller:).\n");
    return kExitOk;
  }
  const ControllerType& row = controller_type(a.type);
  const auto rows = controller_parameters(a.type, a.plant);
  if (const auto from = plugin_of(a.type); !from.empty()) std::printf("(plug-in %s)\n", from.c_str());
  std::printf("%s: %s\nparameters under 'controller:' (type: %s), defaults for plant type %s", row.name.c_str(),
              row.summary.c_str(), row.name.c_str(), a.plant.c_str());
  std::printf(
      " (per-joint values are for two joints; an n-joint plant repeats joint 1's; one number instead of a list is "
      "every joint's value)\n\n");
  for (const auto& p : rows) {
    std::printf("%s = %s", p.key.c_str(), p.value.c_str());
    if (!p.unit.empty()) std::printf(" [%s]", p.unit.c_str());
    std::printf("\n    %s\n    %s: %s\n", p.help.c_str(), p.kind.c_str(), p.allowed.c_str());
  }
  return kExitOk;
}

}  // namespace

Command add_controllers(CLI::App& app) {
  auto a = std::make_shared<ControllersArgs>();
  auto* sub = app.add_subcommand("controllers", "list the controller types, or one type's parameters");
  sub->footer(exit_footer("nothing is written."));
  sub->add_option("type", a->type, "a controller type: list its parameters, defaults, units and ranges");
  sub->add_flag("--markdown", a->markdown, "the list of types as a Markdown table (the README's)");
  sub->add_option("--plant", a->plant, "show the defaults for this plant type (default two-link)")
      ->check(CLI::IsMember({"two-link", "serial", "pam-rig"}));
  return with_plugin_option({sub, [a] { return controllers(*a); }});
}

}  // namespace pamctl::cli
