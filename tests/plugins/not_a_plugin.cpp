// A test shared library without PAMCTL_PLUGIN's entry points: the loader must refuse it as "not a
// pamctl plug-in" (tests/cli/test_cli_plugin.cpp).
extern "C" __attribute__((visibility("default"))) int some_other_library_function(int x) { return x + 1; }
